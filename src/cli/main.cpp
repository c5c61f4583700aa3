// millpbm: the command-line shell over the library. Exit codes: 0 success, 2 bad input (a clear
// one-line message naming the file and key), 1 anything else (a solver failure, a bug).
#include <dlfcn.h>

#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>
#include <vector>

#include "src/cli/commands.h"
#include "src/cli/petsc_arguments.h"
#include "src/common/input_error.h"
#include "src/common/output_set.h"
#include "src/common/plugin.h"

namespace {

// The subcommand the command line names: its first argument that is not an option.
std::string named_subcommand(const std::vector<std::string>& args) {
  for (const std::string& a : args)
    if (!a.empty() && a[0] != '-') return a;
  return {};
}

// `fit` lives in a module of its own (Ceres brings ~20 shared libraries); it is opened only when
// the command line names it. Otherwise a placeholder with the same description keeps `--help`
// complete.
void register_fit_command(CLI::App& app, bool load) {
  if (!load) {
    app.add_subcommand("fit", millpbm::cli::kFitDescription)->allow_extras()->prefix_command();
    return;
  }
  constexpr const char* kModule = "libmillpbm_fit_command.so";
  void* handle = millpbm::open_plugin(kModule, RTLD_NOW | RTLD_LOCAL);
  using Register = void (*)(CLI::App*);
  reinterpret_cast<Register>(millpbm::plugin_symbol(handle, "millpbm_register_fit_command", kModule))(&app);
}

}  // namespace

// Only allocation can throw before the try below (bad_alloc at start-up ends the process anyway).
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  // Ctrl-C or SIGTERM removes the staging folders of unfinished output sets (src/common/output_set.h).
  millpbm::install_interrupt_cleanup();
  // PETSc options (-ts_type bdf, -ts_monitor, ...) are taken out before CLI11 sees the command
  // line and passed through to the PETSc back end untouched.
  std::vector<std::string> args(argv + 1, argv + argc);
  millpbm::cli::petsc_arguments() = millpbm::cli::extract_petsc_arguments(args);

  CLI::App app{"millpbm: population balance models and DEM of batch dry milling", "millpbm"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "millpbm 0.1.0");
  millpbm::cli::register_predict_command(app);
  millpbm::cli::register_dem_commands(app);
  try {
    register_fit_command(app, named_subcommand(args) == "fit");
    std::vector<std::string> reversed(args.rbegin(), args.rend());
    app.parse(reversed);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  } catch (const millpbm::InputError& e) {
    std::fprintf(stderr, "millpbm: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "millpbm: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}
