// `lib/millpbm-fit`: the `fit` command as an executable of its own, which `millpbm fit ...` runs
// in its place (execv). Ceres, glog, SuiteSparse and ATLAS are linked into it statically, so a
// fit pays for no shared-library loading beyond the C and C++ runtimes, and the other commands
// pay nothing for Ceres (bench/RESULTS.md, start-up).
#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "src/cli/commands.h"
#include "src/cli/petsc_arguments.h"
#include "src/cli/shell.h"
#include "src/common/output_set.h"

// Only allocation can throw before run_command_line (bad_alloc at start-up ends the process anyway).
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  millpbm::install_interrupt_cleanup();
  std::vector<std::string> args(argv + 1, argv + argc);
  // As in millpbm itself: PETSc options are taken out before CLI11 sees the command line.
  millpbm::cli::petsc_arguments() = millpbm::cli::extract_petsc_arguments(args);
  CLI::App app{millpbm::cli::kAppDescription, "millpbm"};
  app.require_subcommand(1);
  app.set_version_flag("--version", millpbm::cli::kVersion);
  millpbm::cli::register_fit_command(app);
  return millpbm::cli::run_command_line(app, args);
}
