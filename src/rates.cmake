# Vogel–Peukert rate models (SCIENCE.md §6): spectra from dem/ -> selection functions k_i.
# Included from src/CMakeLists.txt; depends on dem/ only, never on the PBM.
add_library(millpbm_rates ${CMAKE_CURRENT_LIST_DIR}/vogel_peukert_rates.cpp)
target_include_directories(millpbm_rates PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_rates PUBLIC millpbm_dem PRIVATE millpbm_warnings tomlplusplus::tomlplusplus fmt::fmt)
