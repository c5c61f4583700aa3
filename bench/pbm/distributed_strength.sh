#!/bin/bash
# The distributed strength's cost against first order (issue 11): the fine-grid Austin case of
# datasets/cases/fine_grid_1000.toml on n = 250, 1000, 4000 classes, `millpbm predict` (cvode, the
# structured solve) with first-order kinetics and with [kinetics] model = "distributed-strength",
# cv = 0.8 (5 sub-classes per class). Prints the solve time per class of each and their ratio: an
# O(n M) solve keeps the time per class flat in n. Median of 5 runs each.
# Usage: bench/pbm/distributed_strength.sh BUILD_DIR
set -eu
millpbm=${1:?usage: distributed_strength.sh BUILD_DIR}/millpbm
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
root=$(cd "$(dirname "$0")/../.." && pwd)
solve_s() {  # case file -> median solve time in s
  for r in 1 2 3 4 5; do
    "$millpbm" predict "$1" --out "$work/out_$r" | sed -n 's/.*solve time \([0-9.e+-]*\) s.*/\1/p'
  done | sort -g | sed -n 3p
}
echo "classes,first_order_s,distributed_s,first_order_us_per_class,distributed_us_per_class,ratio"
for n in 250 1000 4000; do
  sed "s/^classes = 1000/classes = $n/; s/^classes_per_octave = 80/classes_per_octave = $((n * 80 / 1000))/; /^sieve_upper_um/d" \
    "$root/datasets/cases/fine_grid_1000.toml" > "$work/fo.toml"
  { cat "$work/fo.toml"; printf '[kinetics]\nmodel = "distributed-strength"\ncv = 0.8\n'; } > "$work/ds.toml"
  a=$(solve_s "$work/fo.toml"); b=$(solve_s "$work/ds.toml")
  awk -v n="$n" -v a="$a" -v b="$b" 'BEGIN { printf "%d,%.4g,%.4g,%.3g,%.3g,%.2f\n", n, a, b, 1e6 * a / n, 1e6 * b / n, b / a }'
done
