#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <fstream>

#include "src/pbm/case_file.h"
#include "src/pbm/params_file.h"
#include "app/cli/commands.h"
#include "app/cli/petsc_arguments.h"
#include "src/common/input_error.h"
#include "src/common/units.h"
#include "src/common/output_set.h"
#include "src/common/units.h"
#include "src/pbm/psd_output.h"
#include "src/pbm/solver.h"

namespace millpbm::cli {
namespace {

struct PredictArguments {
  std::string case_file;
  std::string out_dir;
  std::string solver = solver_models().front().name;
  double rtol = 1e-8;
  double atol = 1e-12;
  std::string params_file;
  std::string linear_solver = "structured";
  bool normalize_feed = false;
  bool quiet = false;
};

void run_predict(const PredictArguments& a) {
  // Everything is read and checked before the output folder is touched.
  require_file(a.case_file, "a case TOML");
  if (!a.params_file.empty()) require_file(a.params_file, "a params.csv");
  CaseReadOptions read_options;
  read_options.normalize_feed = a.normalize_feed;
  if (!a.params_file.empty()) {
    read_options.parameter_overrides = read_params_csv(a.params_file);
    read_options.overrides_source = a.params_file;
  }
  GrindingCase grinding_case = read_case_file(a.case_file, read_options);
  if (!a.quiet) {
    for (const std::string& w : grinding_case.warnings) fmt::print(stderr, "millpbm: warning: {}\n", w);
  }
  if (!a.quiet)
    for (const std::string& w : grinding_case.model->breakage().warnings())
      fmt::print(stderr, "millpbm: warning: {}: [breakage] {}\n", a.case_file, w);
  SolverOptions options;
  options.relative_tolerance = a.rtol;
  options.absolute_tolerance = a.atol;
  options.backend_arguments = petsc_arguments();
  StringToLinearSolver(a.linear_solver, &options.linear_solver);  // CLI11 checked the name
  const SolverModel& chosen = *find_solver_model(a.solver);  // CLI11 checked the name
  auto solvers_that = [](bool SolverModel::*takes) {
    std::string names;
    for (const SolverModel& m : solver_models())
      if (m.*takes) names += std::string(names.empty() ? "" : " or ") + "--solver " + m.name;
    return names;
  };
  if (options.linear_solver != LinearSolver::kStructured && !chosen.takes_linear_solver)
    throw InputError("command line: --linear-solver " + a.linear_solver + " needs " +
                     solvers_that(&SolverModel::takes_linear_solver));
  if (!options.backend_arguments.empty() && !chosen.takes_backend_arguments)
    throw InputError("command line: PETSc options (" + options.backend_arguments.front() + " ...) need " +
                     solvers_that(&SolverModel::takes_backend_arguments));
  std::unique_ptr<ForwardSolver> solver = make_solver(a.solver);
  Trajectory result;
  try {
    result = solver->solve(*grinding_case.model, grinding_case.feed_mass_fraction, grinding_case.times_s, options);
  } catch (const std::invalid_argument& e) {
    throw InputError(a.case_file + ": " + e.what());
  }
  if (!result.writes_output) return;
  OutputSet outputs(a.out_dir, "predict");
  write_prediction(outputs.staging(), grinding_case, result, options);
  outputs.commit();
  if (a.quiet) return;
  const auto& last = result.mass_fraction.back();
  double mass = 0.0, lowest = 0.0;
  for (double v : last) {
    mass += v;
    lowest = std::min(lowest, v);
  }
  fmt::print("millpbm predict: {} classes, {} output times up to {:g} min, solver {} ({})\n", grinding_case.model->size(),
             result.times_s.size(), units::s_to_minutes(result.times_s.back()), result.stats.solver, result.stats.method);
  if (result.stats.steps > 0)
    fmt::print("  {} steps, {} right-hand sides, {} linear solves, {} error-test failures\n", result.stats.steps,
               result.stats.rhs_evaluations, result.stats.linear_solves, result.stats.error_test_failures);
  fmt::print("  solve time {:.3g} s; mass at the end {:.15f} (change {:.1e}); smallest mass fraction {:.1e}\n",
             result.stats.solve_seconds, mass, mass - 1.0, lowest);
  fmt::print("  wrote {0}/psd.csv{1}, {0}/psd_stats.csv and {0}/psd.h5\n", a.out_dir, grinding_case.sieve_grid ? ", " + a.out_dir + "/psd_sieve.csv" : "");
}

}  // namespace

void register_predict_command(CLI::App& app) {
  auto args = std::make_shared<PredictArguments>();
  CLI::App* cmd = app.add_subcommand("predict", "Forward prediction of a batch grinding case (TOML) over time");
  cmd->add_option("case", args->case_file, "Case file (TOML): grid, selection, breakage, feed, output times")->required();
  cmd->add_option("--out", args->out_dir,
                  "Output folder for psd.csv, psd_stats.csv, psd.h5 and, with [output] sieve_upper_um, psd_sieve.csv")
      ->type_name("DIR")
      ->required();
  std::string solver_help;
  for (const SolverModel& m : solver_models()) solver_help += std::string(solver_help.empty() ? "" : "; ") + m.name + ": " + m.summary;
  cmd->add_option("--solver", args->solver, solver_help)->check(CLI::IsMember(solver_names()));
  cmd->add_option("--linear-solver", args->linear_solver,
                  "cvode's Newton solve: structured (O(n), default) or klu (assembled sparse Jacobian, for cross-checks)")
      ->check(CLI::IsMember({"structured", "klu"}));
  cmd->add_option("--rtol", args->rtol, "Relative tolerance of the integrator (default 1e-8)")->check(kPositive);
  cmd->add_option("--atol", args->atol, "Absolute tolerance on mass fractions (default 1e-12)")->check(kPositive);
  cmd->add_option("--params", args->params_file,
                  "params.csv of `millpbm fit`: its values replace the case file's (k_<i>_per_min make a rate table)");
  cmd->add_flag("--normalize-feed", args->normalize_feed, "Rescale a feed that does not sum to 1 instead of refusing it");
  cmd->add_flag("--quiet", args->quiet, "Print nothing on success");
  cmd->footer("PETSc options (-ts_type bdf, -ts_monitor, -pc_type ...) pass through to --solver petsc.");
  cmd->callback([args] { run_predict(*args); });
}

}  // namespace millpbm::cli
