# `millpbm dem` and `millpbm rates` (issue 3); included from src/cli/CMakeLists.txt.
target_sources(millpbm_cli_commands PRIVATE ${CMAKE_CURRENT_LIST_DIR}/dem_command.cpp)
target_link_libraries(millpbm_cli_commands PUBLIC millpbm_dem millpbm_rates)
