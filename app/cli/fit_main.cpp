// `lib/millpbm-fit`: the `fit` command as an executable of its own, which `millpbm fit ...` runs
// in its place (execv). Ceres, glog, SuiteSparse and ATLAS are linked into it statically, so a
// fit pays for no shared-library loading beyond the C and C++ runtimes, and the other commands
// pay nothing for Ceres (bench/RESULTS.md, start-up).
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/shell.h"

// Only allocation can throw before run_command_line (bad_alloc at start-up ends the process anyway).
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  const std::vector<std::string> args = millpbm::cli::start_command_line(argc, argv);
  CLI::App app;
  millpbm::cli::describe_app(app);
  millpbm::cli::register_fit_command(app);
  return millpbm::cli::run_command_line(app, args);
}
