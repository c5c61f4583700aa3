#include "estimation/kinetics_comparison.h"

#include <fmt/format.h>

#include <boost/math/distributions/students_t.hpp>
#include <Eigen/Dense>

#include <algorithm>
#include <atomic>
#include <exception>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <mutex>
#include <optional>
#include <stdexcept>
#include <thread>

#include "estimation/fit_models.h"
#include "estimation/profile_likelihood.h"
#include "src/common/csv_number.h"
#include "src/common/input_error.h"
#include "src/common/units.h"
#include "src/pbm/parameters.h"

namespace millpbm::estimation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInfinity = std::numeric_limits<double>::infinity();

// The kinetics parameters of every candidate (kinetics_c, kinetics_cv, kinetics_f, kinetics_r,
// kinetics_reference_um).
bool is_kinetics_parameter(const std::string& name) {
  for (KineticsForm f : kinetics_forms())
    for (const ParameterSpec& s : kinetics_declarations(KineticsFormToString(f)))
      if (s.name == name) return true;
  return false;
}

bool has_parameter(KineticsForm form, const std::string& name) {
  for (const ParameterSpec& s : kinetics_declarations(KineticsFormToString(form)))
    if (s.name == name) return true;
  return false;
}

// `options` for one candidate: its kinetics, without the settings of other candidates' parameters.
FitOptions candidate_options(const FitOptions& options, KineticsForm form) {
  FitOptions o = options;
  o.kinetics = form;
  o.first_order_start_for_kinetics = false;  // the comparison chooses the starts itself
  o.profile_intervals = false;               // only the preferred candidate's, once (compare_kinetics)
  auto drop = [form](auto& map) {
    for (auto it = map.begin(); it != map.end();)
      it = is_kinetics_parameter(it->first) && !has_parameter(form, it->first) ? map.erase(it) : std::next(it);
  };
  drop(o.fixed);
  drop(o.start);
  drop(o.bounds);
  return o;
}

// ln m_1(t)/m_1(0) of the top sieve class, NaN where it is not defined.
double top_log_ratio(double m1, double m1_feed) { return m1 > 0.0 && m1_feed > 0.0 ? std::log(m1 / m1_feed) : kNaN; }

// `values` (name -> value) for the parameters `probe` has, clamped into their bounds.
std::map<std::string, double> clamped_start(const FitProblem& probe, const std::map<std::string, double>& values) {
  std::map<std::string, double> s;
  for (const auto& [name, value] : values) {
    const std::size_t index = probe.model().index_of(name);
    if (index >= probe.parameters().size()) continue;
    const Parameter& q = probe.parameters()[index];
    s[name] = std::clamp(value, q.lower, q.upper);
  }
  return s;
}

// The start of candidate `o` at its parent: the first-order optimum `at_first_order`, and each of
// the candidate's own parameters at the value where its kinetics is first order (the registry's
// first_order_value; its default start where it has none).
std::map<std::string, double> parent_start(const MeasuredPsd& data, const FitOptions& o,
                                           const std::map<std::string, double>& at_first_order) {
  const FitProblem probe(data, o);
  std::map<std::string, double> s = clamped_start(probe, at_first_order);
  for (const ParameterSpec& p : kinetics_parameters(KineticsFormToString(o.kinetics)))
    if (std::isfinite(p.first_order_value)) s[p.name] = p.first_order_value;
  return s;
}

// `o` with the start values of `start` (name -> value) where the user set neither a start nor a value.
FitOptions with_start(const FitOptions& o, const std::map<std::string, double>& start) {
  FitOptions s = o;
  for (const auto& [name, value] : start)
    if (!o.start.count(name) && !o.fixed.count(name)) s.start[name] = value;
  return s;
}

// One start's fit: its result, or why it failed (a std::runtime_error's message); an InputError is
// kept to be rethrown (bad options are the user's, not a start's).
struct StartFit {
  std::optional<FitResult> result;
  std::string failure;
  std::exception_ptr input_error;
  double seconds = 0.0;
};

StartFit fit_start(const MeasuredPsd& data, const FitOptions& o) {
  StartFit out;
  const auto clock = std::chrono::steady_clock::now();
  try {
    out.result = fit(data, o);
  } catch (const InputError&) {
    out.input_error = std::current_exception();
  } catch (const std::runtime_error& e) {
    out.failure = e.what();
  }
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  return out;
}

// Adds one start's fit to `out`, keeping the lowest cost (the earlier start on a tie); failures are
// counted, not fatal, as long as one start works.
void keep_best(StartFit&& f, KineticsCandidate& out) {
  if (f.input_error) std::rethrow_exception(f.input_error);
  ++out.fits;
  out.seconds += f.seconds;
  if (f.result) {
    if (!out.fitted || f.result->cost < out.result.cost) {
      out.result = std::move(*f.result);
      out.fitted = true;
    }
  } else if (out.failure.empty()) {
    out.failure = f.failure;
  }
}

// Fits `o` from each start in `starts` (name -> value maps added to o.start), one after the other,
// and keeps the lowest cost.
void fit_best(const MeasuredPsd& data, const FitOptions& o, const std::vector<std::map<std::string, double>>& starts,
              KineticsCandidate& out) {
  for (const auto& start : starts) keep_best(fit_start(data, with_start(o, start)), out);
}

// `o` for exploring a candidate's starts: CVODES' tolerances at least rtol 1e-6, atol 1e-10 (about
// half the steps of the default 1e-8, 1e-12; the cost then moves by ~1e-2 on the shipped data, far
// below what tells candidates or starts apart). The best start is refined at `o` itself.
FitOptions exploring(const FitOptions& o) {
  FitOptions e = o;
  e.integration.relative_tolerance = std::max(o.integration.relative_tolerance, 1e-6);
  e.integration.absolute_tolerance = std::max(o.integration.absolute_tolerance, 1e-10);
  return e;
}

// The candidate's best explored start fitted again at `o`, from where it ended (every free
// parameter there, the user's starts included); its result replaces the explored one, whose cost
// is of the looser integration. A failed refit leaves the explored result (and says so).
void refine(const MeasuredPsd& data, const FitOptions& o, KineticsCandidate& cand) {
  if (!cand.fitted) return;
  FitOptions at = o;
  for (const ParameterEstimate& p : cand.result.parameters)
    if (!p.fixed) at.start[p.name] = p.value;
  StartFit f = fit_start(data, at);  // on a worker thread: nothing thrown (an InputError is one of `o`,
  cand.seconds += f.seconds;         // which the explored starts ran with already)
  if (f.result)
    cand.result = std::move(*f.result);
  else
    cand.result.warnings.push_back("the refit at the integration tolerances asked for failed (" + f.failure +
                                   "); the result is that of rtol 1e-6");
}

// Wald–Wolfowitz runs test over the signs of `residuals` (zeros and NaN skipped): z of the number
// of runs under independence; strongly negative when residuals of one sign cluster.
double runs_z(const std::vector<double>& residuals) {
  double n1 = 0.0, n2 = 0.0, runs = 0.0;
  int last = 0;
  for (double r : residuals) {
    if (!(r != 0.0) || std::isnan(r)) continue;
    const int sign = r > 0.0 ? 1 : -1;
    (sign > 0 ? n1 : n2) += 1.0;
    if (sign != last) runs += 1.0;
    last = sign;
  }
  const double n = n1 + n2;
  if (n1 < 2.0 || n2 < 2.0) return n >= 10.0 ? -kInfinity : 0.0;  // all one sign: as structured as can be
  const double mean = 2.0 * n1 * n2 / n + 1.0;
  const double variance = 2.0 * n1 * n2 * (2.0 * n1 * n2 - n) / (n * n * (n - 1.0));
  return (runs - mean) / std::sqrt(variance);
}

// KineticsCandidate::flags of a fitted candidate (the rules of estimation/README.md "flags").
void flag(KineticsCandidate& c, const FitOptions& o, const MeasuredPsd& data) {
  const FitResult& r = c.result;
  std::vector<std::string> flags, others;
  // First order has no kinetic parameter (and no declarations).
  const std::vector<ParameterSpec>& own = kinetics_declarations(KineticsFormToString(c.kinetics));
  for (const ParameterEstimate& p : r.parameters) {
    if (p.fixed) continue;
    const bool low = p.has_flag("at lower bound");
    const bool high = p.has_flag("at upper bound");
    if (!low && !high) continue;
    const auto spec = std::find_if(own.begin(), own.end(), [&](const ParameterSpec& s) { return s.name == p.name; });
    if (spec == own.end()) {
      others.push_back(p.name);
    } else {
      const bool first_order =
          (low && spec->first_order_value == spec->lower) || (high && spec->first_order_value == spec->upper);
      flags.push_back(fmt::format("{} on its {} bound{}", p.name, low ? "lower" : "upper",
                                  first_order ? " (first order)" : ""));
    }
  }
  (void)o;
  std::vector<std::string> kinetic = flags;
  c.base_on_bounds = others;
  if (!others.empty()) flags.push_back(fmt::format("on bounds: {}", fmt::join(others, ", ")));
  // Class by class, in time order: a class's disappearance or growth missed systematically leaves
  // long runs of one sign. Time by time, in size order: a size distribution whose shape is missed
  // (too narrow, too wide) does the same across sizes.
  std::vector<double> in_time, in_size;
  const std::size_t nt = r.weighted_residual.size();
  const std::size_t ns = nt > 0 ? r.weighted_residual[0].size() : 0;
  for (std::size_t i = 0; i < ns; ++i)
    for (std::size_t t = 1; t < nt; ++t) in_time.push_back(r.weighted_residual[t][i]);
  for (std::size_t t = 1; t < nt; ++t)
    for (std::size_t i = 0; i < ns; ++i) in_size.push_back(r.weighted_residual[t][i]);
  c.runs_z = runs_z(in_time);
  c.runs_z_sizes = runs_z(in_size);
  // p < 0.0025 (one-sided) each under independent residuals, p < 0.005 for the pair.
  constexpr double kRunsZ = -2.81;
  if (c.runs_z < kRunsZ) {
    flags.push_back(fmt::format("structured residuals (runs z = {:.1f})", c.runs_z));
    kinetic.push_back(flags.back());
  }
  if (c.runs_z_sizes < kRunsZ) {
    flags.push_back(fmt::format("structured residuals across sizes (runs z = {:.1f})", c.runs_z_sizes));
    kinetic.push_back(flags.back());
  }
  // The top size, whose disappearance is what the kinetics are about: its largest |r|/s.
  const double s = std::sqrt(r.residual_variance);
  std::size_t worst = 0;
  for (std::size_t t = 1; t < nt && ns > 0; ++t) {
    const double z = std::abs(r.weighted_residual[t][0]) / s;
    if (std::isfinite(z) && z > c.top_size_max_residual) {
      c.top_size_max_residual = z;
      worst = t;
    }
  }
  // 3.5: for six times, p ≈ 0.3 % under normal residuals.
  if (c.top_size_max_residual > 3.5) {
    flags.push_back(fmt::format("misses the top size (|r|/s = {:.1f} at {:g} min)", c.top_size_max_residual,
                                units::s_to_minutes(data.times_s[worst])));
    kinetic.push_back(flags.back());
  }
  c.flags = fmt::format("{}", fmt::join(flags, "; "));
  c.kinetics_flags = fmt::format("{}", fmt::join(kinetic, "; "));
}

// Which candidate's outputs are written. A flagged first order is not the answer either, even
// unrejected. A lower AIC by less than the rejection margin is not
// evidence against first order, and a candidate with a parameter that the data pin on a bound or
// with structured residuals is not a description of the data: neither is handed on as the answer
// while a simpler or an unflagged one is there.
// Only the kinetics flags count here: a selection or breakage parameter on its bound (μ above the
// top size, Φ = 1) is the same model's in every candidate and says nothing for or against a
// kinetics; the verdict names it beside the choice.
void choose_reported(KineticsComparison& out) {
  const KineticsCandidate& first = out.candidates.front();
  if (!out.first_order_rejected && first.fitted && first.kinetics_flags.empty()) {
    out.reported = 0;
    out.reported_because = "first order: the data do not reject it";
    return;
  }
  std::optional<std::size_t> clean;
  for (std::size_t c = 0; c < out.candidates.size(); ++c) {
    const KineticsCandidate& k = out.candidates[c];
    if (k.fitted && k.kinetics_flags.empty() && (!clean || k.result.aic < out.candidates[*clean].result.aic)) clean = c;
  }
  if (clean) {
    out.reported = *clean;
    out.reported_because = *clean == out.preferred ? "the lowest AIC" : "the lowest AIC without kinetics flags";
  } else if (!out.first_order_rejected && first.fitted) {
    // Nothing describes the data, and nothing earns its extra parameters either: the simplest.
    out.reported = 0;
    out.reported_because = "first order: every candidate has kinetics flags, and the data do not reject it";
  } else {
    out.reported = out.preferred;
    out.reported_because = "the lowest AIC (every candidate has kinetics flags)";
  }
}

// "; its fit has beta on a bound (...)" for a candidate whose selection or breakage parameters sit
// on bounds, empty otherwise.
std::string base_bounds_note(const KineticsCandidate& c) {
  if (c.base_on_bounds.empty()) return "";
  return fmt::format("; its fit has {} on {} (the selection and breakage functions', not the kinetics': see "
                     "params.csv, and widen them with --bound or fix them)",
                     fmt::join(c.base_on_bounds, ", "), c.base_on_bounds.size() == 1 ? "a bound" : "bounds");
}

// KineticsComparison::top_size_curvature*: weighted least squares of y = ln m_1(t)/m_1(0) on t and
// t² through the origin (y(0) = 0 by definition), var(y_t) ∝ (sd_t/m_1(t))².
void top_size_curvature_test(KineticsComparison& out) {
  const FitResult& r = out.reported_candidate().result;
  std::vector<double> t_min, y, w;
  for (std::size_t t = 1; t < out.measured_times_s.size(); ++t) {
    const double ratio = out.measured_top_size_log_ratio[t];
    const double m1 = t < r.measured.size() ? r.measured[t][0] : kNaN;
    const double sd = t < r.std_dev.size() ? r.std_dev[t][0] : kNaN;
    if (!std::isfinite(ratio) || !(m1 > 0.0) || !(sd > 0.0)) continue;
    t_min.push_back(units::s_to_minutes(out.measured_times_s[t]));
    y.push_back(ratio);
    w.push_back((m1 / sd) * (m1 / sd));
  }
  const std::size_t n = y.size();
  if (n < 4) return;
  Eigen::MatrixXd X(static_cast<Eigen::Index>(n), 2);
  Eigen::VectorXd Y(static_cast<Eigen::Index>(n));
  for (std::size_t k = 0; k < n; ++k) {
    const double root_w = std::sqrt(w[k]);
    X(static_cast<Eigen::Index>(k), 0) = root_w * t_min[k];
    X(static_cast<Eigen::Index>(k), 1) = root_w * t_min[k] * t_min[k];
    Y(static_cast<Eigen::Index>(k)) = root_w * y[k];
  }
  const Eigen::Matrix2d XtX = X.transpose() * X;
  const Eigen::Vector2d b = XtX.ldlt().solve(X.transpose() * Y);
  const double dof = static_cast<double>(n - 2);
  const double s2 = (Y - X * b).squaredNorm() / dof;
  const double se = std::sqrt(s2 * XtX.inverse()(1, 1));
  if (!(se > 0.0) || !std::isfinite(se)) return;
  out.top_size_curvature = b(1);
  out.top_size_curvature_t = b(1) / se;
  out.top_size_curvature_dof = n - 2;
  const boost::math::students_t student(dof);
  out.top_size_curvature_p = 2.0 * boost::math::cdf(boost::math::complement(student, std::abs(out.top_size_curvature_t)));
}

}  // namespace

std::string KineticsComparison::verdict() const {
  std::string out = verdict_on_the_fits();
  for (const std::string& note : verdict_notes()) out += "; " + note;
  return out;
}

std::vector<std::string> KineticsComparison::verdict_notes() const {
  std::vector<std::string> notes;
  // Where the top size on its own says otherwise than the comparison of the whole distributions.
  if (std::isfinite(top_size_curvature_p)) {
    const std::string test = fmt::format("curvature of ln m_1 against t: t = {:.2f} on {} degrees of freedom, p = {:.2g}",
                                         top_size_curvature_t, top_size_curvature_dof, top_size_curvature_p);
    if (first_order_rejected && top_size_curvature_p >= kTopSizeCurvatureP)
      notes.push_back("yet the top size alone decays as first order (" + test +
                      "): what the other kinetics gain lies in the finer classes, where the breakage function, not "
                      "the kinetics, may be what first order misses");
    else if (!first_order_rejected && top_size_curvature_p < kTopSizeCurvatureP)
      notes.push_back(fmt::format("yet the top size alone departs from first order ({}: it {})", test,
                                  top_size_curvature > 0.0 ? "slows down" : "speeds up"));
  }
  // Without an error model the verdict weighs every value alike; where the residuals grow with the
  // value that is the wrong weighting, and on the foreign cumulative-kinetic replicates (first
  // order at the top size) it rejected first order 10 times in 50 and flagged the top size as
  // missed, the stated error model 3-5 times (bench/RESULTS.md, "Coverage on data millpbm did not make").
  const FitResult& r = reported_candidate().result;
  if (r.error_model_estimated && std::isfinite(r.suggested_relative_error))
    notes.push_back(fmt::format("but without an error model, and the residuals grow with the value: AIC, the runs "
                                "tests and |r|/s weigh the large values too much, so rerun with --relative-error "
                                "{:.2g} (or the lab's error model) before acting on this verdict",
                                r.suggested_relative_error));
  return notes;
}

std::string KineticsComparison::verdict_on_the_fits() const {
  const KineticsCandidate& first = candidates.front();
  double best_other = std::numeric_limits<double>::infinity();
  const KineticsCandidate* other = nullptr;
  for (std::size_t c = 1; c < candidates.size(); ++c)
    if (candidates[c].fitted && candidates[c].result.aic < best_other) {
      best_other = candidates[c].result.aic;
      other = &candidates[c];
    }
  if (!other) return "first-order kinetics: consistent (no other candidate could be fitted)";
  const double lower_by = first.result.aic - best_other;
  std::string out = fmt::format("first-order kinetics: {} ({} AIC {} by {:.1f}; rejected when lower by more than {:g})",
                                first_order_rejected ? "REJECTED" : "consistent", KineticsFormToString(other->kinetics),
                                lower_by >= 0.0 ? "lower" : "higher", std::abs(lower_by), rejection_margin);
  // Then the candidate whose outputs are written (choose_reported) and why the lowest AIC is not
  // that one when it is not.
  const KineticsCandidate& winner = best();
  const KineticsCandidate& chosen = reported_candidate();
  if (chosen.kinetics_flags.empty()) {
    out += fmt::format("; {} describes the data", KineticsFormToString(chosen.kinetics));
    if (&chosen == &winner) return out + " best" + base_bounds_note(chosen);
    if (winner.kinetics_flags.empty())
      return out + fmt::format(" (the lower AIC of {}, by {:.1f}, is within the margin)",
                               KineticsFormToString(winner.kinetics), chosen.delta_aic) +
             base_bounds_note(chosen);
    return out + fmt::format(" (ΔAIC {:.1f}; the lowest AIC, {}, is flagged: {})", chosen.delta_aic,
                             KineticsFormToString(winner.kinetics), winner.flags) +
           base_bounds_note(chosen);
  }
  // Every candidate has kinetics flags: say so, with the best one's flags.
  return out + fmt::format("; no candidate describes the data: the best, {}, {}", KineticsFormToString(winner.kinetics),
                           winner.flags);
}

KineticsComparison compare_kinetics(const MeasuredPsd& data, const FitOptions& options,
                                    const KineticsComparisonOptions& comparison) {
  if (std::string error; !options.Validate(&error)) throw InputError(error);
  if (const FitModel* m = find_fit_model(options.model); m != nullptr && m->free_breakage)
    throw InputError(
        "--compare-kinetics: model free-b has first-order kinetics only (a free B with κ(F) or sub-classes "
        "is not supported)");
  KineticsComparison out;
  out.rejection_margin = comparison.rejection_margin;
  const std::atomic<bool>* cancel = comparison.cancel;
  auto cancelled = [cancel] { return cancel != nullptr && cancel->load(); };
  // Progress: each candidate as its starts are all done, one call at a time, and the list of those
  // done for an interruption.
  const std::size_t kCandidates = kinetics_models().size();
  std::mutex progress;
  std::vector<KineticsCandidate> finished;
  auto candidate_done = [&](const KineticsCandidate& c) {
    const std::lock_guard<std::mutex> lock(progress);
    finished.push_back(c);
    if (comparison.on_candidate_done) comparison.on_candidate_done(finished.size(), kCandidates, c);
  };
  auto throw_if_cancelled = [&] {
    if (cancelled()) throw KineticsComparisonInterrupted(finished);
  };
  FitOptions with_cancel = options;
  with_cancel.cancel = cancel;

  // First order from its default start (and the user's Latin-hypercube starts).
  KineticsCandidate first;
  first.kinetics = &first_order_kinetics();
  const FitOptions first_options = candidate_options(with_cancel, &first_order_kinetics());
  fit_best(data, first_options, {{}}, first);
  throw_if_cancelled();
  if (!first.fitted) throw std::runtime_error("--compare-kinetics: the first-order fit failed: " + first.failure);
  std::map<std::string, double> at_first_order;
  for (const ParameterEstimate& p : first.result.parameters)
    if (!p.fixed) at_first_order[p.name] = p.value;
  candidate_done(first);
  out.candidates.push_back(std::move(first));

  // The candidates' starts are independent fits: every (candidate, start) is one task, and one
  // worker per core takes the next task (every fit builds its own problem). The slow candidates'
  // starts go first so that no worker is left with a long one at the end; each candidate then keeps
  // the lowest cost over its starts in their own order, so the result does not depend on the
  // schedule.
  std::vector<KineticsForm> forms;
  for (KineticsForm form : kinetics_forms())
    if (form != &first_order_kinetics()) forms.push_back(form);
  std::vector<std::vector<std::map<std::string, double>>> candidate_starts(forms.size());
  std::vector<FitOptions> candidate_fit_options, candidate_explore_options;
  for (std::size_t c = 0; c < forms.size(); ++c) {
    const KineticsForm form = forms[c];
    const FitOptions o = candidate_options(with_cancel, form);
    candidate_fit_options.push_back(o);
    candidate_explore_options.push_back(exploring(o));
    const std::vector<ParameterSpec> own = kinetics_parameters(KineticsFormToString(form));
    std::vector<std::vector<double>> values;  // one value per own parameter, per start
    if (form == &two_population_kinetics())
      for (const auto& [f, r] : comparison.two_population_starts) values.push_back({f, r});
    else
      for (double v : form == &cushioning_kinetics() ? comparison.cushioning_starts
                      : form == &power_kinetics()    ? comparison.power_starts
                                                       : comparison.distributed_strength_starts)
        values.push_back({v});
    // The parent itself (the first-order optimum with the candidate's parameters where the
    // kinetics is first order: it starts at first order's cost, so the nested candidate cannot end
    // above it), the first-order optimum with the candidate's parameter at each value, clamped into
    // the bounds (a first-order value on a bound may come back a rounding outside it), then the
    // registry's default start. A start that repeats an earlier one exactly (two populations with
    // r = 1 are the parent whatever f is) is fitted once.
    std::vector<std::map<std::string, double>>& starts = candidate_starts[c];
    starts.push_back(parent_start(data, o, at_first_order));
    const FitProblem probe(data, o);
    for (const std::vector<double>& v : values) {
      // Two populations: the rates scaled by 1/(f + (1 − f) r), so that the initial rate is the
      // first-order one (k_i is the faster population's).
      const double rate_scale =
          form == &two_population_kinetics() ? 1.0 / (v[0] + (1.0 - v[0]) * v[1]) : 1.0;
      std::map<std::string, double> s;
      for (const auto& [name, value] : at_first_order) {
        const std::size_t index = probe.model().index_of(name);
        if (index >= probe.parameters().size()) continue;
        const Parameter& q = probe.parameters()[index];
        const bool rate = name == "a_per_min" || family_index("k_<i>_per_min", name).has_value();
        s[name] = std::clamp(rate ? value * rate_scale : value, q.lower, q.upper);
      }
      for (std::size_t q = 0; q < own.size() && q < v.size(); ++q)
        s[own[q].name] = std::clamp(v[q], own[q].lower, own[q].upper);
      starts.push_back(std::move(s));
    }
    starts.emplace_back();
    // Where a start would begin, every parameter's value (the probe's start where the map has none
    // or the user set it): a start at the same point as an earlier one ends where it ended.
    auto point = [&](const std::map<std::string, double>& start) {
      std::vector<double> x;
      for (const Parameter& p : probe.parameters()) {
        const auto it = start.find(p.name);
        const bool own_value = it != start.end() && !o.start.count(p.name) && !o.fixed.count(p.name);
        x.push_back(own_value ? it->second : p.value);
      }
      return x;
    };
    std::vector<std::vector<double>> points;
    std::vector<std::map<std::string, double>> distinct;
    for (auto& start : starts) {
      std::vector<double> x = point(start);
      if (std::find(points.begin(), points.end(), x) != points.end()) continue;
      points.push_back(std::move(x));
      distinct.push_back(std::move(start));
    }
    starts = std::move(distinct);
  }
  struct Task {
    std::size_t candidate, start;
  };
  std::vector<Task> tasks;
  for (KineticsForm slow : {&two_population_kinetics(), &distributed_strength_kinetics(), &power_kinetics(),
                            &cushioning_kinetics()})
    for (std::size_t q = 0; q < forms.size(); ++q)
      if (forms[q] == slow)
        for (std::size_t s = 0; s < candidate_starts[q].size(); ++s) tasks.push_back({q, s});
  std::vector<std::vector<StartFit>> done(forms.size());
  for (std::size_t q = 0; q < forms.size(); ++q) done[q].resize(candidate_starts[q].size());
  std::atomic<std::size_t> next_task{0};
  std::vector<std::atomic<std::size_t>> starts_left(forms.size());
  for (std::size_t q = 0; q < forms.size(); ++q) starts_left[q] = candidate_starts[q].size();
  // Each candidate's starts are explored at the looser integration tolerances of exploring(); the
  // best is then fitted once more, from where it ended, at the tolerances asked for (refined), by
  // the worker that finished the candidate's last start. The candidate reports that fit.
  std::vector<KineticsCandidate> explored(forms.size());
  std::vector<std::exception_ptr> bad_options(forms.size());
  auto work = [&] {
    for (std::size_t t = next_task++; t < tasks.size() && !cancelled(); t = next_task++) {
      const Task& task = tasks[t];
      const std::size_t q = task.candidate;
      done[q][task.start] = fit_start(data, with_start(candidate_explore_options[q], candidate_starts[q][task.start]));
      if (--starts_left[q] != 0 || cancelled()) continue;
      KineticsCandidate& cand = explored[q];
      cand.kinetics = forms[q];
      for (StartFit& f : done[q])
        if (f.input_error)
          bad_options[q] = f.input_error;  // rethrown after the join
        else
          keep_best(std::move(f), cand);
      if (bad_options[q]) continue;
      refine(data, candidate_fit_options[q], cand);
      if (!cancelled()) candidate_done(cand);
    }
  };
  {
    const std::size_t workers = std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, tasks.size());
    std::vector<std::thread> threads;
    for (std::size_t w = 1; w < workers; ++w) threads.emplace_back(work);
    work();
    for (std::thread& thread : threads) thread.join();
  }
  throw_if_cancelled();
  for (std::size_t q = 0; q < forms.size(); ++q) {
    if (bad_options[q]) std::rethrow_exception(bad_options[q]);
    out.candidates.push_back(std::move(explored[q]));
  }

  // First order once more from each candidate's optimum (its own parameter dropped): the verdict
  // compares optima, and a candidate that reached a lower first-order basin through its extra
  // parameter must not count as evidence against first order.
  {
    std::vector<std::map<std::string, double>> starts;
    const FitProblem probe(data, first_options);
    for (std::size_t c = 1; c < out.candidates.size(); ++c) {
      if (!out.candidates[c].fitted) continue;
      std::map<std::string, double> s;
      for (const ParameterEstimate& p : out.candidates[c].result.parameters) {
        const std::size_t index = probe.model().index_of(p.name);
        if (p.fixed || index >= probe.parameters().size()) continue;
        const Parameter& q = probe.parameters()[index];
        s[p.name] = std::clamp(p.value, q.lower, q.upper);
      }
      starts.push_back(std::move(s));
    }
    FitOptions again = first_options;
    again.latin_hypercube_starts = 0;
    fit_best(data, again, starts, out.candidates.front());
    // The first-order optimum (lower, when found that way) is the parent of every candidate: a
    // candidate above it starts once more from it, so that no nested candidate ends above its parent
    // (also after the refit at the tolerances asked for: the parent start, explored at looser ones,
    // can have lost to another start by that integration's noise).
    {
      std::map<std::string, double> at_new;
      for (const ParameterEstimate& p : out.candidates.front().result.parameters)
        if (!p.fixed) at_new[p.name] = p.value;
      for (std::size_t c = 1; c < out.candidates.size(); ++c) {
        KineticsCandidate& cand = out.candidates[c];
        if (cand.fitted && cand.result.cost <= out.candidates.front().result.cost) continue;
        const FitOptions o = candidate_options(with_cancel, cand.kinetics);
        fit_best(data, o, {parent_start(data, o, at_new)}, cand);
      }
    }
  }
  throw_if_cancelled();

  double lowest = std::numeric_limits<double>::infinity();
  for (std::size_t c = 0; c < out.candidates.size(); ++c)
    if (out.candidates[c].fitted && out.candidates[c].result.aic < lowest) {
      lowest = out.candidates[c].result.aic;
      out.preferred = c;
    }
  const double first_aic = out.candidates.front().result.aic;
  for (KineticsCandidate& c : out.candidates) {
    c.delta_aic = c.fitted ? c.result.aic - lowest : kNaN;
    if (c.kinetics != &first_order_kinetics() && c.fitted && c.result.aic < first_aic - comparison.rejection_margin)
      out.first_order_rejected = true;
  }
  for (KineticsCandidate& c : out.candidates)
    if (c.fitted) flag(c, options, data);
  choose_reported(out);
  out.reported_options = candidate_options(options, out.reported_candidate().kinetics);
  out.reported_options.profile_intervals = options.profile_intervals;
  if (options.profile_intervals) {
    const auto clock = std::chrono::steady_clock::now();
    add_profile_intervals(data, out.reported_options, out.candidates[out.reported].result);
    out.candidates[out.reported].result.profile_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - clock).count();
  }

  // The top-size disappearance, measured and per fitted candidate.
  const double m1_feed = data.mass_fraction[0][0];
  for (std::size_t t = 0; t < data.times_s.size(); ++t) {
    out.measured_times_s.push_back(data.times_s[t]);
    out.measured_top_size_log_ratio.push_back(top_log_ratio(data.mass_fraction[t][0], m1_feed));
  }
  top_size_curvature_test(out);
  const double t0 = data.times_s.front(), t1 = data.times_s.back();
  const std::size_t points = std::max<std::size_t>(comparison.curve_points, 2);
  std::vector<double> times;
  for (std::size_t q = 0; q < points; ++q)
    times.push_back(t0 + (t1 - t0) * static_cast<double>(q) / static_cast<double>(points - 1));
  for (KineticsCandidate& c : out.candidates) {
    if (!c.fitted) continue;
    const FitProblem problem(data, candidate_options(options, c.kinetics));
    std::vector<double> values;
    for (const ParameterEstimate& p : c.result.parameters) values.push_back(p.value);
    const auto predicted = problem.predict(values, times);
    c.curve_times_s = times;
    for (const auto& row : predicted) c.top_size_log_ratio.push_back(top_log_ratio(row[0], predicted.front()[0]));
  }
  return out;
}

std::string kinetics_csv(const KineticsComparison& comparison) {
  auto num = [](double v) { return std::isfinite(v) ? csv_number(v) : std::string("nan"); };
  std::string out = "kinetics,free_parameters,cost,aic,bic,r2,delta_aic,flags\n";
  // Flags are words separated by "; ", quoted: a field holds commas ("on bounds: mu_um, lambda").
  auto quoted = [](const std::string& text) { return text.empty() ? std::string() : "\"" + text + "\""; };
  for (const KineticsCandidate& c : comparison.candidates) {
    const FitResult& r = c.result;
    if (c.fitted)
      out += fmt::format("{},{},{},{},{},{},{},{}\n", KineticsFormToString(c.kinetics), r.free_index.size(), num(r.cost),
                         num(r.aic), num(r.bic), num(r.r_squared), num(c.delta_aic), quoted(c.flags));
    else
      out += fmt::format("{},nan,nan,nan,nan,nan,nan,\"not fitted\"\n", KineticsFormToString(c.kinetics));
  }
  return out;
}

}  // namespace millpbm::estimation
