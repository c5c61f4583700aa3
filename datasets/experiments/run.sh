#!/bin/bash
# The virtual batch-milling experiment of issue 9 (docs/virtual_experiment.md): the same mill
# without [breakage] (spectra -> millpbm rates --form A and B, contact work and onset energy) and
# with it (psd_dem.csv, DEM-made synthetic data -> millpbm fit --model free-k), at a low powder
# filling and a packed bed; then the table of fitted against DEM-predicted k_i.
#   datasets/experiments/run.sh [MILLPBM] [OUT]     (from the repository root)
# MILLPBM defaults to build/millpbm, OUT to experiments_out. Each DEM run takes 0.5-5 min on one
# core (niced, one thread); all six about 15 min on a quiet machine.
# datasets/experiments/exposure.sh [MILLPBM] [OUT] then measures why the fitted k lies below form B.
set -euo pipefail
exe=${1:-build/millpbm}
out=${2:-experiments_out}
here=datasets/experiments
mkdir -p "$out"
for filling in low packed; do
  # Without breakage: the impact spectra of the unbroken feed.
  [ -f "$out/spectra_$filling/spectra.h5" ] ||
    nice -n 10 "$exe" dem "$here/mill_$filling.toml" --out "$out/spectra_$filling" > "$out/spectra_$filling.log"
  for energy in work onset; do
    for form in A B; do
      "$exe" rates "$out/spectra_$filling/spectra.h5" "$here/material.toml" --form $form --energy $energy \
        --out "$out/rates_${filling}_${energy}_$form" --quiet
    done
    # With breakage: the same mill file with the [breakage] table appended.
    mill="$out/mill_${filling}_breakage_$energy.toml"
    cat "$here/mill_$filling.toml" "$here/breakage_$energy.toml" > "$mill"
    # The packed bed breaks slowest with the onset energy: it records 1.2 s (the same mill, a longer
    # window) so that its top class, too, falls below 40 %.
    if [ "$filling$energy" = packedonset ]; then sed -i 's/^record_s = 1.0/record_s = 1.2/' "$mill"; fi
    [ -f "$out/psd_${filling}_$energy/psd_dem.csv" ] ||
      nice -n 10 "$exe" dem "$mill" --out "$out/psd_${filling}_$energy" > "$out/psd_${filling}_$energy.log"
    "$exe" fit "$out/psd_${filling}_$energy/psd_dem.csv" --model free-k \
      --spectra "$out/spectra_$filling/spectra.h5" --material "$here/material.toml" --spectrum-energy $energy \
      --out "$out/fit_${filling}_$energy" --quiet
  done
done
python3 "$here/table.py" "$out" | tee "$out/table.md"
