# The Python module millpbm (app/python) against the CLI, with Debian's pytest (python3-pytest):
# the same numbers bit for bit in the files, the same messages, fits in a thread pool. The module
# is found through PYTHONPATH, not the development install, so the tests check this build.
if(NOT MILLPBM_PYTHON_FOUND)
  return()
endif()
add_test(NAME python.millpbm
         COMMAND ${MILLPBM_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.millpbm PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/app/python:${CMAKE_BINARY_DIR}/python;MILLPBM_EXECUTABLE=$<TARGET_FILE:millpbm>;MILLPBM_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONNOUSERSITE=1"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
