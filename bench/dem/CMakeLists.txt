# DEM benchmarks: throughput on the lab mill (bench/RESULTS.md, section DEM).
add_executable(millpbm_dem_bench bench_lab_mill.cpp)
target_link_libraries(millpbm_dem_bench PRIVATE millpbm_dem millpbm_warnings)
# Rates from the streamed summary against the raw energies (bench/RESULTS.md, issue 12).
add_executable(millpbm_summary_agreement summary_agreement.cpp)
target_link_libraries(millpbm_summary_agreement PRIVATE millpbm_rates millpbm_spectra millpbm_warnings fmt::fmt-header-only)

# Breakage overhead, issue 9 (bench/dem/breakage_bench.sh).
add_executable(millpbm_dem_breakage_bench bench_breakage.cpp)
target_link_libraries(millpbm_dem_breakage_bench PRIVATE millpbm_dem millpbm_warnings)
