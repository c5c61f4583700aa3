#!/usr/bin/env python3
"""`millpbm fit --compare-kinetics` on sieve tables that millpbm did not make (issue 18).

tests/estimation/data/foreign_*.csv are lab-style sieve tables (grams retained, sieving loss,
rounding) from two empirical descriptions of batch grinding that are not population balances
(scripts/make_foreign_psd.py; SYNTHETIC, not measured). Each is fitted with no error model (one
common σ estimated) and with --relative-error 0.02, and the answer must be trustworthy:

- no candidate that contains first order ends above first order's cost;
- a flag "X on its lower/upper bound" or "on bounds: X" is true of params.csv (the parameter sits on
  the bound params.csv names);
- every interval in params.csv lies inside the bounds params.csv gives, every k_i interval is
  positive around k_i, and the model's band for the mass fractions lies in [0, 1];
- the error model is stated (summary, report), and against a stated one the χ² lack-of-fit test
  warns where the residuals are far beyond it;
- the verdict calls the reported candidate a description exactly when it has no kinetics flags,
  and names the right answer: the cumulative kinetic model's top size is exactly first order (first
  order describes it); the Rosin–Rammler evolution is no population balance (no candidate does);
- the report's first block gives the verdict, the reported kinetics in the title, R², RMSE, AIC,
  the error model and convergence, before the parameter table.

Usage: foreign_data_test.py MILLPBM REPO_ROOT WORK_DIR [--laser]
"""
import csv
import json
import math
import pathlib
import re
import shutil
import subprocess
import sys

FIRST_ORDER_IN_EVERY_CANDIDATE = True  # cushioning/power c = 0, cv = 0, two populations r = 1
EXPECTED = {  # data file -> what the verdict must say
    "foreign_cumulative_kinetic.csv": "first-order describes the data",
    "foreign_rosin_rammler.csv": "no candidate describes the data",
}
ERROR_MODELS = {"none": [], "relative 2 %": ["--relative-error", "0.02"]}
# With --laser (label slow, 18 s): the laser-diffraction export of tests/estimation/data (100 log
# bins, volume %, a log-normal of constant spread whose median shrinks: no population balance keeps
# that shape), fitted as a user would, without an error model.
LASER = {"laser_diffraction_synthetic.txt": "no candidate describes the data"}
LASER_OPTIONS = {"none": ["--quantity", "volume_percent"]}
failures = []


def fail(what):
    failures.append(what)
    print("FAIL:", what)


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(line for line in f if not line.startswith("#")))


def number(text):
    return float(text) if text not in ("", "nan") else math.nan


def kinetics_flags(flags):
    """The flags that speak against the kinetics: all but "on bounds: ..." (estimation/README.md)."""
    return [f for f in flags.split("; ") if f and not f.startswith("on bounds: ")]


# fit.h5's /kinetics_comparison as plain Python values, read by whichever Python has h5py (the
# test's own, or Debian's: python3-h5py, scripts/install-deps.sh); None, with a note, without one.
H5_READ = r"""
import json, sys, h5py
with h5py.File(sys.argv[1], "r") as f:
    g = f["kinetics_comparison"]
    text = lambda v: v.decode() if isinstance(v, bytes) else str(v)
    print(json.dumps({"kinetics": [text(k) for k in g["kinetics"][:]],
                      **{c: [float(x) for x in g[c][:]] for c in ("cost", "aic", "delta_aic")},
                      "verdict": text(g.attrs["verdict"]),
                      "first_order_rejected": float(g.attrs["first_order_rejected"])}))
"""


def kinetics_comparison_h5(path):
    for python in (sys.executable, "/usr/bin/python3"):
        if subprocess.run([python, "-c", "import h5py"], capture_output=True).returncode == 0:
            r = subprocess.run([python, "-c", H5_READ, str(path)], capture_output=True, text=True)
            if r.returncode != 0:
                fail(f"{path}: /kinetics_comparison unreadable: {r.stderr.strip()}")
            return json.loads(r.stdout)
    print("note: no Python with h5py; fit.h5's /kinetics_comparison is not checked")
    return None


def check(millpbm, data, error_model, extra, work):
    tag = f"{data.name} ({error_model})"
    out = work / (data.stem + "_" + error_model.replace(" ", "_").replace("%", "pc"))
    run = subprocess.run([millpbm, "fit", str(data), "--compare-kinetics", *extra, "--out", str(out)],
                         capture_output=True, text=True)
    log = run.stdout + run.stderr
    if run.returncode != 0:
        fail(f"{tag}: exit {run.returncode}: {log}")
        return
    candidates = {r["kinetics"]: r for r in rows(out / "kinetics.csv")}
    first_cost = number(candidates["first-order"]["cost"])
    for name, r in candidates.items():
        cost = number(r["cost"])
        # To the integration error: first order is solved in closed form, the others by CVODES at
        # rtol 1e-8, which moves a cost of weighted residuals (sd 2 % of the value) by ~1e-6 relative
        # where a candidate ends on its first-order point (ΔAIC ~ N·1e-6, nothing next to 2).
        if FIRST_ORDER_IN_EVERY_CANDIDATE and not cost <= first_cost * (1 + 1e-5):
            fail(f"{tag}: {name} ends above first order: cost {cost} > {first_cost}")

    params = rows(out / "params.csv")
    setting = [p["name"] for p in params if p["flags"] == "setting" and p["name"].startswith("kinetics_")
               and p["name"] != "kinetics_reference_um"]
    if len(setting) != 1:
        fail(f"{tag}: params.csv has no single kinetics row: {setting}")
        return
    reported = setting[0][len("kinetics_"):].replace("_", "-")
    by_name = {p["name"]: p for p in params if p["flags"] != "setting"}
    flags = candidates[reported]["flags"]

    def on_bound(name, side):
        p = by_name.get(name)
        if p is None:
            return False
        v, lo, hi = number(p["value"]), number(p["lower_bound"]), number(p["upper_bound"])
        tol = 1e-6 * (hi - lo)
        return (side in ("lower", "either") and v <= lo + tol) or (side in ("upper", "either") and v >= hi - tol)

    for f in flags.split("; "):
        m = re.match(r"(\w+) on its (lower|upper) bound", f)
        if m and not on_bound(m.group(1), m.group(2)):
            fail(f"{tag}: kinetics.csv says '{f}' of {reported}, params.csv has {by_name[m.group(1)]}")
        if f.startswith("on bounds: "):
            for name in f[len("on bounds: "):].split(", "):
                if not on_bound(name, "either"):
                    fail(f"{tag}: kinetics.csv says {name} is on a bound, params.csv has {by_name.get(name)}")
    for name, p in by_name.items():
        lo, hi, value = number(p["lower_bound"]), number(p["upper_bound"]), number(p["value"])
        if not lo <= value <= hi:
            fail(f"{tag}: {name} = {value} outside its bounds [{lo}, {hi}]")
        for column in ("ci95_low", "ci95_high", "profile_low", "profile_high"):
            v = number(p[column])
            if not math.isnan(v) and not lo <= v <= hi:
                fail(f"{tag}: {name} {column} = {v} outside its bounds [{lo}, {hi}]")
    for k in rows(out / "k_fit.csv"):
        rate, low, high = (number(k[c]) for c in ("k_fit_per_min", "k_fit_ci95_low_per_min", "k_fit_ci95_high_per_min"))
        if not math.isnan(low) and not 0 < low <= rate <= high:
            fail(f"{tag}: k_fit class {k['class']}: interval [{low}, {high}] around {rate}")
    for r in rows(out / "psd_fit.csv"):
        low, high = number(r["predicted_ci95_low"]), number(r["predicted_ci95_high"])
        if not math.isnan(low) and not 0 <= low <= number(r["predicted"]) <= high <= 1:
            fail(f"{tag}: psd_fit band [{low}, {high}] at t = {r['time_min']} class {r['class']}")

    if "error model: " not in log:
        fail(f"{tag}: the summary states no error model")
    # Against a stated error the fit tests its own lack of fit: the Rosin–Rammler table's residuals
    # are far beyond 2 % (R² 0.66), which must be said, not only read off s².
    stated = "--relative-error" in extra
    if stated and "χ² = " not in log:
        fail(f"{tag}: no χ² against the stated error in the summary")
    if stated and "rosin_rammler" in data.name and "times the stated error" not in log:
        fail(f"{tag}: the residuals far beyond the stated error are not warned about")
    verdict = next((line.strip() for line in log.splitlines() if line.strip().startswith("first-order kinetics:")), "")
    described = f"{reported} describes the data" in verdict
    if described == bool(kinetics_flags(flags)):
        fail(f"{tag}: verdict '{verdict}' for {reported} with kinetics flags {kinetics_flags(flags)}")
    expected = {**EXPECTED, **LASER}[data.name]
    if expected not in verdict:
        fail(f"{tag}: expected '{expected}' in the verdict: {verdict}")

    # fit.h5 carries kinetics.csv's table and the verdict, for a reader of the HDF5 file alone.
    g = kinetics_comparison_h5(out / "fit.h5")
    if g is not None:
        if g["kinetics"] != list(candidates):
            fail(f"{tag}: fit.h5 /kinetics_comparison/kinetics {g['kinetics']} against kinetics.csv {list(candidates)}")
        for i, name in enumerate(g["kinetics"]):
            for column in ("cost", "aic", "delta_aic"):
                a, b = g[column][i], number(candidates[name][column])
                if not (a == b or (math.isnan(a) and math.isnan(b)) or abs(a - b) <= 1e-12 * max(abs(a), abs(b))):
                    fail(f"{tag}: fit.h5 {column} of {name} {a} against kinetics.csv {b}")
        if g["verdict"] != verdict:
            fail(f"{tag}: fit.h5 verdict '{g['verdict']}' is not the summary's '{verdict}'")
        if bool(g["first_order_rejected"]) != ("REJECTED" in verdict):
            fail(f"{tag}: fit.h5 first_order_rejected {g['first_order_rejected']} against the verdict")

    html = (out / "report.html").read_text()
    answer, parameters = html.find("class='answer'"), html.find("<h2>Parameters")
    if not 0 <= answer < parameters:
        fail(f"{tag}: the report does not open with its answer block")
    first_block = html[answer:parameters]
    title = re.search(r"<title>([^<]*)</title>", html)
    if not title or f"{reported} kinetics" not in title.group(1):
        fail(f"{tag}: report title {title.group(1) if title else None} does not name {reported}")
    for needed in ("R²", "RMSE", "AIC", "error model", "converged", verdict.split(";")[0].replace("'", "&#39;")):
        if needed not in first_block:
            fail(f"{tag}: the report's first block lacks '{needed}'")
    print(f"{tag}: {reported} reported; {verdict}")


def main():
    millpbm, root, work = sys.argv[1], pathlib.Path(sys.argv[2]), pathlib.Path(sys.argv[3])
    laser = "--laser" in sys.argv[4:]
    shutil.rmtree(work, ignore_errors=True)
    work.mkdir(parents=True)
    cases, options = (LASER, LASER_OPTIONS) if laser else (EXPECTED, ERROR_MODELS)
    for name in cases:
        for error_model, extra in options.items():
            check(millpbm, root / "tests" / "estimation" / "data" / name, error_model, extra, work)
    if failures:
        sys.exit(f"{len(failures)} failure(s)")
    print("foreign data: ok")


if __name__ == "__main__":
    main()
