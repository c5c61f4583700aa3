#!/bin/bash
# Issue 12, item 3: the lab mill on the built-in engine (seeds 1 and 2: the run-to-run spread) and
# on LIGGGHTS with 1 and 2 MPI ranks (seed 1) and with seed 2 (1 rank, LIGGGHTS' own spread), side by side; then the table of
# bench/dem/liggghts_agreement_table.py (collision frequency, onset and work percentiles, k_A and
# k_B per class, time per engine). From the repository root, after building millpbm:
#   nice -n 10 bash bench/dem/liggghts_agreement.sh [OUT [RECORD_S]]
# The mill is datasets/mills/lab_mill.toml with only record_s shortened (default 0.1 s: the CPU of
# the 2-core machine is shared; settle_s stays 0.5 s). Runs one after another so that each has the
# machine's cores to itself as far as this script is concerned.
set -euo pipefail
out=${1:-results/liggghts_agreement}
record_s=${2:-0.1}
exe=${MILLPBM:-./build/millpbm}
material=datasets/materials/lab_mill_illustrative.toml
mkdir -p "$out"
for seed in 1 2; do
  sed -e "s/^record_s = 1.0/record_s = $record_s/" -e "s/^seed = 1/seed = $seed/" datasets/mills/lab_mill.toml \
    > "$out/lab_mill_seed$seed.toml"
done
run() {  # name, mill, extra arguments
  local name=$1 mill=$2
  shift 2
  local t0 t1
  t0=$(date +%s.%N)
  "$exe" dem "$mill" --out "$out/$name" "$@" > "$out/$name.log" 2>&1 || { tail -20 "$out/$name.log"; exit 1; }
  t1=$(date +%s.%N)
  echo "$name $(echo "$t1 - $t0" | bc -l) $(cut -d' ' -f1-3 /proc/loadavg)" >> "$out/times.txt"
  for form in A B; do
    "$exe" rates "$out/$name/spectra.h5" "$material" --form $form --out "$out/$name/rates_$form" --quiet
  done
  echo "$name done: $(grep -E '^summary' "$out/$name.log")"
}
# RUNS="liggghts_ranks1 liggghts_ranks2" reruns only those (times.txt keeps the others).
runs=${RUNS:-builtin_seed1 builtin_seed2 liggghts_ranks1 liggghts_ranks2 liggghts_seed2}
[ -z "${RUNS:-}" ] && : > "$out/times.txt"
for name in $runs; do
  sed -i "/^$name /d" "$out/times.txt" 2>/dev/null || true
  case $name in
    builtin_seed1) run builtin_seed1 "$out/lab_mill_seed1.toml" --threads 1 ;;
    builtin_seed2) run builtin_seed2 "$out/lab_mill_seed2.toml" --threads 1 ;;
    liggghts_ranks1) run liggghts_ranks1 "$out/lab_mill_seed1.toml" --engine liggghts --ranks 1 ;;
    liggghts_ranks2) run liggghts_ranks2 "$out/lab_mill_seed1.toml" --engine liggghts --ranks 2 ;;
    liggghts_seed2) run liggghts_seed2 "$out/lab_mill_seed2.toml" --engine liggghts --ranks 1 ;;
  esac
done
/usr/bin/python3 bench/dem/liggghts_agreement_table.py "$out" | tee "$out/table.md"
