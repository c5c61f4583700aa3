// Size classes of docs/science.md §2: coarsest first, class i holds [lower_m(i), upper_m(i)), the last
// class is the pan with lower edge 0 and never breaks.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace millpbm {

class SizeGrid {
 public:
  // Explicit upper edges, strictly decreasing and positive, one per class (the pan included): class
  // i spans [upper[i+1], upper[i]) and the pan [0, upper[n-1]). Throws std::invalid_argument.
  static SizeGrid from_upper_edges(std::vector<double> upper_edges_m);
  // Geometric grid: `classes` classes (the pan included) with upper edges top_m, top_m/r, ...
  static SizeGrid geometric(double top_m, double ratio, std::size_t classes);
  // Geometric grid with ratio 2^(1/classes_per_octave).
  static SizeGrid per_octave(double top_m, double classes_per_octave, std::size_t classes);

  std::size_t size() const { return upper_m_.size(); }
  double upper_m(std::size_t i) const { return upper_m_[i]; }
  // Lower edge; 0 for the pan.
  double lower_m(std::size_t i) const { return i + 1 < size() ? upper_m_[i + 1] : 0.0; }
  // Geometric mean of the edges; for the pan x_n / sqrt(r) with r the ratio of the last two edges
  // (docs/science.md §2), or x_n / sqrt(2) when the grid has a single class.
  double representative_m(std::size_t i) const { return representative_m_[i]; }
  // rho_i = x_{i+1} / x_i (0 for the pan): the factor the running sums of docs/science.md §9 use.
  double lower_to_upper(std::size_t i) const { return i + 1 < size() ? upper_m_[i + 1] / upper_m_[i] : 0.0; }

  std::span<const double> upper_edges_m() const { return upper_m_; }
  std::span<const double> representative_sizes_m() const { return representative_m_; }

  // Index of the class of the coarser grid `coarse` that each class of this grid falls into, for
  // aggregating a fine model grid onto a sieve grid. Every edge of `coarse` must be an edge of this
  // grid (relative tolerance 1e-9) and the top edges must agree; throws std::invalid_argument naming
  // the first edge that does not match.
  std::vector<std::size_t> aggregation_map(const SizeGrid& coarse) const;
  // Sums the mass fractions of this grid into the classes of `coarse` (see aggregation_map).
  std::vector<double> aggregate(std::span<const double> mass_fraction, const SizeGrid& coarse) const;

 private:
  explicit SizeGrid(std::vector<double> upper_m);
  std::vector<double> upper_m_;
  std::vector<double> representative_m_;
};

}  // namespace millpbm
