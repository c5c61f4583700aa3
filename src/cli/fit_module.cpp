// The entry point of the `fit` module (libmillpbm_fit_command.so), which main() opens only when
// the command line names `fit`: Ceres and its libraries cost the other commands nothing.
#include <CLI/CLI.hpp>

#include "src/cli/commands.h"

extern "C" __attribute__((visibility("default"))) void millpbm_register_fit_command(CLI::App* app) {
  millpbm::cli::register_fit_command(*app);
}
