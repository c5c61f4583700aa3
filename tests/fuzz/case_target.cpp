#include <string>

#include "src/common/input_error.h"
#include "src/pbm/case_file.h"
#include "tests/fuzz/fuzz_targets.h"

bool millpbm::fuzz::case_toml(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  bool refused = false;
  try {
    (void)millpbm::parse_case(text, "fuzz.toml");
  } catch (const millpbm::InputError&) {
    refused = true;
  }
  // The same text with a rescaled feed takes the other branch of the feed check.
  try {
    millpbm::CaseReadOptions o;
    o.normalize_feed = true;
    (void)millpbm::parse_case(text, "fuzz.toml", o);
  } catch (const millpbm::InputError&) {
  }
  return refused;
}
