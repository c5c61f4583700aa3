#include "dem/spectra.h"
#include "src/common/input_error.h"
#include "tests/fuzz/fuzz_targets.h"

bool millpbm::fuzz::spectra_h5(const std::uint8_t* data, std::size_t size) {
  const std::string path = write_temp(data, size, "_spectra.h5");
  try {
    (void)millpbm::dem::read_spectra_h5_in_process(path);  // no child: our faults must show
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
