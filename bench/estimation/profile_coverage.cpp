// Coverage and cost of the profile-likelihood intervals (bench/RESULTS.md, "Profile intervals"):
// replicates of the shipped case (datasets/psd/austin_30_synthetic.toml's truth on the grid, times
// and feed of austin_30_synthetic.csv), each with fresh 1 % relative noise (seeded: replicate r uses
// seed 1000 + r), fitted with --relative-error 0.01. Prints, per parameter and for the k_i pooled,
// how often the profile and the Wald 95 % intervals hold the truth (the Wald ones also from the
// sandwich covariance, --robust-covariance), and the time of a fit with and without the profiles,
// alternating, in the same process.
//   bench_profile_coverage DATASET.csv [replicates = 50]
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "estimation/fit.h"
#include "estimation/psd_data.h"
#include "tests/estimation/synthetic.h"

using namespace millpbm;
using namespace millpbm::estimation;

int main(int argc, char** argv) {
  if (argc < 2) {
    fmt::print(stderr, "usage: bench_profile_coverage datasets/psd/austin_30_synthetic.csv [replicates]\n");
    return 2;
  }
  const MeasuredPsd shipped = read_psd_file(argv[1]);
  const int replicates = argc > 2 ? std::atoi(argv[2]) : 50;
  // The truth of datasets/psd/austin_30_synthetic.toml.
  ModelDefinition def;
  def.model = "austin";
  def.upper_edges_m = shipped.upper_edges_m;
  const std::vector<double> truth{0.8, 1.2, 2500.0, 3.0, 0.55, 0.85, 4.5, 0.0};
  const ParametrisedModel model(def);
  std::vector<double> times_min;
  for (double t : shipped.times_s) times_min.push_back(t / 60.0);
  const MeasuredPsd clean = testing::synthetic_psd(model, truth, shipped.mass_fraction[0], times_min);
  const ModelInstance true_instance = model.instantiate(truth);

  FitOptions with;
  with.model = "austin";
  with.relative_error = 0.01;
  FitOptions without = with;
  without.profile_intervals = false;
  FitOptions sandwich = without;
  sandwich.robust_covariance = true;

  std::map<std::string, int> profile_hits, wald_hits, sandwich_hits, open_ends, count;
  int rate_profile_hits = 0, rate_wald_hits = 0, rate_sandwich_hits = 0, rate_count = 0, converged = 0;
  double seconds_with = 0.0, seconds_without = 0.0;
  std::size_t evaluations = 0;
  for (int r = 0; r < replicates; ++r) {
    const MeasuredPsd data = testing::with_relative_noise(clean, 0.01, 1000u + static_cast<unsigned>(r));
    // Alternating order, so that a drift of the machine's load falls on both alike.
    FitResult a, b;
    for (int pass = 0; pass < 2; ++pass) {
      const bool profiles_first = (r + pass) % 2 == 0;
      const auto t0 = std::chrono::steady_clock::now();
      if (profiles_first) a = fit(data, with);
      else b = fit(data, without);
      const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      (profiles_first ? seconds_with : seconds_without) += s;
    }
    const FitResult c = fit(data, sandwich);
    if (a.converged) ++converged;
    evaluations += a.profile_evaluations;
    for (std::size_t k : a.free_index) {
      const ParameterEstimate& p = a.parameters[k];
      const double t = truth[k];
      ++count[p.name];
      const double lo = std::isfinite(p.profile_low) ? p.profile_low : -INFINITY;
      const double hi = std::isfinite(p.profile_high) ? p.profile_high : INFINITY;
      if (!std::isfinite(p.profile_low) || !std::isfinite(p.profile_high)) ++open_ends[p.name];
      if (lo <= t && t <= hi) ++profile_hits[p.name];
      if (p.ci95_low <= t && t <= p.ci95_high) ++wald_hits[p.name];
      if (c.parameters[k].ci95_low <= t && t <= c.parameters[k].ci95_high) ++sandwich_hits[p.name];
    }
    for (std::size_t i = 0; i + 1 < a.rate_per_min.size(); ++i) {
      const double k_true = true_instance.rate_per_s[i] * 60.0;
      ++rate_count;
      if (a.rate_profile_low_per_min[i] <= k_true && k_true <= a.rate_profile_high_per_min[i]) ++rate_profile_hits;
      if (a.rate_ci95_low_per_min[i] <= k_true && k_true <= a.rate_ci95_high_per_min[i]) ++rate_wald_hits;
      if (c.rate_ci95_low_per_min[i] <= k_true && k_true <= c.rate_ci95_high_per_min[i]) ++rate_sandwich_hits;
    }
    fmt::print(stderr, "\rreplicate {}/{}", r + 1, replicates);
  }
  fmt::print(stderr, "\n");
  fmt::print("{} replicates of {} (truth of austin_30_synthetic.toml, 1 % noise, seeds 1000..{}), {} converged\n",
             replicates, argv[1], 1000 + replicates - 1, converged);
  fmt::print("| parameter | profile coverage | Wald coverage | Wald, sandwich (HC3) | open-ended |\n"
             "| --- | --- | --- | --- | --- |\n");
  for (const auto& [name, n] : count)
    fmt::print("| {} | {:.0f} % ({}/{}) | {:.0f} % ({}/{}) | {:.0f} % ({}/{}) | {} |\n", name,
               100.0 * profile_hits[name] / n, profile_hits[name], n, 100.0 * wald_hits[name] / n, wald_hits[name], n,
               100.0 * sandwich_hits[name] / n, sandwich_hits[name], n, open_ends[name]);
  fmt::print("| k_i, 29 classes pooled | {:.1f} % ({}/{}) | {:.1f} % ({}/{}) | {:.1f} % ({}/{}) | |\n",
             100.0 * rate_profile_hits / rate_count, rate_profile_hits, rate_count, 100.0 * rate_wald_hits / rate_count,
             rate_wald_hits, rate_count, 100.0 * rate_sandwich_hits / rate_count, rate_sandwich_hits, rate_count);
  fmt::print("fit with profile intervals: {:.2f} ms, without: {:.2f} ms (ratio {:.2f}); {:.0f} profile evaluations per fit\n",
             1e3 * seconds_with / replicates, 1e3 * seconds_without / replicates, seconds_with / seconds_without,
             static_cast<double>(evaluations) / replicates);
  return 0;
}
