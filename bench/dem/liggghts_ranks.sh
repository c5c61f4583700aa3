#!/bin/bash
# Issue 12, item 3, the MPI part on what the 2-core machine allows: the lab mill with a short
# schedule (settle 0.05 s, record 0.01 s, seed 1) on the built-in engine (1 thread) and on LIGGGHTS
# with 1 and 2 ranks, one after another, with the wall time of each. From the repository root:
#   nice -n 10 bash bench/dem/liggghts_ranks.sh [OUT]
# RUNS="liggghts_ranks2" runs only that one. YIELD=1 sets Open MPI's mpi_yield_when_idle (ranks
# give up the core while they wait): on the oversubscribed shared VM that starved both ranks
# (1 % CPU each), so it is off by default.
set -euo pipefail
out=${1:-results/liggghts_ranks}
exe=${MILLPBM:-./build/millpbm}
mkdir -p "$out"
sed -e 's/^settle_s = 0.5/settle_s = 0.05/' -e 's/^record_s = 1.0/record_s = 0.01/' datasets/mills/lab_mill.toml \
  > "$out/lab_mill_short.toml"
[ "${YIELD:-0}" = 1 ] && export OMPI_MCA_mpi_yield_when_idle=1
[ -z "${RUNS:-}" ] && : > "$out/times.txt"
for name in ${RUNS:-builtin liggghts_ranks1 liggghts_ranks2}; do
  case $name in
    builtin) args=(--threads 1) ;;
    liggghts_ranks1) args=(--engine liggghts --ranks 1) ;;
    liggghts_ranks2) args=(--engine liggghts --ranks 2) ;;
  esac
  t0=$(date +%s.%N)
  "$exe" dem "$out/lab_mill_short.toml" --out "$out/$name" "${args[@]}" > "$out/$name.log" 2>&1 || { tail -20 "$out/$name.log"; exit 1; }
  t1=$(date +%s.%N)
  echo "$name $(echo "$t1 - $t0" | bc -l) $(cut -d' ' -f1-3 /proc/loadavg)" | tee -a "$out/times.txt"
  grep -E "^summary|LIGGGHTS loop time|impacts per feed" "$out/$name.log"
done
