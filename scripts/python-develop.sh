#!/usr/bin/env bash
# Installs the Python module `millpbm` in development mode, as `pip install -e` would: writes
# millpbm.pth into the user site-packages of Debian's python3 (~/.local/lib/python3.X/site-packages,
# read by every python3 of that version, in every new shell), naming the package's source
# (app/python, edits take effect at the next import) and the compiled module (BUILD/python).
#   bash scripts/python-develop.sh [BUILD]   (default build)
set -euo pipefail
cd "$(dirname "$0")/.."
build=$(cd "${1:-build}" && pwd)
python=$(sed -n 's/^MILLPBM_PYTHON_INTERPRETER:FILEPATH=//p' "$build/CMakeCache.txt")
python=${python:-/usr/bin/python3}
site=$("$python" -c 'import site; print(site.getusersitepackages())')
mkdir -p "$site"
printf '%s\n%s\n' "$PWD/app/python" "$build/python" > "$site/millpbm.pth"
echo "python-develop: $site/millpbm.pth -> $PWD/app/python, $build/python"
