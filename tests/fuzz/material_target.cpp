#include "src/common/input_error.h"
#include "src/rates/vogel_peukert_rates.h"
#include "tests/fuzz/fuzz_targets.h"

bool millpbm::fuzz::material_toml(const std::uint8_t* data, std::size_t size) {
  const std::string path = write_temp(data, size, "_material.toml");
  try {
    (void)millpbm::load_vogel_peukert_material(path);
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
