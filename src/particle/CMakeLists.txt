# Particle-scale breakage physics written once (issue 17): the Vogel–Peukert probability, the UFRJ
# strength and damage, and their material constants declared and read once. The DEM's breakage
# and the rates both link it.
add_library(millpbm_particle STATIC material_parameters.cpp)
target_include_directories(millpbm_particle PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_particle PUBLIC millpbm_common PRIVATE millpbm_warnings millpbm_toml fmt::fmt-header-only)
