// millpbm: the command-line shell over the library. Exit codes: 0 success, 2 bad input (a clear
// one-line message naming the file and key), 3 a result written but not trusted (a fit whose
// optimiser did not converge), 1 anything else (a solver failure, a bug).
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <exception>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <vector>

#include "app/cli/commands.h"
#include "app/cli/shell.h"
#include "src/common/plugin.h"
#include "src/common/toml_reader.h"

namespace {

// The subcommand the command line names: its first argument that is not an option.
std::string named_subcommand(const std::vector<std::string>& args) {
  for (const std::string& a : args)
    if (!a.empty() && a[0] != '-') return a;
  return {};
}

// An unknown subcommand: the message names the nearest one when it is a plausible typo (at most
// two edits, and fewer than the name's length, so that "x" does not suggest "dem").
std::string unknown_subcommand_message(const CLI::App& app, const std::string& name) {
  std::string best;
  std::size_t best_distance = 3;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    const std::size_t d = millpbm::edit_distance(name, sub->get_name());  // src/common/toml_reader.h
    if (d < best_distance && d < name.size()) {
      best_distance = d;
      best = sub->get_name();
    }
  }
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return "unknown command '" + name + "'" + (best.empty() ? "" : "; did you mean " + best + "?") +
         " (commands: " + names + ")";
}

// `fit` is an executable of its own (lib/millpbm-fit, with Ceres linked in statically): when the
// command line names it, this process becomes it (execv, same arguments) before anything else is
// built, so no other command loads Ceres and a fit pays for nothing here. Returns only on failure.
void become_fit(char** argv) {
  const std::filesystem::path fit = millpbm::helper_executable_path("millpbm-fit");
  ::execv(fit.c_str(), argv);
  throw std::runtime_error("cannot run the fit back end " + fit.string() + ": " + std::strerror(errno));
}

// Otherwise a placeholder with the same description keeps `--help` complete.
void register_fit_placeholder(CLI::App& app) {
  app.add_subcommand("fit", millpbm::cli::kFitDescription)->allow_extras()->prefix_command();
}

}  // namespace

// Only allocation can throw outside the handlers (bad_alloc at start-up ends the process anyway).
int main(int argc, char** argv) {  // NOLINT(bugprone-exception-escape)
  const std::vector<std::string> args = millpbm::cli::start_command_line(argc, argv);
  const std::string named = named_subcommand(args);
  if (named == "fit") {
    try {
      become_fit(argv);
    } catch (const std::exception& e) {
      std::fprintf(stderr, "millpbm: failed: %s\n", e.what());
      return 1;
    }
  }
  CLI::App app;
  millpbm::cli::describe_app(app);
  millpbm::cli::register_predict_command(app);
  millpbm::cli::register_dem_commands(app);
  millpbm::cli::register_study_command(app);
  register_fit_placeholder(app);
  if (!named.empty()) {
    bool known = false;
    for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
      known = known || sub->get_name() == named;
    if (!known) {
      std::fprintf(stderr, "millpbm: error: %s\n", unknown_subcommand_message(app, named).c_str());
      return 2;
    }
  }
  return millpbm::cli::run_command_line(app, args);
}
