# The Python module millpbm (app/python) against the CLI, with Debian's pytest (python3-pytest):
# the same numbers bit for bit in the files, the same messages, fits in a thread pool. The module
# is found through PYTHONPATH, not the development install, so the tests check this build.
if(NOT MILLPBM_PYTHON_FOUND)
  return()
endif()
# python.millpbm: every function, a few seconds. python.millpbm_compare_kinetics (label slow, the
# full run only): the kinetics comparison against the CLI's and the worked example of
# docs/python.md, which fits every kinetics too (about 20 s each on a quiet core).
set(slow_tests "compare_kinetics or worked_example")
add_test(NAME python.millpbm COMMAND ${MILLPBM_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider
         -k "not (${slow_tests})" ${CMAKE_CURRENT_SOURCE_DIR})
add_test(NAME python.millpbm_compare_kinetics COMMAND ${MILLPBM_PYTHON_INTERPRETER} -m pytest -q -p no:cacheprovider
         -k "${slow_tests}" ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python.millpbm_compare_kinetics PROPERTIES LABELS slow)
set_tests_properties(python.millpbm python.millpbm_compare_kinetics PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/app/python:${CMAKE_BINARY_DIR}/python;MILLPBM_EXECUTABLE=$<TARGET_FILE:millpbm>;MILLPBM_SOURCE_DIR=${PROJECT_SOURCE_DIR};PYTHONNOUSERSITE=1"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR} TIMEOUT 600)
