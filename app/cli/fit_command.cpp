// `millpbm fit`: argument parsing over app/api/fit.h (read the data, fit, write the results), and
// the summary it prints.
#include <fmt/format.h>

#include <signal.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <memory>
#include <string>
#include <vector>

#include "app/api/fit.h"
#include "app/api/input_checks.h"
#include "app/cli/commands.h"
#include "app/cli/shell.h"
#include "estimation/fit_models.h"
#include "src/common/input_error.h"
#include "src/common/model_table.h"
#include "src/pbm/dem_selection.h"
#include "src/pbm/kinetics_table.h"
#include "src/rates/rate_forms.h"

namespace millpbm::cli {
namespace {

// SIGINT while the fit runs: the flag is set, the fit stops at its next iteration and nothing is
// written. The handler is reset by its first call, so a second Ctrl-C ends the process at once.
std::atomic<bool> g_interrupted{false};
static_assert(std::atomic<bool>::is_always_lock_free, "set from a signal handler");
extern "C" void on_interrupt(int /*signal*/) { g_interrupted.store(true); }

class InterruptHandler {
 public:
  InterruptHandler() {
    struct sigaction action {};
    action.sa_handler = on_interrupt;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND;
    ::sigaction(SIGINT, &action, &previous_);
  }
  ~InterruptHandler() { ::sigaction(SIGINT, &previous_, nullptr); }
  InterruptHandler(const InterruptHandler&) = delete;
  InterruptHandler& operator=(const InterruptHandler&) = delete;

 private:
  struct sigaction previous_ {};
};

// The candidates a comparison had done when it was interrupted, a short table.
std::string finished_table(const std::vector<estimation::KineticsCandidate>& done, std::size_t count) {
  std::string out = fmt::format("{} of {} kinetics candidates done; nothing written", done.size(), count);
  if (done.empty()) return out;
  out += fmt::format("\n  {:<22} {:>14} {:>12} {:>7} {:>8}", "kinetics", "cost", "AIC", "starts", "time");
  for (const estimation::KineticsCandidate& c : done)
    out += c.fitted ? fmt::format("\n  {:<22} {:>14.8g} {:>12.2f} {:>7} {:>6.2f} s", estimation::KineticsFormToString(c.kinetics),
                                  c.result.cost, c.result.aic, c.fits, c.seconds)
                    : fmt::format("\n  {:<22} {:>14} {:>12} {:>7} {:>6.2f} s", estimation::KineticsFormToString(c.kinetics),
                                  "failed", "", c.fits, c.seconds);
  return out;
}

struct FitArguments {
  std::string data_file, out_dir, model = "austin", spectra, material, spectrum_energy = "work",
                                  jacobian = "sensitivities", loss = "none";
  std::string solver = "auto";
  std::string kinetics = "first-order";
  std::string delimiter, quantity;  // of a text table; empty: detected, or the file's `# quantity:`
  std::string spectra_outside = "nearest";
  std::vector<std::string> fix, start, bound, free;
  double loss_scale = 1.0, relative_error = 0.0, absolute_error = 0.0, kinetics_reference_um = 0.0;
  double rtol = 1e-8, atol = 1e-12;
  // Stopping rules of the optimiser; defaults from estimation::FitOptions.
  double ftol = estimation::FitOptions{}.function_tolerance, xtol = estimation::FitOptions{}.parameter_tolerance,
         gtol = estimation::FitOptions{}.gradient_tolerance;
  int max_iterations = estimation::FitOptions{}.max_iterations;
  int starts = 0;  // signed: CLI11 would wrap "-1" into a huge std::size_t
  std::size_t refine = 1;
  unsigned seed = 1;
  bool normalize = false, quiet = false, sensitivity_error_control = false, compare_kinetics = false, force = false;
  bool no_profile_intervals = false;
  bool robust_covariance = false;
  bool feed_from_first_time = false;
};

std::pair<std::string, std::string> split_assignment(const std::string& s, const char* option) {
  const std::size_t eq = s.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == s.size())
    throw InputError(fmt::format("command line: {} {}: expected name=value", option, s));
  return {s.substr(0, eq), s.substr(eq + 1)};
}

double to_number(const std::string& s, const std::string& context) {
  try {
    std::size_t used = 0;
    const double v = std::stod(s, &used);
    if (used != s.size() || !std::isfinite(v)) throw std::invalid_argument(s);
    return v;
  } catch (const std::exception&) {
    throw InputError(fmt::format("command line: {}: '{}' is not a number", context, s));
  }
}

void run_fit(const FitArguments& a) {
  api::FitRequest r;
  r.data_file = a.data_file;
  r.model = a.model;
  r.spectra = a.spectra;
  r.material = a.material;
  r.spectrum_energy = a.spectrum_energy;
  r.jacobian = a.jacobian;
  r.loss = a.loss;
  r.solver = a.solver;
  r.kinetics = a.kinetics;
  r.spectra_outside = a.spectra_outside;
  r.delimiter = a.delimiter;
  r.quantity = a.quantity;
  for (const auto& f : a.fix) {
    auto [name, value] = split_assignment(f, "--fix");
    r.fix[name] = to_number(value, "--fix " + f);
  }
  for (const auto& f : a.start) {
    auto [name, value] = split_assignment(f, "--start");
    r.start[name] = to_number(value, "--start " + f);
  }
  for (const auto& f : a.bound) {
    auto [name, value] = split_assignment(f, "--bound");
    const std::size_t colon = value.find(':');
    if (colon == std::string::npos) throw InputError("command line: --bound " + f + ": expected name=lower:upper");
    r.bound[name] = {to_number(value.substr(0, colon), "--bound " + f),
                     to_number(value.substr(colon + 1), "--bound " + f)};
  }
  r.free = a.free;
  r.loss_scale = a.loss_scale;
  r.relative_error = a.relative_error;
  r.absolute_error = a.absolute_error;
  r.kinetics_reference_um = a.kinetics_reference_um;
  r.rtol = a.rtol;
  r.atol = a.atol;
  r.ftol = a.ftol;
  r.xtol = a.xtol;
  r.gtol = a.gtol;
  r.max_iterations = a.max_iterations;
  r.starts = static_cast<std::size_t>(a.starts);
  r.refine = a.refine;
  r.seed = a.seed;
  r.normalize = a.normalize;
  r.feed_from_first_time = a.feed_from_first_time;
  r.sensitivity_error_control = a.sensitivity_error_control;
  r.compare_kinetics = a.compare_kinetics;
  r.no_profile_intervals = a.no_profile_intervals;
  r.robust_covariance = a.robust_covariance;
  if (!a.quiet && a.starts > 0)
    r.on_start_done = [](std::size_t index, std::size_t count, const estimation::StartSummary& s) {
      fmt::print(stderr, "  start {}/{}: cost {:.6g}, {} iterations, {}, {:.3g} s\n", index, count, s.final_cost,
                 s.iterations, s.converged ? "converged" : (s.usable ? "not converged" : "failed"), s.seconds);
    };
  // Doubts about the data are printed as soon as it is read, before a fit that may fail because of them.
  if (!a.quiet) r.on_warning = [](const std::string& w) { fmt::print(stderr, "millpbm: warning: {}\n", w); };
  // --compare-kinetics: each candidate as it is done (the comparison takes seconds).
  if (!a.quiet && a.compare_kinetics)
    r.on_candidate_done = [](std::size_t done, std::size_t count, const estimation::KineticsCandidate& c) {
      if (c.fitted)
        fmt::print(stderr, "kinetics {}/{}: {} done (cost {:.8g}, {} start{}, {:.2g} s)\n", done, count,
                   estimation::KineticsFormToString(c.kinetics), c.result.cost, c.fits, c.fits == 1 ? "" : "s", c.seconds);
      else
        fmt::print(stderr, "kinetics {}/{}: {} failed ({})\n", done, count, estimation::KineticsFormToString(c.kinetics), c.failure);
      std::fflush(stderr);
    };
  api::check_output_folder(a.out_dir, "fit", a.force);
  g_interrupted.store(false);
  r.cancel = &g_interrupted;
  api::FitOutcome outcome;
  {
    const InterruptHandler handler;
    try {
      outcome = api::fit(r);
    } catch (const estimation::KineticsComparisonInterrupted& e) {
      throw Interrupted(finished_table(e.finished, kinetics_models().size()));
    } catch (const std::runtime_error&) {
      if (g_interrupted.load()) throw Interrupted("the fit was stopped; nothing written");
      throw;
    }
    if (g_interrupted.load()) throw Interrupted("the fit was stopped; nothing written");
  }
  const estimation::FitResult& result = outcome.result;
  api::write_fit(outcome, a.out_dir, {invoked_command_line(), kVersion, api::utc_now_iso8601()}, a.force);
  if (!a.quiet) {
    if (outcome.comparison) fmt::print("{}", estimation::comparison_summary_text(*outcome.comparison));
    fmt::print("{}", estimation::summary_text(result));
    fmt::print(
        "  wrote {0}/params.csv, {0}/k_fit.csv, {0}/psd_fit.csv, {0}/psd_fit_stats.csv, {1}{0}/fit.h5 and "
        "{0}/report.html\n",
        a.out_dir, outcome.comparison ? a.out_dir + "/kinetics.csv, " : "");
  }
  // The files are written (they show where the optimiser stopped), but a script must not take the
  // parameters for an optimum: exit code 3.
  if (!result.converged)
    throw IncompleteResult("the optimiser did not converge (" + result.termination + "); the outputs in " +
                           a.out_dir + " are where it stopped");
}

}  // namespace

void register_fit_command(CLI::App& app) {
  auto args = std::make_shared<FitArguments>();
  CLI::App* cmd = app.add_subcommand("fit", kFitDescription);
  cmd->add_option("data", args->data_file, "Measured PSDs (CSV class table or sieve table, see estimation/README.md)")
      ->required();
  cmd->add_option("--out", args->out_dir,
                  "Output folder for params.csv, k_fit.csv, psd_fit.csv, psd_fit_stats.csv, fit.h5, report.html "
                  "and, with --compare-kinetics, kinetics.csv")
      ->type_name("DIR")
      ->required();
  cmd->add_option("--model", args->model, described_names(estimation::fit_models()) + " (austin is the default)")
      ->check(CLI::IsMember(estimation::fit_model_names()));
  cmd->add_option("--spectra", args->spectra,
                  "DEM impact spectra (spectra.h5) for vogel-peukert and the DEM comparison");
  cmd->add_option(
      "--material", args->material,
      "MATERIAL.toml (f_mat_kg_per_J_m, x_w_min_J_m_per_kg) for the DEM-predicted rates of a non-vogel-peukert fit");
  cmd->add_option("--spectrum-energy", args->spectrum_energy,
                  "Impact energy from the spectra; " + described_names(impact_energy_models()))
      ->check(CLI::IsMember(names_of(impact_energy_models())));
  cmd->add_option("--spectra-outside", args->spectra_outside,
                  "Model classes outside every DEM feed class (as predict's [selection] outside); " +
                      described_names(outside_spectrum_models()))
      ->check(CLI::IsMember(names_of(outside_spectrum_models())));
  cmd->add_option("--fix", args->fix, "Hold a parameter: name=value (repeatable), e.g. --fix alpha=1.0");
  cmd->add_option("--free", args->free, "Fit a parameter that is fixed by default (delta)");
  cmd->add_option("--start", args->start, "Starting value: name=value (repeatable)");
  cmd->add_option("--bound", args->bound, "Bounds: name=lower:upper (repeatable)");
  cmd->add_option("--refine", args->refine, "Model classes per sieve class (default 1)")->check(kPositive);
  cmd->add_option("--jacobian", args->jacobian,
                  "sensitivities (default, exact) or numeric (central differences, for checking)")
      ->check(CLI::IsMember({"sensitivities", "numeric"}));
  cmd->add_option("--solver", args->solver,
                  "auto (default: the exact closed-form solution and sensitivities where the model is first order "
                  "with constant rates, CVODES otherwise) or cvode (always integrate, for checking)")
      ->check(CLI::IsMember({"auto", "cvode"}));
  cmd->add_option("--loss", args->loss, "Robust loss: none (default), huber, cauchy, soft_l1")
      ->check(CLI::IsMember({"none", "huber", "cauchy", "soft_l1"}));
  cmd->add_option("--loss-scale", args->loss_scale, "Scale of the robust loss, in weighted-residual units (default 1)")
      ->check(kPositive);
  cmd->add_option("--relative-error", args->relative_error, "Error model without sd columns: relative sd (e.g. 0.01)")
      ->check(kNonNegative);
  cmd->add_option("--absolute-error", args->absolute_error,
                  "Error model without sd columns: absolute sd in mass fraction")
      ->check(kNonNegative);
  std::string kinetics_help;  // from the table: each model and the parameters it adds
  for (const KineticsModel& m : kinetics_models()) {
    std::string adds;
    for (const ParameterSpec& p : m.parameters)
      if (p.fitted) adds += (adds.empty() ? "" : ", ") + p.name;
    kinetics_help += (kinetics_help.empty() ? "" : "; ") + m.name + (adds.empty() ? " (the default)" : " (adds " + adds + ")");
  }
  cmd->add_option("--kinetics", args->kinetics, kinetics_help + "; started from the first-order fit")
      ->check(CLI::IsMember(kinetics_model_names()));
  cmd->add_flag("--no-profile-intervals", args->no_profile_intervals,
                "Skip the profile-likelihood intervals (params.csv profile_low/profile_high empty; Wald intervals only)");
  cmd->add_flag("--robust-covariance", args->robust_covariance,
                "Wald intervals (params.csv ci95_*, k_fit.csv, the model's band) from the sandwich covariance (HC3), "
                "which takes the scatter from each residual: for data whose error model is unknown or that the model "
                "misses (estimation/README.md, Intervals)");
  cmd->add_flag("--compare-kinetics", args->compare_kinetics,
                "Fit every kinetics (" + kinetics_model_list() + ") from several starts, write "
                "kinetics.csv, and say whether first order is rejected (another AIC lower by more than 10); the "
                "other outputs are first order's unless rejected, else the lowest AIC's without kinetics flags. Each candidate is printed on stderr as it is done; Ctrl-C "
                "stops with the candidates done, writes nothing, exit 130");
  cmd->add_option(
      "--kinetics-reference-um", args->kinetics_reference_um,
      "Size below which mass counts as fines in the non-first-order factor (default: the pan's upper edge)");
  cmd->add_option("--starts", args->starts, "Latin-hypercube starts besides the default start (default 0); progress on stderr")
      ->check(CLI::Range(0, 100000));
  cmd->add_option("--seed", args->seed, "Seed of the Latin hypercube (default 1)");
  cmd->add_option("--rtol", args->rtol, "Relative tolerance of the integration (default 1e-8)")
      ->check(kPositive);
  cmd->add_option("--atol", args->atol, "Absolute tolerance of the integration (default 1e-12)")
      ->check(kPositive);
  cmd->add_option("--ftol", args->ftol,
                  "Stop when the cost changes by less than this, relative (Ceres function_tolerance; default 1e-10)")
      ->check(kPositive);
  cmd->add_option("--xtol", args->xtol,
                  "Stop when the step is below xtol (|x| + xtol) (Ceres parameter_tolerance; default 1e-8)")
      ->check(kPositive);
  cmd->add_option("--gtol", args->gtol,
                  "Stop when the largest projected gradient component is below this (Ceres gradient_tolerance; "
                  "default 1e-10)")
      ->check(kPositive);
  cmd->add_option("--max-iterations", args->max_iterations, "Most Levenberg-Marquardt iterations per start (default 200)")
      ->check(kPositive);
  cmd->add_flag("--sensitivity-error-control", args->sensitivity_error_control,
                "Error-control the sensitivities too (more steps; by default only the state steers the steps)");
  cmd->add_option("--delimiter", args->delimiter,
                  "Field separator of a text table: ',', ';' or tab (default: detected from the header line)")
      ->check(CLI::IsMember({",", ";", "tab"}))
      ->option_text("{',' | ';' | tab}");  // not CLI11's "TEXT:{,,;,tab}"
  cmd->add_option("--quantity", args->quantity,
                  "What a text table without a '# quantity:' line holds: retained_fraction, retained_percent, "
                  "retained_g, passing_fraction, passing_percent, or volume_percent (a laser-diffraction export: "
                  "one column size_um of bin edges, the volume % of each bin)")
      ->check(CLI::IsMember(estimation::psd_quantities()));
  cmd->add_flag("--normalize", args->normalize, "Rescale distributions whose sums are off by more than 2 %");
  cmd->add_flag("--feed-from-first-time", args->feed_from_first_time,
                "Data without a t = 0 column: the earliest measured time is the feed, every time shifted by it "
                "(the summary and the report say so)");
  cmd->add_flag("--quiet", args->quiet, "Print nothing on success");
  cmd->add_flag("--force", args->force, kForceHelp);
  cmd->callback([args] { with_flag_names([&] { run_fit(*args); }); });
}

}  // namespace millpbm::cli
