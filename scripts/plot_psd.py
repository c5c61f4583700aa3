#!/usr/bin/env python3
"""Plots the output folder of `millpbm predict`, `millpbm fit` or `millpbm dem` (told apart by their
files, which no two commands share; a folder holding several kinds gets a plot of each):

  predict folder (DIR/psd.csv, µm and min): cumulative passing against size, one curve per time;
      the density q3 = m_i / ln(x_i/x_{i+1}) on log axes; and x80 (P80) against time from
      DIR/psd_stats.csv.
  fit folder (DIR/psd_fit.csv): measured (circles) against fitted (lines) cumulative passing per
      time; and x80 (P80) against time, measured and fitted, from DIR/psd_fit_stats.csv.
  dem folder with [breakage] (DIR/psd_dem.csv): the DEM-made size distributions.

Writes DIR/psd.png (predict), DIR/psd_fit.png (fit), DIR/psd_dem.png (dem). Needs numpy and
matplotlib."""
import argparse
import csv
import math
import os
import sys


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        return float(text)
    except ValueError:
        return math.nan


def p80_axis(ax, rows, time_key, size_key, scale, label_of):
    """x80 against time from psd_stats.csv rows, one series per label (measured / fitted)."""
    series = {}
    for row in rows:
        series.setdefault(label_of(row), []).append((number(row[time_key]), number(row[size_key]) * scale))
    for label, points in series.items():
        points.sort()
        t = [p[0] for p in points]
        x = [p[1] for p in points]
        # Measured: points; fitted: the model's line through them; a prediction: its output times.
        ax.plot(t, x, {"measured": "o", "fitted": "-"}.get(label, "o-"), ms=4, label=label)
    ax.set_xlabel("grinding time [min]")
    ax.set_ylabel("x80 (P80) [µm]")
    ax.grid(True, alpha=0.3)
    if len(series) > 1:
        ax.legend(fontsize=8)


def class_table(rows, time_key):
    """Times (min), upper and lower edges (µm) and the mass fractions [time][class] of a class table
    in psd.csv's layout (time_min,class,upper_um,lower_um,mass_fraction)."""
    times = sorted({number(r[time_key]) for r in rows})
    classes = sorted({int(r["class"]) for r in rows})
    upper = [0.0] * len(classes)
    lower = [0.0] * len(classes)
    m = [[0.0] * len(classes) for _ in times]
    for r in rows:
        i = int(r["class"]) - 1
        upper[i], lower[i] = number(r["upper_um"]), number(r["lower_um"])
        m[times.index(number(r[time_key]))][i] = number(r["mass_fraction"])
    return times, upper, lower, m


def size_axes(ax1, ax2, times, upper, lower, m, np, plt):
    """Cumulative passing against size, and the density q3, one curve per time (min)."""
    upper, lower, m = np.array(upper), np.array(lower), np.array(m)
    passing = np.cumsum(m[:, ::-1], axis=1)[:, ::-1]  # everything in the class and finer
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(times)))
    for t, p, mi, c in zip(times, passing, m, colors):
        ax1.semilogx(upper, p, "o-", ms=3, color=c, label=f"{t:g} min")
        width = np.log(upper[:-1] / lower[:-1])
        ax2.loglog(np.sqrt(upper[:-1] * lower[:-1]), np.maximum(mi[:-1] / width, 1e-12), "-", color=c)
    ax1.set_xlabel("size x [µm]")
    ax1.set_ylabel("mass fraction passing x [-]")
    ax1.set_ylim(0, 1.02)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(title="grinding time", fontsize=8)
    ax2.set_xlabel("representative size [µm]")
    ax2.set_ylabel("density m_i / ln(x_i/x_{i+1}) [-]")
    ax2.set_ylim(1e-6, None)
    ax2.grid(True, which="both", alpha=0.3)


def plot_predict(out_dir, plt, np):
    """A `millpbm predict` folder: psd.csv (time_min, µm) and psd_stats.csv; no h5py needed."""
    times, upper, lower, m = class_table(read_csv(os.path.join(out_dir, "psd.csv")), "time_min")
    stats = os.path.join(out_dir, "psd_stats.csv")
    fig, axes = plt.subplots(1, 3 if os.path.exists(stats) else 2, figsize=(16 if os.path.exists(stats) else 11, 4.5))
    size_axes(axes[0], axes[1], times, upper, lower, m, np, plt)
    if os.path.exists(stats):
        p80_axis(axes[2], read_csv(stats), "time_min", "x80_um", 1.0, lambda row: "predicted")
    fig.suptitle(f"millpbm predict: {os.path.abspath(out_dir)}")
    return fig, os.path.join(out_dir, "psd.png")


def plot_dem_psd(out_dir, plt, np):
    """A `millpbm dem` folder with [breakage]: psd_dem.csv (upper_um,lower_um,t_<T>_s ...)."""
    with open(os.path.join(out_dir, "psd_dem.csv"), newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    time_columns = [k for k in rows[0] if k.startswith("t_") and k.endswith("_s")]
    times = [number(k[2:-2]) / 60.0 for k in time_columns]
    upper = [number(r["upper_um"]) for r in rows]
    lower = [number(r["lower_um"]) for r in rows]
    m = [[number(r[k]) for r in rows] for k in time_columns]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.5))
    size_axes(axes[0], axes[1], times, upper, lower, m, np, plt)
    fig.suptitle(f"millpbm dem (breakage): {os.path.abspath(out_dir)}")
    return fig, os.path.join(out_dir, "psd_dem.png")


def plot_fit(out_dir, plt, np):
    rows = read_csv(os.path.join(out_dir, "psd_fit.csv"))
    times = sorted({number(r["time_min"]) for r in rows})
    stats = os.path.join(out_dir, "psd_fit_stats.csv")
    fig, axes = plt.subplots(1, 2 if os.path.exists(stats) else 1, figsize=(11 if os.path.exists(stats) else 6, 4.5),
                             squeeze=False)
    ax1 = axes[0][0]
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(times)))
    for t, c in zip(times, colors):
        table = sorted((r for r in rows if number(r["time_min"]) == t), key=lambda r: -number(r["upper_um"]))
        upper = np.array([number(r["upper_um"]) for r in table])
        # Cumulative passing at each upper edge: the class and every finer one (a missing value as 0).
        measured = np.cumsum(np.nan_to_num([number(r["measured"]) for r in table])[::-1])[::-1]
        fitted = np.cumsum(np.nan_to_num([number(r["predicted"]) for r in table])[::-1])[::-1]
        ax1.semilogx(upper, measured, "o", ms=4, mfc="none", color=c, label=f"{t:g} min")
        ax1.semilogx(upper, fitted, "-", color=c)
    ax1.set_xlabel("size x [µm]")
    ax1.set_ylabel("mass fraction passing x [-]")
    ax1.set_ylim(0, 1.02)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(title="measured (o), fitted (—)", fontsize=8)
    if os.path.exists(stats):
        p80_axis(axes[0][1], read_csv(stats), "time_min", "x80_um", 1.0, lambda row: row["source"])
    fig.suptitle(f"millpbm fit: {os.path.abspath(out_dir)}")
    return fig, os.path.join(out_dir, "psd_fit.png")


# The folder kinds, told apart by the file each command writes (src/common/output_names.h); a
# folder holding several (predict --out into a fit folder) gets one plot of each.
KINDS = [("psd_fit.csv", "fit", plot_fit), ("psd.csv", "predict", plot_predict), ("psd_dem.csv", "dem", plot_dem_psd)]


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Plot a `millpbm predict` folder (psd.csv), a `millpbm fit` folder (psd_fit.csv) or a "
        "`millpbm dem` folder with breakage (psd_dem.csv): size distributions, and x80 (P80) against time. "
        "Writes DIR/psd.png, DIR/psd_fit.png or DIR/psd_dem.png, one for each kind the folder holds.")
    parser.add_argument("folder", help="output folder of millpbm predict, fit or dem")
    args = parser.parse_args(argv)
    out_dir = args.folder
    kinds = [k for k in KINDS if os.path.exists(os.path.join(out_dir, k[0]))]
    if not kinds:
        print(f"plot_psd.py: {out_dir}: none of psd.csv (predict), psd_fit.csv (fit) or psd_dem.csv (dem) is there",
              file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    for _, _, plot in kinds:
        fig, target = plot(out_dir, plt, np)
        fig.tight_layout()
        fig.savefig(target + ".tmp.png", dpi=110)
        plt.close(fig)
        os.replace(target + ".tmp.png", target)
        print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
