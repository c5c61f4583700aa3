# libFuzzer targets for the input readers (issue 8, item 4); built with clang by scripts/fuzz.sh
# (-DMILLPBM_FUZZ=ON, build-fuzz/). Each target compiles only the sources its reader needs, with
# -fsanitize=fuzzer-no-link,address,undefined; -fsanitize=fuzzer is added at the link of the target.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "MILLPBM_FUZZ needs clang (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

set(MILLPBM_FUZZ_FLAGS -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
    -fno-omit-frame-pointer -g -O1)
set(src ${PROJECT_SOURCE_DIR})

# One static library per layer, instrumented; names prefixed fuzzlib_ so they never clash with the
# ordinary (shared) libraries of the same sources.
function(millpbm_fuzz_library name)
  add_library(${name} STATIC ${ARGN})
  target_include_directories(${name} PUBLIC ${PROJECT_SOURCE_DIR})
  target_compile_options(${name} PRIVATE ${MILLPBM_FUZZ_FLAGS})
  target_link_libraries(${name} PUBLIC millpbm_hdf5 millpbm_toml fmt::fmt-header-only Eigen3::Eigen)
endfunction()

millpbm_fuzz_library(fuzzlib_common ${src}/src/common/toml_reader.cpp ${src}/src/common/size_grid.cpp
                     ${src}/src/common/hdf5_file.cpp ${src}/src/common/output_set.cpp
                     ${src}/src/common/toml_impl.cpp ${src}/src/common/plugin.cpp
                     ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_util.cpp)
millpbm_fuzz_library(fuzzlib_spectra ${src}/dem/spectra.cpp ${src}/dem/impact_summary.cpp)
target_link_libraries(fuzzlib_spectra PUBLIC fuzzlib_common)
millpbm_fuzz_library(fuzzlib_rates ${src}/src/rates/vogel_peukert_rates.cpp)
target_link_libraries(fuzzlib_rates PUBLIC fuzzlib_spectra)
millpbm_fuzz_library(fuzzlib_mill ${src}/dem/mill_config.cpp)
target_link_libraries(fuzzlib_mill PUBLIC fuzzlib_common)
millpbm_fuzz_library(fuzzlib_impacts ${src}/dem/impact_table.cpp ${src}/dem/spectra_accumulator.cpp)
target_link_libraries(fuzzlib_impacts PUBLIC fuzzlib_mill fuzzlib_rates)
millpbm_fuzz_library(fuzzlib_params ${src}/src/pbm/params_file.cpp)
target_link_libraries(fuzzlib_params PUBLIC fuzzlib_common)
millpbm_fuzz_library(fuzzlib_psd ${src}/estimation/psd_data.cpp)
target_link_libraries(fuzzlib_psd PUBLIC fuzzlib_common)
# parse_case builds the model: selection, breakage and kinetics (not the solvers).
millpbm_fuzz_library(fuzzlib_pbm ${src}/src/pbm/case_file.cpp ${src}/src/pbm/austin_selection.cpp
                     ${src}/src/pbm/table_selection.cpp ${src}/src/pbm/dem_selection.cpp
                     ${src}/src/pbm/breakage.cpp ${src}/src/pbm/kinetics.cpp ${src}/src/pbm/batch_grinding.cpp
                     ${src}/src/pbm/parameters.cpp)
target_link_libraries(fuzzlib_pbm PUBLIC fuzzlib_rates fuzzlib_params)
millpbm_fuzz_library(fuzzlib_study ${src}/src/study/study_file.cpp ${src}/src/study/toml_writer.cpp)
target_link_libraries(fuzzlib_study PUBLIC fuzzlib_mill)

set(MILLPBM_FUZZ_TARGETS "")
function(millpbm_fuzz_target name function library)
  add_executable(fuzz_${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_entry.cpp ${CMAKE_CURRENT_SOURCE_DIR}/${name}_target.cpp)
  target_compile_options(fuzz_${name} PRIVATE ${MILLPBM_FUZZ_FLAGS})
  target_compile_definitions(fuzz_${name} PRIVATE MILLPBM_FUZZ_TARGET=${function})
  target_link_libraries(fuzz_${name} PRIVATE ${library})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  set_target_properties(fuzz_${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
endfunction()

millpbm_fuzz_target(case case_toml fuzzlib_pbm)
millpbm_fuzz_target(mill mill_toml fuzzlib_mill)
millpbm_fuzz_target(material material_toml fuzzlib_rates)
millpbm_fuzz_target(psd psd_csv fuzzlib_psd)
millpbm_fuzz_target(params params_csv fuzzlib_pbm)
millpbm_fuzz_target(spectra spectra_h5 fuzzlib_spectra)
millpbm_fuzz_target(study study_toml fuzzlib_study)
millpbm_fuzz_target(impacts impacts_csv fuzzlib_impacts)

# A seed maker: writes small synthetic spectra.h5 files with dem::write_spectra_h5.
add_executable(fuzz_make_spectra_seeds ${CMAKE_CURRENT_SOURCE_DIR}/make_spectra_seeds.cpp)
target_link_libraries(fuzz_make_spectra_seeds PRIVATE fuzzlib_spectra)
target_compile_options(fuzz_make_spectra_seeds PRIVATE -fsanitize=address,undefined)
target_link_options(fuzz_make_spectra_seeds PRIVATE -fsanitize=address,undefined)
add_custom_target(fuzz_all DEPENDS fuzz_case fuzz_mill fuzz_material fuzz_psd fuzz_params fuzz_spectra fuzz_study fuzz_make_spectra_seeds)
