#!/usr/bin/env python3
"""Plots a prediction (DIR/psd.h5 of `millpbm predict`) as cumulative passing vs size, one curve per
time, and the density q3 = m_i / ln(x_i/x_{i+1}) on log axes. Writes DIR/psd.png.

Usage: /usr/bin/python3 scripts/plot_psd.py DIR   (Debian's python3 with h5py and matplotlib)"""
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np


def main():
    out_dir = sys.argv[1]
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
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4.5))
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
    fig.suptitle(f"millpbm predict: {os.path.basename(case)}")
    fig.tight_layout()
    target = os.path.join(out_dir, "psd.png")
    fig.savefig(target + ".tmp.png", dpi=110)
    os.replace(target + ".tmp.png", target)
    print(f"wrote {target}")


if __name__ == "__main__":
    main()
