#!/bin/bash
# End-to-end checks of `millpbm fit`: the shipped synthetic dataset fits and writes the four files
# with the exact params.csv header; bad input exits with code 2, names file:line:column and writes
# nothing. Usage: fit_cli_test.sh MILLPBM REPO_ROOT WORK_DIR
set -u
millpbm=$1; root=$2; work=$3
rm -rf "$work"; mkdir -p "$work"
fail() { echo "FAIL: $*"; exit 1; }

"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --out "$work/good" > "$work/good.log" || fail "fit of the shipped dataset"
for f in params.csv rates.csv psd_fit.csv fit.h5 report.html; do [ -s "$work/good/$f" ] || fail "missing $f"; done
[ "$(head -1 "$work/good/psd_fit.csv")" = "time_min,class,upper_um,lower_um,measured,predicted,predicted_ci95_low,predicted_ci95_high,sd,weighted_residual" ] || fail "psd_fit.csv header"
# 30 classes x 8 times, plus the header.
[ "$(wc -l < "$work/good/psd_fit.csv")" -eq 241 ] || fail "psd_fit.csv rows: $(wc -l < "$work/good/psd_fit.csv")"
[ "$(head -1 "$work/good/params.csv")" = "name,value,std_error,ci95_low,ci95_high,unit" ] || fail "params.csv header"
grep -q "^alpha," "$work/good/params.csv" || fail "alpha row"
grep -q "<svg" "$work/good/report.html" || fail "no inline SVG in report.html"
grep -q "Cumulative breakage function of class 1" "$work/good/report.html" || fail "no breakage-function chart"
grep -qE "src=|href=\"http" "$work/good/report.html" && fail "report.html refers to external assets"
grep -q "converged" "$work/good.log" || fail "summary on stdout"
# The shipped data are synthetic and say so in their header: the report must say so too.
grep -q "These data are synthetic, not a measurement" "$work/good/report.html" || fail "report does not flag synthetic data"
grep -q "make_synthetic_psd.py" "$work/good/report.html" || fail "report lacks the data file's provenance lines"

# The optimiser's stopping rules reach Ceres: one iteration cannot converge from the default start,
# and the summary says so.
"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --max-iterations 1 \
  --out "$work/one_iteration" > "$work/one_iteration.log" || fail "fit with --max-iterations 1"
grep -q "1 iterations" "$work/one_iteration.log" || fail "--max-iterations 1: $(cat "$work/one_iteration.log")"
grep -q "did not report convergence" "$work/one_iteration.log" || fail "--max-iterations 1: no warning"
# Every start fit chains: free-k with κ(F) starts from a first-order free-k fit, which starts from a
# power-law fit; values that came back on a bound must still be accepted as starts.
"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --model free-k --kinetics cushioning \
  --out "$work/free_k_cushioning" > "$work/free_k_cushioning.log" 2>&1 || fail "free-k with cushioning: $(cat "$work/free_k_cushioning.log")"
grep -q "^kinetics_c," "$work/free_k_cushioning/params.csv" || fail "free-k with cushioning: no kinetics_c row"

# A 2:1 sieve series: the model on the sieve grid carries discretisation error, and the summary says
# so and how to avoid it; refined, it does not.
"$millpbm" fit "$root/datasets/psd/sieve_table_example.csv" --relative-error 0.02 --out "$work/coarse" > "$work/coarse.log" 2>&1 || fail "sieve table fit"
grep -q "the sieve series is coarse (up to 2:1" "$work/coarse.log" || fail "no coarse-grid warning: $(cat "$work/coarse.log")"
"$millpbm" fit "$root/datasets/psd/sieve_table_example.csv" --relative-error 0.02 --refine 2 --out "$work/refined" > "$work/refined.log" 2>&1 || fail "refined sieve table fit"
grep -q "sieve series is coarse" "$work/refined.log" && fail "coarse-grid warning despite --refine 2"

# Multistart: progress per start on stderr, the tally in the summary and the report.
"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --starts 2 \
  --out "$work/multistart" > "$work/multistart.log" 2> "$work/multistart.err" || fail "fit with --starts 2"
grep -q "start 3/3: cost" "$work/multistart.err" || fail "--starts 2: no progress: $(cat "$work/multistart.err")"
grep -qE "starts: [1-3] of 3 reached the best cost" "$work/multistart.log" || fail "--starts 2: no tally"
grep -q "<h2>Starts</h2>" "$work/multistart/report.html" || fail "--starts 2: no starts table in the report"
"$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --relative-error 0.01 --ftol 1e-2 \
  --out "$work/loose" > "$work/loose.log" || fail "fit with --ftol 1e-2"
grep -q "Function tolerance reached" "$work/loose.log" || fail "--ftol 1e-2: $(cat "$work/loose.log")"

expect_input_error() {  # name, expected text, command...
  local name=$1 text=$2; shift 2
  "$@" > "$work/$name.log" 2>&1; local rc=$?
  [ $rc -eq 2 ] || fail "$name: exit code $rc, expected 2"
  grep -qF -- "$text" "$work/$name.log" || fail "$name: message lacks '$text': $(cat "$work/$name.log")"
  [ ! -e "$work/out_$name" ] || fail "$name: wrote output"
}
sed 's/^4000,2828.43,7.000000e-01,4.220899e-01/4000,2828.43,7.000000e-01,-4.220899e-01/' \
  "$root/datasets/psd/austin_30_synthetic.csv" > "$work/negative.csv"
grep -q -- "-4.220899e-01" "$work/negative.csv" || fail "could not make the negative-value file"
expect_input_error negative "negative.csv:6:4 (column t_0.5_min): negative amount" \
  "$millpbm" fit "$work/negative.csv" --out "$work/out_negative"
expect_input_error unknown_parameter "--fix alpah: model austin has no such parameter" \
  "$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --fix alpah=1 --out "$work/out_unknown_parameter"
expect_input_error missing_file "cannot open" "$millpbm" fit "$work/nope.csv" --out "$work/out_missing_file"
expect_input_error vp_without_spectra "needs --spectra" \
  "$millpbm" fit "$root/datasets/psd/austin_30_synthetic.csv" --model vogel-peukert --out "$work/out_vp_without_spectra"
echo "fit CLI: all checks passed"
