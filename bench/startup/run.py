#!/usr/bin/python3
"""Whole-process times of millpbm commands, side by side (bench/RESULTS.md, "Start-up").

Each command is run N times, the commands interleaved round by round so a noisy spell of the
machine hits all of them; the best and the median wall time of each are printed, and the ratios
the issue asks for: `--help` and a cvode `predict` against /bin/true (the cost of any process here),
and a whole `millpbm fit` process against a whole SciPy process on the same data.

    /usr/bin/python3 bench/startup/run.py [--millpbm build/millpbm] [--reference OLD/millpbm] [--rounds 20]
"""
import argparse
import os
import statistics
import subprocess
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--millpbm", default=os.path.join(ROOT, "build", "millpbm"))
    ap.add_argument("--reference", help="another millpbm executable (an older build) to time beside it")
    ap.add_argument("--rounds", type=int, default=20)
    ap.add_argument("--scipy-rounds", type=int, default=3)
    a = ap.parse_args()
    out = tempfile.mkdtemp()
    case = os.path.join(ROOT, "datasets", "cases", "austin_20.toml")
    data = os.path.join(ROOT, "datasets", "psd", "austin_30_synthetic.csv")
    commands = {"/bin/true": ["/bin/true"]}
    builds = [("", a.millpbm)] + ([("reference ", a.reference)] if a.reference else [])
    for label, exe in builds:
        commands[label + "millpbm --help"] = [exe, "--help"]
        commands[label + "millpbm predict (cvode, austin_20)"] = [exe, "predict", case, "--out", out + "/p", "--quiet"]
        commands[label + "millpbm fit (austin, 30 x 7)"] = [exe, "fit", data, "--relative-error", "0.01", "--out", out + "/f"]
    scipy = ["/usr/bin/python3", os.path.join(ROOT, "bench", "estimation", "scipy_reference.py"), "--data", data, "--repeats", "1"]
    times = {k: [] for k in commands}
    times["SciPy fit process"] = []
    for r in range(a.rounds):
        for name, cmd in commands.items():
            t0 = time.perf_counter()
            subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, check=True)
            times[name].append(time.perf_counter() - t0)
        if r < a.scipy_rounds:
            t0 = time.perf_counter()
            subprocess.run(scipy, stdout=subprocess.DEVNULL, check=True)
            times["SciPy fit process"].append(time.perf_counter() - t0)
    width = max(len(k) for k in times)
    for name, t in times.items():
        print(f"{name:<{width}}  best {min(t) * 1e3:8.2f} ms  median {statistics.median(t) * 1e3:8.2f} ms  ({len(t)} runs)")
    floor = min(times["/bin/true"])
    print(f"start-up above /bin/true: --help {(min(times['millpbm --help']) - floor) * 1e3:.2f} ms, "
          f"predict {(min(times['millpbm predict (cvode, austin_20)']) - floor) * 1e3:.2f} ms (whole command, solve and writing included)")
    ratio = min(times["SciPy fit process"]) / min(times["millpbm fit (austin, 30 x 7)"])
    print(f"whole fit process: SciPy / millpbm = {ratio:.0f}x (best of each)")
    if a.reference:
        for what in ("millpbm --help", "millpbm predict (cvode, austin_20)", "millpbm fit (austin, 30 x 7)"):
            print(f"{what}: reference / this build = {min(times['reference ' + what]) / min(times[what]):.1f}x")


if __name__ == "__main__":
    main()
