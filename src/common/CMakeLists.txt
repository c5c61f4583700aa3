# The bottom layer, shared by every module: input errors, the TOML reader with file:line:key
# messages, size grids (SCIENCE.md §2), HDF5 result files, atomic output sets and units.
add_library(millpbm_common SHARED
  hdf5_file.cpp
  toml_reader.cpp
  output_set.cpp
  size_grid.cpp
)
target_include_directories(millpbm_common PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_common
  PUBLIC millpbm_hdf5 tomlplusplus::tomlplusplus
  PRIVATE millpbm_warnings fmt::fmt Threads::Threads)
