# Estimation benchmarks (bench/RESULTS.md, ## Estimation); the SciPy reference is scipy_reference.py.
add_executable(bench_estimation fit_bench.cpp)
target_link_libraries(bench_estimation PRIVATE millpbm_estimation fmt::fmt-header-only millpbm_warnings)
