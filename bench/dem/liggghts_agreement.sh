#!/bin/bash
# Issue 12, item 3: the lab mill on the built-in engine (1 thread) and on LIGGGHTS (1 and 2 MPI
# ranks), several seeds each, one run after another; then the table of
# bench/dem/liggghts_agreement_table.py (per engine the mean and seed-to-seed standard deviation of
# the collision frequencies, onset and work percentiles, k_A and k_B, drum power; the test of the
# engines' means against the combined spread; the wall time per run). From the repository root,
# after building millpbm:
#   nice -n 10 bash bench/dem/liggghts_agreement.sh [OUT [RECORD_S]]
# The mill is datasets/mills/lab_mill.toml with only run.seed set per run, and run.record_s if
# RECORD_S is given (the file's own 0.5 s settle and 1.0 s recording otherwise).
# A run is named ENGINE_sSEED, ENGINE one of builtin (--threads 1), liggghts1 (--ranks 1),
# liggghts2 (--ranks 2, with OMPI_MCA_mpi_yield_when_idle=1 as in liggghts_ranks.sh).
# RUNS="liggghts1_s3 liggghts2_s1" runs only those (times.txt keeps the others); the default is
# three seeds on each of builtin and liggghts1 and two on liggghts2.
set -euo pipefail
out=${1:-results/liggghts_agreement}
record_s=${2:-}
exe=${MILLPBM:-./build/millpbm}
material=datasets/materials/lab_mill_illustrative.toml
mkdir -p "$out"
mill_for_seed() {  # seed -> path of the mill file for it
  local seed=$1 f="$out/lab_mill_seed$1.toml"
  local rec=(-e "s/^seed = 1\$/seed = $seed/")
  [ -n "$record_s" ] && rec+=(-e "s/^record_s = 1.0/record_s = $record_s/")
  sed "${rec[@]}" datasets/mills/lab_mill.toml > "$f"
  grep -q "^seed = $seed\$" "$f" || { echo "could not set seed $seed in $f" >&2; exit 1; }
  echo "$f"
}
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
  echo "$name done at $(date -u +%H:%M:%S): $(grep -E '^summary' "$out/$name.log" || true)"
}
runs=${RUNS:-builtin_s1 builtin_s2 builtin_s3 liggghts1_s1 liggghts1_s2 liggghts1_s3 liggghts2_s1 liggghts2_s2}
[ -z "${RUNS:-}" ] && : > "$out/times.txt"
touch "$out/times.txt"
for name in $runs; do
  sed -i "/^$name /d" "$out/times.txt"
  seed=${name##*_s}
  mill=$(mill_for_seed "$seed")
  rm -rf "${out:?}/$name"
  case ${name%_s*} in
    builtin) run "$name" "$mill" --threads 1 ;;
    liggghts1) run "$name" "$mill" --engine liggghts --ranks 1 ;;
    liggghts2) (export OMPI_MCA_mpi_yield_when_idle=1; run "$name" "$mill" --engine liggghts --ranks 2) ;;
    *) echo "unknown run $name" >&2; exit 1 ;;
  esac
done
/usr/bin/python3 bench/dem/liggghts_agreement_table.py "$out" | tee "$out/table.md"
