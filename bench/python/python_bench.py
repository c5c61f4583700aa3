#!/usr/bin/python3
"""Issue 20's measurements of the Python module (bench/RESULTS.md, "The Python module"):

1. predict of the 2 000-class case (bench/python/austin_2000.toml): millpbm.predict() from Python,
   the mass fractions taken out as a numpy array, against the same api::predict called in a C++
   loop inside the module (_millpbm._time_cxx_predict), alternating, best of N each;
2. the Austin fit of datasets/psd/austin_30_synthetic.csv (--relative-error 0.01) with millpbm.fit()
   against SciPy's least_squares on the same problem (bench/estimation/scipy_reference.py), in this
   process;
3. four fits in a ThreadPoolExecutor of 2 threads against the same four in sequence.

    /usr/bin/python3 bench/python/python_bench.py [--repeats 10]
(with the module importable: scripts/python-develop.sh, or PYTHONPATH=app/python:build/python)."""
import argparse
import concurrent.futures
import contextlib
import io
import os
import runpy
import sys
import time

import millpbm
import _millpbm

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
CASE = os.path.join(ROOT, "bench/python/austin_2000.toml")
DATA = os.path.join(ROOT, "datasets/psd/austin_30_synthetic.csv")


def best(f, repeats):
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        f()
        times.append(time.perf_counter() - t0)
    return min(times), sorted(times)[len(times) // 2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=10)
    args = ap.parse_args()

    # 1. predict, alternating Python and C++ calls.
    o = _millpbm._PredictOptions()
    o.case_file = CASE
    py_times, cxx_times = [], []
    millpbm.predict(CASE).mass_fraction  # warm
    for _ in range(args.repeats):
        t0 = time.perf_counter()
        m = millpbm.predict(CASE).mass_fraction
        py_times.append(time.perf_counter() - t0)
        cxx_times.append(_millpbm._time_cxx_predict(o, 1))
    py_b, cxx_b = min(py_times), min(cxx_times)
    print(f"predict {m.shape[1]} classes x {m.shape[0]} times: Python {py_b * 1e3:.2f} ms, C++ {cxx_b * 1e3:.2f} ms "
          f"(best of {args.repeats}); overhead {100 * (py_b / cxx_b - 1):+.1f} %; medians "
          f"{sorted(py_times)[len(py_times) // 2] * 1e3:.2f} / {sorted(cxx_times)[len(cxx_times) // 2] * 1e3:.2f} ms")

    # 2. fit against SciPy in this process.
    fit_b, fit_m = best(lambda: millpbm.fit(DATA, relative_error=0.01), args.repeats)
    lean_b, lean_m = best(lambda: millpbm.fit(DATA, relative_error=0.01, no_profile_intervals=True), args.repeats)
    f = millpbm.fit(DATA, relative_error=0.01)
    print(f"millpbm.fit: {fit_b * 1e3:.1f} ms (best of {args.repeats}, median {fit_m * 1e3:.1f} ms), cost {f.cost:.6g}, "
          f"a_per_min {f.parameters['a_per_min'].value:.6g}")
    print(f"millpbm.fit(no_profile_intervals=True) (what SciPy's least_squares computes: the fit, no profiles): "
          f"{lean_b * 1e3:.1f} ms (best of {args.repeats}, median {lean_m * 1e3:.1f} ms)")
    try:
        import scipy  # noqa: F401
    except ImportError:
        print("scipy: not installed (python3-scipy)")
    else:
        out = io.StringIO()
        sys.argv = ["scipy_reference.py", "--repeats", "3"]
        with contextlib.redirect_stdout(out):
            runpy.run_path(os.path.join(ROOT, "bench/estimation/scipy_reference.py"), run_name="__main__")
        text = out.getvalue()
        print(text.rstrip())
        scipy_s = float(text.split(" s per fit")[0].split(",")[-1])
        print(f"SciPy / millpbm.fit = {scipy_s / fit_b:.0f}x with the profile intervals, "
              f"{scipy_s / lean_b:.0f}x without (same process, best of each)")

    # 3. four fits, 2 threads against in sequence.
    options = [dict(relative_error=0.01), dict(relative_error=0.02), dict(model="power-law", relative_error=0.01),
               dict(relative_error=0.01, fix={"beta": 4.5})]
    data = millpbm.read_psd(DATA)
    seq_b, _ = best(lambda: [millpbm.fit(data, **x) for x in options], max(3, args.repeats // 2))
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        pool_b, _ = best(lambda: list(pool.map(lambda x: millpbm.fit(data, **x), options)), max(3, args.repeats // 2))
    print(f"four fits: in sequence {seq_b * 1e3:.1f} ms, 2-thread pool {pool_b * 1e3:.1f} ms, "
          f"speed-up {seq_b / pool_b:.2f}x (best of each; {os.cpu_count()} CPUs)")


if __name__ == "__main__":
    main()
