#include "app/cli/petsc_arguments.h"

#include <array>

namespace millpbm::cli {

std::vector<std::string> extract_petsc_arguments(std::vector<std::string>& args) {
  static constexpr std::array<const char*, 13> prefixes = {"-millpbm_", "-ts_", "-snes_", "-ksp_", "-pc_", "-mat_", "-vec_",
                                                           "-log_", "-options_", "-malloc", "-info", "-dm_", "-petsc"};
  std::vector<std::string> petsc, kept;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    if (a == "--") {
      petsc.insert(petsc.end(), args.begin() + static_cast<long>(i) + 1, args.end());
      break;
    }
    bool is_petsc = false;
    for (const char* p : prefixes)
      if (a.rfind(p, 0) == 0) is_petsc = true;
    if (!is_petsc) {
      kept.push_back(a);
      continue;
    }
    petsc.push_back(a);
    if (i + 1 < args.size() && !args[i + 1].empty() && args[i + 1][0] != '-') petsc.push_back(args[++i]);
  }
  args = std::move(kept);
  return petsc;
}

std::vector<std::string>& petsc_arguments() {
  static std::vector<std::string> stored;
  return stored;
}

}  // namespace millpbm::cli
