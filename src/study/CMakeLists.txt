# Studies (issue 10): a family of DEM runs from one study file. For now the study file reader and
# the variant writer; the `millpbm study` command is not built yet. See src/study/README.md.
# It reads mill files (dem/mill_config.h), so it links the DEM library; nothing below includes it.
add_library(millpbm_study STATIC study_file.cpp toml_writer.cpp)
target_include_directories(millpbm_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_study
  PUBLIC millpbm_dem millpbm_common millpbm_toml
  PRIVATE millpbm_warnings fmt::fmt-header-only)
