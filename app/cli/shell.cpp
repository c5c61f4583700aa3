#include "app/cli/shell.h"

#include <cstdio>
#include <exception>

#include "app/cli/commands.h"
#include "app/cli/petsc_arguments.h"
#include "src/common/input_error.h"
#include "src/common/output_set.h"

namespace millpbm::cli {

namespace {
std::string& command_line_text() {
  static std::string text;
  return text;
}
}  // namespace

const std::string& invoked_command_line() { return command_line_text(); }

std::vector<std::string> start_command_line(int argc, char** argv) {
  install_interrupt_cleanup();
  std::vector<std::string> args(argv + 1, argv + argc);
  // `millpbm fit` execs lib/millpbm-fit with the same arguments: name it millpbm either way.
  std::string& text = command_line_text();
  text = "millpbm";
  for (const std::string& a : args)
    text += " " + (a.find_first_of(" \t'\"") == std::string::npos && !a.empty() ? a : "'" + a + "'");
  petsc_arguments() = extract_petsc_arguments(args);
  return args;
}

void describe_app(CLI::App& app) {
  app.description(kAppDescription);
  app.name("millpbm");
  app.require_subcommand(1);
  app.set_version_flag("--version", kVersion);
}

int run_command_line(CLI::App& app, const std::vector<std::string>& args) {
  try {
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
  } catch (const IncompleteResult& e) {
    std::fprintf(stderr, "millpbm: warning: %s\n", e.what());
    return kExitIncomplete;
  } catch (const InputError& e) {
    std::fprintf(stderr, "millpbm: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "millpbm: failed: %s\n", e.what());
    return 1;
  }
  return 0;
}

}  // namespace millpbm::cli
