// Austin selection function, docs/science.md §4 (Austin, Klimpel & Luckie, Process Engineering of Size
// Reduction, 1984), and its Λ = 0 special case, the power law.
#include <cmath>
#include <stdexcept>

#include "src/pbm/selection.h"

namespace millpbm {
namespace {

class AustinSelection final : public SelectionFunction {
 public:
  AustinSelection(const SizeGrid& grid, const AustinSelectionParams& p, std::string name)
      : name_(std::move(name)), rate_per_s_(grid.size(), 0.0) {
    if (!(p.a_per_s >= 0.0) || !std::isfinite(p.a_per_s)) throw std::invalid_argument("a must be finite and >= 0");
    if (!std::isfinite(p.alpha)) throw std::invalid_argument("alpha must be finite");
    if (!(p.lambda >= 0.0) || !std::isfinite(p.lambda)) throw std::invalid_argument("lambda must be finite and >= 0");
    if (p.lambda > 0.0 && !(p.mu_m > 0.0)) throw std::invalid_argument("mu must be positive when lambda > 0");
    for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
      const double x = grid.representative_m(i);
      const double correction = p.lambda > 0.0 ? 1.0 / (1.0 + std::pow(x / p.mu_m, p.lambda)) : 1.0;
      rate_per_s_[i] = p.a_per_s * std::pow(x / kAustinReferenceSize_m, p.alpha) * correction;
    }
  }
  std::string name() const override { return name_; }
  void rates_per_s(double, std::span<double> out) const override {
    std::copy(rate_per_s_.begin(), rate_per_s_.end(), out.begin());
  }

 private:
  std::string name_;
  std::vector<double> rate_per_s_;  // constant in time: computed once, not per right-hand side
};

}  // namespace

std::unique_ptr<SelectionFunction> make_austin_selection(const SizeGrid& grid, const AustinSelectionParams& p) {
  return std::make_unique<AustinSelection>(grid, p, "austin");
}

std::unique_ptr<SelectionFunction> make_power_law_selection(const SizeGrid& grid, double a_per_s, double alpha) {
  return std::make_unique<AustinSelection>(grid, AustinSelectionParams{a_per_s, alpha, 0.0, 0.0}, "power-law");
}

}  // namespace millpbm
