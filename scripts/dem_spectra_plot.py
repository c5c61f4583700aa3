#!/usr/bin/python3
"""Histogram plot of millpbm DEM spectra (spectra.h5 from `millpbm dem`).

usage: /usr/bin/python3 scripts/dem_spectra_plot.py SPECTRA.h5 OUT.png [--label NAME]
           [--ref SPECTRA2.h5 --ref-label NAME2] [--liggghts-report report.txt]

One panel per energy measure (onset energy, contact work), impacts per feed particle per second
in each log bin, split by partner type (ball, wall, feed), summed over the size classes. With
--ref a second file is drawn as a black outline for comparison; with --liggghts-report the E_m
histogram of the LIGGGHTS reference post-processing (`report`, docs/lab_mill_reference.md) is drawn on the onset panel (use a
spectra.h5 made with raw_impacts = true and bins_per_decade = 2, and --em, to compare like with like).
"""
import argparse
import re

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path, em=False):
    """Histograms per partner [3, nb], per feed particle and second. em: rebuild the onset one from
    the raw impacts with spectra.py's E_m (default energy for ball and wall partners, 1/2 m* v^2 /
    (m_i + m_j) for feed-feed)."""
    f = h5py.File(path, "r")
    edges = f["energy_bin_edges_J_per_kg"][:]
    nb = len(edges) - 1
    window = float(f.attrs["window_s"])
    nfeed = float(f.attrs["feed_particles"])
    out = {}
    for measure in ("onset", "work"):
        h = np.zeros((3, nb))
        for name in f["classes"]:
            if name.startswith("class_"):
                h += f["classes"][name][measure + "_histogram"][:].reshape(3, nb)
        out[measure] = h / (nfeed * window)
    if em:
        if "impacts" not in f:
            raise SystemExit(path + ": --em needs raw impacts ([spectra] raw_impacts = true)")
        g = f["impacts"]
        pt = g["partner_type"][:]
        e = np.where(pt == 2, g["onset_pfm_J_per_kg"][:], g["onset_J_per_kg"][:])
        h = np.zeros((3, nb))
        for t in range(3):
            h[t] = np.histogram(e[pt == t], bins=edges)[0]
        out["onset"] = h / (nfeed * window)
    return edges, out


def load_liggghts_report(path):
    """Bins and impacts per feed particle per second of the E_m table in report.txt."""
    rows = []
    pat = re.compile(r"^\s*\[\s*([0-9.e+-]+),\s*([0-9.e+-]+)\)\s+(\d+)\s+(\d+)\s+(\d+)\s+(\d+)\s+([0-9.e+-]+)")
    with open(path) as f:
        for line in f:
            m = pat.match(line)
            if m:
                rows.append((float(m.group(1)), float(m.group(2)), float(m.group(7))))
    lo = np.array([r[0] for r in rows])
    hi = np.array([r[1] for r in rows])
    rate = np.array([r[2] for r in rows])
    return np.append(lo, hi[-1]), rate


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("spectra")
    ap.add_argument("png")
    ap.add_argument("--label", default="millpbm dem")
    ap.add_argument("--ref")
    ap.add_argument("--ref-label", default="reference")
    ap.add_argument("--liggghts-report")
    ap.add_argument("--em", action="store_true", help="onset panel in spectra.py's E_m convention (raw impacts)")
    a = ap.parse_args()
    edges, h = load(a.spectra, a.em)
    ref = load(a.ref) if a.ref else None
    centres = np.sqrt(edges[:-1] * edges[1:])
    widths = np.diff(np.log10(edges))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    titles = {"onset": "onset energy E_m (spectra.py convention)" if a.em else "onset energy ½m*v_n²/m_p",
              "work": "contact work of the loading phase / m_p"}
    colors = ["tab:blue", "tab:orange", "tab:green"]
    for ax, measure in zip(axes, ("onset", "work")):
        bottom = np.zeros(len(centres))
        for t, name in enumerate(("ball", "wall", "feed")):
            ax.bar(np.log10(edges[:-1]), h[measure][t], width=widths, align="edge", bottom=bottom,
                   color=colors[t], label=name, alpha=0.8)
            bottom += h[measure][t]
        if ref is not None:
            total = ref[1][measure].sum(axis=0)
            ax.step(np.log10(ref[0][:-1]), total, where="post", color="k", label=a.ref_label)
        if a.liggghts_report and measure == "onset":
            le, lr = load_liggghts_report(a.liggghts_report)
            ax.step(np.log10(le), np.append(lr, lr[-1]), where="post", color="k", lw=1.5,
                    label="LIGGGHTS reference (E_m)")
        ax.set_title(titles[measure])
        ax.set_xlabel("log10 E [J/kg]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("impacts per feed particle per s, per bin")
    axes[0].legend(title=a.label, fontsize=8, title_fontsize=8, loc="upper left")
    fig.tight_layout()
    fig.savefig(a.png, dpi=120)


if __name__ == "__main__":
    main()
