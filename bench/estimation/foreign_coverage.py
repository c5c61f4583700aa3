#!/usr/bin/env python3
"""Coverage of k_1's 95 % intervals on replicates of a sieve table millpbm did not make.

The cumulative kinetic table of scripts/make_foreign_psd.py (SYNTHETIC: R(x,t) = exp(-K (x/x_f)^n t),
written as a lab writes a sieve table, in grams of a 500 g charge with 2 % relative and 0.05 g
absolute scatter and a 0.5-1.5 % sieving loss) has one quantity whose truth is known exactly: its
top class -2360+1700 µm is first order with k_1 = K = 0.35 /min. This script writes N replicates
(fresh noise, seeds 1000 ...), fits each with `millpbm fit --model austin` under three error models
(none; the relative part as stated; both parts as stated; none and both with the sandwich covariance,
--robust-covariance) and counts how often k_1's Wald and
profile intervals hold 0.35. With --compare-kinetics it also counts the verdicts (the table is
first order at its top size: first order should be rejected in about the test's false-alarm rate).

Usage (from the repository root, after the build):
    /usr/bin/python3 bench/estimation/foreign_coverage.py [N] [--compare-kinetics] [--millpbm build/millpbm]
Prints a markdown table for bench/RESULTS.md.
"""
import argparse
import concurrent.futures
import contextlib
import csv
import io
import math
import os
import pathlib
import subprocess
import sys
import tempfile

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import make_foreign_psd as foreign  # noqa: E402

K1_TRUE_PER_MIN = 0.35
CHARGE_G = 500.0
ERROR_MODELS = {
    "none (one common σ, estimated)": [],
    "--relative-error 0.02": ["--relative-error", "0.02"],
    "--relative-error 0.02 --absolute-error 1e-4": ["--relative-error", "0.02", "--absolute-error", f"{0.05 / CHARGE_G:g}"],
    "none, --robust-covariance": ["--robust-covariance"],
    "--relative-error 0.02 --absolute-error 1e-4 --robust-covariance":
        ["--relative-error", "0.02", "--absolute-error", f"{0.05 / CHARGE_G:g}", "--robust-covariance"],
}


def number(text):
    return float(text) if text not in ("", "nan") else math.nan


def k1_row(folder):
    with open(folder / "k_fit.csv", newline="") as f:
        rows = list(csv.DictReader(line for line in f if not line.startswith("#")))
    return rows[0]


def one(millpbm, model, table, args, out, compare):
    command = [millpbm, "fit", str(table), "--model", model, "--out", str(out), "--quiet", *args]
    if compare:
        command.append("--compare-kinetics")
    p = subprocess.run(command, capture_output=True, text=True)
    # 3: the optimiser did not converge; the outputs are where it stopped, and count (they are what
    # the user gets), with the fit counted as not converged.
    if p.returncode not in (0, 3):
        return {"error": p.stderr.strip()[-300:]}
    k = k1_row(out)
    result = {key: number(k[col]) for key, col in (("k", "k_fit_per_min"), ("wald_low", "k_fit_ci95_low_per_min"),
                                                     ("wald_high", "k_fit_ci95_high_per_min"),
                                                     ("profile_low", "k_fit_profile_low_per_min"),
                                                     ("profile_high", "k_fit_profile_high_per_min"))}
    result["converged"] = p.returncode == 0
    if compare:
        # First order is rejected when another candidate's AIC is lower by more than 10, i.e. when
        # first order's delta_aic (AIC − the lowest) exceeds 10 (kinetics.csv; --quiet prints no verdict).
        with open(out / "kinetics.csv", newline="") as f:
            table = {row["kinetics"]: row for row in csv.DictReader(line for line in f if not line.startswith("#"))}
        result["rejected"] = number(table["first-order"]["delta_aic"]) > 10.0
    return result


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("replicates", type=int, nargs="?", default=50)
    parser.add_argument("--millpbm", default=str(ROOT / "build" / "millpbm"))
    parser.add_argument("--compare-kinetics", action="store_true")
    parser.add_argument("--model", default="austin", help="the fit's --model (default austin)")
    a = parser.parse_args()
    jobs = []
    with tempfile.TemporaryDirectory() as tmp, concurrent.futures.ThreadPoolExecutor(os.cpu_count() or 2) as pool:
        tmp = pathlib.Path(tmp)
        for r in range(a.replicates):
            table = tmp / f"replicate_{r}.csv"
            with contextlib.redirect_stdout(io.StringIO()):  # its "wrote ..." line, once per replicate
                foreign.write(table, f"replicate {r}", f"replicate {r} of the cumulative kinetic table (seed {1000 + r})",
                              foreign.grams_retained(foreign.oversize_cumulative_kinetic, np.random.default_rng(1000 + r)))
            for name, args in ERROR_MODELS.items():
                out = tmp / f"fit_{r}_{len(jobs)}"
                jobs.append((name, pool.submit(one, a.millpbm, a.model, table, args, out, a.compare_kinetics)))
        results = {name: [] for name in ERROR_MODELS}
        for name, job in jobs:
            results[name].append(job.result())
    print(f"k_1 of the cumulative kinetic table (truth {K1_TRUE_PER_MIN} /min), {a.replicates} replicates, "
          f"`millpbm fit --model {a.model}`{' --compare-kinetics' if a.compare_kinetics else ''}:\n")
    head = "| error model | converged | Wald covers | profile covers | median k_1 | median Wald half-width |"
    if a.compare_kinetics:
        head += " first order rejected |"
    print(head)
    print("|" + " --- |" * (head.count("|") - 1))
    for name, rs in results.items():
        ok = [r for r in rs if "error" not in r]
        for r in rs:
            if "error" in r:
                print(f"  ({name}: {r['error']})", file=sys.stderr)
        wald = sum(1 for r in ok if r["wald_low"] <= K1_TRUE_PER_MIN <= r["wald_high"])
        prof = sum(1 for r in ok if r["profile_low"] <= K1_TRUE_PER_MIN <= r["profile_high"])
        ks = sorted(r["k"] for r in ok)
        halves = sorted(0.5 * (r["wald_high"] - r["wald_low"]) for r in ok)
        converged = sum(1 for r in ok if r["converged"])
        line = (f"| {name} | {converged}/{len(rs)} | {100 * wald / len(ok):.0f} % ({wald}/{len(ok)}) | "
                f"{100 * prof / len(ok):.0f} % ({prof}/{len(ok)}) | {ks[len(ks) // 2]:.4f} | {halves[len(halves) // 2]:.4f} |")
        if a.compare_kinetics:
            rejected = sum(1 for r in ok if r["rejected"])
            line += f" {rejected}/{len(ok)} |"
        print(line)


if __name__ == "__main__":
    main()
