#include "src/pbm/kinetics_models/factor_kinetics.h"

#include <limits>

#include "src/common/units.h"

namespace millpbm::factor_kinetics {

std::vector<ParameterSpec> factor_parameters(double c_upper) {
  const double required = std::numeric_limits<double>::quiet_NaN();
  ParameterSpec c = declare_parameter("kinetics_c", "c", "1", 1.0, ParameterDomain::kNonNegative, required, 0.1, 0.0,
                                      c_upper, false, "c: the strength of the non-first-order factor κ(F); 0 is first order");
  c.first_order_value = 0.0;
  ParameterSpec reference =
      declare_parameter("kinetics_reference_um", "reference_um", "um", units::kMetresPerMicrometre,
                        ParameterDomain::kPositive, required, 0.0, 0.0, 0.0, false,
                        "F is the mass fraction in the classes at or below this size");
  reference.fitted = false;
  return {c, reference};
}

}  // namespace millpbm::factor_kinetics
