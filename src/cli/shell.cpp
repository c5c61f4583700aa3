#include "src/cli/shell.h"

#include <cstdio>
#include <exception>

#include "src/cli/commands.h"
#include "src/common/input_error.h"

namespace millpbm::cli {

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
