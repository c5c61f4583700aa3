#!/bin/bash
# Breakage overhead (issue 9, bench/RESULTS.md): the packed-bed mill of datasets/experiments without
# [breakage], with [breakage] at f_Mat = 0 (all of the machinery, nothing breaks: equal particle
# count) and with the experiment's [breakage] (f_Mat = 500: particles break and the count grows),
# alternating N times so that all three see the same machine load.
#   bench/dem/breakage_bench.sh N BENCH_BINARY [settle_s bench_s]   (from the repository root)
set -euo pipefail
n=$1
bench=$2
settle=${3:-0.3}
time=${4:-0.2}
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
exp=datasets/experiments
cp $exp/mill_packed.toml "$dir/off.toml"
cat $exp/mill_packed.toml $exp/breakage_work.toml > "$dir/on.toml"
sed 's/^f_mat_kg_per_J_m = 500.0/f_mat_kg_per_J_m = 0.0/' "$dir/on.toml" > "$dir/idle.toml"
for k in $(seq 1 "$n"); do
  for v in off idle on; do
    echo "run $k load $(cut -d' ' -f1 /proc/loadavg): $("$bench" "$dir/$v.toml" "$settle" "$time")"
  done
done
