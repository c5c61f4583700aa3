// One forward solve with every parameter's sensitivity, as the fit does per Levenberg–Marquardt
// iteration: the closed form (estimation/exact_sensitivities.h) against CVODES with the fit's default
// options, side by side, for the Austin model (7 parameters) and free k (n − 1 rates + Φ, γ, β) on
// n classes of a √2 series at the 7 measured times of the tests. Prints one line per case; the
// class limit kExactSensitivityMaxClasses comes from where the ratio crosses 1 (bench/RESULTS.md).
//   bench_exact_sensitivities [repeats]
#include <fmt/format.h>

#include <chrono>
#include <cstdlib>
#include <functional>
#include <optional>

#include "estimation/exact_sensitivities.h"
#include "estimation/fit.h"
#include "tests/estimation/synthetic.h"

using namespace millpbm;
using namespace millpbm::estimation;

namespace {

double best_seconds(int repeats, const std::function<void()>& run) {
  double best = 1e300;
  for (int r = 0; r < repeats; ++r) {
    const auto t0 = std::chrono::steady_clock::now();
    run();
    best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  return best;
}

void compare(const char* name, const ModelDefinition& def, const std::vector<double>& values,
             const std::vector<double>& feed, int repeats) {
  const ParametrisedModel model(def);
  const ModelInstance instance = model.instantiate(values);
  std::vector<std::size_t> parameters(values.size());
  for (std::size_t p = 0; p < parameters.size(); ++p) parameters[p] = p;
  parameters.pop_back();  // δ (last in both models) is held, as in the fit
  const std::vector<double> scale(parameters.size(), 1.0);
  std::vector<double> times_s;
  for (double m : testing::kTimesMin) times_s.push_back(60.0 * m);
  const FitOptions defaults;
  bool accepted = true;
  const double closed = best_seconds(repeats, [&] {
    accepted = exact_sensitivities(instance, parameters, scale, feed, times_s).has_value();
  });
  const double integrated = best_seconds(repeats, [&] {
    SensitivityKernel kernel(instance, parameters, scale);
    solve_with_sensitivities(*instance.model, feed, times_s, parameters.size(), kernel.terms(), defaults.integration);
  });
  fmt::print("{:<7} n = {:>3}, {:>3} parameters: closed form {:9.3f} ms{}, CVODES {:9.3f} ms, CVODES / closed {:6.2f}\n",
             name, def.upper_edges_m.size(), parameters.size(), closed * 1e3, accepted ? "" : " (declined)",
             integrated * 1e3, integrated / closed);
}

}  // namespace

int main(int argc, char** argv) {
  const int repeats = argc > 1 ? std::atoi(argv[1]) : 20;
  for (std::size_t n : {15, 30, 60, 120}) {
    testing::AustinCase c(2500.0, n);
    // A fine grid from 4 mm on: √2 spacing runs below a micrometre at n = 40, so refine the
    // series to keep the sizes physical (2^(1/4) from 60 classes on).
    const double ratio = n <= 30 ? std::sqrt(2.0) : std::pow(2.0, 15.0 / static_cast<double>(n));
    c.def.upper_edges_m = testing::geometric_edges(4e-3, ratio, n);
    compare("austin", c.def, c.truth, c.feed, repeats);
    ModelDefinition free_k = c.def;
    free_k.model = "free-k";
    const ParametrisedModel probe(c.def);
    std::vector<double> values(probe.instantiate(c.truth).rate_per_s);
    values.pop_back();                                  // the pan has no rate
    for (double& k : values) k *= 60.0;                 // 1/s -> 1/min, the file unit
    for (double b : {0.55, 0.85, 4.5, 0.0}) values.push_back(b);
    compare("free-k", free_k, values, c.feed, std::max(1, repeats / 5));
  }
}
