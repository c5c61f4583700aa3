#!/bin/bash
# The exposure analysis of the virtual experiment (issue 9; docs/virtual_experiment.md, "Why the
# fitted k is below form B"): what per-impact sampling gives on the impact sequences of the unbroken
# feed, with no Poisson assumption, its controls, the burst statistic, and the spread of the fitted
# top-class k over seeds. Run after run.sh with the same OUT (it reads its fits and PSDs):
#   datasets/experiments/exposure.sh [MILLPBM] [OUT]     (from the repository root)
# Eight more DEM runs, niced, one thread, one at a time: the breakage-free mills again with every
# impact kept (impact_table.toml; the packed bed records 1.2 s to cover its onset run, and its
# first 1.0 s are the run.sh spectra run's), and the packed bed at seeds 2 and 3 (without
# [breakage], impacts kept, and with it, both energies). 0.5-2 min each on a quiet machine.
set -euo pipefail
exe=${1:-build/millpbm}
out=${2:-experiments_out}
here=datasets/experiments
for f in low_work low_onset packed_work packed_onset; do
  [ -f "$out/fit_$f/k_fit.csv" ] || { echo "exposure.sh: $out/fit_$f/k_fit.csv is missing: run datasets/experiments/run.sh $exe $out first" >&2; exit 2; }
done
for run in low:1 packed:1 packed:2 packed:3; do
  filling=${run%:*} seed=${run#*:}
  tag=${filling}$([ "$seed" = 1 ] || echo "_seed$seed")
  # Without breakage, every impact kept (impacts.csv).
  mill="$out/mill_${tag}_impacts.toml"
  cat "$here/mill_$filling.toml" "$here/impact_table.toml" | sed "s/^seed = 1$/seed = $seed/" > "$mill"
  if [ "$filling" = packed ]; then sed -i 's/^record_s = 1.0/record_s = 1.2/' "$mill"; fi
  grep -q "^seed = $seed$" "$mill"
  [ -f "$out/impacts_$tag/impacts.csv" ] ||
    nice -n 10 "$exe" dem "$mill" --out "$out/impacts_$tag" > "$out/impacts_$tag.log"
  [ "$seed" = 1 ] && continue
  # The breakage runs of the packed bed at this seed (as run.sh's: onset records 1.2 s), their fits
  # with this seed's spectra, and its rates.
  for energy in work onset; do
    mill="$out/mill_packed_breakage_${energy}_seed$seed.toml"
    cat "$here/mill_packed.toml" "$here/breakage_$energy.toml" | sed "s/^seed = 1$/seed = $seed/" > "$mill"
    if [ $energy = onset ]; then sed -i 's/^record_s = 1.0/record_s = 1.2/' "$mill"; fi
    grep -q "^seed = $seed$" "$mill"
    [ -f "$out/psd_packed_${energy}_seed$seed/psd_dem.csv" ] ||
      nice -n 10 "$exe" dem "$mill" --out "$out/psd_packed_${energy}_seed$seed" > "$out/psd_packed_${energy}_seed$seed.log"
    "$exe" fit "$out/psd_packed_${energy}_seed$seed/psd_dem.csv" --model free-k \
      --spectra "$out/impacts_$tag/spectra.h5" --material "$here/material.toml" --spectrum-energy $energy \
      --out "$out/fit_packed_${energy}_seed$seed" --quiet
    for form in A B; do
      "$exe" rates "$out/impacts_$tag/spectra.h5" "$here/material.toml" --form $form --energy $energy \
        --out "$out/rates_${tag}_${energy}_$form" --quiet
    done
  done
done
/usr/bin/python3 "$here/exposure.py" "$out" | tee "$out/exposure.md"
