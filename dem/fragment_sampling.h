// Fragments of a broken DEM particle drawn from the Austin breakage function of its own diameter
// x_p (issue 9): the mass fraction of the fragments finer than x is
//
//     B(y) = Φ y^γ + (1 − Φ) y^β,      y = x / x_p ∈ (0, 1]
//
// (docs/science.md §4, with the parent's diameter in place of the class edge). Fragments finer
// than the smallest simulated size x_min leave the simulation: their mass B(y_min) m_p,
// y_min = x_min / x_p, goes to the pan. The rest, M = (1 − B(y_min)) m_p, is shared out among
// fragments whose sizes are drawn from the *number* density whose mass density is b = dB/dy,
// n(y) ∝ b(y) / y³ on [y_min, 1] (a mixture of two truncated power laws, sampled exactly by
// inversion; drawing sizes from b itself would weight every fragment by its mass once more):
// draws until the next one would overshoot M, that one kept with probability (M − S)/m (so that
// the expected drawn mass is M), then all masses scaled by M / S, so mass is conserved to
// round-off (the pan takes the difference). One parent cannot hold the whole of B: a fragment
// heavier than M cannot exist, and the scaling moves the sizes by a few per cent; the fragments'
// mass distribution therefore deviates from B at the coarse end (dem/README.md, "Breakage",
// measured).
#pragma once

#include <vector>

#include "dem/breakage_rng.h"

namespace millpbm::dem {

struct AustinFragments {
  double phi = 0.5, gamma = 1.0, beta = 4.0;

  // B(y): the mass fraction finer than y = x / x_p (1 for y >= 1).
  double cumulative_mass_fraction(double y) const;
  // The number CDF of the sampled fragment sizes on [y_min, 1]: the fraction of fragments (drawn
  // by sample_ratio) finer than y. The Kolmogorov–Smirnov test compares draws with it.
  double cumulative_number_fraction(double y, double y_min) const;
  // One fragment size y ∈ [y_min, 1] from n(y) ∝ b(y) / y³, from two uniforms in [0, 1).
  double sample_ratio(double y_min, double u_component, double u_size) const;
};

// The outcome of one breakage.
struct FragmentSplit {
  std::vector<double> diameters_m;  // fragments that stay in the simulation (>= min_diameter_m), largest first
  std::vector<double> masses_kg;    // their masses; sum + pan_kg == parent mass to round-off
  double pan_kg = 0.0;              // mass finer than min_diameter_m
};

// Splits a parent of `mass_kg` and `diameter_m` (density = mass / volume) into fragments.
FragmentSplit split_particle(const AustinFragments& b, double diameter_m, double mass_kg, double min_diameter_m,
                             BreakageRng& rng);

}  // namespace millpbm::dem
