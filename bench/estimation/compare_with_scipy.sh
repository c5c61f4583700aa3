#!/bin/bash
# Side by side: millpbm fit vs the SciPy reference on the shipped synthetic dataset (30 sieve
# classes x 7 measured times, 7 Austin parameters), at the same integration tolerances.
# Usage: bench/estimation/compare_with_scipy.sh [MILLPBM] ; prints one line per run.
set -eu
millpbm=${1:-build/millpbm}
root=$(cd "$(dirname "$0")/../.." && pwd)
data=$root/datasets/psd/austin_30_synthetic.csv
out=$(mktemp -d)
for tol in "1e-8 1e-12" "1e-6 1e-10"; do
  set -- $tol
  best=""
  for rep in 1 2 3 4 5; do
    s=$("$millpbm" fit "$data" --relative-error 0.01 --rtol "$1" --atol "$2" --out "$out/fit" | sed -n 's/.* start(s), \([0-9.]*\) s$/\1/p')
    best=$(/usr/bin/python3 -c "print(min(float(x) for x in '$best $s'.split()))")
  done
  echo "millpbm: rtol $1 atol $2: $best s per fit (best of 5; the fit itself, from millpbm's summary)"
  /usr/bin/python3 "$root/bench/estimation/scipy_reference.py" --data "$data" --rtol "$1" --atol "$2" --repeats 3
done
rm -rf "$out"
