#!/usr/bin/env bash
# Issue 17 item 7, "nothing gets slower": whole commands of this checkout's build against a build of
# a reference commit, side by side (farm-bench alternates A and B and takes the ratio pair by pair).
# Usage: bash bench/layout/side_by_side.sh REFERENCE_BUILD_DIR [BUILD_DIR]
#   e.g. git worktree add /tmp/ref 3a62a9d && cmake -S /tmp/ref -B /tmp/ref/build -DCMAKE_BUILD_TYPE=Release \
#        -DMILLPBM_BUILD_TESTS=OFF -DMILLPBM_BUILD_BENCH=OFF && cmake --build /tmp/ref/build --target millpbm millpbm_fit
#        bash bench/layout/side_by_side.sh /tmp/ref/build
# Prints farm-bench's table per command; the ratio line is A (this build) / B (the reference).
set -euo pipefail
cd "$(dirname "$0")/../.."
ref=$(cd "$1" && pwd)
build=${2:-build}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
# The Austin case of datasets/cases/austin_20.toml on 2 000 and 100 000 classes over 12 octaves.
for n in 2000 100000; do
  sed -e "s/^ratio = .*/ratio = $(python3 -c "print(2 ** (12 / $n))")/" -e "s/^classes = .*/classes = $n/" \
    datasets/cases/austin_20.toml > "$work/austin_$n.toml"
done
# A short DEM of the lab mill (the engine's step loop, spectra and output writing).
sed -e 's/^settle_s = .*/settle_s = 0.05/' -e 's/^record_s = .*/record_s = 0.1/' datasets/mills/lab_mill.toml > "$work/mill.toml"
run() {  # name, runs, timeout, command words (with @B@ for the build folder)
  local name=$1 runs=$2 timeout=$3
  shift 3
  local a=() b=()
  for w in "$@"; do a+=("${w//@B@/$build}"); b+=("${w//@B@/$ref}"); done
  local a_out b_out
  echo "== $name"
  farm-bench -n "$runs" --timeout "$timeout" --vs "$(printf '%q ' "${b[@]}" | sed "s#@O@#$work/b_out#g")" -- \
    $(printf '%s\n' "${a[@]}" | sed "s#@O@#$work/a_out#g")
}
run "--help" 30 100 @B@/millpbm --help
run "predict, 2 000 classes" 20 200 @B@/millpbm predict "$work/austin_2000.toml" --out @O@
run "predict, 100 000 classes" 5 300 @B@/millpbm predict "$work/austin_100000.toml" --out @O@
run "fit, shipped Austin data" 20 200 @B@/millpbm fit datasets/psd/austin_30_synthetic.csv --model austin \
  --relative-error 0.01 --out @O@ --quiet --no-profile-intervals
run "dem, lab mill 0.15 s" 3 600 @B@/millpbm dem "$work/mill.toml" --out @O@
