# Studies (issue 10): a family of DEM runs from one study file, `millpbm study`. See app/study/README.md.
# It reads mill files (dem/mill_config.h), computes rates (src/rates) and forecasts PSDs (src/pbm,
# the [evolution]); nothing below includes it.
add_library(millpbm_study STATIC study_file.cpp toml_writer.cpp child_runs.cpp variant_run.cpp slurm_runner.cpp
            study_table.cpp evolution.cpp
            study_runner.cpp study_report.cpp)
target_include_directories(millpbm_study PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_study
  PUBLIC millpbm_dem millpbm_rates millpbm_core millpbm_common millpbm_toml
  PRIVATE millpbm_warnings fmt::fmt-header-only)
