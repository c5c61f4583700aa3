# Particle-scale breakage physics written once (issue 17): the Vogel–Peukert probability and the
# UFRJ strength and damage. Header-only; the DEM's breakage and the rates both include it.
add_library(millpbm_particle INTERFACE)
target_include_directories(millpbm_particle INTERFACE ${PROJECT_SOURCE_DIR})
