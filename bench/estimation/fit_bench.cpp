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
#include <stdexcept>
#include <string>

#include "estimation/fit.h"
#include "src/pbm/solver.h"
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

// The data as a class-table CSV (estimation/README.md), so that the same fit can be timed through
// the CLI as users time it.
void write_csv(const MeasuredPsd& data, const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (!f) throw std::runtime_error("cannot write " + path);
  fmt::print(f, "# SYNTHETIC data, not a measurement: written by `bench_estimation free-k --write-csv`\n");
  fmt::print(f, "# quantity: retained_fraction\nupper_um,lower_um");
  for (double t : data.times_s) fmt::print(f, ",t_{:g}_min", t / 60.0);
  fmt::print(f, "\n");
  for (std::size_t i = 0; i < data.classes(); ++i) {
    const double lower = i + 1 < data.classes() ? data.upper_edges_m[i + 1] : 0.0;
    fmt::print(f, "{:.17g},{:.17g}", data.upper_edges_m[i] * 1e6, lower * 1e6);
    for (std::size_t t = 0; t < data.times_s.size(); ++t) fmt::print(f, ",{:.17g}", data.mass_fraction[t][i]);
    fmt::print(f, "\n");
  }
  std::fclose(f);
}

}  // namespace

// Usage: bench_estimation [all|austin|free-k] [--write-csv FILE (free-k's data; no timing)]
int main(int argc, char** argv) {
  const std::string which = argc > 1 ? argv[1] : "all";
  const std::string csv = argc > 3 && std::string(argv[2]) == "--write-csv" ? argv[3] : "";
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
    if (!csv.empty()) {
      write_csv(data, csv);
      return 0;
    }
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
