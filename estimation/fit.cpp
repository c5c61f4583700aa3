#include "estimation/fit.h"

#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <fmt/format.h>

#include <boost/math/distributions/chi_squared.hpp>
#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <optional>
#include <limits>
#include <numeric>
#include <random>
#include <string_view>
#include <tuple>

#include "estimation/exact_sensitivities.h"
#include "estimation/profile_likelihood.h"
#include "estimation/subclass_sensitivities.h"
#include "estimation/student_t.h"
#include "src/common/input_error.h"
#include "src/common/units.h"
#include "src/pbm/parameters.h"

namespace millpbm::estimation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
// With a relative error model, a class with (almost) nothing in it would get an infinite weight;
// below this mass fraction the error is taken as absolute.
constexpr double kRelativeErrorFloor = 1e-4;

std::vector<double> refine_edges(const std::vector<double>& sieve_upper_m, std::size_t refine) {
  std::vector<double> out;
  const std::size_t n = sieve_upper_m.size();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    const double ratio = sieve_upper_m[i] / sieve_upper_m[i + 1];
    for (std::size_t s = 0; s < refine; ++s)
      out.push_back(sieve_upper_m[i] / std::pow(ratio, static_cast<double>(s) / static_cast<double>(refine)));
  }
  out.push_back(sieve_upper_m.back());  // the pan stays one class
  return out;
}

struct Observation {
  std::size_t time;   // index into data.times_s (>= 1)
  std::size_t sieve;  // sieve class
  double value, sd;
};

}  // namespace

struct FitProblem::Impl {
  MeasuredPsd data;
  FitOptions options;
  std::unique_ptr<ParametrisedModel> model;
  std::vector<Parameter> parameters;
  std::vector<std::size_t> free;
  std::vector<std::pair<std::size_t, std::size_t>> sieve_range;  // model classes [first, last) per sieve class
  std::vector<double> feed;                                      // on the model grid
  std::vector<Observation> observations;
  bool mono_size_feed = false;
  // The last two evaluations: Ceres evaluates the cost at a candidate and, once it is accepted,
  // the Jacobian at the same point; the covariance and the report evaluate the optimum again, which
  // may be the point before a last rejected candidate. With `always_sensitivities` the first
  // evaluation computes the Jacobian too and the others reuse it.
  struct CacheEntry {
    std::vector<double> x, r, jac;
    std::vector<std::vector<double>> predicted;  // [time][sieve class], for the report
    bool ok = false, has_jac = false;
  };
  mutable CacheEntry cache[2];
  mutable std::size_t cache_next = 0;
  bool always_sensitivities = false;

  bool evaluate(const std::vector<double>& internal, std::vector<double>& r, std::vector<double>* jac) const {
    for (const CacheEntry& c : cache)
      if (!c.x.empty() && internal == c.x && (c.has_jac || !jac)) {
        r = c.r;
        if (jac) *jac = c.jac;
        return c.ok;
      }
    std::vector<double> own_jac;
    std::vector<double>* j = jac ? jac : (always_sensitivities ? &own_jac : nullptr);
    CacheEntry& c = cache[cache_next];
    cache_next = 1 - cache_next;
    const bool ok = evaluate_uncached(internal, r, j, &c.predicted);
    c.x = internal;
    c.ok = ok;
    c.r = r;
    c.has_jac = j != nullptr;
    if (j) c.jac = *j;
    return ok;
  }

  bool evaluate_uncached(const std::vector<double>& internal, std::vector<double>& r, std::vector<double>* jac,
                         std::vector<std::vector<double>>* predicted = nullptr) const {
    const std::vector<double> values = to_values(internal);
    ModelInstance instance;
    try {
      instance = model->instantiate(values);
    } catch (const std::invalid_argument&) {
      return false;
    }
    const std::size_t nf = free.size();
    std::vector<double> chain(nf);
    for (std::size_t k = 0; k < nf; ++k) chain[k] = parameters[free[k]].log_scale ? values[free[k]] : 1.0;
    SensitivityTrajectory traj;
    try {
      traj = forward(instance, data.times_s, jac != nullptr, chain);
    } catch (const std::runtime_error&) {
      return false;
    }
    if (predicted) *predicted = to_sieve_grid(traj.mass_fraction);
    r.assign(observations.size(), 0.0);
    if (jac) jac->assign(observations.size() * nf, 0.0);
    for (std::size_t o = 0; o < observations.size(); ++o) {
      const Observation& ob = observations[o];
      const auto [first, last] = sieve_range[ob.sieve];
      double pred = 0.0;
      for (std::size_t i = first; i < last; ++i) pred += traj.mass_fraction[ob.time][i];
      r[o] = (ob.value - pred) / ob.sd;
      if (!std::isfinite(r[o])) return false;
      if (jac)
        for (std::size_t k = 0; k < nf; ++k) {
          double s = 0.0;
          for (std::size_t i = first; i < last; ++i) s += traj.sensitivity[ob.time][k][i];
          (*jac)[o * nf + k] = -s / ob.sd;
        }
    }
    return true;
  }

  // The model at times_s and, with `sensitivities`, ∂m/∂θ of every free parameter (each scaled by
  // `chain`): in closed form where it applies (estimation/exact_sensitivities.h), integrated by CVODES
  // otherwise, the sensitivities of every free parameter in one call (SensitivityKernel; a
  // distributed strength or two populations: SubClassSensitivityKernel,
  // estimation/subclass_sensitivities.h). Throws
  // std::runtime_error when CVODES fails.
  SensitivityTrajectory forward(const ModelInstance& instance, std::span<const double> times_s, bool sensitivities,
                                const std::vector<double>& chain) const {
    const std::size_t nf = sensitivities ? free.size() : 0;
    if (instance.model->kinetics().distributed_strength()) {  // exact sensitivities with sub-classes
      ++integrated_solves;
      return solve_subclass_sensitivities(instance, std::span<const std::size_t>(free.data(), nf),
                                          std::span<const double>(chain.data(), nf), feed, times_s,
                                          options.integration);
    }
    if (options.forward_solver == ForwardSolverType::kAuto) {
      const std::span<const std::size_t> params(free.data(), nf);
      if (auto exact = exact_sensitivities(instance, params, std::span<const double>(chain.data(), nf), feed, times_s)) {
        ++closed_form_solves;
        return std::move(*exact);
      }
    }
    ++integrated_solves;
    std::optional<SensitivityKernel> kernel;
    SensitivityTerms terms;
    if (nf > 0) terms = kernel.emplace(instance, std::vector<std::size_t>(free.begin(), free.end()), chain).terms();
    return solve_with_sensitivities(*instance.model, feed, times_s, nf, terms, options.integration);
  }
  mutable std::size_t closed_form_solves = 0, integrated_solves = 0;

  // Model classes summed onto the sieve classes, per time.
  std::vector<std::vector<double>> to_sieve_grid(const std::vector<std::vector<double>>& model_mass) const {
    std::vector<std::vector<double>> out;
    for (const auto& m : model_mass) {
      std::vector<double> row(data.classes(), 0.0);
      for (std::size_t i = 0; i < row.size(); ++i)
        for (std::size_t j = sieve_range[i].first; j < sieve_range[i].second; ++j) row[i] += m[j];
      out.push_back(std::move(row));
    }
    return out;
  }

  std::vector<double> to_values(const std::vector<double>& internal) const {
    std::vector<double> v(parameters.size());
    for (std::size_t p = 0; p < parameters.size(); ++p) v[p] = parameters[p].value;
    for (std::size_t k = 0; k < free.size(); ++k) {
      const Parameter& p = parameters[free[k]];
      if (!p.log_scale) {
        v[free[k]] = internal[k];
        continue;
      }
      // exp(ln u) can exceed u by an ulp: a point inside the internal box is inside the bounds (a
      // restart from a profile point on μ's upper bound was refused as "outside its bounds").
      const double value = std::exp(internal[k]);
      const bool inside = internal[k] >= std::log(p.lower) && internal[k] <= std::log(p.upper);
      v[free[k]] = inside ? std::clamp(value, p.lower, p.upper) : value;
    }
    return v;
  }
  double to_internal(std::size_t p, double value) const { return parameters[p].log_scale ? std::log(value) : value; }
};

std::vector<double> model_grid_edges(const MeasuredPsd& data, std::size_t refine) {
  return refine_edges(data.upper_edges_m, std::max<std::size_t>(refine, 1));
}

namespace {

// The parameter `name`, or an InputError naming the option and the parameters the model has.
Parameter& parameter_named(const ParametrisedModel& model, std::vector<Parameter>& params, const std::string& name,
                           const char* option) {
  const std::size_t p = model.index_of(name);
  if (p == params.size()) {
    std::vector<std::string> names;
    for (const auto& q : params) names.push_back(q.name);
    throw InputError(fmt::format("{} {}: model {} has no such parameter; it has {}", option, name,
                                 model.definition().model, fmt::join(names, ", ")));
  }
  return params[p];
}

// --free and --bound (before the data-informed start, which clamps to the bounds).
void apply_freed_and_bounds(const ParametrisedModel& model, const FitOptions& options, std::vector<Parameter>& params) {
  for (const auto& name : options.freed) parameter_named(model, params, name, "--free").fixed = false;
  for (const auto& [name, range] : options.bounds) {
    Parameter& p = parameter_named(model, params, name, "--bound");
    if (!(range.first < range.second))
      throw InputError(fmt::format("--bound {}: the lower bound must be below the upper", name));
    if (p.log_scale && range.first <= 0.0)
      throw InputError(fmt::format("--bound {}: a log-scaled parameter needs a positive lower bound", name));
    p.lower = range.first;
    p.upper = range.second;
  }
}

// The coarsest class only loses mass, so k_1 = ln(m_1(0)/m_1(t_1))/t_1 exactly (first order): it
// sets a (austin selection, at the default α, μ, Λ) or every k_i (a rate table, scaled by
// x̄_i/x̄_1, the order of magnitude of a power law with α = 1).
void start_rates_from_coarsest_class(const MeasuredPsd& data, const ParametrisedModel& model,
                                     std::vector<Parameter>& params) {
  const auto& feed = data.mass_fraction[0];
  if (!(feed[0] > 0.0 && data.mass_fraction[1][0] > 0.0 && data.mass_fraction[1][0] < feed[0])) return;
  const double k1_per_min = std::log(feed[0] / data.mass_fraction[1][0]) / units::s_to_minutes(data.times_s[1]);
  if (!std::isfinite(k1_per_min)) return;
  const SizeGrid& grid = model.grid();
  // The Austin form and its power law, by their parameters (the selection's name stays in its table).
  const std::size_t none = params.size();
  if (model.index_of("a_per_min") < none && model.index_of("alpha") < none) {
    // a at the other parameters' starts: k_1 / (the rate with a = 1).
    Parameter& a = parameter_named(model, params, "a_per_min", "start");
    AustinSelectionParams p{1.0, parameter_named(model, params, "alpha", "start").value, 0.0, 0.0};
    if (model.index_of("mu_um") < none && model.index_of("lambda") < none) {
      p.mu_m = units::um_to_m(parameter_named(model, params, "mu_um", "start").value);
      p.lambda = parameter_named(model, params, "lambda", "start").value;
    }
    const double shape = austin_rate(grid.representative_m(0), p).rate_per_s;  // k_1 / a, in any unit of a
    a.value = std::clamp(k1_per_min / shape, a.lower * 1.0001, a.upper * 0.9999);
  } else if (model.fit_model().rates_are_parameters) {
    const std::string& family = selection_declarations("table")[0].name;
    for (Parameter& p : params)
      if (const auto i = family_index(family, p.name))
        p.value = std::clamp(k1_per_min * grid.representative_m(*i - 1) / grid.representative_m(0), p.lower * 1.0001,
                             p.upper * 0.9999);
  }
}

// For a mono-size feed, the Austin–Luckie BII estimate
//   B_i1 ≈ ln[(1 − P_i(0))/(1 − P_i(t_1))] / ln[(1 − P_2(0))/(1 − P_2(t_1))], P_i passing x_i,
// starts free-b's B_i1 (on the sieve grid) and, fitted at its fine end, Φ and γ.
void start_breakage_from_bii(const MeasuredPsd& data, const ParametrisedModel& model, const FitOptions& options,
                             std::vector<Parameter>& params) {
  const std::size_t ns = data.classes();
  auto passing = [&](std::size_t t, std::size_t i) {
    double s = 0.0;
    for (std::size_t l = i; l < ns; ++l) s += std::isnan(data.mass_fraction[t][l]) ? 0.0 : data.mass_fraction[t][l];
    return s;
  };
  const double den = std::log((1.0 - passing(0, 1)) / (1.0 - passing(1, 1)));
  if (model.fit_model().free_breakage && options.refine == 1) {
    // The BII values themselves start the nonparametric B, made non-increasing and positive.
    const std::vector<ParameterSpec> cumulative = breakage_parameters("free", model.grid());  // B_3_1 .. B_n_1
    double previous = 1.0;
    for (std::size_t i = 2; i < ns; ++i) {
      double b = std::log((1.0 - passing(0, i)) / (1.0 - passing(1, i))) / den;
      if (!std::isfinite(b) || b <= 0.0) b = 1e-6 * previous;
      b = std::min(b, previous * (1.0 - 1e-9));
      Parameter& q = parameter_named(model, params, cumulative[i - 2].name, "start");
      q.value = std::clamp(b, q.lower * 1.0001, q.upper * 0.9999);
      previous = q.value;
    }
  }
  std::vector<double> lx, lb;
  for (std::size_t i = 2; i < ns; ++i) {
    const double rho = data.upper_edges_m[i] / data.upper_edges_m[1];
    const double b = std::log((1.0 - passing(0, i)) / (1.0 - passing(1, i))) / den;
    // Only the fine end, where (x_i/x_2)^β is negligible, is a straight line Φ ρ^γ.
    if (rho < 0.3 && b > 0.0 && std::isfinite(b)) {
      lx.push_back(std::log(rho));
      lb.push_back(std::log(b));
    }
  }
  if (lx.size() < 2) return;
  const double mx = std::accumulate(lx.begin(), lx.end(), 0.0) / static_cast<double>(lx.size());
  const double mb = std::accumulate(lb.begin(), lb.end(), 0.0) / static_cast<double>(lb.size());
  double sxx = 0.0, sxb = 0.0;
  for (std::size_t q = 0; q < lx.size(); ++q) {
    sxx += (lx[q] - mx) * (lx[q] - mx);
    sxb += (lx[q] - mx) * (lb[q] - mb);
  }
  const double gamma = sxb / sxx, phi = std::exp(mb - gamma * mx);
  const std::size_t pg = model.index_of("gamma"), pp = model.index_of("phi");
  if (std::isfinite(gamma) && std::isfinite(phi) && pg < params.size() && pp < params.size()) {
    params[pg].value = std::clamp(gamma, 0.2, 2.5);
    params[pp].value = std::clamp(phi, 0.05, 0.95);
  }
}

// --start and --fix, then the checks of every value; returns the free parameters' indices.
std::vector<std::size_t> apply_start_and_fixed(const ParametrisedModel& model, const FitOptions& options,
                                               std::vector<Parameter>& params) {
  for (const auto& [name, value] : options.start) parameter_named(model, params, name, "--start").value = value;
  for (const auto& [name, value] : options.fixed) {
    Parameter& p = parameter_named(model, params, name, "--fix");
    p.value = value;
    p.fixed = true;
  }
  std::vector<std::size_t> free;
  for (std::size_t p = 0; p < params.size(); ++p) {
    const Parameter& q = params[p];
    if (!std::isfinite(q.value) || (q.log_scale && q.value <= 0.0))
      throw InputError(fmt::format("parameter {}: invalid value {}", q.name, q.value));
    // A value outside the bounds is outside the region where the model is defined and continuous
    // (Λ = 0 is the power law, not the hump's limit): refused for fixed values too.
    if (q.fixed && (q.value < q.lower || q.value > q.upper))
      throw InputError(fmt::format("parameter {}: fixed value {} outside its bounds [{}, {}]{}", q.name, q.value,
                                   q.lower, q.upper,
                                   q.name == "lambda" && q.value < q.lower
                                       ? "; without the hump the model is power-law (--model power-law)"
                                       : "; widen them with --bound if the model is defined there"));
    if (q.fixed) continue;
    if (q.value < q.lower || q.value > q.upper)
      throw InputError(
          fmt::format("parameter {}: start {} outside its bounds [{}, {}]", q.name, q.value, q.lower, q.upper));
    free.push_back(p);
  }
  if (free.empty()) throw InputError("every parameter is fixed: nothing to fit");
  return free;
}

// A start at which no class breaks (every k_i = 0: a vogel-peukert threshold above every impact,
// or sizes in the wrong unit) has a zero Jacobian in every rate parameter: the optimiser would
// report "converged" at the start. Refused with the sizes, so that the cause can be seen.
void refuse_a_start_without_breakage(const MeasuredPsd& data, const ParametrisedModel& model,
                                     const std::vector<Parameter>& params) {
  std::vector<double> values;
  for (const Parameter& p : params) values.push_back(p.value);
  std::vector<double> rate_per_s;
  try {
    rate_per_s = model.instantiate(values).rate_per_s;
  } catch (const std::invalid_argument&) {
    return;  // an invalid start is reported by the solve, with its own reason
  }
  const std::size_t breaking = rate_per_s.empty() ? 0 : rate_per_s.size() - 1;  // the pan never breaks
  for (std::size_t i = 0; i < breaking; ++i)
    if (rate_per_s[i] > 0.0) return;
  throw InputError(fmt::format(
      "{}: at the start every class has the breakage rate k_i = 0 (sizes {:g} to {:g} um), so nothing can be "
      "fitted; check the size unit of the file's columns, or set --start",
      data.source.string(), units::m_to_um(data.upper_edges_m.back()), units::m_to_um(data.upper_edges_m.front())));
}

// Every measured class at every time after the feed, weighted by the error model (FitOptions).
std::vector<Observation> weighted_observations(const MeasuredPsd& data, const FitOptions& options) {
  std::vector<Observation> out;
  const bool have_sd = !data.std_dev.empty();
  for (std::size_t t = 1; t < data.times_s.size(); ++t)
    for (std::size_t i = 0; i < data.classes(); ++i) {
      const double y = data.mass_fraction[t][i];
      if (std::isnan(y)) continue;
      double sd = 1.0;
      const bool error_model = options.relative_error > 0.0 || options.absolute_error > 0.0;
      if (have_sd && !std::isnan(data.std_dev[t][i])) {
        sd = data.std_dev[t][i];
      } else if (error_model) {
        const double rel = options.relative_error * std::max(y, options.absolute_error > 0.0 ? y : kRelativeErrorFloor);
        sd = std::sqrt(options.absolute_error * options.absolute_error + rel * rel);
      } else if (have_sd) {
        // A time without sd columns beside times with them: weight 1 would be in another unit.
        throw InputError(fmt::format(
            "{}: time {} min has no sd_t_ columns while other times have them; add them or give "
            "--relative-error/--absolute-error for the times without",
            data.source.string(), units::s_to_minutes(data.times_s[t])));
      }
      out.push_back({t, i, y, sd});
    }
  return out;
}

}  // namespace

FitProblem::FitProblem(const MeasuredPsd& data, const FitOptions& options) : impl_(std::make_unique<Impl>()) {
  Impl& d = *impl_;
  d.data = data;
  d.options = options;
  if (options.refine < 1) throw InputError("--refine must be at least 1");
  ModelDefinition def;
  def.model = options.model;
  def.upper_edges_m = refine_edges(data.upper_edges_m, options.refine);
  def.kinetics = options.kinetics;
  def.kinetics_reference_m =
      options.kinetics_reference_m > 0.0 ? options.kinetics_reference_m : data.upper_edges_m[data.classes() - 1];
  def.spectrum = options.spectrum;
  d.model = std::make_unique<ParametrisedModel>(def);
  d.parameters = d.model->default_parameters();
  apply_freed_and_bounds(*d.model, options, d.parameters);
  start_rates_from_coarsest_class(data, *d.model, d.parameters);
  d.mono_size_feed = data.mass_fraction[0][0] >= 0.999;
  if (d.mono_size_feed && options.austin_luckie_start) start_breakage_from_bii(data, *d.model, options, d.parameters);
  d.free = apply_start_and_fixed(*d.model, options, d.parameters);
  refuse_a_start_without_breakage(data, *d.model, d.parameters);

  // Model grid <-> sieve grid and the feed on the model grid (split evenly over a sieve class's
  // model classes: the data say nothing finer).
  const std::size_t ns = data.classes();
  std::size_t first = 0;
  for (std::size_t i = 0; i < ns; ++i) {
    const std::size_t count = i + 1 < ns ? options.refine : 1;
    d.sieve_range.emplace_back(first, first + count);
    for (std::size_t s = 0; s < count; ++s) d.feed.push_back(data.mass_fraction[0][i] / static_cast<double>(count));
    first += count;
  }
  d.observations = weighted_observations(data, options);
  if (d.observations.size() <= d.free.size())
    throw InputError(fmt::format("{}: {} data points cannot determine {} free parameters", data.source.string(),
                                 d.observations.size(), d.free.size()));
}

FitProblem::~FitProblem() = default;
const ParametrisedModel& FitProblem::model() const { return *impl_->model; }
const std::vector<Parameter>& FitProblem::parameters() const { return impl_->parameters; }
const std::vector<std::size_t>& FitProblem::free_index() const { return impl_->free; }
std::size_t FitProblem::residual_count() const { return impl_->observations.size(); }
std::vector<double> FitProblem::residual_sd() const {
  std::vector<double> out;
  for (const Observation& ob : impl_->observations) out.push_back(ob.sd);
  return out;
}

std::vector<double> FitProblem::to_internal(const std::vector<double>& all_values) const {
  std::vector<double> out;
  for (std::size_t p : impl_->free) out.push_back(impl_->to_internal(p, all_values[p]));
  return out;
}
std::vector<double> FitProblem::to_values(const std::vector<double>& internal) const {
  return impl_->to_values(internal);
}

bool FitProblem::evaluate(const std::vector<double>& internal, std::vector<double>& residuals,
                          std::vector<double>* jacobian) const {
  return impl_->evaluate(internal, residuals, jacobian);
}

void FitProblem::reuse_jacobians(bool on) { impl_->always_sensitivities = on; }

std::pair<std::size_t, std::size_t> FitProblem::forward_solve_counts() const {
  return {impl_->closed_form_solves, impl_->integrated_solves};
}

std::vector<std::vector<double>> FitProblem::predict(const std::vector<double>& all_values) const {
  const Impl& d = *impl_;
  // An evaluation at these values already integrated the model (the optimum, evaluated by Ceres).
  // Compared as values, not as internal coordinates: ln(exp(x)) need not give x back, and then the
  // cache missed or hit by the luck of the last bit (one more integration of the model).
  for (const auto& c : d.cache)
    if (c.ok && !c.predicted.empty() && d.to_values(c.x) == all_values) return c.predicted;
  const ModelInstance instance = d.model->instantiate(all_values);
  return d.to_sieve_grid(d.forward(instance, d.data.times_s, false, {}).mass_fraction);
}

std::vector<std::vector<double>> FitProblem::predict(const std::vector<double>& all_values,
                                                     const std::vector<double>& times_s) const {
  const Impl& d = *impl_;
  const ModelInstance instance = d.model->instantiate(all_values);
  return d.to_sieve_grid(d.forward(instance, times_s, false, {}).mass_fraction);
}

namespace {

// The residuals of all observations against one-element parameter blocks, Jacobian from the
// forward sensitivities.
class SensitivityCost final : public ceres::CostFunction {
 public:
  // Residuals [first, first + count) of the problem (all of them, or one observation).
  SensitivityCost(const FitProblem& problem, std::size_t first, std::size_t count)
      : problem_(problem), first_(first), count_(count) {
    set_num_residuals(static_cast<int>(count));
    for (std::size_t k = 0; k < problem.free_index().size(); ++k) mutable_parameter_block_sizes()->push_back(1);
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::size_t nf = problem_.free_index().size();
    std::vector<double> internal(nf);
    for (std::size_t k = 0; k < nf; ++k) internal[k] = parameters[k][0];
    // One integration serves every block at one point: FitProblem caches the last two.
    std::vector<double> r, jac;
    if (!problem_.evaluate(internal, r, jacobians ? &jac : nullptr)) return false;
    std::copy(r.begin() + static_cast<std::ptrdiff_t>(first_), r.begin() + static_cast<std::ptrdiff_t>(first_ + count_),
              residuals);
    if (jacobians)
      for (std::size_t k = 0; k < nf; ++k)
        if (jacobians[k])
          for (std::size_t o = 0; o < count_; ++o) jacobians[k][o] = jac[(first_ + o) * nf + k];
    return true;
  }

 private:
  const FitProblem& problem_;
  std::size_t first_, count_;
};

struct NumericResidual {
  const FitProblem* problem;
  bool operator()(double const* const* parameters, double* residuals) const {
    const std::size_t nf = problem->free_index().size();
    std::vector<double> internal(nf);
    for (std::size_t k = 0; k < nf; ++k) internal[k] = parameters[k][0];
    std::vector<double> r;
    if (!problem->evaluate(internal, r, nullptr)) return false;
    std::copy(r.begin(), r.end(), residuals);
    return true;
  }
};

// The robust loss of the options, owned by the caller until it hands it to a ceres::Problem
// (which takes ownership); null for none.
std::unique_ptr<ceres::LossFunction> make_loss(const FitOptions& o) {
  switch (o.loss) {
    case LossType::kHuber:
      return std::make_unique<ceres::HuberLoss>(o.loss_scale);
    case LossType::kCauchy:
      return std::make_unique<ceres::CauchyLoss>(o.loss_scale);
    case LossType::kSoftL1:
      return std::make_unique<ceres::SoftLOneLoss>(o.loss_scale);
    case LossType::kNone:
      break;
  }
  return nullptr;
}

// Whether θ = v sits on its lower or upper bound (to rounding: the optimiser stops within 1e-9).
bool on_lower_bound(const Parameter& p, double v) {
  return v <= p.lower + 1e-9 * std::max({std::abs(p.lower), std::abs(p.upper - p.lower), 1e-300});
}
bool on_upper_bound(const Parameter& p, double v) {
  return v >= p.upper - 1e-9 * std::max({std::abs(p.upper), std::abs(p.upper - p.lower), 1e-300});
}

// θ's bounds in the internal coordinates (ln θ for a log-scaled parameter).
std::pair<double, double> internal_bounds(const Parameter& p) {
  return p.log_scale ? std::pair{std::log(p.lower), std::log(p.upper)} : std::pair{p.lower, p.upper};
}

// Builds a Ceres problem over `x` (one block per free parameter), bounded in internal
// coordinates. The problem owns the costs and the losses (Ceres' default ownership). Ceres applies
// a loss to the squared norm of a whole residual block, so with a robust loss every observation
// is its own block (ρ(r_o²) per observation; one block of all would only rescale the cost and
// leave the optimum where least squares has it); without one, one block of all residuals.
void build_problem(ceres::Problem& problem, const FitProblem& fp, const FitOptions& options, std::vector<double>& x,
                   JacobianType jacobian) {
  std::vector<double*> blocks;
  for (double& v : x) blocks.push_back(&v);
  const std::size_t nr = fp.residual_count();
  if (jacobian == JacobianType::kNumeric) {
    auto dyn = std::make_unique<ceres::DynamicNumericDiffCostFunction<NumericResidual, ceres::CENTRAL>>(
        new NumericResidual{&fp});  // the cost function owns its functor
    for (std::size_t k = 0; k < x.size(); ++k) dyn->AddParameterBlock(1);
    dyn->SetNumResiduals(static_cast<int>(nr));
    problem.AddResidualBlock(dyn.release(), make_loss(options).release(), blocks);
  } else if (options.loss == LossType::kNone) {
    problem.AddResidualBlock(std::make_unique<SensitivityCost>(fp, 0, nr).release(), nullptr, blocks);
  } else {
    for (std::size_t o = 0; o < nr; ++o)
      problem.AddResidualBlock(std::make_unique<SensitivityCost>(fp, o, 1).release(), make_loss(options).release(),
                               blocks);
  }
  for (std::size_t k = 0; k < x.size(); ++k) {
    const auto [lo, hi] = internal_bounds(fp.parameters()[fp.free_index()[k]]);
    problem.SetParameterLowerBound(blocks[k], 0, lo);
    problem.SetParameterUpperBound(blocks[k], 0, hi);
  }
}

// ---- Start: the start fits and the starting points ------------------------------------------

// fit() without the profile intervals: the start fits and candidates call it.
FitResult estimate(const MeasuredPsd& data, const FitOptions& options);

// Fits `inner` first, lets `take` turn its result into starting values of `outer`, then fits
// `outer`: the result, timed from `clock_start`, records the start fit's time and name. Without a
// usable start fit, `outer` keeps its default start.
FitResult fit_from_start_fit(const MeasuredPsd& data, const FitOptions& inner, FitOptions outer, const char* name,
                             std::chrono::steady_clock::time_point clock_start,
                             const std::function<void(const FitResult&, const FitProblem&, FitOptions&)>& take) {
  double first_seconds = 0.0;
  std::size_t first_closed_form = 0, first_integrated = 0;
  try {
    const FitResult first = estimate(data, inner);
    first_seconds = first.seconds;
    first_closed_form = first.forward_solves_closed_form;
    first_integrated = first.forward_solves_integrated;
    const FitProblem probe(data, outer);
    take(first, probe, outer);
  } catch (const std::runtime_error&) {
    // No usable start fit: keep the default start.
  }
  FitResult res = estimate(data, outer);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  res.start_fit_seconds += first_seconds;
  res.forward_solves_closed_form += first_closed_form;
  res.forward_solves_integrated += first_integrated;
  res.start_fit = res.start_fit.empty() ? std::string(name) : std::string(name) + ", " + res.start_fit;
  return res;
}

// Non-first-order kinetics: fits the first-order model (κ = 1 is c = 0) and starts from it twice:
// with kinetics_c at its default start (from the one-class start alone the fit can slide to c = 0
// with the other parameters on their bounds: noise-free c = 2 data ended at R² 0.98), and at its
// parent, the value where the kinetics is first order (c = 0), which begins at the first-order
// optimum's cost: the better of the two is the result, so the nested fit never ends above first order.
FitResult fit_from_first_order(const MeasuredPsd& data, const FitOptions& options,
                               std::chrono::steady_clock::time_point clock_start) {
  FitOptions inner = options, outer = options;
  inner.kinetics = &first_order_kinetics();
  inner.latin_hypercube_starts = 0;
  inner.on_start_done = {};
  const std::vector<ParameterSpec> own = kinetics_parameters(KineticsFormToString(options.kinetics));
  for (const ParameterSpec& k : kinetics_declarations(KineticsFormToString(options.kinetics))) {
    inner.start.erase(k.name);
    inner.fixed.erase(k.name);
    inner.bounds.erase(k.name);
  }
  outer.first_order_start_for_kinetics = false;
  FitOptions at_parent = outer;
  bool has_parent = false;
  FitResult res;
  double first_seconds = 0.0;
  std::size_t first_closed_form = 0, first_integrated = 0;
  try {
    const FitResult first = estimate(data, inner);
    first_seconds = first.seconds;
    first_closed_form = first.forward_solves_closed_form;
    first_integrated = first.forward_solves_integrated;
    const FitProblem probe(data, outer);
    for (const auto& p : first.parameters) {
      if (p.fixed || outer.start.count(p.name)) continue;
      // Clamped: a value on a bound can come back a rounding outside it.
      const Parameter& q = probe.parameters()[probe.model().index_of(p.name)];
      outer.start[p.name] = std::clamp(p.value, q.lower, q.upper);
    }
    at_parent.start = outer.start;
    for (const ParameterSpec& k : own)
      if (std::isfinite(k.first_order_value) && !options.start.count(k.name) && !options.fixed.count(k.name)) {
        at_parent.start[k.name] = k.first_order_value;
        has_parent = true;
      }
  } catch (const std::runtime_error&) {
    // No usable first-order fit: the default start only.
  }
  res = estimate(data, outer);
  if (has_parent) {
    at_parent.latin_hypercube_starts = 0;
    try {
      FitResult parent = estimate(data, at_parent);
      if (parent.cost < res.cost) {
        parent.solver_seconds += res.solver_seconds;
        parent.forward_solves_closed_form += res.forward_solves_closed_form;
        parent.forward_solves_integrated += res.forward_solves_integrated;
        res = std::move(parent);
      } else {
        res.solver_seconds += parent.solver_seconds;
        res.forward_solves_closed_form += parent.forward_solves_closed_form;
        res.forward_solves_integrated += parent.forward_solves_integrated;
      }
    } catch (const std::runtime_error&) {
      // The start at the parent failed: the default start's fit stands.
    }
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  res.start_fit_seconds += first_seconds;
  res.forward_solves_closed_form += first_closed_form;
  res.forward_solves_integrated += first_integrated;
  res.start_fit = res.start_fit.empty() ? std::string("first-order") : "first-order, " + res.start_fit;
  return res;
}

// free-k: fits the power law (model power-law: five parameters, no flat μ–Λ valley to crawl
// along) and starts from its k_i and B, a far better start for the
// many-parameter fit than the one-class estimate.
FitResult fit_from_power_law(const MeasuredPsd& data, const FitOptions& options,
                             std::chrono::steady_clock::time_point clock_start) {
  FitOptions inner = options, outer = options;
  inner.model = "power-law";
  inner.latin_hypercube_starts = 0;
  inner.start.clear();
  inner.bounds.clear();
  inner.fixed.clear();
  inner.on_start_done = {};
  // The breakage parameters are the same in both models: held where the user holds them, and the
  // power law's values start the free-k fit.
  for (const ParameterSpec& b : breakage_declarations("austin"))
    if (auto it = options.fixed.find(b.name); it != options.fixed.end()) inner.fixed[b.name] = it->second;
  outer.austin_start_for_free_k = false;
  return fit_from_start_fit(data, inner, outer, "power-law", clock_start,
                            [](const FitResult& first, const FitProblem& probe, FitOptions& o) {
                              for (const ParameterSpec& b : breakage_declarations("austin"))
                                for (const auto& p : first.parameters)
                                  if (p.name == b.name && !o.start.count(p.name)) o.start[p.name] = p.value;
                              const std::vector<ParameterSpec> rates = selection_parameters("table", probe.model().grid());
                              for (std::size_t i = 0; i < rates.size() && i < first.rate_per_min.size(); ++i) {
                                const std::string& name = rates[i].name;
                                const Parameter& q = probe.parameters()[probe.model().index_of(name)];
                                if (!o.start.count(name))
                                  o.start[name] = std::clamp(first.rate_per_min[i], q.lower * 1.0001, q.upper * 0.9999);
                              }
                            });
}

// The default (data-informed) start, then a Latin hypercube over the bounds in internal
// coordinates (log-uniform for log-scaled parameters), seeded.
std::vector<std::vector<double>> starting_points(const FitProblem& fp, const FitOptions& options) {
  const auto& params = fp.parameters();
  const auto& free = fp.free_index();
  const std::size_t nf = free.size(), ns = options.latin_hypercube_starts;
  std::vector<double> all(params.size());
  for (std::size_t p = 0; p < params.size(); ++p) all[p] = params[p].value;
  std::vector<std::vector<double>> starts{fp.to_internal(all)};
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  std::vector<std::vector<std::size_t>> strata(nf);
  for (auto& s : strata) {
    s.resize(ns);
    std::iota(s.begin(), s.end(), std::size_t{0});
    std::shuffle(s.begin(), s.end(), rng);
  }
  for (std::size_t s = 0; s < ns; ++s) {
    std::vector<double> x(nf);
    for (std::size_t k = 0; k < nf; ++k) {
      const auto [lo, hi] = internal_bounds(params[free[k]]);
      x[k] = lo + (hi - lo) * (static_cast<double>(strata[k][s]) + unit(rng)) / static_cast<double>(ns);
    }
    starts.push_back(std::move(x));
  }
  return starts;
}

// The PBM is discretised on the model grid; on a coarse sieve series its classes lump sizes that
// break at different rates, and the fitted parameters carry that discretisation error.
std::optional<std::string> coarse_grid_warning(const MeasuredPsd& data, const FitOptions& options) {
  if (options.refine != 1 || data.classes() <= 2) return std::nullopt;
  double ratio = 1.0;
  for (std::size_t i = 0; i + 2 < data.classes(); ++i)
    ratio = std::max(ratio, data.upper_edges_m[i] / data.upper_edges_m[i + 1]);
  if (ratio <= 1.5) return std::nullopt;
  return fmt::format(
      "the sieve series is coarse (up to {:.3g}:1 between edges) and the model runs on it: its classes lump "
      "sizes that break differently, so the parameters carry discretisation error; --refine 2 (or more) "
      "puts the model on a finer grid",
      ratio);
}

// ---- Solve and polish -----------------------------------------------------------------------

ceres::Solver::Options solver_options(const FitOptions& options) {
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = options.max_iterations;
  so.function_tolerance = options.function_tolerance;
  so.gradient_tolerance = options.gradient_tolerance;
  so.parameter_tolerance = options.parameter_tolerance;
  so.logging_type = ceres::SILENT;
  so.num_threads = 1;
  return so;
}

// Where one start ended.
struct StartOutcome {
  std::vector<double> x;  // internal coordinates
  double final_cost = 0.0;
  int iterations = 0;
  bool usable = false, converged = false;
  double seconds = 0.0;  // Ceres' own time, the polish included
  std::string message;
};

// Ceres projects its steps onto the bounds; when the unconstrained step points far out of the
// box, the projected steps shrink and it can stop on its parameter tolerance short of the
// constrained optimum (seen with kinetics_c against 0). Active set: hold the parameters that ended
// on a bound there and solve for the others; keep that if it is better. Only after convergence:
// an iteration limit is the user's to set.
void polish_on_bounds(const FitProblem& fp, const FitOptions& options, const ceres::Solver::Options& so,
                      StartOutcome& out) {
  const auto& params = fp.parameters();
  const auto& free = fp.free_index();
  std::vector<std::size_t> on_bound;
  for (std::size_t k = 0; k < free.size(); ++k) {
    const auto [lo, hi] = internal_bounds(params[free[k]]);
    const double tol = 1e-10 * std::max({1.0, std::abs(lo), std::abs(hi)});
    if (out.x[k] <= lo + tol || out.x[k] >= hi - tol) on_bound.push_back(k);
  }
  if (!out.converged || on_bound.empty() || on_bound.size() == free.size()) return;
  std::vector<double> x = out.x;
  ceres::Problem polish;
  build_problem(polish, fp, options, x, options.jacobian);
  std::vector<std::string> names;
  for (std::size_t k : on_bound) {
    polish.SetParameterBlockConstant(&x[k]);
    names.push_back(params[free[k]].name);
  }
  ceres::Solver::Summary second;
  ceres::Solve(so, &polish, &second);
  out.seconds += second.total_time_in_seconds;
  if (!second.IsSolutionUsable() || !(second.final_cost < out.final_cost)) return;
  out.x = std::move(x);
  out.iterations += static_cast<int>(second.iterations.size()) - 1;
  std::string first = out.message;
  while (!first.empty() && (first.back() == '.' || first.back() == ' ')) first.pop_back();
  out.message = fmt::format("{}; then, with {} held on the bound: {}", first, fmt::join(names, ", "), second.message);
  out.final_cost = second.final_cost;
  out.converged = second.termination_type == ceres::CONVERGENCE;
}

// For each free parameter at `x`: how much the cost rises per unit step into the box from the
// bound it sits nearer, and the noise of that gradient component, |J_k| (the score test's scale
// with unit-variance residuals). False when the model cannot be evaluated there.
bool bound_scores(const FitProblem& fp, const FitOptions& options, const std::vector<double>& x,
                  std::vector<double>& outward, std::vector<double>& noise) {
  std::vector<double> at = x;
  ceres::Problem all;
  build_problem(all, fp, options, at, options.jacobian);
  double cost = 0.0;
  std::vector<double> gradient;
  ceres::CRSMatrix jacobian;
  if (!all.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, &gradient, &jacobian)) return false;
  const std::size_t nf = x.size();
  noise.assign(nf, 0.0);
  outward.assign(nf, 0.0);
  for (std::size_t e = 0; e < jacobian.values.size(); ++e)
    noise[static_cast<std::size_t>(jacobian.cols[e])] += jacobian.values[e] * jacobian.values[e];
  for (std::size_t k = 0; k < nf; ++k) {
    noise[k] = std::sqrt(noise[k]);
    const auto [lo, hi] = internal_bounds(fp.parameters()[fp.free_index()[k]]);
    outward[k] = x[k] - lo < hi - x[k] ? gradient[k] : -gradient[k];
  }
  return true;
}

// Stops Ceres when a parameter has sat on a bound for kPinnedIterations successful iterations in a
// row while the steps gain less than half what the quadratic model promised, and its gradient points
// out of the box by more than its noise |J_k| (an active bound): Ceres projects its steps onto the
// bounds, and with the gradient pointing out of the box the projected steps of the other parameters
// gain ~0.1–0.2 of the promise and shrink, a crawl of tens of iterations (cushioning and power back
// to c = 0 on first-order data). A parameter on its bound with a gradient ~0 is left alone: there
// the bound is a degenerate point of the model (two populations at r = 1, where f has no effect
// and r is the rates' direction; cv = 0, where the distribution enters at second order), and the
// way off it is second order. Needs update_state_every_iteration: `x` is the iterate.
class PinnedOnBound final : public ceres::IterationCallback {
 public:
  static constexpr int kPinnedIterations = 6;
  // `ignored`: parameters never to stop for (held before and released, or found not active).
  PinnedOnBound(const FitProblem& fp, const FitOptions& options, const std::vector<double>& x,
                const std::vector<bool>& held, std::vector<bool>& ignored)
      : fp_(fp), options_(options), x_(x), held_(held), ignored_(ignored), run_(x.size(), 0),
        pinned_(x.size(), false) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& it) override {
    if (it.iteration == 0 || !it.step_is_successful) return ceres::SOLVER_CONTINUE;
    bool test = false;
    for (std::size_t k = 0; k < x_.size(); ++k) {
      run_[k] = !held_[k] && !ignored_[k] && on_internal_bound(k) ? run_[k] + 1 : 0;
      test = test || (it.relative_decrease < 0.5 && run_[k] >= kPinnedIterations);
    }
    if (!test) return ceres::SOLVER_CONTINUE;
    std::vector<double> outward, noise;
    if (!bound_scores(fp_, options_, x_, outward, noise)) return ceres::SOLVER_CONTINUE;
    bool any = false;
    for (std::size_t k = 0; k < x_.size(); ++k) {
      if (held_[k] || ignored_[k] || run_[k] < kPinnedIterations) continue;
      if (outward[k] > noise[k]) {
        pinned_[k] = any = true;
      } else {
        ignored_[k] = true;
      }
    }
    return any ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }
  bool on_internal_bound(std::size_t k) const {
    const auto [lo, hi] = internal_bounds(fp_.parameters()[fp_.free_index()[k]]);
    const double tol = 1e-10 * std::max({1.0, std::abs(lo), std::abs(hi)});
    return x_[k] <= lo + tol || x_[k] >= hi - tol;
  }
  // The parameters it stopped for.
  const std::vector<bool>& pinned() const { return pinned_; }

 private:
  const FitProblem& fp_;
  const FitOptions& options_;
  const std::vector<double>& x_;
  const std::vector<bool>& held_;
  std::vector<bool>& ignored_;
  std::vector<int> run_;
  std::vector<bool> pinned_;
};

// Aborts Ceres at its next iteration once FitOptions::cancel is set.
class Cancelled final : public ceres::IterationCallback {
 public:
  explicit Cancelled(const std::atomic<bool>* flag) : flag_(flag) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    return flag_ != nullptr && flag_->load() ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }

 private:
  const std::atomic<bool>* flag_;
};

// One start: Ceres' Levenberg–Marquardt from `start` with an active set, then the polish.
// Active set: when PinnedOnBound stops a crawl, the parameters it stopped for are held on their
// bounds and the others solved for; a held parameter whose gradient then no longer points out of
// the box by more than its noise is released (once) and the solve repeated. It ends where Ceres
// converged with every held parameter's gradient pointing out of the box (a constrained optimum:
// the KKT conditions), or where it would have ended anyway.
StartOutcome solve_from(const FitProblem& fp, const FitOptions& options, const std::vector<double>& start) {
  StartOutcome out;
  out.x = start;
  const std::size_t nf = start.size();
  std::vector<bool> held(nf, false), ignored(nf, false);
  double radius = 0.0;
  int iterations_left = options.max_iterations;
  std::vector<std::string> notes;
  const ceres::Solver::Options so = solver_options(options);
  auto names_of = [&](const std::vector<std::size_t>& ks) {
    std::vector<std::string> names;
    for (std::size_t k : ks) names.push_back(fp.parameters()[fp.free_index()[k]].name);
    return fmt::format("{}", fmt::join(names, ", "));
  };
  for (;;) {
    ceres::Problem problem;
    build_problem(problem, fp, options, out.x, options.jacobian);
    for (std::size_t k = 0; k < nf; ++k)
      if (held[k]) problem.SetParameterBlockConstant(&out.x[k]);
    PinnedOnBound pinned(fp, options, out.x, held, ignored);
    ceres::Solver::Options round_options = so;
    round_options.max_num_iterations = std::max(iterations_left, 1);
    // Each round goes on with the trust region where the last one left it (a restart at Ceres'
    // initial radius would take the long steps of a fresh start).
    if (radius > 0.0) round_options.initial_trust_region_radius = radius;
    round_options.update_state_every_iteration = true;
    round_options.callbacks.push_back(&pinned);
    Cancelled cancelled(options.cancel);
    round_options.callbacks.push_back(&cancelled);
    ceres::Solver::Summary summary;
    ceres::Solve(round_options, &problem, &summary);
    const int used = static_cast<int>(summary.iterations.size()) - 1;
    if (!summary.iterations.empty()) radius = summary.iterations.back().trust_region_radius;
    iterations_left -= used;
    out.iterations += used;
    out.final_cost = summary.final_cost;
    out.usable = summary.IsSolutionUsable();
    out.converged = summary.termination_type == ceres::CONVERGENCE;
    out.seconds += summary.total_time_in_seconds;
    out.message = summary.message;
    if (!out.usable) break;
    std::vector<std::size_t> newly;
    for (std::size_t k = 0; k < nf; ++k)
      if (pinned.pinned()[k]) {
        held[k] = true;
        newly.push_back(k);
      }
    if (!newly.empty()) {
      notes.push_back(names_of(newly) + " held on the bound");
      if (iterations_left > 0) continue;
      out.converged = false;  // the iteration limit, reached while stopping a crawl
      break;
    }
    if (std::find(held.begin(), held.end(), true) == held.end() || !out.converged || iterations_left <= 0) break;
    // Converged with some held: release those whose gradient no longer points out of the box.
    std::vector<double> outward, noise;
    if (!bound_scores(fp, options, out.x, outward, noise)) break;
    std::vector<std::size_t> released;
    for (std::size_t k = 0; k < nf; ++k)
      if (held[k] && !(outward[k] > noise[k])) {
        held[k] = false;
        ignored[k] = true;
        released.push_back(k);
      }
    if (released.empty()) break;
    notes.push_back(names_of(released) + " released");
  }
  if (!notes.empty()) {
    std::string last = out.message;
    while (!last.empty() && (last.back() == '.' || last.back() == ' ')) last.pop_back();
    out.message = fmt::format("active set: {}; then {}", fmt::join(notes, "; "), last);
  }
  if (options.cancel != nullptr && options.cancel->load()) {
    out.usable = out.converged = false;
    out.message = "interrupted";
    return out;
  }
  polish_on_bounds(fp, options, so, out);
  return out;
}

StartSummary summarise(const FitProblem& fp, const std::vector<double>& start, const StartOutcome& o) {
  StartSummary ss;
  const std::vector<double> start_values = fp.to_values(start), end_values = fp.to_values(o.x);
  for (std::size_t p : fp.free_index()) {
    ss.start.push_back(start_values[p]);
    ss.end.push_back(end_values[p]);
  }
  ss.final_cost = o.final_cost;
  ss.iterations = o.iterations;
  ss.usable = o.usable;
  ss.converged = o.converged;
  ss.seconds = o.seconds;
  ss.message = o.message;
  return ss;
}

// ---- The error model ----------------------------------------------------------------------------


// FitResult::error_model: what weighted the residuals, and how the covariance was scaled. Without
// an error model every value has weight 1 and the fit is ordinary least squares with one common σ,
// estimated from the residuals as nonlinear least squares does (σ̂² = Σ e²/dof); that is said, not
// left to be guessed (estimation/README.md "Error model").
void describe_error_model(const MeasuredPsd& data, const FitOptions& o, FitResult& res) {
  const bool have_sd = !data.std_dev.empty();
  const bool given = o.relative_error > 0.0 || o.absolute_error > 0.0;
  std::string model;
  if (o.relative_error > 0.0 && o.absolute_error > 0.0)
    model = fmt::format("sd = √({:g}² + ({:g}·value)²) (--absolute-error, --relative-error)", o.absolute_error,
                        o.relative_error);
  else if (o.relative_error > 0.0)
    model = fmt::format("sd = {:g} × value, floored at value {:g} (--relative-error)", o.relative_error,
                        kRelativeErrorFloor);
  else if (o.absolute_error > 0.0)
    model = fmt::format("sd = {:g} in mass fraction (--absolute-error)", o.absolute_error);
  if (have_sd)
    res.error_model = "the file's sd columns" + (given ? "; where a time has none, " + model : std::string());
  else if (given)
    res.error_model = model;
  if (!have_sd && !given) {
    res.error_model_estimated = true;
    res.error_model = fmt::format(
        "none given: one common σ for every value, estimated from the residuals, σ̂ = {:.3g} (mass fraction); "
        "give --relative-error, --absolute-error or sd_t_ columns if the scatter is known",
        std::sqrt(res.residual_variance));
  } else {
    res.error_model += fmt::format("; covariance scaled by the residual variance s² = {:.3g} (1: the error model "
                                   "matches the scatter)",
                                   res.residual_variance);
    // Lack of fit against the stated error (a robust loss down-weights what this would count).
    if (o.loss == LossType::kNone && res.degrees_of_freedom > 0 && std::isfinite(res.cost)) {
      const double dof = static_cast<double>(res.degrees_of_freedom);
      res.chi_square = 2.0 * res.cost;
      const boost::math::chi_squared chi2(dof);
      res.chi_square_p = boost::math::cdf(boost::math::complement(chi2, res.chi_square));
      // "= 0.0012", or "< 1e-300" where p underflows to 0 (past χ² ≈ dof + 40 √dof).
      auto p_is = [](double p) { return p > 0.0 ? fmt::format("= {:.2g}", p) : std::string("< 1e-300"); };
      const char* scaled = o.robust_covariance ? "from the sandwich (each residual's scatter)" : "scaled by s";
      res.error_model += fmt::format("; χ² = {:.4g} on {} degrees of freedom, p {}", res.chi_square,
                                     res.degrees_of_freedom, p_is(res.chi_square_p));
      if (res.residuals_exceed_error())
        res.warnings.push_back(fmt::format(
            "the residuals are {:.3g} times the stated error (s² = {:.3g}, χ² p {}): the error model is too "
            "small for the scatter, or the model misses the data; the intervals are {}, but check the residual chart",
            std::sqrt(res.residual_variance), res.residual_variance, p_is(res.chi_square_p), scaled));
      else if (const double below = boost::math::cdf(chi2, res.chi_square); below < kLackOfFitP)
        res.warnings.push_back(fmt::format(
            "the residuals are {:.3g} times the stated error (s² = {:.3g}, P(χ² this small) {}): the error model "
            "is larger than the scatter; the intervals are {}, so they follow the scatter",
            std::sqrt(res.residual_variance), res.residual_variance, p_is(below), scaled));
    }
  }
  if (o.robust_covariance)
    res.error_model += "; Wald intervals from the sandwich covariance (HC3: each residual's own scatter, "
                       "--robust-covariance), not from s²";
}

// ---- Covariance ------------------------------------------------------------------------------

// Covariance of the internal coordinates at `best`, (JᵀJ)⁻¹ from Ceres scaled by the residual
// variance s². DENSE_SVD with a pseudo-inverse (null_space_rank −1) survives a rank-deficient
// Jacobian; the directions it drops are reported as non-identifiable. NaN when it fails.
Eigen::MatrixXd internal_covariance(const FitProblem& fp, const FitOptions& options, const std::vector<double>& best,
                                    double residual_variance, std::vector<std::string>& warnings) {
  const std::size_t nf = best.size();
  const auto n = static_cast<Eigen::Index>(nf);
  Eigen::MatrixXd cov = Eigen::MatrixXd::Constant(n, n, kNaN);
  std::vector<double> x = best;
  ceres::Problem problem;
  build_problem(problem, fp, options, x, JacobianType::kSensitivities);
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  co.null_space_rank = -1;
  co.min_reciprocal_condition_number = 1e-14;
  co.apply_loss_function = true;
  ceres::Covariance covariance(co);
  std::vector<const double*> blocks;
  for (const double& v : x) blocks.push_back(&v);
  if (!covariance.Compute(blocks, &problem)) {
    warnings.push_back("ceres::Covariance could not be computed");
    return cov;
  }
  std::vector<double> c(nf * nf);
  covariance.GetCovarianceMatrix(blocks, c.data());
  for (std::size_t a = 0; a < nf; ++a)
    for (std::size_t b = 0; b < nf; ++b)
      cov(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = c[a * nf + b] * residual_variance;
  return cov;
}

// The heteroscedasticity- and misfit-robust ("sandwich", HC3) covariance of the internal
// coordinates: A⁺ (Σ_o J_oᵀ J_o r_o²/(1 − h_o)²) A⁺ with A = JᵀJ of the weighted residuals, A⁺ its
// pseudo-inverse (the null directions dropped as in internal_covariance) and h_o = J_o A⁺ J_oᵀ the
// leverage. It takes the scatter from each residual instead of from one s², so residuals that are
// larger where the model misses the data, or where the error model understates the scatter, widen
// the intervals of the parameters that rest on them (MacKinnon & White 1985, HC3). HC3 rather than
// HC2 (r²/(1 − h), unbiased where the model and a common error shape hold): on 40 replicates of 72
// observations with relative scatter and no error model, HC2 covered 88–90 %, HC3 95–97 %; the
// price is a wider interval for a parameter that rests on a few high-leverage points (Λ of the
// shipped case: 1.6 times s²'s standard error, HC2 1.1).
Eigen::MatrixXd sandwich_covariance(const std::vector<double>& r, const std::vector<double>& jac, std::size_t nf,
                                    double singular_value_floor) {
  const auto n = static_cast<Eigen::Index>(nf), nr = static_cast<Eigen::Index>(r.size());
  const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(jac.data(), nr, n);
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(J, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  const double sv_max = sv.size() > 0 ? sv(0) : 0.0;
  Eigen::Index kept = 0;
  while (kept < sv.size() && sv(kept) > singular_value_floor * sv_max) ++kept;
  const Eigen::MatrixXd U = svd.matrixU().leftCols(kept);
  const Eigen::MatrixXd V = svd.matrixV().leftCols(kept);
  const Eigen::VectorXd inv_sv = sv.head(kept).cwiseInverse();
  // A⁺ Jᵀ = V S⁻¹ Uᵀ; the sandwich is (V S⁻¹ Uᵀ) diag(w) (U S⁻¹ Vᵀ).
  Eigen::MatrixXd weighted_u = U;
  for (Eigen::Index o = 0; o < nr; ++o) {
    const double leverage = std::min(U.row(o).squaredNorm(), 0.99);  // h_o; capped where one point holds a parameter
    weighted_u.row(o) *= std::abs(r[static_cast<std::size_t>(o)]) / (1.0 - leverage);
  }
  const Eigen::MatrixXd half = weighted_u * inv_sv.asDiagonal() * V.transpose();  // diag(√w) J A⁺
  return half.transpose() * half;
}

// ---- Identifiability -------------------------------------------------------------------------

struct Identifiability {
  std::vector<double> singular_values;  // descending
  std::vector<bool> identifiable;       // per free parameter
  std::vector<std::string> sentences;   // what is not determined, and why
  // The numerically null directions (those the pseudo-inverse covariance drops), unit vectors in
  // relative-change coordinates (internal change = column_scale ∘ direction), with the parameters
  // that carry them.
  Eigen::VectorXd column_scale;
  std::vector<Eigen::VectorXd> null_directions;
  std::vector<std::string> null_direction_names;
};

// The SVD of the weighted Jacobian `jac` (residuals × free, row-major) with its columns scaled to
// relative changes (log parameters as they are, others times |θ|). A direction is undetermined
// when it is numerically null, or when moving the parameters along it by 100 % (relative) stays
// inside the 95 % interval of the noise (t·s/σ_k > 1); the parameters with weight v² > 0.1 in it
// are named, alone or as a combination.
Identifiability identifiability(const FitProblem& fp, const FitOptions& options, const std::vector<double>& values,
                                const std::vector<double>& jac, double s, double t95) {
  const auto& params = fp.parameters();
  const auto& free = fp.free_index();
  const std::size_t nf = free.size(), nr = jac.size() / std::max<std::size_t>(nf, 1);
  Identifiability out;
  out.column_scale.resize(static_cast<Eigen::Index>(nf));
  Eigen::MatrixXd js(static_cast<Eigen::Index>(nr), static_cast<Eigen::Index>(nf));
  for (std::size_t k = 0; k < nf; ++k) {
    const Parameter& p = params[free[k]];
    const double v = values[free[k]];
    const double column_scale = p.log_scale ? 1.0 : (std::abs(v) > 1e-8 ? std::abs(v) : 1.0);
    out.column_scale(static_cast<Eigen::Index>(k)) = column_scale;
    for (std::size_t o = 0; o < nr; ++o)
      js(static_cast<Eigen::Index>(o), static_cast<Eigen::Index>(k)) = jac[o * nf + k] * column_scale;
  }
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(js, Eigen::ComputeThinV);
  const Eigen::VectorXd& sv = svd.singularValues();
  out.identifiable.assign(nf, true);
  for (Eigen::Index q = 0; q < sv.size(); ++q) out.singular_values.push_back(sv(q));
  const double sv_max = sv.size() > 0 ? sv(0) : 0.0;
  for (Eigen::Index q = 0; q < sv.size(); ++q) {
    const double half_width = sv(q) > 0.0 ? t95 * s / sv(q) : std::numeric_limits<double>::infinity();
    const bool null = sv(q) < options.singular_value_floor * sv_max;
    if (!null && half_width <= 1.0) continue;
    std::vector<std::string> terms, names;
    for (std::size_t k = 0; k < nf; ++k) {
      const double v = svd.matrixV()(static_cast<Eigen::Index>(k), q);
      if (v * v < 0.1) continue;
      out.identifiable[k] = false;
      names.push_back(params[free[k]].name);
      terms.push_back(fmt::format("{:+.2f}·{}{}", v, params[free[k]].log_scale ? "ln " : "", params[free[k]].name));
    }
    if (null) {
      out.null_directions.push_back(svd.matrixV().col(q));
      out.null_direction_names.push_back(names.empty() ? "several parameters" : fmt::format("{}", fmt::join(names, ", ")));
    }
    if (names.empty()) continue;
    const std::string why = null ? fmt::format("singular value {:.2e} of {:.2e}", sv(q), sv_max)
                                 : fmt::format("a 95 % change along it of {:.3g} (relative)", half_width);
    if (names.size() == 1)
      out.sentences.push_back(
          fmt::format("{} is not determined by the data ({}); fix it or measure sizes where it acts", names[0], why));
    else
      out.sentences.push_back(fmt::format("the combination {} of {} is not determined by the data ({}); fix one of them",
                                          fmt::join(terms, " "), fmt::join(names, ", "), why));
  }
  return out;
}

// ---- Assembling the result -------------------------------------------------------------------

// The chain-rule factor ∂θ/∂(internal) of each free parameter: θ for a log-scaled one, else 1.
std::vector<double> chain_factors(const FitProblem& fp, const std::vector<double>& values) {
  std::vector<double> chain;
  for (std::size_t p : fp.free_index()) chain.push_back(fp.parameters()[p].log_scale ? values[p] : 1.0);
  return chain;
}

// The parameter table in file units (delta method for the log-scaled ones, intervals built in the
// internal coordinates so that they stay positive), the covariance and the correlation, and the
// bound warnings.
void assemble_parameters(const FitProblem& fp, const std::vector<double>& values, const Eigen::MatrixXd& cov_int,
                         const std::vector<bool>& identifiable, double t95, FitResult& res) {
  const auto& params = fp.parameters();
  const auto& free = fp.free_index();
  const std::size_t nf = free.size();
  for (std::size_t p = 0; p < params.size(); ++p) {
    ParameterEstimate e;
    e.name = params[p].name;
    e.unit = params[p].unit;
    e.value = values[p];
    e.fixed = params[p].fixed;
    e.lower_bound = params[p].lower;
    e.upper_bound = params[p].upper;
    e.std_error = e.ci95_low = e.ci95_high = kNaN;
    res.parameters.push_back(e);
  }
  res.free_index = free;
  res.covariance.assign(nf * nf, kNaN);
  res.correlation.assign(nf * nf, kNaN);
  const std::vector<double> chain = chain_factors(fp, values);
  auto cov = [&](std::size_t a, std::size_t b) { return cov_int(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)); };
  for (std::size_t a = 0; a < nf; ++a)
    for (std::size_t b = 0; b < nf; ++b) {
      res.covariance[a * nf + b] = cov(a, b) * chain[a] * chain[b];
      res.correlation[a * nf + b] = cov(a, b) / std::sqrt(cov(a, a) * cov(b, b));
    }
  for (std::size_t k = 0; k < nf; ++k) {
    ParameterEstimate& e = res.parameters[free[k]];
    e.identifiable = identifiable[k];
    if (!identifiable[k]) continue;
    const double se_int = std::sqrt(cov(k, k));
    if (!std::isfinite(se_int)) continue;
    e.std_error = se_int * chain[k];
    if (params[free[k]].log_scale) {
      e.ci95_low = e.value * std::exp(-t95 * se_int);
      e.ci95_high = e.value * std::exp(t95 * se_int);
    } else {
      e.ci95_low = e.value - t95 * se_int;
      e.ci95_high = e.value + t95 * se_int;
    }
  }
  // The Wald interval inside the bounds (fit.h, ParameterEstimate::ci95_low); flagged below.
  std::vector<std::pair<bool, bool>> wald_cut(params.size(), {false, false});
  for (std::size_t k = 0; k < nf; ++k) {
    ParameterEstimate& e = res.parameters[free[k]];
    const Parameter& q = params[free[k]];
    if (!std::isfinite(e.ci95_low) || !std::isfinite(e.ci95_high)) continue;
    if (e.ci95_low < q.lower) {
      e.ci95_low = q.lower;
      wald_cut[free[k]].first = true;
    }
    if (e.ci95_high > q.upper) {
      e.ci95_high = q.upper;
      wald_cut[free[k]].second = true;
    }
  }
  for (std::size_t p = 0; p < params.size(); ++p) {
    ParameterEstimate& e = res.parameters[p];
    std::vector<std::string> flags;
    if (e.fixed) flags.emplace_back("fixed");
    if (!e.fixed && on_lower_bound(params[p], e.value)) flags.emplace_back("at lower bound");
    if (!e.fixed && on_upper_bound(params[p], e.value)) flags.emplace_back("at upper bound");
    if (!e.fixed && !e.identifiable) flags.emplace_back("not identifiable");
    if (wald_cut[p].first) flags.emplace_back("Wald cut at lower bound");
    if (wald_cut[p].second) flags.emplace_back("Wald cut at upper bound");
    e.flags = fmt::format("{}", fmt::join(flags, ";"));
  }
  for (std::size_t k = 0; k < nf; ++k) {
    const Parameter& p = params[free[k]];
    const double v = res.parameters[free[k]].value;
    if (on_lower_bound(p, v) || on_upper_bound(p, v))
      res.warnings.push_back(
          fmt::format("{} = {:g} is on a bound: its Wald interval assumes it is not (the profile interval does not)",
                      p.name, v));
  }
  // Austin's hump above the top size, undetermined: what the engineer can do about it, in words.
  const ParameterEstimate* mu = nullptr;
  const ParameterEstimate* lambda = nullptr;
  for (const ParameterEstimate& e : res.parameters) {
    if (e.name == "mu_um") mu = &e;
    if (e.name == "lambda") lambda = &e;
  }
  const double top_um = units::m_to_um(fp.model().grid().upper_m(0));
  if (mu && lambda && !mu->fixed && !lambda->fixed && (!mu->identifiable || !lambda->identifiable) && mu->value > top_um)
    res.warnings.push_back(fmt::format(
        "the rate's maximum lies above the top size (mu_um = {:g} µm, top size {:g} µm): the data show no hump, only "
        "k_i = a·x^α; --model power-law fits that with two parameters fewer (or fix mu_um and lambda)",
        mu->value, top_um));
}

// Data, model and residuals on the sieve grid, the model's 95 % interval at every measured point
// (delta method, var = g Σ gᵀ with g = ∂model/∂internal = −sd ∂r/∂internal), and the goodness of
// fit: RMSE and R² of the unweighted residuals, AIC and BIC of the weighted ones.
void assemble_predictions(const MeasuredPsd& data, const FitProblem& fp, const std::vector<double>& values,
                          const std::vector<double>& r, const std::vector<double>& jac, const Eigen::MatrixXd& cov_int,
                          double t95, FitResult& res) {
  const std::size_t nf = fp.free_index().size(), nt = data.times_s.size(), ns = data.classes();
  const auto predicted = fp.predict(values);
  res.times_s = data.times_s;
  res.sieve_upper_edges_m = data.upper_edges_m;
  res.measured = data.mass_fraction;
  res.predicted = predicted;
  res.weighted_residual.assign(nt, std::vector<double>(ns, kNaN));
  res.std_dev.assign(nt, std::vector<double>(ns, kNaN));
  res.predicted_ci95_low.assign(nt, std::vector<double>(ns, kNaN));
  res.predicted_ci95_high = res.predicted_ci95_low;
  double mean_y = 0.0;
  std::size_t count = 0;
  for (std::size_t t = 1; t < nt; ++t)
    for (std::size_t i = 0; i < ns; ++i)
      if (!std::isnan(data.mass_fraction[t][i])) {
        mean_y += data.mass_fraction[t][i];
        ++count;
      }
  mean_y /= static_cast<double>(count);
  const std::vector<double> sd = fp.residual_sd();
  double sum_e2 = 0.0, ss_tot = 0.0;
  std::size_t o = 0;  // observations are in time-major, class-minor order (FitProblem)
  for (std::size_t t = 1; t < nt; ++t)
    for (std::size_t i = 0; i < ns; ++i) {
      const double y = data.mass_fraction[t][i];
      if (std::isnan(y)) continue;
      const double e = y - predicted[t][i];
      sum_e2 += e * e;
      ss_tot += (y - mean_y) * (y - mean_y);
      res.weighted_residual[t][i] = r[o];
      res.std_dev[t][i] = sd[o];
      Eigen::VectorXd g(static_cast<Eigen::Index>(nf));
      for (std::size_t k = 0; k < nf; ++k) g(static_cast<Eigen::Index>(k)) = -sd[o] * jac[o * nf + k];
      const double var = g.dot(cov_int * g);
      if (std::isfinite(var)) {
        const double half = t95 * std::sqrt(std::max(var, 0.0));
        // A mass fraction lies in [0, 1]; the band is cut there, as the parameters' Wald intervals are.
        res.predicted_ci95_low[t][i] = std::max(predicted[t][i] - half, 0.0);
        res.predicted_ci95_high[t][i] = std::min(predicted[t][i] + half, 1.0);
      }
      ++o;
    }
  res.rmse = std::sqrt(sum_e2 / static_cast<double>(count));
  res.r_squared = 1.0 - sum_e2 / ss_tot;
  const double N = static_cast<double>(r.size()), P = static_cast<double>(nf);
  const double log_term = N * std::log(std::max(2.0 * res.cost / N, 1e-300));
  res.aic = log_term + 2.0 * P;
  res.bic = log_term + P * std::log(N);
}

// Without an error model, one common σ weights every value alike. Sieve data mostly scatter in
// proportion to the value; when the residuals say so (the slope of ln|e| against ln m, which is
// d ln σ/d ln m: 0 for a common σ, 1 for a relative one, above 0.5 here), a warning names the
// relative error they show, 1.4826 × the median of |e|/m over the values above 1e-4 (a robust σ:
// an unweighted fit misses the small values by more than their scatter, which an RMS would count),
// so that the user can weight them as they scatter (estimation/README.md "Error model").
void suggest_error_model(std::size_t free_parameters, bool robust, FitResult& res) {
  if (!res.error_model_estimated) return;
  std::vector<double> log_m, log_e, relative;
  for (std::size_t t = 1; t < res.measured.size(); ++t)
    for (std::size_t i = 0; i < res.measured[t].size(); ++i) {
      const double y = res.measured[t][i], m = res.predicted[t][i];
      if (std::isnan(y) || !(m > 1e-4)) continue;
      const double e = y - m;
      relative.push_back(std::abs(e) / m);
      if (e == 0.0) continue;
      log_m.push_back(std::log(m));
      log_e.push_back(std::log(std::abs(e)));
    }
  const std::size_t n = log_m.size();
  if (n < 10 || n <= free_parameters) return;
  const double mean_m = std::accumulate(log_m.begin(), log_m.end(), 0.0) / static_cast<double>(n);
  const double mean_e = std::accumulate(log_e.begin(), log_e.end(), 0.0) / static_cast<double>(n);
  double sxx = 0.0, sxy = 0.0;
  for (std::size_t k = 0; k < n; ++k) {
    sxx += (log_m[k] - mean_m) * (log_m[k] - mean_m);
    sxy += (log_m[k] - mean_m) * (log_e[k] - mean_e);
  }
  if (!(sxx > 0.0)) return;
  res.scatter_slope = sxy / sxx;
  if (res.scatter_slope <= 0.5) return;
  const auto middle = relative.begin() + static_cast<std::ptrdiff_t>(relative.size() / 2);
  std::nth_element(relative.begin(), middle, relative.end());
  res.suggested_relative_error = 1.4826 * *middle;
  res.warnings.push_back(fmt::format(
      "the residuals grow with the value (|e| ∝ value^{:.2f}): one common σ is not how these data scatter; "
      "they scatter by about {:.2g} of the value, so --relative-error {:.2g} would weight them as they scatter{}",
      res.scatter_slope, res.suggested_relative_error, res.suggested_relative_error,
      robust ? "" : " (--robust-covariance gives intervals that follow each residual's scatter as it is)"));
}

// Fitted rates per model class with 95 % intervals, var(ln k_i) = g Σ gᵀ, g = ∂ ln k_i/∂(internal),
// and class 1's cumulative B for the report. Σ is the pseudo-inverse covariance, which keeps the
// weakly determined directions (their variance widens the interval, as it should) and drops the
// null ones: k_i is left without a Wald interval (NaN, flagged) where it moves along a null
// direction or its interval spans more than a factor e, i.e. where the data do not determine k_i
// itself. A k_i made of parameters that are not determined one by one (the hump's μ and Λ above
// the top size) is still determined when the data see it, e.g. the top class's k_1 through m_1(t),
// and then gets its interval.
void assemble_rates(const FitProblem& fp, const std::vector<double>& values, const Eigen::MatrixXd& cov_int,
                    const Identifiability& id, double t95, FitResult& res) {
  const auto& free = fp.free_index();
  const std::size_t nf = free.size();
  const std::vector<double> chain = chain_factors(fp, values);
  const ModelInstance instance = fp.model().instantiate(values);
  const SizeGrid& grid = fp.model().grid();
  for (std::size_t i = 0; i < grid.size(); ++i)
    res.breakage_cumulative_of_class_1.push_back(instance.model->breakage().cumulative(i, 0));
  for (std::size_t i = 0; i < grid.size(); ++i) {
    res.model_upper_edges_m.push_back(grid.upper_m(i));
    const double k = instance.rate_per_s[i];
    const double k_per_min = units::per_s_to_per_minute(k);
    res.rate_per_min.push_back(k_per_min);
    double var = 0.0;
    std::vector<std::string> moved_by;
    if (k > 0.0) {
      Eigen::VectorXd g(static_cast<Eigen::Index>(nf));
      for (std::size_t a = 0; a < nf; ++a) g(static_cast<Eigen::Index>(a)) = instance.drate_per_s[free[a]][i] * chain[a] / k;
      var = g.dot(cov_int * g);
      // Cosine between the gradient and a null direction, in relative-change coordinates: where
      // k_i does not move along the direction it is rounding (the SVD resolves a null vector to
      // about 1e-16 · σ_max/gap); where it does, order 1. 1e-6 separates the two.
      const Eigen::VectorXd g_relative = g.cwiseProduct(id.column_scale);
      const double size = g_relative.norm();
      for (std::size_t q = 0; q < id.null_directions.size(); ++q)
        if (size > 0.0 && std::abs(g_relative.dot(id.null_directions[q])) > 1e-6 * size)
          moved_by.push_back(id.null_direction_names[q]);
    }
    // As for a parameter (identifiability()): where the 95 % change of ln k_i exceeds 1 (a factor e
    // either way) the data do not determine k_i, and a Wald interval such as [0.003, 49000] /min (the
    // fast fraction of a two-population fit with f = 0.006) would only dress that up as a number.
    const double wald_half = t95 * std::sqrt(std::max(var, 0.0));
    std::string flag;
    if (!moved_by.empty())
      flag = fmt::format("Wald not determined (moves with {})", fmt::join(moved_by, " and "));
    else if (wald_half > 1.0)
      flag = fmt::format("Wald not determined (a 95 % change of ln k_i of {:.3g})", wald_half);
    res.rate_wald_flags.push_back(flag);
    const double half = !flag.empty() || !std::isfinite(var) ? kNaN : wald_half;
    res.rate_ci95_low_per_min.push_back(k_per_min * std::exp(-half));
    res.rate_ci95_high_per_min.push_back(k_per_min * std::exp(half));
  }
}

}  // namespace

std::string FitResult::rate_flags(std::size_t i) const {
  std::vector<std::string> words;
  if (i < rate_wald_flags.size() && !rate_wald_flags[i].empty()) words.push_back(rate_wald_flags[i]);
  if (i < rate_profile_flags.size() && !rate_profile_flags[i].empty()) words.push_back(rate_profile_flags[i]);
  return fmt::format("{}", fmt::join(words, ";"));
}

bool ParameterEstimate::has_flag(std::string_view flag) const {
  if (flag.empty()) return false;
  for (std::size_t begin = 0; begin <= flags.size();) {
    const std::size_t end = std::min(flags.find(';', begin), flags.size());
    if (std::string_view(flags).substr(begin, end - begin) == flag) return true;
    begin = end + 1;
  }
  return false;
}

// ---- Options --------------------------------------------------------------------------------

const char* JacobianTypeToString(JacobianType type) {
  return type == JacobianType::kNumeric ? "numeric" : "sensitivities";
}

bool StringToJacobianType(std::string_view value, JacobianType* type) {
  for (JacobianType t : {JacobianType::kSensitivities, JacobianType::kNumeric})
    if (value == JacobianTypeToString(t)) {
      *type = t;
      return true;
    }
  return false;
}

const char* ForwardSolverTypeToString(ForwardSolverType type) {
  return type == ForwardSolverType::kCvode ? "cvode" : "auto";
}

bool StringToForwardSolverType(std::string_view value, ForwardSolverType* type) {
  for (ForwardSolverType t : {ForwardSolverType::kAuto, ForwardSolverType::kCvode})
    if (value == ForwardSolverTypeToString(t)) {
      *type = t;
      return true;
    }
  return false;
}

const char* LossTypeToString(LossType type) {
  switch (type) {
    case LossType::kHuber:
      return "huber";
    case LossType::kCauchy:
      return "cauchy";
    case LossType::kSoftL1:
      return "soft_l1";
    case LossType::kNone:
      break;
  }
  return "none";
}

bool StringToLossType(std::string_view value, LossType* type) {
  for (LossType t : {LossType::kNone, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1})
    if (value == LossTypeToString(t)) {
      *type = t;
      return true;
    }
  return false;
}

bool FitOptions::Validate(std::string* error) const {
  auto fail = [&](std::string message) {
    if (error) *error = std::move(message);
    return false;
  };
  if (refine < 1) return fail("--refine must be at least 1");
  if (!(loss_scale > 0.0) || !std::isfinite(loss_scale)) return fail("--loss-scale must be positive");
  if (!(relative_error >= 0.0) || !(absolute_error >= 0.0) || !std::isfinite(relative_error) ||
      !std::isfinite(absolute_error))
    return fail("--relative-error and --absolute-error must be finite and >= 0");
  if (!(kinetics_reference_m >= 0.0) || !std::isfinite(kinetics_reference_m))
    return fail("--kinetics-reference-um must be positive (or 0 for the default)");
  if (max_iterations < 1) return fail("--max-iterations must be at least 1");
  for (const auto& [name, value] : {std::pair{"--ftol", function_tolerance}, std::pair{"--gtol", gradient_tolerance},
                                    std::pair{"--xtol", parameter_tolerance},
                                    std::pair{"--rtol", integration.relative_tolerance},
                                    std::pair{"--atol", integration.absolute_tolerance}})
    if (!(value > 0.0) || !std::isfinite(value)) return fail(fmt::format("{} must be positive", name));
  if (!(singular_value_floor > 0.0 && singular_value_floor < 1.0))
    return fail("singular_value_floor must lie in (0, 1)");
  // A robust loss acts per observation, one residual block each (build_problem); central
  // differences per block would integrate the model 2P times for every observation.
  if (loss != LossType::kNone && jacobian == JacobianType::kNumeric)
    return fail("--loss needs --jacobian sensitivities (a robust loss is applied per observation)");
  // The sandwich is built from the plain residuals; a robust loss reweights them, and the two
  // answers to one question (residuals that do not follow the error model) would mix.
  if (loss != LossType::kNone && robust_covariance)
    return fail("--robust-covariance and --loss are two answers to the same question: choose one");
  return true;
}

// ---- The fit --------------------------------------------------------------------------------

FitResult fit(const MeasuredPsd& data, const FitOptions& options) {
  const auto clock_start = std::chrono::steady_clock::now();
  FitResult res = estimate(data, options);
  if (options.profile_intervals) {
    const auto clock_profiles = std::chrono::steady_clock::now();
    add_profile_intervals(data, options, res);
    // A profile that went below the optimum found a better point than the optimiser: restart the
    // fit from it (twice at most), so that the intervals are the optimum's, not a local minimum's.
    for (std::size_t restart = 0; restart < 2 && !res.profile_lower_values.empty(); ++restart) {
      FitOptions again = options;
      again.latin_hypercube_starts = 0;
      again.first_order_start_for_kinetics = false;
      again.austin_start_for_free_k = false;
      const FitProblem probe(data, options);
      const std::vector<Parameter>& params = probe.parameters();
      for (std::size_t p = 0; p < params.size() && p < res.profile_lower_values.size(); ++p)
        if (!params[p].fixed) again.start[params[p].name] = res.profile_lower_values[p];
      FitResult better = estimate(data, again);
      if (!(better.cost < res.cost)) break;
      better.profile_restarts = res.profile_restarts + 1;
      better.start_fit = res.start_fit;  // the restart refines the fit that gave the start
      better.start_fit_seconds += res.start_fit_seconds;
      better.starts.insert(better.starts.begin(), res.starts.begin(), res.starts.end());
      better.solver_seconds += res.solver_seconds;
      better.forward_solves_closed_form += res.forward_solves_closed_form;
      better.forward_solves_integrated += res.forward_solves_integrated;
      better.profile_evaluations += res.profile_evaluations;
      const std::size_t evaluations = better.profile_evaluations;
      res = std::move(better);
      add_profile_intervals(data, options, res);
      res.profile_evaluations += evaluations;
      res.warnings.push_back(fmt::format(
          "a profile found a lower cost than the optimiser's optimum; the fit restarted from there (restart {})",
          res.profile_restarts));
    }
    res.profile_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_profiles).count();
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  return res;
}

namespace {

FitResult estimate(const MeasuredPsd& data, const FitOptions& options) {
  const auto clock_start = std::chrono::steady_clock::now();
  if (std::string error; !options.Validate(&error)) throw InputError(error);
  if (options.kinetics != &first_order_kinetics() && options.first_order_start_for_kinetics)
    return fit_from_first_order(data, options, clock_start);
  const FitModel* fit_model = find_fit_model(options.model);
  if (fit_model != nullptr && fit_model->rates_are_parameters && options.austin_start_for_free_k) return fit_from_power_law(data, options, clock_start);

  FitProblem fp(data, options);
  fp.reuse_jacobians(options.jacobian == JacobianType::kSensitivities);
  const std::size_t nf = fp.free_index().size();
  FitResult res;
  res.model = options.model;
  res.jacobian = JacobianTypeToString(options.jacobian);
  res.warnings = options.input_warnings;
  if (auto warning = coarse_grid_warning(data, options)) res.warnings.push_back(*warning);

  // Every start, the lowest final cost wins.
  const std::vector<std::vector<double>> starts = starting_points(fp, options);
  std::vector<double> best;
  double best_cost = std::numeric_limits<double>::infinity();
  std::size_t best_start = 0;
  for (const auto& start : starts) {
    const StartOutcome outcome = solve_from(fp, options, start);
    res.solver_seconds += outcome.seconds;
    res.starts.push_back(summarise(fp, start, outcome));
    if (options.on_start_done) options.on_start_done(res.starts.size(), starts.size(), res.starts.back());
    if (outcome.usable && outcome.final_cost < best_cost) {
      best_cost = outcome.final_cost;
      best = outcome.x;
      best_start = res.starts.size() - 1;
    }
  }
  if (best.empty()) throw std::runtime_error("no start gave a usable solution: " + res.starts.front().message);
  for (const StartSummary& ss : res.starts)
    if (ss.usable && ss.final_cost <= best_cost * (1.0 + 1e-6) + 1e-300) ++res.starts_at_best;
  res.iterations = res.starts[best_start].iterations;
  res.termination = res.starts[best_start].message;
  res.converged = res.starts[best_start].converged;
  if (!res.converged) res.warnings.push_back("Ceres did not report convergence: " + res.termination);

  // The statistics at the optimum, from the residuals and the (exact) sensitivity Jacobian there.
  std::vector<double> r, jac;
  if (!fp.evaluate(best, r, &jac)) throw std::runtime_error("the model cannot be evaluated at the optimum");
  const std::vector<double> values = fp.to_values(best);
  // The instance must outlive the loop: a range-for keeps only the last temporary alive (C++20).
  const ModelInstance at_optimum = fp.model().instantiate(values);
  for (const std::string& w : at_optimum.model->breakage().warnings()) res.warnings.push_back("breakage at the optimum: " + w);
  double ss_res = 0.0;
  for (double v : r) ss_res += v * v;
  res.observations = r.size();
  res.degrees_of_freedom = r.size() - nf;
  res.cost = 0.5 * ss_res;
  res.residual_variance = ss_res / static_cast<double>(res.degrees_of_freedom);
  describe_error_model(data, options, res);
  const double t95 = student_t_quantile(0.975, static_cast<double>(res.degrees_of_freedom));
  const Eigen::MatrixXd cov_int = options.robust_covariance
                                      ? sandwich_covariance(r, jac, nf, options.singular_value_floor)
                                      : internal_covariance(fp, options, best, res.residual_variance, res.warnings);
  Identifiability id = identifiability(fp, options, values, jac, std::sqrt(res.residual_variance), t95);
  res.singular_values = std::move(id.singular_values);
  res.non_identifiable = std::move(id.sentences);
  assemble_parameters(fp, values, cov_int, id.identifiable, t95, res);
  assemble_predictions(data, fp, values, r, jac, cov_int, t95, res);
  assemble_rates(fp, values, cov_int, id, t95, res);
  suggest_error_model(nf, options.robust_covariance, res);
  std::tie(res.forward_solves_closed_form, res.forward_solves_integrated) = fp.forward_solve_counts();
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - clock_start).count();
  return res;
}

}  // namespace

}  // namespace millpbm::estimation
