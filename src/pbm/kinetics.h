// Non-first-order kinetics (docs/science.md §3): a population-dependent effectiveness factor κ(m) that
// multiplies every k_i. The forms here depend on m only through F, the mass fraction finer than a
// reference size, so ∂κ/∂m_i = κ'(F) for the fine classes and 0 otherwise: a rank-one term in the
// Jacobian (docs/science.md §9), handled by Sherman–Morrison on top of the O(n) triangular solve.
#pragma once

#include <cstddef>
#include <memory>
#include <span>
#include <string>

#include "src/common/size_grid.h"

namespace millpbm {

class EffectivenessFactor {
 public:
  virtual ~EffectivenessFactor() = default;
  virtual std::string name() const = 0;
  // κ(F) and dκ/dF for a finer fraction F in [0, 1].
  virtual double value(double finer_fraction) const = 0;
  virtual double derivative(double finer_fraction) const = 0;
  // ∂κ/∂c at F: the parameter derivative the fit's sensitivities need (src/pbm/parameters.h).
  virtual double derivative_c(double finer_fraction) const = 0;
};

// κ = 1 / (1 + c F): cushioning by fines (Bilgili & Scarlett 2005 style).
std::unique_ptr<EffectivenessFactor> make_cushioning_factor(double c);
// κ = (1 − F)^c (Capece et al. 2011 style). c = 0 gives first order for both forms.
std::unique_ptr<EffectivenessFactor> make_power_factor(double c);

// κ(m) for a grid: the factor and the first class counted as "finer than the reference size".
struct PopulationKinetics {
  std::shared_ptr<const EffectivenessFactor> factor;  // null: first-order kinetics
  std::size_t first_fine_class = 0;                   // classes >= this one make up F
  double reference_size_m = 0.0;

  bool first_order() const { return factor == nullptr; }
  double finer_fraction(std::span<const double> m) const;
};

// F counts the classes whose upper edge is at or below reference_size_m (relative tolerance 1e-9),
// so the reference size should be a grid edge; throws std::invalid_argument if no class qualifies.
PopulationKinetics make_population_kinetics(const SizeGrid& grid, std::shared_ptr<const EffectivenessFactor> factor,
                                            double reference_size_m);

}  // namespace millpbm
