#!/usr/bin/env bash
# clang-tidy (the repo's .clang-tidy; a finding fails) over the library sources a change touches,
# or over all of them. Needs a configured build folder with compile_commands.json.
# Usage: scripts/tidy.sh BUILD_DIR [--all | BASE]
#   --all (the default when CI=true or no base can be found): every .cpp under src/, dem/, estimation/
#   BASE: the .cpp files changed since that commit (default: the commit 4 hours before HEAD)
set -euo pipefail
cd "$(dirname "$0")/.."
build=${1:?usage: scripts/tidy.sh BUILD_DIR [--all | BASE]}
mode=${2:-}
if [[ -z "$mode" && "${CI:-}" == true ]]; then mode=--all; fi
if [[ -z "$mode" ]]; then mode=$(git rev-list -1 --before='4 hours ago' HEAD 2>/dev/null || true); fi
[[ -z "$mode" ]] && mode=--all
if [[ "$mode" == --all ]]; then
  mapfile -t files < <(git ls-files 'src/*.cpp' 'dem/*.cpp' 'estimation/*.cpp')
else
  mapfile -t files < <(git diff --name-only --diff-filter=d "$mode" -- 'src/*.cpp' 'dem/*.cpp' 'estimation/*.cpp')
fi
# The PETSc plugin is compiled only with PETSc; skip what the build folder does not compile.
compiled=()
for f in "${files[@]}"; do
  grep -q "\"file\": \"$PWD/$f\"" "$build/compile_commands.json" && compiled+=("$f")
done
if ((${#compiled[@]} == 0)); then echo "tidy: no changed library source"; exit 0; fi
echo "tidy: clang-tidy on ${#compiled[@]} files"
log=$(mktemp)
trap 'rm -f "$log"' EXIT
if ! run-clang-tidy -p "$build" -j "${MILLPBM_JOBS:-$(nproc)}" -quiet "${compiled[@]/#/$PWD/}" > "$log" 2>&1; then
  grep -E "(warning|error):" "$log" | sort -u
  echo "tidy: findings above (fix them, or say in .clang-tidy why a check is off)"
  exit 1
fi
echo "tidy: clean"
