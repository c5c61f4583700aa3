#include "src/common/size_grid.h"

#include <cmath>
#include <stdexcept>
#include <sstream>
#include <string>

namespace millpbm {
namespace {

std::string metres(double x) {
  std::ostringstream s;
  s.precision(10);
  s << x << " m";
  return s.str();
}

}  // namespace

SizeGrid::SizeGrid(std::vector<double> upper_m) : upper_m_(std::move(upper_m)) {
  const std::size_t n = upper_m_.size();
  if (n == 0) throw std::invalid_argument("a size grid needs at least one class");
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(upper_m_[i]) || upper_m_[i] <= 0.0)
      throw std::invalid_argument("upper edge of class " + std::to_string(i + 1) +
                                  " must be a finite positive size");
    if (i > 0 && !(upper_m_[i] < upper_m_[i - 1]))
      throw std::invalid_argument("upper edges must decrease strictly from class 1 (coarsest); class " +
                                  std::to_string(i + 1) + " is not below class " + std::to_string(i));
  }
  representative_m_.resize(n);
  for (std::size_t i = 0; i + 1 < n; ++i) representative_m_[i] = std::sqrt(upper_m_[i] * upper_m_[i + 1]);
  const double last_ratio = n >= 2 ? upper_m_[n - 2] / upper_m_[n - 1] : 2.0;
  representative_m_[n - 1] = upper_m_[n - 1] / std::sqrt(last_ratio);
}

SizeGrid SizeGrid::from_upper_edges(std::vector<double> upper_edges_m) { return SizeGrid(std::move(upper_edges_m)); }

SizeGrid SizeGrid::geometric(double top_m, double ratio, std::size_t classes) {
  if (!(ratio > 1.0) || !std::isfinite(ratio)) throw std::invalid_argument("grid ratio must be a finite number above 1");
  if (classes == 0) throw std::invalid_argument("a grid needs at least one class");
  std::vector<double> upper(classes);
  // Powers, not repeated division, so that edge i is exact to one rounding however large n is.
  const double log_ratio = std::log(ratio);
  for (std::size_t i = 0; i < classes; ++i) upper[i] = top_m * std::exp(-log_ratio * static_cast<double>(i));
  return SizeGrid(std::move(upper));
}

SizeGrid SizeGrid::per_octave(double top_m, double classes_per_octave, std::size_t classes) {
  if (!(classes_per_octave > 0.0)) throw std::invalid_argument("classes per octave must be positive");
  return geometric(top_m, std::exp2(1.0 / classes_per_octave), classes);
}

std::vector<std::size_t> SizeGrid::aggregation_map(const SizeGrid& coarse) const {
  constexpr double tol = 1e-9;
  auto same = [](double a, double b) { return std::abs(a - b) <= tol * std::max(a, b); };
  if (!same(upper_m_[0], coarse.upper_m(0)))
    throw std::invalid_argument("the model grid's top edge " + metres(upper_m_[0]) +
                                " differs from the sieve grid's " + metres(coarse.upper_m(0)));
  std::vector<std::size_t> map(size());
  std::size_t c = 0;
  for (std::size_t i = 0; i < size(); ++i) {
    if (c + 1 < coarse.size() && same(upper_m_[i], coarse.upper_m(c + 1))) ++c;
    else if (c + 1 < coarse.size() && upper_m_[i] < coarse.upper_m(c + 1))
      throw std::invalid_argument("sieve edge " + metres(coarse.upper_m(c + 1)) + " is not an edge of the model grid");
    map[i] = c;
  }
  if (c + 1 != coarse.size())
    throw std::invalid_argument("the model grid ends above the sieve grid's edge " + metres(coarse.upper_m(c + 1)));
  return map;
}

std::vector<double> SizeGrid::aggregate(std::span<const double> mass_fraction, const SizeGrid& coarse) const {
  if (mass_fraction.size() != size()) throw std::invalid_argument("aggregate: wrong number of mass fractions");
  const auto map = aggregation_map(coarse);
  std::vector<double> out(coarse.size(), 0.0);
  for (std::size_t i = 0; i < size(); ++i) out[map[i]] += mass_fraction[i];
  return out;
}

}  // namespace millpbm
