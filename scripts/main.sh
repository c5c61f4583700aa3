#!/usr/bin/env bash
# The README's main job: installs what is missing, builds, and runs the shipped example case.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "${MILLPBM_JOBS:-$(nproc)}"
./build/millpbm predict datasets/cases/austin_20.toml --out results/austin_20
/usr/bin/python3 scripts/plot_psd.py results/austin_20
echo "main job done: results/austin_20/psd.csv, psd.h5 and psd.png"
