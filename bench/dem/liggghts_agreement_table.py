#!/usr/bin/env python3
"""Table of issue 12's agreement measurement from the runs of bench/dem/liggghts_agreement.sh.

    /usr/bin/python3 bench/dem/liggghts_agreement_table.py OUT

Runs are OUT/ENGINE_sSEED (ENGINE: builtin, liggghts1 = 1 MPI rank, liggghts2 = 2 ranks). Per
engine: the mean and the seed-to-seed sample standard deviation (n - 1) of the collision frequency
per feed particle (all partners and by partner), the p50/p90/p99 of the onset energy and of the
contact work (J/kg, over all impacts on the class), k_A and k_B (OUT/RUN/rates_A|B/dem_rates.csv:
millpbm rates, contact work, threshold on) and the drum power (spectra.h5 /power).

The percentiles come from the streamed per-class summary (`onset_summary/by_energy`,
`work_summary/by_energy`: bins of 1/500 decade with count, min and max per bin), since the runs keep
no raw energies: the rank is found in the cumulative counts and interpolated linearly between the
bin's smallest and largest energy, so a percentile is exact to within one bin (0.46 %).

The test of agreement between two engines a and b: |mean_b - mean_a| <= 2 sqrt(sd_a^2/n_a +
sd_b^2/n_b) (two standard errors of the difference of the means; "yes" when it holds). An engine
with one seed has no spread of its own: it borrows the pooled seed-to-seed standard deviation of the
engines with several seeds (sqrt of the sum of their squared deviations over the sum of their n - 1),
marked with a '*'. Also printed: the ratio mean_b / mean_a. Needs numpy and h5py.
"""
import csv
import math
import os
import re
import sys

import h5py
import numpy as np

ENGINES = ["builtin", "liggghts1", "liggghts2"]
PCT = [50, 90, 99]
PARTNERS = ["ball", "wall", "feed"]  # the column order of classes/impacts (partner_types)


def summary_percentiles(group, qs):
    """Percentiles (0..100) of the energies in a summary group (count, min_v, max_v per bin)."""
    count = group["count"][:].astype(np.int64)
    lo, hi = group["min_v"][:], group["max_v"][:]
    zeros = int(group.attrs["non_positive"])
    total = zeros + int(count.sum())
    cum = zeros + np.cumsum(count)

    def value(i):  # the i-th smallest energy (0-based), placed evenly between its bin's min and max
        if i < zeros:
            return 0.0
        k = int(np.searchsorted(cum, i, side="right"))
        before = cum[k - 1] if k > 0 else zeros
        frac = (i - before) / (count[k] - 1) if count[k] > 1 else 0.5
        return lo[k] + frac * (hi[k] - lo[k])

    out = []
    for q in qs:
        rank = q / 100.0 * (total - 1)  # numpy's default ('linear') percentile
        i = int(math.floor(rank))
        j = min(i + 1, total - 1)
        out.append(value(i) + (rank - i) * (value(j) - value(i)))
    return out


def load(out, name):
    d = {}
    with h5py.File(os.path.join(out, name, "spectra.h5"), "r") as f:
        e = f.attrs.get("engine", b"builtin")
        d["engine"] = e.decode() if isinstance(e, bytes) else str(e)
        T = float(f.attrs["window_s"])
        cl = f["classes"]
        n = cl["particles"][:]
        imp = cl["impacts"][:]
        d["window_s"] = T
        d["nu"] = imp.sum(axis=1) / (n * T)
        for k, p in enumerate(PARTNERS):
            d["nu_" + p] = imp[:, k] / (n * T)
        d["onset"], d["work"] = [], []
        for c in range(len(n)):
            g = cl["class_%d" % (c + 1)]
            d["onset"].append(summary_percentiles(g["onset_summary/by_energy"], PCT))
            d["work"].append(summary_percentiles(g["work_summary/by_energy"], PCT))
        d["power_W"] = float(f["power"].attrs["power_W"])
    for form in "AB":
        with open(os.path.join(out, name, "rates_" + form, "dem_rates.csv")) as f:
            d["k_" + form] = np.array([float(r["rate_per_s"]) for r in csv.DictReader(f)])
    return d


def quantities(d, nclass):
    """(name, value) of one run, in table order."""
    rows = []
    for c in range(nclass):
        tag = "" if nclass == 1 else " class %d" % (c + 1)
        rows.append(("collisions /feed particle /s" + tag, d["nu"][c]))
        for p in ["ball", "feed", "wall"]:
            rows.append(("  with " + p + tag, d["nu_" + p][c]))
        for m in ["onset", "work"]:
            for k, q in enumerate(PCT):
                rows.append(("%s p%d [J/kg]%s" % (m, q, tag), d[m][c][k]))
        rows.append(("k_A [1/s]" + tag, d["k_A"][c]))
        rows.append(("k_B [1/s]" + tag, d["k_B"][c]))
    rows.append(("drum power [W]", d["power_W"]))
    return rows


def main():
    out = sys.argv[1]
    names = sorted(n for n in os.listdir(out) if re.fullmatch(r"(%s)_s\d+" % "|".join(ENGINES), n)
                   and os.path.exists(os.path.join(out, n, "spectra.h5")))
    runs = {n: load(out, n) for n in names}
    if not runs:
        sys.exit("no runs with spectra.h5 in " + out)
    nclass = len(next(iter(runs.values()))["nu"])
    groups = {e: [n for n in names if n.rsplit("_s", 1)[0] == e] for e in ENGINES}
    groups = {e: g for e, g in groups.items() if g}
    qnames = [q for q, _ in quantities(next(iter(runs.values())), nclass)]
    vals = {n: dict(quantities(runs[n], nclass)) for n in names}
    stats = {}  # engine -> quantity -> (mean, sd or None, n)
    pooled = {}  # quantity -> pooled sd over the engines with several seeds
    for e, g in groups.items():
        stats[e] = {}
        for q in qnames:
            v = np.array([vals[n][q] for n in g], dtype=float)
            stats[e][q] = (v.mean(), v.std(ddof=1) if len(v) > 1 else None, len(v))
    for q in qnames:
        ss = dof = 0.0
        for e, g in groups.items():
            if len(g) > 1:
                v = np.array([vals[n][q] for n in g], dtype=float)
                ss += ((v - v.mean()) ** 2).sum()
                dof += len(v) - 1
        pooled[q] = math.sqrt(ss / dof) if dof > 0 else None

    # Per run.
    print("Per run:\n")
    print("| quantity | " + " | ".join(names) + " |")
    print("|" + " --- |" * (len(names) + 1))
    for q in qnames:
        print("| %s | " % q + " | ".join("%.4g" % vals[n][q] for n in names) + " |")
    print()

    # Per engine and the tests.
    pairs = [(a, b) for a, b in [("builtin", "liggghts1"), ("builtin", "liggghts2"), ("liggghts1", "liggghts2")]
             if a in stats and b in stats]
    head = "| quantity | " + " | ".join("%s mean ± sd (n=%d)" % (e, len(groups[e])) for e in stats)
    for a, b in pairs:
        head += " | %s/%s | within 2 SE?" % (b, a)
    print("Per engine (sd: seed-to-seed sample standard deviation; test: |Δmean| ≤ 2·sqrt(sd_a²/n_a + sd_b²/n_b)):\n")
    print(head + " |")
    print("|" + " --- |" * (head.count("|")))
    fails = {p: [] for p in pairs}
    for q in qnames:
        line = "| %s | " % q
        cells = []
        for e in stats:
            m, sd, n = stats[e][q]
            cells.append("%.4g ± %s" % (m, "%.2g" % sd if sd is not None else "–"))
        line += " | ".join(cells)
        for a, b in pairs:
            ma, sa, na = stats[a][q]
            mb, sb, nb = stats[b][q]
            borrowed = ""
            ref = pooled[q]
            if sa is None:
                sa, borrowed = ref, "*"
            if sb is None:
                sb, borrowed = ref, "*"
            if sa is None or sb is None or not math.isfinite(ma) or not math.isfinite(mb):
                line += " | %.3f | – " % (mb / ma if ma else float("nan"))
                continue
            se = math.sqrt(sa * sa / na + sb * sb / nb)
            ok = abs(mb - ma) <= 2 * se
            if not ok:
                fails[(a, b)].append(q.strip())
            line += " | %.3f | %s (%.1f SE)%s" % (mb / ma if ma else float("nan"), "yes" if ok else "**no**",
                                                    abs(mb - ma) / se if se > 0 else float("inf"), borrowed)
        print(line + " |")
    print()
    for (a, b), f in fails.items():
        print("%s vs %s: outside 2 SE: %s" % (b, a, ", ".join(f) if f else "none"))
    print()

    times = {}
    if os.path.exists(os.path.join(out, "times.txt")):
        for line in open(os.path.join(out, "times.txt")):
            w = line.split()
            times[w[0]] = (float(w[1]), " ".join(w[2:]))
    print("| run | engine | window [s] | wall time of `millpbm dem` [s] | load average (1, 5, 15 min) at the end |")
    print("| --- | --- | --- | --- | --- |")
    for n in names:
        t = times.get(n, (float("nan"), ""))
        print("| %s | %s | %.4g | %.1f | %s |" % (n, runs[n]["engine"], runs[n]["window_s"], t[0], t[1]))


if __name__ == "__main__":
    main()
