#include "dem/fragment_sampling.h"

#include <algorithm>
#include <cmath>
#include <functional>

namespace millpbm::dem {
namespace {

// ∫_{lo}^{y} t^(a − 4) dt, the number integral of the power-law term a of b(y) / y³.
double power_integral(double a, double lo, double y) {
  const double p = a - 3.0;
  if (std::abs(p) < 1e-12) return std::log(y / lo);
  return (std::pow(y, p) - std::pow(lo, p)) / p;
}

// Inverse of power_integral(a, lo, ·) / power_integral(a, lo, 1) at u.
double power_inverse(double a, double lo, double u) {
  const double p = a - 3.0;
  if (std::abs(p) < 1e-12) return lo * std::pow(1.0 / lo, u);
  const double lp = std::pow(lo, p);
  return std::pow(lp + u * (1.0 - lp), 1.0 / p);
}

}  // namespace

double AustinFragments::cumulative_mass_fraction(double y) const {
  if (y >= 1.0) return 1.0;
  if (y <= 0.0) return 0.0;
  return phi * std::pow(y, gamma) + (1.0 - phi) * std::pow(y, beta);
}

// The two weights of the mixture: Φγ and (1 − Φ)β times their number integrals over [y_min, 1].
double AustinFragments::cumulative_number_fraction(double y, double y_min) const {
  if (y <= y_min) return 0.0;
  if (y >= 1.0) return 1.0;
  const double w1 = phi * gamma, w2 = (1.0 - phi) * beta;
  const double total = w1 * power_integral(gamma, y_min, 1.0) + w2 * power_integral(beta, y_min, 1.0);
  return (w1 * power_integral(gamma, y_min, y) + w2 * power_integral(beta, y_min, y)) / total;
}

double AustinFragments::sample_ratio(double y_min, double u_component, double u_size) const {
  const double i1 = phi * gamma * power_integral(gamma, y_min, 1.0);
  const double i2 = (1.0 - phi) * beta * power_integral(beta, y_min, 1.0);
  const double a = u_component * (i1 + i2) < i1 ? gamma : beta;
  return std::clamp(power_inverse(a, y_min, u_size), y_min, 1.0);
}

FragmentSplit split_particle(const AustinFragments& b, double diameter_m, double mass_kg, double min_diameter_m,
                             BreakageRng& rng) {
  FragmentSplit out;
  const double y_min = min_diameter_m / diameter_m;
  // Mass per diameter cubed of this parent: a fragment of diameter d has mass k d³.
  const double k = mass_kg / (diameter_m * diameter_m * diameter_m);
  const double kept_kg = (1.0 - b.cumulative_mass_fraction(y_min)) * mass_kg;
  // Draw until the next fragment would overshoot the mass to share out; keep that last one with
  // the probability that makes the expected drawn mass exact ((M − S) / m; always when it is the
  // first), then scale all masses by M / S so that they share out M exactly.
  std::vector<double> mass;
  double drawn_kg = 0.0;
  for (;;) {
    const double u1 = rng.uniform(), u2 = rng.uniform();
    const double d = b.sample_ratio(y_min, u1, u2) * diameter_m;
    const double m = k * d * d * d;
    if (drawn_kg + m >= kept_kg) {
      const double keep = drawn_kg == 0.0 ? 1.0 : (kept_kg - drawn_kg) / m;
      if (rng.uniform() < keep) {
        mass.push_back(m);
        drawn_kg += m;
      }
      break;
    }
    mass.push_back(m);
    drawn_kg += m;
  }
  std::sort(mass.begin(), mass.end(), std::greater<>());  // largest first: it takes the parent's index
  const double scale = kept_kg / drawn_kg;
  double fragments_kg = 0.0;
  for (const double m0 : mass) {
    const double m = m0 * scale;
    const double d = std::cbrt(m / k);
    // A fragment scaled below the smallest simulated size goes to the pan.
    if (d < min_diameter_m) continue;
    out.diameters_m.push_back(d);
    out.masses_kg.push_back(m);
    fragments_kg += m;
  }
  // The pan takes what the fragments do not hold, so that parent = fragments + pan to round-off.
  out.pan_kg = mass_kg - fragments_kg;
  return out;
}

}  // namespace millpbm::dem
