# The millpbm executable: a thin shell over the libraries that loads what a command uses and no
# more. PETSc (`--solver petsc`, the plugin of src/pbm/petsc) is a shared object opened on demand
# and Ceres lives in the `fit` executable below, so `--help`, `predict`, `dem`, `rates` and `study`
# start in a few milliseconds (bench/RESULTS.md, start-up).
add_library(millpbm_cli_shell STATIC shell.cpp petsc_arguments.cpp)
target_link_libraries(millpbm_cli_shell PUBLIC millpbm_common CLI11::CLI11 PRIVATE millpbm_warnings)
add_library(millpbm_cli_commands STATIC predict_command.cpp dem_command.cpp study_command.cpp)
target_link_libraries(millpbm_cli_commands PUBLIC millpbm_cli_shell millpbm_api millpbm_core millpbm_dem millpbm_rates millpbm_study
                      CLI11::CLI11 fmt::fmt-header-only PRIVATE millpbm_warnings)

# `millpbm fit` is an executable of its own, build/lib/millpbm-fit (estimation/ with Ceres linked
# statically, the top-level CMakeLists.txt says how), which `millpbm` execs when the command line
# names `fit`: no other command loads Ceres, and the fit loads no shared library for it.
add_executable(millpbm_fit fit_main.cpp fit_command.cpp)
target_link_libraries(millpbm_fit PRIVATE millpbm_cli_shell millpbm_api_fit millpbm_estimation CLI11::CLI11 fmt::fmt-header-only
                      millpbm_warnings)
set_target_properties(millpbm_fit PROPERTIES OUTPUT_NAME millpbm-fit RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib
                      SKIP_BUILD_RPATH TRUE)
# It opens no plugin, so it can carry its own copy of the C++ runtime: ~2 ms less of symbol binding.
# Not position-independent: the 8 400 relative relocations of a PIE (Ceres' vtables and tables)
# would nearly double the loader's time (3.3 M against 1.9 M cycles); a fixed load address is a
# price a local, unprivileged command-line tool can pay (bench/RESULTS.md, start-up).
if(NOT MILLPBM_SANITIZE)
  target_link_options(millpbm_fit PRIVATE -static-libstdc++ -no-pie)
endif()

add_executable(millpbm main.cpp)
target_link_libraries(millpbm PRIVATE millpbm_cli_commands millpbm_warnings ${CMAKE_DL_LIBS})
# The PETSc plugin may take HDF5 from the executable (the top-level CMakeLists.txt says why): every
# H5 symbol that any millpbm library uses is pulled out of the static HDF5 (EXTERN in a generated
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
add_dependencies(millpbm millpbm_fit)
if(MILLPBM_WITH_PETSC)
  add_dependencies(millpbm millpbm_petsc)
endif()
