// Subcommands of the millpbm CLI. Each module registers its own; main() only dispatches and turns
// errors into messages and exit codes (InputError -> 2, anything else -> 1).
#pragma once

#include <CLI/CLI.hpp>

namespace millpbm::cli {

// `millpbm predict`: forward PBM prediction (src/).
void register_predict_command(CLI::App& app);
// `millpbm dem` and `millpbm rates`: DEM of a ball mill and DEM-predicted rates (dem/, src/).
void register_dem_commands(CLI::App& app);
// `millpbm fit`: estimation from measured PSDs (estimation/).
void register_fit_command(CLI::App& app);

}  // namespace millpbm::cli
