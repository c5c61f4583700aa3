#include "dem/mill_config.h"
#include "src/common/input_error.h"
#include "tests/fuzz/fuzz_targets.h"

bool millpbm::fuzz::mill_toml(const std::uint8_t* data, std::size_t size) {
  const std::string path = write_temp(data, size, "_mill.toml");
  try {
    (void)millpbm::dem::load_mill_config(path);
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
