#!/usr/bin/env bash
# The README's test command: installs what is missing, builds with warnings as errors, runs
# clang-tidy (on the sources changed in the last 4 hours; on all of them in CI), runs every test,
# then rebuilds the fast tests under AddressSanitizer + UndefinedBehaviorSanitizer and runs them.
set -euo pipefail
cd "$(dirname "$0")/.."
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 OMPI_MCA_rmaps_base_oversubscribe=1
jobs=${MILLPBM_JOBS:-$(nproc)}
bash scripts/install-deps.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DMILLPBM_WERROR=ON
cmake --build build -j "$jobs"
if [[ "${MILLPBM_SKIP_TIDY:-0}" != 1 ]]; then bash scripts/tidy.sh build; fi
ctest --test-dir build --output-on-failure -j "$jobs"
if [[ "${MILLPBM_SKIP_SANITIZERS:-0}" != 1 ]]; then
  # PETSc/MPI and the benchmarks stay out of the sanitizer build: OpenMPI's own leaks and
  # uninstrumented code would drown real findings, and the fast core tests cover our code.
  cmake -S . -B build-asan -DCMAKE_BUILD_TYPE=Debug -DMILLPBM_SANITIZE=ON -DMILLPBM_WERROR=ON \
        -DMILLPBM_WITH_PETSC=OFF -DMILLPBM_BUILD_BENCH=OFF
  cmake --build build-asan -j "$jobs"
  ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=print_stacktrace=1 \
    ctest --test-dir build-asan --output-on-failure -j "$jobs" -L sanitize
fi
