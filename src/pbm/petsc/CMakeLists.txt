add_library(millpbm_petsc MODULE petsc_solver.cpp)
target_link_libraries(millpbm_petsc PRIVATE millpbm_core PkgConfig::PETSC MPI::MPI_C millpbm_warnings)
