# Estimation with Ceres (issue 4): measured PSDs, parametrised models with their parameter
# derivatives, CVODES forward sensitivities, the least-squares fit, its uncertainty and its reports.
add_library(millpbm_estimation STATIC
  psd_data.cpp
  parametrised_model.cpp
  sensitivities.cpp
  fit.cpp
  report.cpp
  dem_spectra.cpp
  student_t.cpp
)
target_include_directories(millpbm_estimation PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(millpbm_estimation
  PUBLIC millpbm_core millpbm_rates
  PRIVATE millpbm_warnings millpbm_hdf5 Ceres::ceres SUNDIALS::cvodes_shared SUNDIALS::nvecserial_shared fmt::fmt)
