#!/bin/bash
# Side-by-side DEM throughput of two (or more) builds of millpbm_dem_bench, alternating runs so
# that both see the same machine load; prints every run and the best of N per build.
#   bench/dem/compare_bench.sh N BENCH_BINARY... (run from the repository root)
# Each run: lab mill with the LIGGGHTS insertion regions, settle 0.3 s, time 0.1 s, 1 thread;
# also the user CPU seconds of the whole run (less sensitive to other jobs than the wall clock).
set -euo pipefail
n=$1
shift
mill=datasets/mills/lab_mill_liggghts_regions.toml
declare -A best
for k in $(seq 1 "$n"); do
  for b in "$@"; do
    out=$({ /usr/bin/time -f "user %U" "$b" "$mill" 0.3 0.1 1; } 2>&1)
    rate=$(echo "$out" | sed -n 's/.*bench .*-> \([0-9.e+]*\) particle-steps.*/\1/p')
    echo "$b run $k load $(cut -d' ' -f1 /proc/loadavg): $rate particle-steps/s, $(echo "$out" | grep -o 'user [0-9.]*') s," \
      "$(echo "$out" | grep -o '[0-9]* contacts, [0-9]* rebuilds')"
    if [ -z "${best[$b]:-}" ] || awk "BEGIN{exit !($rate > ${best[$b]})}"; then best[$b]=$rate; fi
  done
done
for b in "$@"; do echo "best of $n: ${best[$b]} particle-steps/s  $b"; done
