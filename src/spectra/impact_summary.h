// The streamed summary of a class's impact energies (docs/science.md §6, "Rates from the summary"):
// fine log-spaced bins carrying, per bin, the count, the sum of the binned variable, the sum of the
// energy, and the smallest and largest value. Its size depends on the spread of the energies (at most
// kBinsPerDecade bins per decade they span), not on the number of impacts, so a mill of 10^5
// particles recording for seconds keeps it in the same memory as a lab mill. src/rates evaluates
// both Vogel–Peukert forms from it at any threshold, with a proven error bound.
#pragma once

#include <cstdint>
#include <vector>

namespace millpbm::dem {

// Log-binned moments of one positive variable v (an energy E [J/kg], or x·E [J m/kg] with the
// impacted particle's own diameter x). Bin k holds the values with floor(kBinsPerDecade·log10 v) =
// first_bin + k; the evaluation uses each bin's own smallest and largest value, never its edges, so
// rounding in log10 cannot misplace a value.
struct LogMoments {
  // 500 per decade: neighbouring edges differ by 0.46 %, which bounds the error of the one bin that
  // straddles a threshold far below 1e-3 of a class's rate on the lab mill (dem/README.md).
  static constexpr int kBinsPerDecade = 500;
  std::int32_t first_bin = 0;
  std::vector<std::int64_t> count;
  std::vector<double> sum_v;       // Σ v over the bin
  std::vector<double> sum_energy;  // Σ E over the bin (= sum_v when v is E itself)
  std::vector<double> min_v, max_v;
  std::int64_t non_positive = 0;  // impacts with v <= 0 (no approach, no work): never above a threshold

  void add(double v, double energy_J_per_kg);
  std::int64_t impacts() const;  // every impact added, non_positive included
  bool empty() const { return count.empty() && non_positive == 0; }
  std::size_t memory_bytes() const;
};

// The two binnings of one energy measure of a class: by x·E for the class's own rates (each impact
// with its particle's own diameter, docs/science.md §6) and by E for a model class that uses the
// class's spectrum at its own x̄ (a refined or borrowed class, src/pbm/dem_selection.h).
struct EnergySummary {
  LogMoments by_x_energy;  // v = x_q E_q [J m/kg]
  LogMoments by_energy;    // v = E_q [J/kg]
  void add(double energy_J_per_kg, double diameter_m) {
    by_x_energy.add(diameter_m * energy_J_per_kg, energy_J_per_kg);
    by_energy.add(energy_J_per_kg, energy_J_per_kg);
  }
};

}  // namespace millpbm::dem
