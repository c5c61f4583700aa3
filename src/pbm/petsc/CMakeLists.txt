# The PETSc TS back end, a plugin opened only for `--solver petsc` (src/pbm/solver.cpp). It carries
# its own copy of the static PBM library and exports only its entry point, so PETSc's OpenMPI HDF5
# and the executable's static serial HDF5 never resolve to each other.
add_library(millpbm_petsc MODULE petsc_solver.cpp)
target_link_libraries(millpbm_petsc PRIVATE millpbm_core PkgConfig::PETSC MPI::MPI_C millpbm_warnings)
target_link_options(millpbm_petsc PRIVATE "LINKER:--exclude-libs,ALL")
target_compile_definitions(millpbm_petsc PRIVATE OMPI_SKIP_MPICXX)
