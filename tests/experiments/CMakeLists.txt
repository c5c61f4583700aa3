# datasets/experiments/exposure.py (issue 9, the exposure analysis of the virtual experiment) on
# constructed impact streams with known survival. It needs numpy and scipy, which the system
# python3 has (scripts/ use it too); without them the test is skipped (exit 77).
find_program(MILLPBM_SYSTEM_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
if(MILLPBM_SYSTEM_PYTHON3)
  add_test(NAME experiments_exposure COMMAND ${MILLPBM_SYSTEM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/exposure_test.py)
  set_tests_properties(experiments_exposure PROPERTIES LABELS sanitize SKIP_RETURN_CODE 77 TIMEOUT 120)
endif()
