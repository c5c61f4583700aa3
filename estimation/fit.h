// Least-squares estimation of PBM parameters from measured PSDs with Ceres (docs/science.md §8):
// residuals per sieve class and measured time (the model grid aggregated onto the sieve grid),
// weighted by the error model, Jacobians from CVODES forward sensitivities (or Ceres numeric
// differentiation for checking), Latin-hypercube multistart, and the uncertainty at the optimum.
#pragma once

#include <atomic>
#include <cstddef>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "estimation/parametrised_model.h"
#include "estimation/psd_data.h"
#include "estimation/sensitivities.h"

namespace millpbm::estimation {

// One start of a multistart fit.
struct StartSummary {
  std::vector<double> start;  // free parameters, file units
  std::vector<double> end;    // where Ceres stopped, file units
  double final_cost = 0.0;
  int iterations = 0;
  bool usable = false;     // Ceres reported a usable solution
  bool converged = false;  // ... and convergence
  double seconds = 0.0;
  std::string message;
};

// How the fit's Jacobian is computed.
enum class JacobianType {
  kSensitivities,  // CVODES forward sensitivities (estimation/sensitivities.h): exact, the default
  kNumeric,        // Ceres central differences of the forward solve, for checking
};
// How the model and its sensitivities are solved at each evaluation.
enum class ForwardSolverType {
  kAuto,   // the closed form where it applies and is well conditioned (estimation/exact_sensitivities.h:
           // first-order kinetics, constant rates, up to kExactSensitivityMaxClasses classes), CVODES
           // otherwise: the default
  kCvode,  // CVODES forward sensitivities at every evaluation (estimation/sensitivities.h), for checking
};
// The robust loss ρ(r²) of the weighted residuals (Ceres' loss functions), with FitOptions::loss_scale.
enum class LossType { kNone, kHuber, kCauchy, kSoftL1 };

// The names of the command line and fit.h5 ("sensitivities", "numeric"; "none", "huber",
// "cauchy", "soft_l1"). StringTo... returns false, leaving *type unchanged, for a name it does not
// know. (KineticsForm's are beside it, in parametrised_model.h.)
const char* JacobianTypeToString(JacobianType type);
bool StringToJacobianType(std::string_view value, JacobianType* type);
const char* ForwardSolverTypeToString(ForwardSolverType type);  // "auto", "cvode"
bool StringToForwardSolverType(std::string_view value, ForwardSolverType* type);
const char* LossTypeToString(LossType type);
bool StringToLossType(std::string_view value, LossType* type);

struct FitOptions {
  // Returns false, with a sentence naming the option in *error, when a value is out of its range
  // (fit() throws it as an InputError before any work). Names and bounds of parameters are
  // checked against the model when the problem is built (FitProblem).
  bool Validate(std::string* error) const;

  // The model (estimation/parametrised_model.h): "austin" (default), "free-k", "vogel-peukert",
  // "free-b". A name, not an enum: the parameters it has come from the registry by model name.
  std::string model = "austin";
  // Parameters held at a value (name -> value, in the unit of params.csv); all others are fitted.
  // Default: none (δ is held at 0 by the registry unless freed).
  std::map<std::string, double> fixed;
  // Parameters to free that the registry fixes by default (delta). Default: none.
  std::vector<std::string> freed;
  // Starting values and bounds overriding the registry's defaults (name -> value; name ->
  // [lower, upper], lower < upper, positive for a log-scaled parameter). Default: none.
  std::map<std::string, double> start;
  std::map<std::string, std::pair<double, double>> bounds;
  // Model classes per sieve class (each sieve class split geometrically; the pan stays one
  // class). Default 1: the model runs on the sieve grid. At least 1.
  std::size_t refine = 1;
  // The non-first-order factor κ(F) and the size at or below which mass counts in F. Default:
  // first order; reference 0 means the finest sieve edge above the pan.
  KineticsForm kinetics = &first_order_kinetics();
  double kinetics_reference_m = 0.0;
  ImpactSpectrum spectrum;  // vogel-peukert only: the DEM side of the rates (estimation/dem_spectra.h)
  // Warnings the caller found in the inputs (e.g. spectra extended to classes the DEM did not
  // simulate); fit() reports them with its own. Default: none.
  std::vector<std::string> input_warnings;
  // Default: the exact sensitivity Jacobian.
  JacobianType jacobian = JacobianType::kSensitivities;
  // Error model when the file gives no sd columns: sd = sqrt(absolute² + (relative·value)²), with
  // value floored at 1e-4 for a relative-only model; both 0 (the default) means unweighted
  // residuals (sd = 1). Each >= 0.
  double relative_error = 0.0;
  double absolute_error = 0.0;
  // Robust loss, applied to each weighted residual (ρ(r_o²)), and its scale in weighted-residual
  // units (> 0). Default: none (least squares), 1. Needs the sensitivity Jacobian.
  LossType loss = LossType::kNone;
  double loss_scale = 1.0;
  // Latin-hypercube starts in addition to the default start, seeded by `seed`. Default 0: the
  // default start only; seed 1.
  std::size_t latin_hypercube_starts = 0;
  unsigned seed = 1;
  // Called after each start (1-based index, count): progress for long multistart fits. Default: none.
  std::function<void(std::size_t index, std::size_t count, const StartSummary&)> on_start_done;
  // Set (e.g. by a SIGINT handler): the optimiser stops at its next iteration and the start counts as
  // failed. Default: none.
  const std::atomic<bool>* cancel = nullptr;
  // Austin–Luckie BII starting values for Φ, γ (and B_i1 for free-b) when the feed is mono-size
  // (>= 99.9 % in class 1). Default: on.
  bool austin_luckie_start = true;
  // free-k: start from a power-law fit (austin with Λ = 0, 5 parameters) to the same data, whose
  // k_i and B are a far better start for the many-parameter fit than the one-class estimate; falls
  // back to that if it fails. Default: on.
  bool austin_start_for_free_k = true;
  // Non-first-order kinetics: start from the first-order fit of the same model (κ = 1 is c = 0)
  // with kinetics_c at its default start. From the one-class start alone, the fit can slide to
  // c = 0 with the other parameters on their bounds (noise-free c = 2 data ended at R² 0.98).
  // Default: on.
  bool first_order_start_for_kinetics = true;
  // Integration of the model and its sensitivities (tolerances > 0). Default: rtol 1e-9, atol
  // 1e-13, and the state alone steers the steps (sensitivity_error_control false: the state meets
  // the tolerances on its own; sensitivities within ~1e-6 relative of the error-controlled ones
  // at rtol 1e-8); --sensitivity-error-control turns it back on.
  // Closed form where it applies (default), or CVODES always. The tolerances below are CVODES'.
  ForwardSolverType forward_solver = ForwardSolverType::kAuto;
  SensitivityOptions integration = [] {
    SensitivityOptions s;
    s.sensitivity_error_control = false;
    return s;
  }();
  // Ceres' stopping rules, per start (each > 0): stop after max_iterations Levenberg–Marquardt
  // iterations; when |Δcost| < function_tolerance · cost; when the largest component of the
  // projected gradient is below gradient_tolerance; when the step is below
  // parameter_tolerance · (|x| + parameter_tolerance). Defaults 200, 1e-10, 1e-10, 1e-8: tighter
  // than SciPy's 1e-8 on purpose; on noisy data the last iterations are cheap and settle the
  // intervals.
  int max_iterations = 200;
  double function_tolerance = 1e-10;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // A direction of the scaled Jacobian whose singular value is below this fraction of the largest
  // is numerically undeterminable even with perfect data. Default 1e-7; in (0, 1).
  double singular_value_floor = 1e-7;
  // Profile-likelihood intervals of every fitted parameter and every k_i
  // (estimation/profile_likelihood.h) beside the Wald intervals. Default: on; the fits that only
  // give starting values or compete as candidates turn it off.
  bool profile_intervals = true;
  // The Wald intervals (parameters, k_i, the model's band) from the sandwich covariance (HC3),
  // which takes the scatter from each residual rather than from one s²: robust to an error model
  // that is wrong in shape and to a model that misses the data. Default off (s²(JᵀJ)⁻¹).
  bool robust_covariance = false;
};

struct ParameterEstimate {
  std::string name, unit;
  double value = 0.0;
  double std_error = 0.0;  // NaN when the parameter is not identifiable or fixed
  // Wald, from the covariance, cut to the bounds: the true value lies inside them, so the cut loses
  // no coverage, and an interval past a bound (Φ below 0) is not something the model can mean. A
  // cut side is flagged "Wald cut at lower bound" / "Wald cut at upper bound".
  double ci95_low = 0.0, ci95_high = 0.0;
  // The bounds the fit searched within (--bound, or the model's declared range), in `unit`.
  double lower_bound = std::numeric_limits<double>::quiet_NaN();
  double upper_bound = std::numeric_limits<double>::quiet_NaN();
  // The 95 % profile-likelihood interval (estimation/profile_likelihood.h): inside the bounds by
  // construction; NaN on a side where the profile does not rise to the threshold inside them
  // (open-ended), or where no profile was computed.
  double profile_low = std::numeric_limits<double>::quiet_NaN();
  double profile_high = std::numeric_limits<double>::quiet_NaN();
  // ";"-separated words, empty when nothing is to be said: "at lower bound", "at upper bound",
  // "not identifiable" (open on both sides), "open below", "open above", "lower cost found", "fixed",
  // "Wald cut at lower bound", "Wald cut at upper bound".
  std::string flags;
  std::string profile_flags;  // the profile's own part of `flags`
  bool fixed = false;
  bool identifiable = true;
  // Whether `flags` holds `flag` as one of its words ("at upper bound" is not "Wald cut at upper bound").
  bool has_flag(std::string_view flag) const;
};


// Below this χ² p-value the residuals are said to exceed the stated error (FitResult::chi_square_p):
// one in a thousand fits of a right model with a right error model is warned about.
inline constexpr double kLackOfFitP = 1e-3;

struct FitResult {
  std::string model;
  std::vector<ParameterEstimate> parameters;  // all, fixed ones included, in model order
  std::vector<std::size_t> free_index;        // indices of the fitted ones
  // Covariance and correlation of the fitted parameters (file units, delta method for log-scaled
  // ones), row-major free × free; NaN rows for non-identifiable parameters.
  std::vector<double> covariance, correlation;
  std::vector<double> singular_values;        // of the column-scaled weighted Jacobian, descending
  std::vector<std::string> non_identifiable;  // sentences naming parameters or combinations
  std::vector<std::string> warnings;
  // Data and model on the sieve grid: [time][class]; residual = (measured − model)/sd (NaN if no data).
  std::vector<double> times_s;
  std::vector<double> sieve_upper_edges_m;
  std::vector<std::vector<double>> measured, predicted, weighted_residual, std_dev;
  // The model's 95 % interval at every measured point (delta method: var = g Σ gᵀ with g the
  // sensitivity of the prediction to the free parameters; Student t); NaN where nothing was measured.
  std::vector<std::vector<double>> predicted_ci95_low, predicted_ci95_high;
  // Fitted rates per model class with 95 % intervals (delta method on ln k), and why an interval
  // is NaN ("Wald not determined (moves with beta)": k_i moves along a direction the data do not
  // see), empty otherwise.
  std::vector<double> model_upper_edges_m, rate_per_min, rate_ci95_low_per_min, rate_ci95_high_per_min;
  std::vector<std::string> rate_wald_flags;
  // ... and their 95 % profile-likelihood intervals (NaN where open-ended or not computed), with flags.
  std::vector<double> rate_profile_low_per_min, rate_profile_high_per_min;
  std::vector<std::string> rate_profile_flags;
  std::size_t profile_evaluations = 0;  // model evaluations the profiles took
  // A profile point below the optimum's cost (NaN/empty if none): fit() restarts from it.
  double profile_lower_cost = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> profile_lower_values;  // all parameters, file units
  std::size_t profile_restarts = 0;          // restarts of the fit from such a point
  double profile_seconds = 0.0;
  // The fitted cumulative breakage function of the coarsest class, B_i1 per model class (1 for
  // classes 1 and 2, docs/science.md §4), for the report's breakage chart.
  std::vector<double> breakage_cumulative_of_class_1;
  std::size_t observations = 0, degrees_of_freedom = 0;
  double cost = 0.0;               // ½ Σ r² (weighted), Ceres' convention
  double residual_variance = 0.0;  // Σ r² / dof
  // With an error model given (sd columns, --relative-error, --absolute-error) and no robust loss:
  // χ² = Σ r² and its upper-tail probability on degrees_of_freedom, P(χ²_dof ≥ χ²). A small p says
  // the residuals exceed the stated error: the error model is too small or the model misses the
  // data. NaN without an error model (σ is then estimated from the residuals, so χ²/dof = 1).
  double chi_square = std::numeric_limits<double>::quiet_NaN();
  double chi_square_p = std::numeric_limits<double>::quiet_NaN();
  bool residuals_exceed_error() const { return chi_square_p < kLackOfFitP; }  // false when NaN
  // k_fit.csv's flags of model class i: why its Wald interval is NaN, then the profile's words.
  std::string rate_flags(std::size_t i) const;
  // Without an error model: the slope of ln|e| against ln(fitted value) (0: a common σ, 1: a
  // relative scatter), and where it is above 0.5 the relative error the residuals show (a warning
  // suggests it as --relative-error); NaN otherwise.
  double scatter_slope = std::numeric_limits<double>::quiet_NaN();
  double suggested_relative_error = std::numeric_limits<double>::quiet_NaN();
  // The error model in words (always stated): the file's sd columns, --relative-error /
  // --absolute-error, or, with neither, one common σ for every value estimated from the residuals
  // (σ̂ = √(Σ e²/dof), mass fraction); then the covariance's scaling by s² = residual_variance.
  std::string error_model;
  bool error_model_estimated = false;  // no error model was given: σ̂ is the error model
  double rmse = 0.0;               // of the unweighted residuals, mass fraction
  double r_squared = 0.0, aic = 0.0, bic = 0.0;
  int iterations = 0;
  std::string termination;  // why Ceres stopped, in words
  bool converged = false;
  std::vector<StartSummary> starts;
  double seconds = 0.0;         // the whole fit(): starts, Ceres, covariance, SVD, predictions
  double solver_seconds = 0.0;  // ceres::Solve alone, summed over the starts (what SciPy's least_squares is)
  double start_fit_seconds = 0.0;  // the fit that gives the start (free-k, non-first-order), 0 if none
  std::string start_fit;           // what that fit was: "power-law", "first-order"; empty if none
  std::size_t starts_at_best = 0;  // starts whose final cost is within 1e-6 (relative) of the best
  std::string jacobian;            // JacobianTypeToString of the option used
  // Forward solves of the whole fit (every start, the covariance and the report's curves): in
  // closed form, and integrated by CVODES (non-first-order kinetics, time-variant rates, repeated or
  // ill-conditioned rates, --solver cvode).
  std::size_t forward_solves_closed_form = 0, forward_solves_integrated = 0;
};

// The least-squares problem itself, for fits and for checks of its Jacobian.
class FitProblem {
 public:
  // Throws InputError when the options do not fit the data (unknown parameter, bad bounds, ...).
  FitProblem(const MeasuredPsd& data, const FitOptions& options);
  ~FitProblem();

  const ParametrisedModel& model() const;
  // All parameters with their start values and bounds after --fix/--start/--bound.
  const std::vector<Parameter>& parameters() const;
  const std::vector<std::size_t>& free_index() const;
  std::size_t residual_count() const;
  // The standard deviation of each residual's measured value, in residual order.
  std::vector<double> residual_sd() const;
  // Internal coordinates of the free parameters (ln of the value for log-scaled ones).
  std::vector<double> to_internal(const std::vector<double>& all_values) const;
  std::vector<double> to_values(const std::vector<double>& internal) const;  // all parameters
  // Residuals (measured − model)/sd and, when jacobian is not null, ∂r/∂internal (row-major,
  // residuals × free) from the sensitivities. Returns false if the model cannot be evaluated there.
  bool evaluate(const std::vector<double>& internal, std::vector<double>& residuals,
                std::vector<double>* jacobian) const;
  // Compute the Jacobian at every evaluation and keep the last one, so that the Jacobian Ceres asks
  // for at an accepted point costs nothing (fit() turns it on with the sensitivity Jacobian).
  void reuse_jacobians(bool on);
  // Forward solves so far: {closed form, integrated}.
  std::pair<std::size_t, std::size_t> forward_solve_counts() const;
  // Model mass fractions on the sieve grid at the data times.
  std::vector<std::vector<double>> predict(const std::vector<double>& all_values) const;
  // ... and at other times (non-decreasing, from the feed's time): the curves of a report.
  std::vector<std::vector<double>> predict(const std::vector<double>& all_values,
                                           const std::vector<double>& times_s) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// The model grid's upper edges for data on a sieve grid with `refine` model classes per sieve class.
std::vector<double> model_grid_edges(const MeasuredPsd& data, std::size_t refine);

// Fits, then computes the uncertainty and goodness of fit. Throws InputError for bad options and
// std::runtime_error when no start gives a usable solution.
FitResult fit(const MeasuredPsd& data, const FitOptions& options);

}  // namespace millpbm::estimation
