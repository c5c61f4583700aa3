# The millpbm executable: a thin shell over the libraries that loads what a command uses and no
# more. PETSc (`--solver petsc`, the plugin of src/pbm/petsc) and Ceres (`fit`, the module below)
# are shared objects opened on demand, so `--help`, `predict`, `dem` and `rates` start in a few
# milliseconds (bench/RESULTS.md, start-up).
add_library(millpbm_cli_commands STATIC predict_command.cpp petsc_arguments.cpp dem_command.cpp
            study_command.cpp)
target_link_libraries(millpbm_cli_commands PUBLIC millpbm_core millpbm_dem millpbm_rates millpbm_study CLI11::CLI11 fmt::fmt-header-only
                      PRIVATE millpbm_warnings)

# `millpbm fit` (estimation/ with Ceres and its ~20 shared libraries), loaded by main() only when
# the command line names `fit`. It carries its own copy of the static libraries below it.
add_library(millpbm_fit_command MODULE fit_command.cpp fit_module.cpp)
target_link_libraries(millpbm_fit_command PRIVATE millpbm_estimation CLI11::CLI11 fmt::fmt-header-only millpbm_warnings)
target_link_options(millpbm_fit_command PRIVATE "LINKER:--exclude-libs,ALL")

add_executable(millpbm main.cpp)
target_link_libraries(millpbm PRIVATE millpbm_cli_commands millpbm_warnings ${CMAKE_DL_LIBS})
# The fit module takes HDF5 from the executable (the top-level CMakeLists.txt says why): every H5
# symbol that any millpbm library uses is pulled out of the static HDF5 (EXTERN in a generated
# linker script, so nothing is kept by hand) and exported.
set(hdf5_symbols ${CMAKE_CURRENT_BINARY_DIR}/hdf5_symbols.ld)
add_custom_command(OUTPUT ${hdf5_symbols}
  COMMAND sh -c "nm -u $<TARGET_FILE:millpbm_estimation> $<TARGET_FILE:millpbm_common> $<TARGET_FILE:millpbm_spectra> | grep -o 'H5[A-Za-z0-9_]*' | sort -u | sed 's/.*/EXTERN(&)/' > ${hdf5_symbols}"
  DEPENDS millpbm_estimation millpbm_common millpbm_spectra VERBATIM)
add_custom_target(millpbm_hdf5_symbols DEPENDS ${hdf5_symbols})
add_dependencies(millpbm millpbm_hdf5_symbols)
target_link_options(millpbm PRIVATE ${hdf5_symbols} "LINKER:--export-dynamic-symbol=H5*")
# No RUNPATH: the executable links no shared library of ours, and plugins are opened by path.
set_target_properties(millpbm PROPERTIES LINK_DEPENDS ${hdf5_symbols} SKIP_BUILD_RPATH TRUE)
add_dependencies(millpbm millpbm_fit_command)
if(MILLPBM_WITH_PETSC)
  add_dependencies(millpbm millpbm_petsc)
endif()
