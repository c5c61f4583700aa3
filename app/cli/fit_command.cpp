// `millpbm fit`: a thin shell over estimation/ (read the data, fit, write the results).
#include <fmt/format.h>

#include <cmath>
#include <ctime>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "estimation/dem_spectra.h"
#include "estimation/fit.h"
#include "estimation/kinetics_comparison.h"
#include "estimation/psd_data.h"
#include "estimation/report.h"
#include "app/cli/commands.h"
#include "app/cli/shell.h"
#include "src/common/input_error.h"
#include "src/common/units.h"
#include "src/common/output_set.h"
#include "src/pbm/kinetics_table.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm::cli {
namespace {

// Now, UTC, as 2026-12-20T18:30:05Z.
std::string utc_now_iso8601() {
  const std::time_t now = std::time(nullptr);
  std::tm utc{};
  gmtime_r(&now, &utc);
  char text[32];
  return std::strftime(text, sizeof text, "%Y-%m-%dT%H:%M:%SZ", &utc) > 0 ? text : "";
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
  bool normalize = false, quiet = false, sensitivity_error_control = false, compare_kinetics = false;
  bool no_profile_intervals = false;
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
  // Everything is read and checked, and the fit done, before the output folder is touched.
  require_file(a.data_file, "a PSD data");
  if (!a.spectra.empty()) require_file(a.spectra, "a spectra.h5");
  if (!a.material.empty()) require_file(a.material, "a material TOML");
  estimation::PsdReadOptions read_options;
  read_options.normalize = a.normalize;
  read_options.quantity = a.quantity;
  read_options.feed_from_first_time = a.feed_from_first_time;
  if (!a.delimiter.empty()) read_options.delimiter = a.delimiter == "tab" ? '\t' : a.delimiter[0];
  estimation::MeasuredPsd data = estimation::read_psd_file(a.data_file, read_options);
  estimation::FitOptions o;
  o.model = a.model;
  for (const auto& f : a.fix) {
    auto [name, value] = split_assignment(f, "--fix");
    o.fixed[name] = to_number(value, "--fix " + f);
  }
  for (const auto& f : a.start) {
    auto [name, value] = split_assignment(f, "--start");
    o.start[name] = to_number(value, "--start " + f);
  }
  for (const auto& f : a.bound) {
    auto [name, value] = split_assignment(f, "--bound");
    const std::size_t colon = value.find(':');
    if (colon == std::string::npos) throw InputError("command line: --bound " + f + ": expected name=lower:upper");
    o.bounds[name] = {to_number(value.substr(0, colon), "--bound " + f),
                      to_number(value.substr(colon + 1), "--bound " + f)};
  }
  o.freed = a.free;
  o.refine = a.refine;
  // CLI11 has checked the names; StringTo... turns them into the options' enums.
  if (!estimation::StringToJacobianType(a.jacobian, &o.jacobian))
    throw InputError("command line: --jacobian " + a.jacobian + ": expected sensitivities or numeric");
  if (!estimation::StringToForwardSolverType(a.solver, &o.forward_solver))
    throw InputError("command line: --solver " + a.solver + ": expected auto or cvode");
  if (!estimation::StringToLossType(a.loss, &o.loss))
    throw InputError("command line: --loss " + a.loss + ": expected none, huber, cauchy or soft_l1");
  if (!estimation::StringToKineticsForm(a.kinetics, &o.kinetics))
    throw InputError("command line: --kinetics " + a.kinetics +
                     ": expected first-order, cushioning, power, distributed-strength or two-population");
  if (a.compare_kinetics && a.kinetics != "first-order")
    throw InputError("command line: --compare-kinetics fits every kinetics; leave out --kinetics " + a.kinetics);
  o.loss_scale = a.loss_scale;
  o.relative_error = a.relative_error;
  o.absolute_error = a.absolute_error;
  o.latin_hypercube_starts = static_cast<std::size_t>(a.starts);
  o.seed = a.seed;
  o.integration.relative_tolerance = a.rtol;
  o.integration.absolute_tolerance = a.atol;
  o.integration.sensitivity_error_control = a.sensitivity_error_control;
  o.function_tolerance = a.ftol;
  o.parameter_tolerance = a.xtol;
  o.gradient_tolerance = a.gtol;
  o.max_iterations = a.max_iterations;
  o.profile_intervals = !a.no_profile_intervals;
  o.kinetics_reference_m = units::um_to_m(a.kinetics_reference_um);
  if (a.model == "vogel-peukert" && a.spectra.empty())
    throw InputError("command line: --model vogel-peukert needs --spectra spectra.h5 (the DEM side of the rates)");
  if (!a.material.empty() && a.spectra.empty()) throw InputError("command line: --material needs --spectra");
  const auto energy =
      a.spectrum_energy == "onset" ? ImpactEnergy::kOnset : ImpactEnergy::kWork;
  const SizeGrid model_grid = SizeGrid::from_upper_edges(estimation::model_grid_edges(data, a.refine));
  const OutsideSpectrum outside = a.spectra_outside == "zero"    ? OutsideSpectrum::kZero
                                  : a.spectra_outside == "error" ? OutsideSpectrum::kError
                                                                 : OutsideSpectrum::kNearest;
  std::optional<estimation::SpectraFile> spectra;  // read once: the fit and the DEM comparison share it
  if (!a.spectra.empty()) {
    spectra = estimation::load_spectra(a.spectra);
    if (a.model == "vogel-peukert") o.spectrum = estimation::impact_spectrum(*spectra, model_grid, energy, outside);
    const std::string note = estimation::borrowed_spectrum_note(
        model_grid, estimation::classes_outside_spectra(*spectra, model_grid), outside);
    if (!note.empty()) o.input_warnings.push_back(a.spectra + ": " + note);
  }
  if (!a.spectra.empty() && a.model != "vogel-peukert" && a.material.empty())
    throw InputError("command line: comparing a " + a.model +
                     " fit with DEM rates needs --material MATERIAL.toml "
                     "(f_mat_kg_per_J_m, x_w_min_J_m_per_kg)");
  VogelPeukertMaterial material;
  if (!a.material.empty()) material = load_vogel_peukert_material(a.material);
  if (!a.quiet && a.starts > 0)
    o.on_start_done = [](std::size_t index, std::size_t count, const estimation::StartSummary& s) {
      fmt::print(stderr, "  start {}/{}: cost {:.6g}, {} iterations, {}, {:.3g} s\n", index, count, s.final_cost,
                 s.iterations, s.converged ? "converged" : (s.usable ? "not converged" : "failed"), s.seconds);
    };
  // Doubts about the data are printed now, before a fit that may fail because of them, and kept
  // for the summary and the report.
  if (!a.quiet)
    for (const std::string& w : data.warnings) fmt::print(stderr, "millpbm: warning: {}\n", w);
  o.input_warnings.insert(o.input_warnings.end(), data.warnings.begin(), data.warnings.end());
  // --compare-kinetics: every candidate is fitted; the outputs are those of the lowest AIC, with
  // kinetics.csv and the comparison in the report beside them.
  std::optional<estimation::KineticsComparison> comparison;
  if (a.compare_kinetics) {
    comparison = estimation::compare_kinetics(data, o);
    o = comparison->preferred_options;
  }
  const estimation::FitResult result = comparison ? comparison->best().result : estimation::fit(data, o);
  std::optional<estimation::DemRates> dem;
  if (spectra) {
    if (a.model == "vogel-peukert" && a.material.empty())
      for (const auto& p : result.parameters) {
        if (p.name == "f_mat_kg_per_J_m") material.f_mat_kg_per_J_m = p.value;
        if (p.name == "x_w_min_J_m_per_kg") material.x_w_min_J_m_per_kg = p.value;
      }
    dem = estimation::dem_rates(*spectra, model_grid, material.f_mat_kg_per_J_m, material.x_w_min_J_m_per_kg, energy,
                                outside);
  }
  OutputSet outputs(a.out_dir, "fit");
  estimation::FitProvenance provenance{invoked_command_line(), kVersion, utc_now_iso8601()};
  estimation::write_fit(outputs.staging(), data, o, result, dem ? &*dem : nullptr, comparison ? &*comparison : nullptr,
                        provenance);
  outputs.commit();
  if (!a.quiet) {
    if (comparison) fmt::print("{}", estimation::comparison_summary_text(*comparison));
    fmt::print("{}", estimation::summary_text(result));
    fmt::print(
        "  wrote {0}/params.csv, {0}/rates.csv, {0}/psd_fit.csv, {0}/psd_stats.csv, {1}{0}/fit.h5 and "
        "{0}/report.html\n",
        a.out_dir, comparison ? a.out_dir + "/kinetics.csv, " : "");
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
                  "Output folder for params.csv, rates.csv, psd_fit.csv, psd_stats.csv, fit.h5, report.html and, "
                  "with --compare-kinetics, kinetics.csv")
      ->type_name("DIR")
      ->required();
  cmd->add_option("--model", args->model, "austin (default; the hump with Λ in [0.5, 10]), power-law (no hump), free-k, vogel-peukert or free-b (mono-size feed)")
      ->check(CLI::IsMember({"austin", "power-law", "free-k", "vogel-peukert", "free-b"}));
  cmd->add_option("--spectra", args->spectra,
                  "DEM impact spectra (spectra.h5) for vogel-peukert and the DEM comparison");
  cmd->add_option(
      "--material", args->material,
      "MATERIAL.toml (f_mat_kg_per_J_m, x_w_min_J_m_per_kg) for the DEM-predicted rates of a non-vogel-peukert fit");
  cmd->add_option("--spectrum-energy", args->spectrum_energy, "Impact energy from the spectra: work (default) or onset")
      ->check(CLI::IsMember({"work", "onset"}));
  cmd->add_option("--spectra-outside", args->spectra_outside,
                  "Model classes outside every DEM feed class: nearest (default; the nearest class's spectrum at "
                  "the class's own size, as predict's [selection] outside), zero (k = 0) or error")
      ->check(CLI::IsMember({"nearest", "zero", "error"}));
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
  cmd->add_flag("--compare-kinetics", args->compare_kinetics,
                "Fit every kinetics (" + kinetics_model_list() + ") from several starts, write "
                "kinetics.csv, and say whether first order is rejected (another AIC lower by more than 10); the "
                "other outputs are the lowest AIC's");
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
  cmd->callback([args] { run_fit(*args); });
}

}  // namespace millpbm::cli
