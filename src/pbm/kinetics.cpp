#include "src/pbm/kinetics.h"

#include <cmath>
#include <stdexcept>

namespace millpbm {
namespace {

void check_parameter(double c) {
  if (!std::isfinite(c) || c < 0.0) throw std::invalid_argument("the kinetics parameter c must be finite and >= 0");
}

class CushioningFactor final : public EffectivenessFactor {
 public:
  explicit CushioningFactor(double c) : c_(c) { check_parameter(c); }
  std::string name() const override { return "cushioning"; }
  double value(double f) const override { return 1.0 / (1.0 + c_ * f); }
  double derivative(double f) const override { return -c_ / ((1.0 + c_ * f) * (1.0 + c_ * f)); }
  double derivative_c(double f) const override { return -f / ((1.0 + c_ * f) * (1.0 + c_ * f)); }

 private:
  double c_;
};

class PowerFactor final : public EffectivenessFactor {
 public:
  explicit PowerFactor(double c) : c_(c) { check_parameter(c); }
  std::string name() const override { return "power"; }
  // F is clamped to [0, 1]: a solver's trial iterate may overshoot by roundoff, and (1 − F)^c of a
  // negative base is NaN.
  double value(double f) const override { return c_ == 0.0 ? 1.0 : std::pow(clamp(1.0 - f), c_); }
  double derivative(double f) const override {
    if (c_ == 0.0) return 0.0;
    const double base = clamp(1.0 - f);
    return base > 0.0 ? -c_ * std::pow(base, c_ - 1.0) : (c_ >= 1.0 ? 0.0 : -INFINITY);
  }
  // ∂/∂c (1 − F)^c = ln(1 − F) (1 − F)^c; at F = 1, κ = 0 for every c > 0, so 0.
  double derivative_c(double f) const override {
    const double base = clamp(1.0 - f);
    return base > 0.0 ? std::log(base) * std::pow(base, c_) : 0.0;
  }

 private:
  static double clamp(double x) { return x < 0.0 ? 0.0 : (x > 1.0 ? 1.0 : x); }
  double c_;
};

}  // namespace

std::unique_ptr<EffectivenessFactor> make_cushioning_factor(double c) { return std::make_unique<CushioningFactor>(c); }
std::unique_ptr<EffectivenessFactor> make_power_factor(double c) { return std::make_unique<PowerFactor>(c); }

double PopulationKinetics::finer_fraction(std::span<const double> m) const {
  double f = 0.0;
  for (std::size_t i = first_fine_class; i < m.size(); ++i) f += m[i];
  return f;
}

PopulationKinetics make_population_kinetics(const SizeGrid& grid, std::shared_ptr<const EffectivenessFactor> factor,
                                            double reference_size_m) {
  if (!(reference_size_m > 0.0) || !std::isfinite(reference_size_m))
    throw std::invalid_argument("the reference size must be finite and positive");
  std::size_t first = grid.size();
  for (std::size_t i = 0; i < grid.size(); ++i)
    if (grid.upper_m(i) <= reference_size_m * (1.0 + 1e-9)) { first = i; break; }
  if (first == grid.size()) throw std::invalid_argument("no class lies below the reference size");
  return PopulationKinetics{std::move(factor), first, reference_size_m};
}

}  // namespace millpbm
