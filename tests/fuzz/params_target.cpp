#include <string>

#include "src/common/input_error.h"
#include "src/pbm/case_file.h"
#include "src/pbm/params_file.h"
#include "tests/fuzz/fuzz_targets.h"
#include "tests/pbm/austin_case.h"

bool millpbm::fuzz::params_csv(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  millpbm::CaseReadOptions options;
  try {
    options.parameter_overrides = millpbm::parse_params_csv(text, "fuzz.csv");
  } catch (const millpbm::InputError&) {
    return true;
  }
  options.overrides_source = "fuzz.csv";
  try {
    (void)millpbm::parse_case(millpbm::test::kAustinCaseToml, "case.toml", options);
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
