// Timing of the estimation benchmarks of bench/RESULTS.md (## Estimation):
//   austin  7-parameter Austin fit (a, α, μ, Λ, Φ, γ, β) to 30 sieve classes × 7 measured times;
//   free-k  free k_i fit (99 rates + Φ, γ, β) to 100 classes (12 per octave) × 7 measured times.
// Data: the forward PBM with 1 % seeded relative noise (synthetic). Prints one line per case.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <random>
#include <string>

#include "estimation/fit.h"
#include "src/solver.h"
#include "tests/estimation/synthetic.h"  // the same synthetic data as the tests

using namespace millpbm;
using namespace millpbm::estimation;

namespace {

void report(const char* name, const MeasuredPsd& data, const FitOptions& o, int repeats) {
  FitResult res = fit(data, o);  // warm-up
  const auto t0 = std::chrono::steady_clock::now();
  for (int r = 0; r < repeats; ++r) res = fit(data, o);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / repeats;
  fmt::print(
      "{}: {} classes x {} times, {} free parameters, {} iterations, cost {:.6g}, {:.4f} s per fit; {} "
      "non-identifiable directions, {} warnings\n",
      name, data.classes(), data.times_s.size() - 1, res.free_index.size(), res.iterations, res.cost, s,
      res.non_identifiable.size(), res.warnings.size());
  if (std::getenv("BENCH_VERBOSE"))
    for (const auto& w : res.warnings) fmt::print("  {}\n", w);
}

}  // namespace

int main(int argc, char** argv) {
  const std::string which = argc > 1 ? argv[1] : "all";
  const std::vector<double> times{0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 15.0, 30.0};
  if (which == "all" || which == "austin") {
    ModelDefinition def;
    def.model = "austin";
    def.upper_edges_m = testing::geometric_edges(4e-3, std::sqrt(2.0), 30);
    ParametrisedModel model(def);
    std::vector<double> feed(30, 0.0);
    feed[0] = 0.7;
    feed[1] = 0.3;
    const MeasuredPsd data = testing::with_relative_noise(testing::synthetic_psd(model, {0.8, 1.2, 2500.0, 3.0, 0.55, 0.85, 4.5, 0.0}, feed, times), 0.01, 1);
    FitOptions o;
    o.relative_error = 0.01;
    o.integration.relative_tolerance = 1e-8;
    o.integration.absolute_tolerance = 1e-12;
    report("austin", data, o, 20);
    o.integration.sensitivity_error_control = true;
    report("austin (sensitivities error-controlled)", data, o, 5);
  }
  if (which == "all" || which == "free-k") {
    ModelDefinition def;
    def.model = "free-k";
    def.upper_edges_m = testing::geometric_edges(4e-3, std::pow(2.0, 1.0 / 12.0), 100);  // 12 classes per octave, 4 mm to 13 um
    ParametrisedModel model(def);
    std::vector<double> v;
    for (std::size_t i = 0; i + 1 < 100; ++i) v.push_back(0.8 * std::pow(def.upper_edges_m[i] / 1e-3, 0.7));
    for (double b : {0.55, 0.85, 4.5, 0.0}) v.push_back(b);
    std::vector<double> feed(100, 0.0);
    feed[0] = 1.0;
    const MeasuredPsd data = testing::with_relative_noise(testing::synthetic_psd(model, v, feed, times), 0.01, 2);
    FitOptions o;
    o.model = "free-k";
    o.relative_error = 0.01;
    o.integration.relative_tolerance = 1e-8;
    o.integration.absolute_tolerance = 1e-12;
    report("free-k", data, o, 3);
    o.austin_start_for_free_k = false;
    report("free-k (one-class start)", data, o, 1);
    o.austin_start_for_free_k = true;
    o.integration.sensitivity_error_control = true;
    report("free-k (sensitivities error-controlled)", data, o, 1);
  }
  return 0;
}
