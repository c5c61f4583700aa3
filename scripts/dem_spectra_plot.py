#!/usr/bin/python3
"""Histogram plot of millpbm DEM spectra (spectra.h5 from `millpbm dem`).

usage: /usr/bin/python3 scripts/dem_spectra_plot.py SPECTRA.h5 OUT.png [--label NAME] [--ref SPECTRA2.h5 --ref-label NAME2]

One panel per energy measure (onset energy, contact work), impacts per feed particle per second
in each log bin, split by partner type (ball, wall, feed), summed over the size classes. With
--ref a second file is drawn as a black outline for comparison.
"""
import argparse

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402


def load(path):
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
    return edges, out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("spectra")
    ap.add_argument("png")
    ap.add_argument("--label", default="millpbm dem")
    ap.add_argument("--ref")
    ap.add_argument("--ref-label", default="reference")
    a = ap.parse_args()
    edges, h = load(a.spectra)
    ref = load(a.ref) if a.ref else None
    centres = np.sqrt(edges[:-1] * edges[1:])
    widths = np.diff(np.log10(edges))
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    titles = {"onset": "onset energy ½m*v_n²/m_p", "work": "contact work of the loading phase / m_p"}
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
        ax.set_title(titles[measure])
        ax.set_xlabel("log10 E [J/kg]")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("impacts per feed particle per s, per bin")
    axes[0].legend(title=a.label)
    fig.tight_layout()
    fig.savefig(a.png, dpi=120)


if __name__ == "__main__":
    main()
