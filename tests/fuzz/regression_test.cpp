// Feeds every file under tests/fuzz/regressions/<target>/ to its reader (the inputs the fuzzers
// once crashed on, kept as regressions). A reader may accept the input or throw InputError; any
// other exception fails the test, and a crash or a sanitizer report (the test is labelled
// "sanitize") fails it too. A file whose name starts with "refused_" must be refused (InputError):
// the bug was that the reader accepted it (e.g. wrapped a number).
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "tests/fuzz/fuzz_targets.h"

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s tests/fuzz/regressions\n", argv[0]);
    return 2;
  }
  const std::map<std::string, bool (*)(const std::uint8_t*, std::size_t)> targets = {
      {"case", millpbm::fuzz::case_toml},   {"mill", millpbm::fuzz::mill_toml},
      {"material", millpbm::fuzz::material_toml}, {"psd", millpbm::fuzz::psd_csv},
      {"params", millpbm::fuzz::params_csv}, {"spectra", millpbm::fuzz::spectra_h5_any_format},
      {"study", millpbm::fuzz::study_toml}, {"impacts", millpbm::fuzz::impacts_csv}};
  int files = 0, failures = 0;
  for (const auto& [name, run] : targets) {
    const fs::path dir = fs::path(argv[1]) / name;
    if (!fs::is_directory(dir)) continue;
    std::vector<fs::path> inputs;
    for (const auto& e : fs::directory_iterator(dir))
      if (e.is_regular_file() && e.path().filename().string()[0] != '.') inputs.push_back(e.path());
    std::sort(inputs.begin(), inputs.end());
    for (const auto& p : inputs) {
      std::ifstream in(p, std::ios::binary);
      const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
      ++files;
      try {
        const bool refused = run(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size());
        if (!refused && p.filename().string().rfind("refused_", 0) == 0) {
          ++failures;
          std::fprintf(stderr, "FAIL %s: %s: accepted, expected an InputError\n", name.c_str(), p.c_str());
        }
      } catch (const std::exception& e) {
        ++failures;
        std::fprintf(stderr, "FAIL %s: %s: not an InputError: %s\n", name.c_str(), p.c_str(), e.what());
      }
    }
  }
  std::printf("fuzz regressions: %d files, %d failures\n", files, failures);
  return failures == 0 ? 0 : 1;
}
