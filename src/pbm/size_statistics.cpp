#include "src/pbm/size_statistics.h"

#include <cmath>
#include <limits>
#include <vector>

namespace millpbm {

double size_at_passing_m(std::span<const double> upper_edges_m, std::span<const double> mass_fraction, double passing) {
  constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  const std::size_t n = upper_edges_m.size();
  if (n == 0 || mass_fraction.size() != n) return kNaN;
  double total = 0.0;
  for (double m : mass_fraction) total += m;  // NaN propagates: an incomplete measurement has no x50
  if (!(total > 0.0)) return kNaN;
  // passing_at[i]: fraction passing the upper edge of class i (class i and every finer class).
  std::vector<double> passing_at(n);
  double finer = 0.0;
  for (std::size_t i = n; i-- > 0;) {
    finer += mass_fraction[i];
    passing_at[i] = finer / total;
  }
  // Inside the pan; the relative 1e-12 keeps a target that is the pan's passing up to the rounding
  // of the sum (0.1 of masses summing to 1 ± 1 ulp) at the pan's edge instead of NaN.
  constexpr double kRounding = 1e-12;
  if (passing < passing_at[n - 1] * (1.0 - kRounding)) return kNaN;
  if (passing <= passing_at[n - 1]) return upper_edges_m[n - 1];
  // The finest edge pair that brackets it: passing_at[i + 1] < passing <= passing_at[i]. Searching
  // from the fine end skips empty classes (equal passing at both edges) below the target.
  for (std::size_t i = n - 1; i-- > 0;) {
    if (passing_at[i] < passing) continue;
    const double lo = passing_at[i + 1], hi = passing_at[i];
    const double w = (passing - lo) / (hi - lo);
    return std::exp(std::log(upper_edges_m[i + 1]) + w * (std::log(upper_edges_m[i]) - std::log(upper_edges_m[i + 1])));
  }
  return upper_edges_m[0];  // passing == 1 within rounding above the top class
}

}  // namespace millpbm
