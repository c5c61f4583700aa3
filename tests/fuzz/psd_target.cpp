#include <string>

#include "estimation/psd_data.h"
#include "src/common/input_error.h"
#include "tests/fuzz/fuzz_targets.h"

// Class tables (upper_um,...) and lab sieve tables (aperture_um,...): the reader picks the layout
// by the first column name, so one target covers both; the corpus seeds both.
bool millpbm::fuzz::psd_csv(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  bool refused = false;
  for (bool normalize : {false, true}) {
    try {
      millpbm::estimation::PsdReadOptions o;
      o.normalize = normalize;
      (void)millpbm::estimation::parse_psd_text(text, "fuzz.csv", o);
    } catch (const millpbm::InputError&) {
      refused = refused || !normalize;
    }
  }
  return refused;
}
