# DEM benchmarks: throughput on the lab mill (bench/RESULTS.md, section DEM).
add_executable(millpbm_dem_bench bench_lab_mill.cpp)
target_link_libraries(millpbm_dem_bench PRIVATE millpbm_dem millpbm_warnings)
# Breakage overhead, issue 9 (bench/dem/breakage_bench.sh).
add_executable(millpbm_dem_breakage_bench bench_breakage.cpp)
target_link_libraries(millpbm_dem_breakage_bench PRIVATE millpbm_dem millpbm_warnings)
