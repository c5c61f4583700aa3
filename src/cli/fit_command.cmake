# `millpbm fit` (estimation/, issue 4); included by src/cli/CMakeLists.txt when present.
target_sources(millpbm_cli_commands PRIVATE ${CMAKE_CURRENT_LIST_DIR}/fit_command.cpp)
target_link_libraries(millpbm_cli_commands PUBLIC millpbm_estimation)
