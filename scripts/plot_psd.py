#!/usr/bin/env python3
"""Plots the output folder of `millpbm predict` or of `millpbm fit` (told apart by their files):

  predict folder (DIR/psd.h5): cumulative passing against size, one curve per time; the density
      q3 = m_i / ln(x_i/x_{i+1}) on log axes; and x80 (P80) against time from DIR/psd_stats.csv.
  fit folder (DIR/psd_fit.csv): measured (circles) against fitted (lines) cumulative passing per
      time; and x80 (P80) against time, measured and fitted, from DIR/psd_stats.csv.

Writes DIR/psd.png (predict) or DIR/psd_fit.png (fit). Needs numpy and matplotlib (and h5py for a
predict folder)."""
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


def plot_predict(out_dir, plt, np):
    import h5py

    with h5py.File(os.path.join(out_dir, "psd.h5"), "r") as f:
        upper = f["grid/upper_m"][:]
        lower = f["grid/lower_m"][:]
        times = f["times_s"][:]
        m = f["mass_fraction"][:]
        case = f.attrs.get("case_file", "")
    if isinstance(case, bytes):
        case = case.decode()
    # passing fraction at each upper edge: everything in that class and finer
    passing = np.cumsum(m[:, ::-1], axis=1)[:, ::-1]
    stats = os.path.join(out_dir, "psd_stats.csv")
    fig, axes = plt.subplots(1, 3 if os.path.exists(stats) else 2, figsize=(16 if os.path.exists(stats) else 11, 4.5))
    ax1, ax2 = axes[0], axes[1]
    colors = plt.cm.viridis(np.linspace(0, 0.9, len(times)))
    for t, p, mi, c in zip(times, passing, m, colors):
        ax1.semilogx(upper * 1e6, p, "o-", ms=3, color=c, label=f"{t / 60:g} min")
        width = np.log(upper[:-1] / lower[:-1])
        ax2.loglog(np.sqrt(upper[:-1] * lower[:-1]) * 1e6, np.maximum(mi[:-1] / width, 1e-12), "-", color=c)
    ax1.set_xlabel("size x [µm]")
    ax1.set_ylabel("mass fraction passing x [-]")
    ax1.set_ylim(0, 1.02)
    ax1.grid(True, which="both", alpha=0.3)
    ax1.legend(title="grinding time", fontsize=8)
    ax2.set_xlabel("representative size [µm]")
    ax2.set_ylabel("density m_i / ln(x_i/x_{i+1}) [-]")
    ax2.set_ylim(1e-6, None)
    ax2.grid(True, which="both", alpha=0.3)
    if os.path.exists(stats):
        rows = read_csv(stats)
        for row in rows:
            row["time_min"] = str(number(row["time_s"]) / 60.0)
        p80_axis(axes[2], rows, "time_min", "x80_m", 1e6, lambda row: "predicted")
    fig.suptitle(f"millpbm predict: {os.path.basename(case)}")
    return fig, os.path.join(out_dir, "psd.png")


def plot_fit(out_dir, plt, np):
    rows = read_csv(os.path.join(out_dir, "psd_fit.csv"))
    times = sorted({number(r["time_min"]) for r in rows})
    stats = os.path.join(out_dir, "psd_stats.csv")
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


def main(argv=None):
    parser = argparse.ArgumentParser(
        description="Plot a `millpbm predict` folder (psd.h5) or a `millpbm fit` folder (psd_fit.csv): size "
        "distributions and x80 (P80) against time. Writes DIR/psd.png or DIR/psd_fit.png.")
    parser.add_argument("folder", help="output folder of millpbm predict or millpbm fit")
    args = parser.parse_args(argv)
    out_dir = args.folder
    is_fit = os.path.exists(os.path.join(out_dir, "psd_fit.csv"))
    if not is_fit and not os.path.exists(os.path.join(out_dir, "psd.h5")):
        print(f"plot_psd.py: {out_dir}: neither psd.h5 (predict) nor psd_fit.csv (fit) is there", file=sys.stderr)
        return 2
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, target = (plot_fit if is_fit else plot_predict)(out_dir, plt, np)
    fig.tight_layout()
    fig.savefig(target + ".tmp.png", dpi=110)
    os.replace(target + ".tmp.png", target)
    print(f"wrote {target}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
