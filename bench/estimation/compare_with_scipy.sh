#!/bin/bash
# Side by side: millpbm fit vs the SciPy reference on the shipped synthetic dataset (30 sieve
# classes x 7 measured times, 7 Austin parameters), at the same integration tolerances. The two
# alternate, three rounds (millpbm best of 5 per round, SciPy one fit per round), so that a noisy
# spell of the machine hits both; the ratio is of the best times.
# Usage: bench/estimation/compare_with_scipy.sh [MILLPBM [FIT OPTIONS...]] ; prints one line per run
# and the ratio. FIT OPTIONS go to every millpbm fit, e.g. `--solver cvode` to integrate as SciPy does
# (by default millpbm solves first-order models in closed form, estimation/README.md).
set -eu
millpbm=${1:-build/millpbm}
shift || true
extra=("$@")
root=$(cd "$(dirname "$0")/../.." && pwd)
data=$root/datasets/psd/austin_30_synthetic.csv
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT
min() { /usr/bin/python3 -c "import sys; print(min(float(x) for x in sys.argv[1:]))" "$@"; }
for tol in "1e-8 1e-12" "1e-6 1e-10"; do
  set -- $tol
  ours="" theirs=""
  for round in 1 2 3; do
    for rep in 1 2 3 4 5; do
      s=$("$millpbm" fit "$data" --relative-error 0.01 --rtol "$1" --atol "$2" --out "$out/fit" ${extra[@]+"${extra[@]}"} |
        sed -n 's/.* start(s), \([0-9.e-]*\) s$/\1/p')
      ours="$ours $s"
    done
    line=$(/usr/bin/python3 "$root/bench/estimation/scipy_reference.py" --data "$data" --rtol "$1" --atol "$2" --repeats 1)
    theirs="$theirs $(echo "$line" | sed -n 's/.*, \([0-9.]*\) s per fit.*/\1/p')"
  done
  echo "$line"
  best_ours=$(min $ours) best_theirs=$(min $theirs)
  echo "rtol $1 atol $2: millpbm $best_ours s per fit (whole fit(), best of 15), SciPy $best_theirs s (least_squares, best of 3): $(/usr/bin/python3 -c "print(f'{$best_theirs / $best_ours:.0f}x')")"
done
