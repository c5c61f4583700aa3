// First-order diagnosis (estimation/README.md "Comparing kinetics"): the same model fitted with every
// kinetics candidate — first-order, cushioning, power, distributed-strength, two-population — from
// several starts each, compared by AIC. First-order kinetics is rejected when another candidate's AIC is lower by
// more than KineticsComparisonOptions::rejection_margin (10), and consistent with the data otherwise.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "estimation/fit.h"
#include "estimation/parametrised_model.h"
#include "estimation/psd_data.h"

namespace millpbm::estimation {

struct KineticsCandidate;

struct KineticsComparisonOptions {
  // AIC difference beyond which first order is rejected. Default 10: for one extra parameter a
  // likelihood-ratio statistic above 12, p ≈ 5e-4 under first order (Burnham & Anderson's
  // "essentially no support" for the worse model).
  double rejection_margin = 10.0;
  // Starting values of each candidate's own parameter, tried from the first-order optimum (the other
  // parameters there) and, once more, from the registry's default start of every parameter. From the
  // first-order optimum alone a fit can stay at c = 0 (a saddle for power, a flat valley for cv).
  std::vector<double> cushioning_starts{0.5, 2.0, 8.0};
  std::vector<double> power_starts{0.3, 1.0, 3.0};
  std::vector<double> distributed_strength_starts{0.3, 0.7, 1.2};
  // Two populations: (f, r) pairs, from the first-order optimum with its rates scaled so that the
  // initial rate f k + (1 − f) r k stays the first-order one. r = 1 is the first-order optimum
  // itself (f has no effect there), so the candidate never ends above first order's cost.
  std::vector<std::pair<double, double>> two_population_starts{{0.5, 0.05}, {0.3, 0.2}, {0.7, 0.02}, {0.5, 1.0}};
  // Points of the fitted top-size curves in the report, from the first to the last measured time.
  std::size_t curve_points = 60;
  // Called as each candidate's starts are all done (first order first, then in the order they
  // finish), with how many are done, of how many, and the candidate (its best start so far: the
  // cross-check from the other optima may still lower first order's cost). Called from the worker
  // threads, one call at a time. Default: none.
  std::function<void(std::size_t done, std::size_t count, const KineticsCandidate&)> on_candidate_done;
  // Set (e.g. by a SIGINT handler): no further start begins, the running ones stop at their next
  // iteration, and compare_kinetics throws KineticsComparisonInterrupted. Default: none.
  const std::atomic<bool>* cancel = nullptr;
};

struct KineticsCandidate {
  KineticsForm kinetics = &first_order_kinetics();
  bool fitted = false;  // false: no start gave a usable solution (`failure` says why)
  std::string failure;
  FitResult result;        // the best of its starts
  std::size_t fits = 0;    // starts tried
  double seconds = 0.0;    // wall time of all its fits
  double delta_aic = 0.0;  // AIC − the lowest AIC among the fitted candidates
  // ln m_1(t)/m_1(0) of the fitted model (the top sieve class) on curve_times_s.
  std::vector<double> curve_times_s, top_size_log_ratio;
  // Why the candidate may not describe the data, ";"-separated, empty when nothing is wrong
  // (estimation/README.md "Comparing kinetics", flags): "kinetics_c on its upper bound", "kinetics_c
  // on its lower bound (first order)", "on bounds: mu_um, lambda", "structured residuals (runs z = −3.4)",
  // "misses the top size (|r|/s = 4.1 at 0.33 min)".
  std::string flags;
  // The same, split: what speaks against the kinetics (its own parameter on a bound, structured
  // residuals, the top size missed) and the selection or breakage parameters on a bound
  // ("on bounds: ..."), which every candidate shares the same model for. Only the first decides
  // whether a candidate describes the data; the second is said beside it.
  std::string kinetics_flags;
  std::vector<std::string> base_on_bounds;
  // The runs test's z over the signs of the weighted residuals, class by class in time order
  // (too few runs: a curve missed systematically), and the largest |r|/s of the top size.
  double runs_z = 0.0, top_size_max_residual = 0.0;
  // The same runs test time by time, in size order (a size distribution's shape missed).
  double runs_z_sizes = 0.0;
};

// The top-size curvature test's level (KineticsComparison::top_size_curvature_p): below it the
// verdict says where the top size alone disagrees with the comparison.
inline constexpr double kTopSizeCurvatureP = 0.01;

struct KineticsComparison {
  // first-order, cushioning, power, distributed-strength, two-population
  std::vector<KineticsCandidate> candidates;
  std::size_t preferred = 0;                  // the fitted candidate with the lowest AIC
  // The candidate whose outputs (params.csv, k_fit.csv, psd_fit.csv, fit.h5, the report) are written:
  // first order while the data do not reject it and it has no kinetics flags (the simplest model
  // they allow); otherwise the lowest AIC without kinetics flags; when every candidate has them,
  // first order again unless rejected, else the lowest AIC. `reported_because` says which rule
  // chose it, in words.
  std::size_t reported = 0;
  std::string reported_because;
  bool first_order_rejected = false;
  double rejection_margin = 10.0;
  // ln m_1(t)/m_1(0) of the data (NaN where m_1(t) is not positive or not measured).
  std::vector<double> measured_times_s, measured_top_size_log_ratio;
  // The top size on its own, the classic first-order test: ln m_1(t)/m_1(0) = −k t + c t², weighted
  // by (m_1/sd)² of the reported fit's error model, σ from the residuals; t = ĉ/se(ĉ) on n − 2
  // degrees of freedom and its two-sided p (NaN with fewer than four measured times). c > 0: the
  // top size slows down (cushioning, a resistant fraction); c < 0: it speeds up.
  double top_size_curvature = std::numeric_limits<double>::quiet_NaN();
  double top_size_curvature_t = std::numeric_limits<double>::quiet_NaN();
  double top_size_curvature_p = std::numeric_limits<double>::quiet_NaN();
  std::size_t top_size_curvature_dof = 0;
  // The options the reported candidate was fitted with (its params.csv and report use them).
  FitOptions reported_options;

  const KineticsCandidate& best() const { return candidates[preferred]; }
  const KineticsCandidate& reported_candidate() const { return candidates[reported]; }
  // The verdict in words a process engineer can act on, e.g. "first-order kinetics: REJECTED
  // (power AIC lower by 35.2; rejected when lower by more than 10); no candidate describes the
  // data: the best, power, has kinetics_c on its upper bound".
  std::string verdict() const;
  // verdict() is these two joined: the verdict on the fits, and the notes that qualify it (the top
  // size alone disagreeing with the comparison; no error model while the residuals grow with the
  // value), each a clause without the leading "; ". The report sets the notes under the verdict.
  std::string verdict_on_the_fits() const;
  std::vector<std::string> verdict_notes() const;
  // True when the preferred candidate carries kinetics flags: it is named the best, but not a description.
  bool preferred_is_flagged() const { return !best().kinetics_flags.empty(); }
};

// Thrown by compare_kinetics when KineticsComparisonOptions::cancel was set: the candidates whose
// starts were all done by then, in the order they finished.
struct KineticsComparisonInterrupted : std::runtime_error {
  explicit KineticsComparisonInterrupted(std::vector<KineticsCandidate> done)
      : std::runtime_error("the kinetics comparison was interrupted"), finished(std::move(done)) {}
  std::vector<KineticsCandidate> finished;
};

// Fits every candidate to `data` with `options` (model, error model, bounds; options.kinetics is
// ignored, and entries of fixed/start/bounds naming another candidate's parameter are dropped for
// the candidates without it). Throws InputError for bad options and std::runtime_error when the
// first-order fit itself fails.
KineticsComparison compare_kinetics(const MeasuredPsd& data, const FitOptions& options,
                                    const KineticsComparisonOptions& comparison = {});

// The text of kinetics.csv: exactly kinetics,free_parameters,cost,aic,bic,r2,delta_aic,flags, one row
// per candidate (nan for a candidate that could not be fitted; flags as KineticsCandidate::flags).
std::string kinetics_csv(const KineticsComparison& comparison);

}  // namespace millpbm::estimation
