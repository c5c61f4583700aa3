# The Python module `millpbm` (docs/python.md): the package app/python/millpbm/ (pure Python) over
# the compiled `_millpbm` (module.cpp, one translation unit over app/api/), built into
# build/python/. scripts/main.sh installs both in development mode (a millpbm.pth in the user
# site-packages naming app/python and build/python), as `pip install -e` would.
# A MODULE library linking the static libraries, which are position-independent
# (CMAKE_POSITION_INDEPENDENT_CODE); Ceres comes with millpbm_api_fit, into this module alone.
# Debian's static HDF5 is not position-independent: the module links the shared serial HDF5.
set(MILLPBM_PYTHON_FOUND FALSE CACHE INTERNAL "the Python module is built")
set(MILLPBM_PYTHON_INTERPRETER /usr/bin/python3 CACHE FILEPATH
    "The Python the module is built for (Debian's, with python3-numpy and python3-pybind11)")
# Not in the sanitizer and fuzz builds: python3 is not built with ASan (the module could not be
# imported without preloading it), and the CI time goes to what those builds test.
if(MILLPBM_SANITIZE OR MILLPBM_FUZZ)
  return()
endif()
if(NOT EXISTS ${MILLPBM_PYTHON_INTERPRETER})
  message(STATUS "millpbm: ${MILLPBM_PYTHON_INTERPRETER} not found; the Python module is not built")
  return()
endif()
set(Python_EXECUTABLE ${MILLPBM_PYTHON_INTERPRETER})
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
find_package(pybind11 CONFIG QUIET)
if(NOT Python_FOUND OR NOT pybind11_FOUND)
  message(STATUS "millpbm: pybind11 or the Python headers not found (scripts/install-deps.sh installs them); "
                 "the Python module is not built")
  return()
endif()
find_library(MILLPBM_HDF5_SHARED NAMES hdf5 PATHS /usr/lib/x86_64-linux-gnu/hdf5/serial NO_DEFAULT_PATH REQUIRED)
pybind11_add_module(millpbm_python MODULE NO_EXTRAS module.cpp)  # NO_EXTRAS: no LTO (build time)
target_link_libraries(millpbm_python PRIVATE millpbm_api millpbm_api_fit millpbm_dem ${MILLPBM_HDF5_SHARED} fmt::fmt-header-only
                      millpbm_warnings)
# The shared HDF5 comes before the archives that call it on the link line: keep it (gcc passes --as-needed).
target_link_options(millpbm_python PRIVATE "LINKER:--no-as-needed")
set_target_properties(millpbm_python PROPERTIES OUTPUT_NAME _millpbm LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/python)
set(MILLPBM_PYTHON_BUILD_DIR ${CMAKE_BINARY_DIR}/python PARENT_SCOPE)
set(MILLPBM_PYTHON_FOUND TRUE CACHE INTERNAL "the Python module is built")
