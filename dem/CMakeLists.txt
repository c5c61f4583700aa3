# DEM of a ball mill (issue 3): engine, impacts, spectra, VTK, checkpoints. See dem/README.md.
add_library(millpbm_dem
  mill_config.cpp
  timestep.cpp
  simulation.cpp
  spectra.cpp
  vtk_writer.cpp
  mill_run.cpp
)
target_include_directories(millpbm_dem PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_dem
  PUBLIC fmt::fmt OpenMP::OpenMP_CXX
  PRIVATE millpbm_warnings tomlplusplus::tomlplusplus millpbm_hdf5)
