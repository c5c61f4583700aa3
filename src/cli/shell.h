// What both executables, `millpbm` and the fit back end `lib/millpbm-fit`, do with a command line
// once their subcommands are registered: parse, run, and turn errors into one-line messages and
// exit codes (0 success, 2 bad input, 3 a result written but not trusted, 1 anything else).
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

namespace millpbm::cli {

inline constexpr const char* kAppDescription = "millpbm: population balance models and DEM of batch dry milling";
inline constexpr const char* kVersion = "millpbm 0.1.0";

int run_command_line(CLI::App& app, const std::vector<std::string>& args);

}  // namespace millpbm::cli
