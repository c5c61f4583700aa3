#!/bin/bash
# scripts/plot_psd.py on a fit folder (psd_fit.csv, psd_fit_stats.csv), a predict folder (psd.csv,
# psd_stats.csv), a folder holding both (issue 19: no shared names, a plot of each) and its --help. Exits 77 (ctest: skipped) with a message when no Python at hand has matplotlib.
# Usage: plot_psd_test.sh PYTHON MILLPBM REPO_ROOT WORK_DIR
set -u
python=$1; millpbm=$2; root=$3; work=$4
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }
# The configured Python, else Debian's (the README's /usr/bin/python3), whichever has matplotlib.
found=""
for candidate in "$python" /usr/bin/python3; do
  if [ -x "$candidate" ] && "$candidate" -c "import matplotlib, numpy" 2> /dev/null; then found=$candidate; break; fi
done
if [ -z "$found" ]; then
  echo "SKIPPED: neither $python nor /usr/bin/python3 has matplotlib and numpy; scripts/plot_psd.py is not tested"
  exit 77
fi
python=$found
echo "plotting with $python"
"$python" "$root/scripts/plot_psd.py" --help > "$work/help.log" || fail "--help"
grep -q "usage: plot_psd.py" "$work/help.log" || fail "--help text: $(cat "$work/help.log")"
"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --quiet --out "$work/fit" || fail "fit"
"$python" "$root/scripts/plot_psd.py" "$work/fit" > "$work/fit.log" 2>&1 || fail "fit folder: $(cat "$work/fit.log")"
[ -s "$work/fit/psd_fit.png" ] || fail "no psd_fit.png"
# A PNG starts with \x89PNG.
[ "$(head -c 4 "$work/fit/psd_fit.png" | tail -c 3)" = "PNG" ] || fail "psd_fit.png is not a PNG"
"$millpbm" predict "$root/datasets/cases/austin_20.toml" --out "$work/predict" --quiet || fail "predict"
"$python" "$root/scripts/plot_psd.py" "$work/predict" > "$work/predict.log" 2>&1 || fail "predict folder: $(cat "$work/predict.log")"
[ -s "$work/predict/psd.png" ] || fail "no psd.png"
# predict into the fit's folder: no file of the fit is replaced (distinct names), both are plotted.
"$millpbm" predict "$root/datasets/psd/austin_30_synthetic.toml" --params "$work/fit/params.csv" --out "$work/fit" --quiet \
  || fail "predict into the fit folder"
rm -f "$work/fit/psd_fit.png"
"$python" "$root/scripts/plot_psd.py" "$work/fit" > "$work/both.log" 2>&1 || fail "fit + predict folder: $(cat "$work/both.log")"
[ -s "$work/fit/psd_fit.png" ] && [ -s "$work/fit/psd.png" ] || fail "fit + predict folder: not both plotted: $(cat "$work/both.log")"
"$python" "$root/scripts/plot_psd.py" "$work" > "$work/none.log" 2>&1 && fail "a folder with neither file was plotted"
grep -q "none of psd.csv" "$work/none.log" || fail "message for a folder with neither file: $(cat "$work/none.log")"
echo "plot_psd.py: ok"
