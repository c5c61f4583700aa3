# DEM benchmarks: throughput on the lab mill (bench/RESULTS.md, section DEM).
add_executable(millpbm_dem_bench bench_lab_mill.cpp)
target_link_libraries(millpbm_dem_bench PRIVATE millpbm_dem millpbm_warnings)
