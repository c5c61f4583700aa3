#!/usr/bin/env bash
# Forward-prediction benchmark of issue 2, every solver side by side with SciPy in one script.
# Usage: bash bench/pbm/run.sh [BUILD_DIR]   (after a Release build). Writes bench/pbm/results.csv.
set -euo pipefail
cd "$(dirname "$0")/../.."
build=${1:-build}
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
out=bench/pbm/results.csv
echo "solver,n,best_solve_s,median_solve_s,steps,peak_rss_MiB,max_abs_diff_to_cvode_rtol1e-12" > "$out.tmp"
for n in 30 100 1000 10000 100000; do
  # Many repetitions where a run takes milliseconds: the VM's noise is larger than the run.
  reps=$([ "$n" -le 1000 ] && echo 30 || echo 5)
  "$build/pbm_bench" cvode "$n" "$reps" >> "$out.tmp"
  "$build/pbm_bench" petsc "$n" 3 >> "$out.tmp"
  if [ "$n" -le 1000 ]; then
    "$build/pbm_bench" reid "$n" 3 >> "$out.tmp"
    /usr/bin/python3 bench/pbm/scipy_reference.py "$n" 3 >> "$out.tmp"
  fi
done
mv "$out.tmp" "$out"
column -s, -t "$out"
