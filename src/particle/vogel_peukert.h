// The Vogel–Peukert probability that one impact breaks a particle (docs/science.md §6, k = 1), the
// one place it is written: the DEM's breakage (dem/particle_breakage.cpp) and both rate forms of
// src/rates call it, so the DEM and the rates count exactly the same impacts as breaking.
//
//   P = 1 − exp(−f_Mat (x E − x·W_min)⁺)
//
// with f_Mat [kg/(J m)], x·W_min [J m/kg], the impacted particle's own diameter x [m] and the
// mass-specific impact energy E [J/kg]. The excess x E − x·W_min is formed first (not
// x (E − W_min(x))), so that the threshold test below and the rates' threshold agree to the bit.
#pragma once

#include <cmath>

namespace millpbm {

// P as a function of the specific excess z = x E − x·W_min [J m/kg]; 0 for z ≤ 0 (and NaN).
inline double vogel_peukert_probability_of_excess(double f_mat_kg_per_J_m, double excess_J_m_per_kg) {
  if (!(excess_J_m_per_kg > 0.0)) return 0.0;
  return -std::expm1(-f_mat_kg_per_J_m * excess_J_m_per_kg);  // accurate for small f z
}

inline double vogel_peukert_probability(double f_mat_kg_per_J_m, double x_w_min_J_m_per_kg, double diameter_m,
                                        double energy_J_per_kg) {
  return vogel_peukert_probability_of_excess(f_mat_kg_per_J_m, diameter_m * energy_J_per_kg - x_w_min_J_m_per_kg);
}

// P and its derivatives with respect to the two material constants, beside the value:
// ∂P/∂f_Mat = z e^(−f z), ∂P/∂(x·W_min) = −f e^(−f z) (both 0 below the threshold; P is continuous
// at z = 0, its x·W_min derivative jumps there from 0 to −f).
struct VogelPeukertProbability {
  double value = 0.0;
  double d_f_mat = 0.0;     // [J m/kg]
  double d_x_w_min = 0.0;   // [kg/(J m)]
};

inline VogelPeukertProbability vogel_peukert_probability_with_derivatives(double f_mat_kg_per_J_m,
                                                                          double excess_J_m_per_kg) {
  VogelPeukertProbability p;
  if (!(excess_J_m_per_kg > 0.0)) return p;
  const double survive = std::exp(-f_mat_kg_per_J_m * excess_J_m_per_kg);
  p.value = -std::expm1(-f_mat_kg_per_J_m * excess_J_m_per_kg);
  p.d_f_mat = excess_J_m_per_kg * survive;
  p.d_x_w_min = -f_mat_kg_per_J_m * survive;
  return p;
}

}  // namespace millpbm
