#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <set>
#include <stdexcept>
#include <string>

#include "tests/fuzz/fuzz_targets.h"

namespace millpbm::fuzz {
namespace {

// The temporary files of this process, removed when it exits normally (a crashing fuzzer leaves
// them in its own TMPDIR, build-fuzz/fuzz-work/<target>/tmp).
struct TempFiles {
  std::set<std::string> paths;
  ~TempFiles() {
    for (const auto& p : paths) std::remove(p.c_str());
  }
};

}  // namespace

std::string write_temp(const std::uint8_t* data, std::size_t size, const std::string& suffix) {
  static TempFiles temps;
  static const std::string base = (std::filesystem::temp_directory_path() /
                                   ("millpbm_fuzz_" + std::to_string(::getpid()))).string();
  const std::string path = base + suffix;
  temps.paths.insert(path);
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) throw std::logic_error("fuzz: cannot write " + path);
  if (size > 0 && std::fwrite(data, 1, size, f) != size) {
    std::fclose(f);
    throw std::logic_error("fuzz: short write to " + path);
  }
  std::fclose(f);
  return path;
}

}  // namespace millpbm::fuzz
