// Characteristic sizes of a size distribution: x10, x50 and x80, the sizes below which 10, 50 and
// 80 % of the mass passes, what milling engineers read first (x80 is Bond's P80).
#pragma once

#include <array>
#include <span>

namespace millpbm {

// The cumulative passing fractions of the characteristic sizes, in the order of the columns
// x10, x50, x80 of psd_stats.csv.
inline constexpr std::array<double, 3> kCharacteristicPassing{0.10, 0.50, 0.80};

// The size [m] below which the fraction `passing` of the mass lies. `upper_edges_m` are the
// classes' upper edges, coarsest first (SCIENCE.md §2), the last class the pan (lower edge 0);
// `mass_fraction` one value per class. The passing fraction at a class's upper edge is the mass of
// that class and every finer one over the total; between two edges the size is interpolated
// linearly in ln(size) against passing. NaN when the size falls in the pan (passing at the pan's
// upper edge is above `passing`: below that edge no size is known), or when a mass is NaN or the
// total is not positive.
double size_at_passing_m(std::span<const double> upper_edges_m, std::span<const double> mass_fraction, double passing);

}  // namespace millpbm
