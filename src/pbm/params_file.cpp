#include "src/pbm/params_file.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "src/common/input_error.h"

namespace millpbm {

// name,value,... rows of a params.csv written by `millpbm fit` (the first two columns are used).
std::vector<std::pair<std::string, double>> parse_params_csv(const std::string& text, const std::string& path) {
  std::istringstream in(text);
  std::string line;
  std::getline(in, line);
  // Only name and value are used, so a hand-written name,value file is accepted too.
  if (line.rfind("name,value", 0) != 0) throw InputError(path + ":1: expected the header " + std::string(kParamsCsvHeader));
  std::vector<std::pair<std::string, double>> out;
  for (int number = 2; std::getline(in, line); ++number) {
    if (line.empty()) continue;
    const auto comma = line.find(',');
    const auto next = line.find(',', comma + 1);
    if (comma == std::string::npos) throw InputError(path + ":" + std::to_string(number) + ": expected name,value");
    const std::string value_text = line.substr(comma + 1, next == std::string::npos ? std::string::npos : next - comma - 1);
    char* end = nullptr;
    const double value = std::strtod(value_text.c_str(), &end);
    if (value_text.empty() || *end != '\0' || !std::isfinite(value))
      throw InputError(path + ":" + std::to_string(number) + ": column value: expected a finite number, found '" + value_text + "'");
    out.emplace_back(line.substr(0, comma), value);
  }
  return out;
}

std::vector<std::pair<std::string, double>> read_params_csv(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": is a folder, expected params.csv");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open the parameter file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_params_csv(text.str(), path);
}

}  // namespace millpbm
