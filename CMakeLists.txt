cmake_minimum_required(VERSION 3.25)
project(millpbm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(MILLPBM_WERROR "Treat compiler warnings as errors" OFF)
option(MILLPBM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(MILLPBM_WITH_PETSC "Build the PETSc TS back end (a plugin loaded on demand)" ON)
option(MILLPBM_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(MILLPBM_BUILD_TESTS "Build the tests in tests/" ON)
option(MILLPBM_FUZZ "Build the libFuzzer targets in tests/fuzz (clang; scripts/fuzz.sh)" OFF)

# Every executable and plugin lands in build/ itself, so scripts and docs can name ./build/millpbm.
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_BUILD_RPATH_USE_ORIGIN ON)
set(CMAKE_BUILD_RPATH "$ORIGIN/lib;$ORIGIN")

add_library(millpbm_warnings INTERFACE)
target_compile_options(millpbm_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion
                       -Wno-sign-conversion)
if(MILLPBM_WERROR)
  target_compile_options(millpbm_warnings INTERFACE -Werror)
endif()
if(MILLPBM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# PETSc links the OpenMPI build of HDF5; everything in this process must use the same one.
set(HDF5_PREFER_PARALLEL TRUE)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(SUNDIALS 6 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(tomlplusplus REQUIRED)
find_package(fmt REQUIRED)
find_package(Ceres REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
find_package(MPI REQUIRED COMPONENTS C)  # headers for parallel HDF5; linked only by the PETSc plugin
if(MILLPBM_WITH_PETSC)
  pkg_check_modules(PETSC REQUIRED IMPORTED_TARGET petsc)
endif()

# HDF5 as one imported target, so that every module links the same (parallel) library.
add_library(millpbm_hdf5 INTERFACE)
target_include_directories(millpbm_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS} ${HDF5_INCLUDE_DIRS}
                           ${MPI_C_INCLUDE_DIRS})
target_link_libraries(millpbm_hdf5 INTERFACE ${HDF5_C_LIBRARIES})
target_compile_definitions(millpbm_hdf5 INTERFACE ${HDF5_C_DEFINITIONS} H5_USE_110_API OMPI_SKIP_MPICXX)

# Layers that only point down (the folder include graph has no cycle, tests/layering_test.sh):
# src/common <- dem <- src/rates <- src/pbm <- estimation <- src/cli.
add_subdirectory(src/common)
add_subdirectory(dem)
add_subdirectory(src/rates)
add_subdirectory(src/pbm)
add_subdirectory(estimation)
add_subdirectory(src/cli)

if(MILLPBM_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(MILLPBM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
if(MILLPBM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
