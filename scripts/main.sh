#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, and fits the PBM to the PSD data shipped
# in datasets/psd/ (SYNTHETIC data made by millpbm predict + 1 % noise; see datasets/psd/README.md).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
# Only what the main job runs: the millpbm executable with what it loads (lib/millpbm-fit, the
# PETSc plugin) and the Python module (build/python/_millpbm*.so, app/python); the tests and
# benchmarks are built by scripts/test.sh.
targets=(millpbm)
if grep -q '^MILLPBM_PYTHON_FOUND:INTERNAL=TRUE' build/CMakeCache.txt 2>/dev/null; then targets+=(millpbm_python); fi
cmake --build build -j "${MILLPBM_JOBS:-$(nproc)}" --target "${targets[@]}"
# `import millpbm` from any folder, in development mode (as `pip install -e`): a millpbm.pth in the
# user site-packages names the package's source (app/python) and the compiled module (build/python).
if [[ " ${targets[*]} " == *" millpbm_python "* ]]; then bash scripts/python-develop.sh build; fi
./build/millpbm fit datasets/psd/austin_30_synthetic.csv --model austin --relative-error 0.01 --out results/fit
echo "main job done: open results/fit/report.html (parameters with 95 % intervals, measured and fitted PSDs,"
echo "residuals, fitted k_i); results/fit/params.csv feeds 'millpbm predict --params results/fit/params.csv'"
