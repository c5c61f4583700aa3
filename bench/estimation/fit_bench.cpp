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

using namespace millpbm;
using namespace millpbm::estimation;

namespace {

MeasuredPsd make_data(const ParametrisedModel& model, const std::vector<double>& values,
                      const std::vector<double>& feed, const std::vector<double>& times_min, unsigned seed) {
  ModelInstance inst = model.instantiate(values);
  std::vector<double> times_s;
  for (double t : times_min) times_s.push_back(60.0 * t);
  SolverOptions so;
  so.relative_tolerance = 1e-12;
  so.absolute_tolerance = 1e-16;
  Trajectory tr = make_cvode_solver()->solve(*inst.model, feed, times_s, so);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  for (std::size_t t = 1; t < tr.mass_fraction.size(); ++t)
    for (double& v : tr.mass_fraction[t]) v *= 1.0 + 0.01 * normal(rng);
  MeasuredPsd psd;
  psd.quantity = "retained_fraction";
  psd.upper_edges_m.assign(model.grid().upper_edges_m().begin(), model.grid().upper_edges_m().end());
  psd.times_s = times_s;
  psd.mass_fraction = tr.mass_fraction;
  return psd;
}

std::vector<double> edges(double top_m, double ratio, std::size_t n) {
  std::vector<double> e;
  for (std::size_t i = 0; i < n; ++i) e.push_back(top_m / std::pow(ratio, static_cast<double>(i)));
  return e;
}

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
    def.upper_edges_m = edges(4e-3, std::sqrt(2.0), 30);
    ParametrisedModel model(def);
    std::vector<double> feed(30, 0.0);
    feed[0] = 0.7;
    feed[1] = 0.3;
    const MeasuredPsd data = make_data(model, {0.8, 1.2, 2500.0, 3.0, 0.55, 0.85, 4.5, 0.0}, feed, times, 1);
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
    def.upper_edges_m = edges(4e-3, std::pow(2.0, 1.0 / 12.0), 100);  // 12 classes per octave, 4 mm to 13 um
    ParametrisedModel model(def);
    std::vector<double> v;
    for (std::size_t i = 0; i + 1 < 100; ++i) v.push_back(0.8 * std::pow(def.upper_edges_m[i] / 1e-3, 0.7));
    for (double b : {0.55, 0.85, 4.5, 0.0}) v.push_back(b);
    std::vector<double> feed(100, 0.0);
    feed[0] = 1.0;
    const MeasuredPsd data = make_data(model, v, feed, times, 2);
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
