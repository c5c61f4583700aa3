#include <string>

#include "dem/impact_table.h"
#include "dem/mill_config.h"
#include "src/common/input_error.h"
#include "src/rates/vogel_peukert_rates.h"
#include "tests/fuzz/fuzz_targets.h"

namespace {

// Two feed classes (2 and 1 mm), so that the class lookup, the per-class header lists and both
// summaries are exercised; parsed once per process.
const millpbm::dem::MillConfig& fuzz_mill() {
  static const millpbm::dem::MillConfig cfg = millpbm::dem::parse_mill_config(
      "[drum]\ndiameter_m = 0.10\nlength_m = 0.05\nspeed_fraction_critical = 0.7\n"
      "[materials.steel]\ndensity_kg_m3 = 7800\nyoungs_modulus_Pa = 1e8\npoisson_ratio = 0.3\n"
      "[materials.glass]\ndensity_kg_m3 = 2500\nyoungs_modulus_Pa = 1e8\npoisson_ratio = 0.3\n"
      "[[interactions]]\npair = [\"steel\", \"steel\"]\nrestitution = 0.8\nfriction = 0.4\n"
      "[[interactions]]\npair = [\"steel\", \"glass\"]\nrestitution = 0.6\nfriction = 0.5\n"
      "[[interactions]]\npair = [\"glass\", \"glass\"]\nrestitution = 0.6\nfriction = 0.5\n"
      "[balls]\nmaterial = \"steel\"\ndiameter_m = 0.006\ncount = 10\n"
      "[feed]\nmaterial = \"glass\"\ndiameter_m = [0.002, 0.001]\nmass_fraction = [0.5, 0.5]\ncount = 20\n",
      "fuzz_mill.toml");
  return cfg;
}

}  // namespace

// The impact table (`millpbm impacts`): an accepted table must also give finite rates from its
// summary at a threshold inside the spectrum, so the summary's evaluation is fuzzed too.
bool millpbm::fuzz::impacts_csv(const std::uint8_t* data, std::size_t size) {
  const std::string path = write_temp(data, size, "_impacts.csv");
  try {
    const dem::Spectra s = dem::import_impact_table(path, fuzz_mill());
    for (const RateForm form : {RateForm::kA, RateForm::kB})
      (void)vogel_peukert_rates_from_summary(s, {1.0, 1e-5}, {form, ImpactEnergy::kOnset, true});
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
