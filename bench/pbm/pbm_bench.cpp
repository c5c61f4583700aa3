// Forward-prediction benchmark of issue 2: the Austin case of datasets/cases/austin_20.toml on a
// 2^(1/q) grid from 4 mm with n classes spanning 12 octaves (q = n/12), 30 min, 21 output times,
// rtol 1e-8. Prints one CSV line: solver,n,best_solve_s,median_solve_s,steps,peak_rss_MiB,max_abs_diff_to_reference.
// Run one size per process so that the peak RSS belongs to that size (bench/pbm/run.sh does).
#include <sys/resource.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "src/pbm/solver.h"

using namespace millpbm;

int main(int argc, char** argv) {
  if (argc < 3) {
    std::fprintf(stderr, "usage: pbm_bench SOLVER N [REPEATS] [PETSc options...]\n");
    return 2;
  }
  const std::string solver_name = argv[1];
  const std::size_t n = std::stoul(argv[2]);
  const int repeats = argc > 3 ? std::atoi(argv[3]) : 5;
  SolverOptions options;
  options.relative_tolerance = 1e-8;
  options.absolute_tolerance = 1e-12;
  for (int i = 4; i < argc; ++i) options.backend_arguments.emplace_back(argv[i]);

  SizeGrid grid = SizeGrid::per_octave(4e-3, static_cast<double>(n) / 12.0, n);
  auto selection = std::shared_ptr<const SelectionFunction>(make_austin_selection(grid, {0.8 / 60.0, 1.2, 2.5e-3, 3.0}));
  auto breakage = BreakageDistribution::austin(grid, {0.55, 0.85, 4.5, 0.0});
  BatchGrindingModel model(grid, selection, std::move(breakage));
  std::vector<double> m0(n, 0.0);
  m0[0] = 0.7;
  m0[1] = 0.3;
  std::vector<double> times;
  for (int i = 0; i <= 20; ++i) times.push_back(90.0 * i);

  auto solver = make_solver(solver_name);
  std::vector<double> seconds;
  Trajectory result;
  for (int r = 0; r < repeats; ++r) {
    result = solver->solve(model, m0, times, options);
    seconds.push_back(result.stats.solve_seconds);
  }
  std::sort(seconds.begin(), seconds.end());
  // Accuracy against cvode at rtol 1e-12 (the reference where reid cannot go).
  double diff = -1.0;
  if (n <= 20000) {
    auto ref = make_cvode_solver()->solve(model, m0, times, {1e-12, 1e-16, {}});
    diff = 0.0;
    for (std::size_t t = 0; t < times.size(); ++t)
      for (std::size_t i = 0; i < n; ++i) diff = std::max(diff, std::abs(ref.mass_fraction[t][i] - result.mass_fraction[t][i]));
  }
  rusage usage{};
  getrusage(RUSAGE_SELF, &usage);
  if (result.writes_output)
    std::printf("%s,%zu,%.6g,%.6g,%ld,%.1f,%.2e\n", solver_name.c_str(), n, seconds.front(), seconds[seconds.size() / 2],
                result.stats.steps, static_cast<double>(usage.ru_maxrss) / 1024.0, diff);
  return 0;
}
