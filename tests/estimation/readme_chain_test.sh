#!/bin/bash
# The README's "From DEM to a fitted PBM" (issue 19, item 3), each step's output the next step's
# input, on a shortened lab mill (the same feed class, 50 ms settling and recording instead of
# 0.5 + 1 s): dem -> rates -> predict datasets/cases/lab_mill_vogel_peukert.toml (k_i from step 1's
# spectra with step 2's material: class 1's k is dem_rates.csv's) -> fit --model vogel-peukert
# --spectra (gives back the material constants) -> predict --params (reproduces the prediction).
# The classes outside the DEM's feed class are named in one warning line and drawn apart in the
# report. Usage: readme_chain_test.sh MILLPBM REPO_ROOT WORK_DIR
set -u
millpbm=$1; root=$2; work=$3
rm -rf "$work"; mkdir -p "$work/datasets/cases" "$work/datasets/materials" "$work/datasets/mills"
fail() { echo "FAIL: $*"; exit 1; }
cd "$work" || exit 1
sed 's/^settle_s = .*/settle_s = 0.05/; s/^record_s = .*/record_s = 0.05/' "$root/datasets/mills/lab_mill.toml" > datasets/mills/lab_mill.toml
grep -q "^record_s = 0.05" datasets/mills/lab_mill.toml || fail "could not shorten lab_mill.toml"
cp "$root/datasets/cases/lab_mill_vogel_peukert.toml" datasets/cases/
cp "$root/datasets/materials/lab_mill_illustrative.toml" datasets/materials/
# The README's commands, as written there (with the shortened mill).
"$millpbm" dem datasets/mills/lab_mill.toml --out results/dem --quiet || fail "step 1: dem"
"$millpbm" rates results/dem/spectra.h5 datasets/materials/lab_mill_illustrative.toml --out results/dem --quiet || fail "step 2: rates"
"$millpbm" predict datasets/cases/lab_mill_vogel_peukert.toml --out results/pred --quiet || fail "step 3: predict"
"$millpbm" fit results/pred/psd.h5 --model vogel-peukert --spectra results/dem/spectra.h5 --relative-error 0.01 \
  --starts 8 --out results/fit > fit.log 2>&1 || fail "step 4: fit: $(cat fit.log)"
"$millpbm" predict datasets/cases/lab_mill_vogel_peukert.toml --params results/fit/params.csv --out results/forecast \
  > forecast.log 2>&1 || fail "step 5: predict --params: $(cat forecast.log)"
# Step 3 used step 2's rate: class 1 only breaks out, m_1(t) = exp(-k_1 t).
k_dem=$(awk -F, 'NR == 2 { print $8 }' results/dem/dem_rates.csv)
awk -F, -v k="$k_dem" 'NR > 1 && $2 == 1 && $1 > 0 { kk = -log($5) / ($1 * 60); d = kk / k - 1; if (d < 0) d = -d;
                                                     if (d > 1e-6) { print $1 " min: k_1 " kk " 1/s, dem_rates.csv " k; bad = 1 } n++ }
                        END { if (n != 6) { print n " times"; bad = 1 } exit bad }' results/pred/psd.csv > k.diff \
  || fail "predict's k_1 is not dem_rates.csv's: $(cat k.diff)"
# Step 4 gave back the material constants the prediction was made with (noise-free data).
for p in f_mat_kg_per_J_m:1.0 x_w_min_J_m_per_kg:1e-05; do
  name=${p%%:*}; want=${p#*:}
  got=$(grep "^$name," results/fit/params.csv | cut -d, -f2)
  awk -v g="$got" -v w="$want" 'BEGIN { d = g / w - 1; if (d < 0) d = -d; exit !(d < 1e-4) }' \
    || fail "fit: $name = $got, the prediction used $want"
done
grep -q "^# status: converged" results/fit/params.csv || fail "fit: not converged"
# The classes outside the DEM feed class: one warning line, drawn apart in the report.
[ "$(grep -c "lie outside every DEM feed class" fit.log)" -eq 1 ] || fail "fit: not one outside-classes line: $(cat fit.log)"
grep -q "7 of the 7 breaking model classes\|6 of the 7 breaking model classes" fit.log || fail "fit: the line does not count the classes: $(grep outside fit.log)"
grep -q "DEM, extrapolated" results/fit/report.html || fail "report: the extrapolated DEM rates are not drawn apart"
grep -q "(extrapolated)" results/fit/report.html || fail "report: the k_i table does not mark the extrapolated DEM rates"
# Step 5 reproduces step 3 (the same case with the fitted values).
paste -d, results/pred/psd.csv results/forecast/psd.csv | awk -F, 'NR > 1 { d = $5 - $10; if (d < 0) d = -d; if (d > 1e-6) bad = 1 }
  END { exit bad }' || fail "predict --params does not reproduce the prediction"
grep -q "selection.f_mat_kg_per_J_m 1 → " forecast.log || fail "predict --params: no replaced values: $(cat forecast.log)"
echo "readme chain: ok"
