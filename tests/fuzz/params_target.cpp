#include <string>

#include "src/common/input_error.h"
#include "src/pbm/case_file.h"
#include "src/pbm/params_file.h"
#include "tests/fuzz/fuzz_targets.h"

namespace {

// A valid case (datasets/cases/austin_20.toml, shorter) that the parameters of the params.csv are
// applied to, as `millpbm predict CASE --params params.csv` does.
const char* const kCase = R"([grid]
top_um = 4000
ratio = 1.4142135623730951
classes = 20
[selection]
model = "austin"
a_per_min = 0.8
alpha = 1.2
mu_um = 2500
lambda = 3.0
[breakage]
model = "austin"
phi = 0.55
gamma = 0.85
beta = 4.5
delta = 0.0
[feed]
mass_fraction = [0.7, 0.3]
[output]
times_min = [0.0, 0.5, 2.0, 10.0]
)";

}  // namespace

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
    (void)millpbm::parse_case(kCase, "case.toml", options);
    return false;
  } catch (const millpbm::InputError&) {
    return true;
  }
}
