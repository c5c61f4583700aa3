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

// What both mains do first: Ctrl-C or SIGTERM removes the staging folders of unfinished output sets
// (src/common/output_set.h), and the PETSc options (-ts_type bdf, -ts_monitor, ...) are taken out
// of the command line into petsc_arguments() before CLI11 sees it. Returns the rest.
std::vector<std::string> start_command_line(int argc, char** argv);
// The command line as the user typed it ("millpbm fit data.csv --out DIR"), for reports and
// provenance; set by start_command_line.
const std::string& invoked_command_line();

// The application's description and version flag, and its one required subcommand.
void describe_app(CLI::App& app);

int run_command_line(CLI::App& app, const std::vector<std::string>& args);

}  // namespace millpbm::cli
