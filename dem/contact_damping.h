// Damping sub-model of the contact law: viscous damping set by the coefficient of restitution e
// (docs/science.md §7; LIGGGHTS tsuji/"viscoelastic" damping of the hertz model): for a spring of
// stiffness S and a reduced mass m*, γ = −2 √(5/6) β √(S m*) with β = ln e / √(ln² e + π²).
// With the Hertz spring and an unclamped normal force this gives exactly e at every impact
// speed (ChungOoi.Test3… in tests/dem/contact_model_test.cpp). The same factor damps the
// tangential spring while it sticks.
#pragma once

#include <cmath>
#include <numbers>

namespace millpbm::dem {

struct RestitutionDamping {
  double damping_factor = 0.0;  // −2 √(5/6) β >= 0

  static RestitutionDamping from_restitution(double restitution) {
    const double ln_e = std::log(restitution);
    const double beta = ln_e / std::sqrt(ln_e * ln_e + std::numbers::pi * std::numbers::pi);
    return {-2.0 * std::sqrt(5.0 / 6.0) * beta};
  }

  // γ [N s/m] of a spring of stiffness S [N/m] on the reduced mass m* [kg].
  double coefficient(double stiffness_N_per_m, double reduced_mass_kg) const {
    return damping_factor * std::sqrt(stiffness_N_per_m * reduced_mass_kg);
  }
};

}  // namespace millpbm::dem
