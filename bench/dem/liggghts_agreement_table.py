#!/usr/bin/env python3
"""Table of issue 12's agreement measurement from the runs of bench/dem/liggghts_agreement.sh.

    /usr/bin/python3 bench/dem/liggghts_agreement_table.py OUT

For every run: collision frequency per feed particle (all partners and by partner), percentiles
of the onset energy and of the contact work (J/kg), k_A and k_B per class (millpbm rates, contact
work, with threshold), the wall time of the run. Then the run-to-run spread of the built-in
engine (|seed 1 - seed 2| relative to their mean) and each LIGGGHTS run's deviation from the
built-in mean in units of that spread (<= 1: within the spread). Needs numpy and h5py.
"""
import csv
import os
import sys

import h5py
import numpy as np

RUNS = ["builtin_seed1", "builtin_seed2", "liggghts_ranks1", "liggghts_ranks2", "liggghts_seed2"]
PCT = [50, 90, 99]


def load(out, name):
    d = {}
    with h5py.File(os.path.join(out, name, "spectra.h5"), "r") as f:
        d["engine"] = f.attrs.get("engine", b"builtin")
        if isinstance(d["engine"], bytes):
            d["engine"] = d["engine"].decode()
        T = float(f.attrs["window_s"])
        cl = f["classes"]
        n = cl["particles"][:]
        imp = cl["impacts"][:]
        d["window_s"] = T
        d["nu"] = imp.sum(axis=1) / (n * T)
        for k, p in enumerate(["ball", "wall", "feed"]):
            d["nu_" + p] = imp[:, k] / (n * T)
        d["onset"], d["work"] = [], []
        for c in range(len(n)):
            g = cl["class_%d" % (c + 1)]
            d["onset"].append(np.percentile(g["onset_J_per_kg"][:], PCT))
            d["work"].append(np.percentile(g["contact_work_J_per_kg"][:], PCT))
    for form in "AB":
        with open(os.path.join(out, name, "rates_" + form, "rates.csv")) as f:
            d["k_" + form] = np.array([float(r["rate_per_s"]) for r in csv.DictReader(f)])
    return d


def main():
    out = sys.argv[1]
    runs = {r: load(out, r) for r in RUNS if os.path.exists(os.path.join(out, r, "spectra.h5"))}
    times = {}
    if os.path.exists(os.path.join(out, "times.txt")):
        for line in open(os.path.join(out, "times.txt")):
            w = line.split()
            times[w[0]] = (float(w[1]), " ".join(w[2:]))
    nclass = len(next(iter(runs.values()))["nu"])
    rows = []  # (quantity, values per run)
    for c in range(nclass):
        tag = "" if nclass == 1 else " class %d" % (c + 1)
        rows.append(("collisions /feed particle /s" + tag, [runs[r]["nu"][c] for r in runs]))
        for p in ["ball", "feed", "wall"]:
            rows.append(("  with " + p + tag, [runs[r]["nu_" + p][c] for r in runs]))
        for m, label in [("onset", "onset"), ("work", "work")]:
            for k, q in enumerate(PCT):
                rows.append(("%s p%d [J/kg]%s" % (label, q, tag), [runs[r][m][c][k] for r in runs]))
        rows.append(("k_A [1/s]" + tag, [runs[r]["k_A"][c] for r in runs]))
        rows.append(("k_B [1/s]" + tag, [runs[r]["k_B"][c] for r in runs]))
    names = list(runs)
    have_spread = "builtin_seed1" in runs and "builtin_seed2" in runs
    head = "| quantity | " + " | ".join(names) + " |"
    if have_spread:
        head += " spread (seeds) | " + " | ".join("%s dev/spread" % n for n in names if n.startswith("liggghts")) + " |"
    print(head)
    print("|" + " --- |" * (head.count("|") - 1))
    for q, vals in rows:
        line = "| %s | " % q + " | ".join("%.4g" % v for v in vals) + " |"
        if have_spread:
            a, b = vals[names.index("builtin_seed1")], vals[names.index("builtin_seed2")]
            mean, spread = 0.5 * (a + b), abs(a - b)
            line += " %.1f %% |" % (100 * spread / mean if mean else 0)
            for n in names:
                if n.startswith("liggghts"):
                    v = vals[names.index(n)]
                    line += " %.2f |" % (abs(v - mean) / spread if spread else float("inf"))
        print(line)
    print()
    print("| run | engine | window [s] | wall time of `millpbm dem` [s] | load average (1, 5, 15 min) at the end |")
    print("| --- | --- | --- | --- | --- |")
    for n in names:
        t = times.get(n, (float("nan"), ""))
        print("| %s | %s | %.4g | %.1f | %s |" % (n, runs[n]["engine"], runs[n]["window_s"], t[0], t[1]))


if __name__ == "__main__":
    main()
