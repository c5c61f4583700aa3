#include "estimation/profile_likelihood.h"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <memory>
#include <mutex>
#include <stdexcept>
#include <thread>

#include "estimation/student_t.h"
#include "src/common/units.h"

namespace millpbm::estimation {
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kRateProfileSpan = 1e4;  // how far a k_i profile walks, as a factor either way

using Vector = Eigen::VectorXd;
using Matrix = Eigen::MatrixXd;

// The quantity g(x) being profiled, in internal coordinates x of the free parameters, with ∇g:
// a free parameter itself (g = x_k), or ln k_i of a class (k_i in 1/min).
struct Target {
  std::optional<std::size_t> free_k;  // a parameter
  std::size_t rate_class = 0;         // else the class whose ln k_i
  double lower = -kInf, upper = kInf;  // the values g may take (a parameter's bounds)
};

struct Evaluation {
  double cost = kNaN;  // ½ Σ r²
  Vector gradient_cost;  // Jᵀ r
  Matrix normal;         // JᵀJ
  double g = kNaN;
  Vector gradient_g;
};

class Profiler {
 public:
  Profiler(const FitProblem& fp, double cost_min, double s2) : fp_(fp), cost_min_(cost_min), s2_(s2) {
    const auto& params = fp.parameters();
    for (std::size_t p : fp.free_index()) {
      const Parameter& q = params[p];
      lower_.push_back(q.log_scale ? std::log(q.lower) : q.lower);
      upper_.push_back(q.log_scale ? std::log(q.upper) : q.upper);
      log_scale_.push_back(q.log_scale);
    }
  }

  std::size_t evaluations() const { return evaluations_; }

  std::optional<Evaluation> evaluate(const Target& target, const std::vector<double>& x) const {
    std::vector<double> r, jac;
    ++evaluations_;
    if (!fp_.evaluate(x, r, &jac)) return std::nullopt;
    const std::size_t nf = x.size(), nr = r.size();
    std::optional<Evaluation> e = target_at(target, x);
    if (!e) return std::nullopt;
    const Eigen::Map<const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> J(
        jac.data(), static_cast<Eigen::Index>(nr), static_cast<Eigen::Index>(nf));
    const Eigen::Map<const Vector> rv(r.data(), static_cast<Eigen::Index>(nr));
    e->cost = 0.5 * rv.squaredNorm();
    if (e->cost < lowest_cost_) {
      lowest_cost_ = e->cost;
      lowest_x_ = x;
    }
    e->gradient_cost = J.transpose() * rv;
    e->normal = J.transpose() * J;
    return e;
  }

  // g and ∇g alone (no model solve).
  std::optional<Evaluation> target_at(const Target& target, const std::vector<double>& x) const {
    const std::size_t nf = x.size();
    Evaluation e;
    e.gradient_g = Vector::Zero(static_cast<Eigen::Index>(nf));
    if (target.free_k) {
      e.g = x[*target.free_k];
      e.gradient_g(static_cast<Eigen::Index>(*target.free_k)) = 1.0;
    } else {
      const std::vector<double> values = fp_.to_values(x);
      ModelInstance instance;
      try {
        instance = fp_.model().instantiate(values);
      } catch (const std::exception&) {
        return std::nullopt;
      }
      const double k = instance.rate_per_s[target.rate_class];
      if (!(k > 0.0)) return std::nullopt;
      e.g = std::log(units::per_s_to_per_minute(k));
      const auto& free = fp_.free_index();
      for (std::size_t a = 0; a < nf; ++a)
        e.gradient_g(static_cast<Eigen::Index>(a)) =
            instance.drate_per_s[free[a]][target.rate_class] * (log_scale_[a] ? values[free[a]] : 1.0) / k;
    }
    return e;
  }

  // min ½|r(x)|² subject to g(x) = v and the bounds, from `x` (updated): Gauss–Newton steps on the
  // KKT system of the linearised constraint, Levenberg-damped, with the variables a step would take
  // past a bound held on it. Returns the deviance 2 (C − C_min)/s², or NaN when it fails or
  // cannot reach g = v inside the bounds.
  double deviance_at(const Target& target, double v, std::vector<double>& x) const {
    const std::size_t nf = x.size();
    for (std::size_t a = 0; a < nf; ++a) x[a] = std::clamp(x[a], lower_[a], upper_[a]);
    if (target.free_k) x[*target.free_k] = std::clamp(v, lower_[*target.free_k], upper_[*target.free_k]);
    std::optional<Evaluation> e = evaluate(target, x);
    if (!e) return kNaN;
    double damping = 1e-10;
    for (int iteration = 0; iteration < 12; ++iteration) {
      std::vector<bool> held(nf, false);
      Vector step;
      double multiplier = 0.0;
      // Up to nf passes: each holds the variables the step would take past a bound.
      for (std::size_t pass = 0; pass <= nf; ++pass) {
        step = kkt_step(*e, v, x, held, damping, multiplier);
        bool clamped = false;
        for (std::size_t a = 0; a < nf; ++a) {
          if (held[a]) continue;
          const double to = x[a] + step(static_cast<Eigen::Index>(a));
          if (to < lower_[a] - 1e-15 || to > upper_[a] + 1e-15) {
            held[a] = true;
            clamped = true;
          }
        }
        if (!clamped) break;
      }
      // Converged when the Gauss–Newton model promises less than the tolerance below and the
      // constraint holds: no need to evaluate the step.
      const double promised = -(e->gradient_cost.dot(step) + 0.5 * step.dot(e->normal * step));
      if (promised <= 1e-5 * s2_ && std::abs(e->g - v) < 1e-9 * std::max(1.0, std::abs(v))) break;
      // From a good prediction (the walk's Wald direction) the first step is short and the
      // Gauss–Newton model of the cost along it is exact to third order in the step: where it
      // promises less than 0.02 s² (the deviance moves by 0.04 of a threshold near 4), take the
      // model's value instead of evaluating the step — one model solve per profile point.
      if (iteration == 0 && promised >= 0.0 && promised <= 0.02 * s2_) {
        for (std::size_t a = 0; a < nf; ++a)
          x[a] = std::clamp(x[a] + step(static_cast<Eigen::Index>(a)), lower_[a], upper_[a]);
        return 2.0 * (e->cost - promised - cost_min_) / s2_;
      }
      std::vector<double> trial(nf);
      for (std::size_t a = 0; a < nf; ++a)
        trial[a] = std::clamp(x[a] + step(static_cast<Eigen::Index>(a)), lower_[a], upper_[a]);
      const std::optional<Evaluation> next = evaluate(target, trial);
      const double violation = std::abs(e->g - v), next_violation = next ? std::abs(next->g - v) : kInf;
      // Merit: the cost plus a penalty on the constraint, weighted above the constraint's Lagrange
      // multiplier (the cost per unit of g: an exact penalty needs weight > |λ|) so that a step may
      // trade one for the other. Without the multiplier the weight (then 10(|∇C·∇g| + 1), about 10
      // at the optimum) was below the ≈ 600 it takes to move ln k_1 by its Wald half-width: every
      // step towards g = v was refused, and the point came back as unreachable or far too costly.
      const double weight =
          std::max(10.0 * (std::abs(e->gradient_cost.dot(e->gradient_g)) + 1.0), 2.0 * std::abs(multiplier));
      const bool better =
          next && std::isfinite(next->cost) &&
          next->cost + weight * next_violation <= e->cost + weight * violation + 1e-14 * std::max(e->cost, 1e-300);
      if (!better) {
        // An integrated model's cost carries the integrator's noise (rtol): a step that promised
        // less than 1e-3 s² (the deviance to 2e-3) and did not pay is noise, not a direction —
        // once g = v holds. Before, a step that must raise the cost to reach g = v promises less
        // than nothing, and stopping there gave up on a reachable point (an "open" profile end).
        if (promised <= 1e-3 * s2_ && violation < 1e-9 * std::max(1.0, std::abs(v))) break;
        damping = std::max(damping * 10.0, 1e-6);
        if (damping > 1e8) break;
        continue;
      }
      const double decrease = e->cost - next->cost;
      const double step_size = step.lpNorm<Eigen::Infinity>();
      x = trial;
      e = next;
      damping = std::max(damping / 10.0, 1e-12);
      // The deviance is wanted to 1e-4 (its threshold is ≈ 4): a cost decrease below 1e-5 s²/2
      // with the constraint met changes it by less; Gauss–Newton converges quadratically there.
      if (step_size < 1e-10 ||
          (std::abs(decrease) <= 1e-5 * s2_ && next_violation < 1e-9 * std::max(1.0, std::abs(v))))
        break;
    }
    // Deep along a curved valley (μ and Λ of a hump near the top size) the damped steps can run
    // out of iterations a hair from g = v (1e-6 in ln k_i): Newton steps on g alone, along ∇g over
    // the variables inside their bounds, close that gap at a cost change of order λ·1e-6, which
    // the deviance does not feel; before, such a point counted as unreachable and the side "open".
    // |g − v| relative to max(1, |v|): reached below 1e-7 (the reachability test below), restored
    // from below 1e-3.
    auto gap = [&] { return std::abs(e->g - v) / std::max(1.0, std::abs(v)); };
    for (int restore = 0; restore < 4 && gap() > 1e-7 && gap() < 1e-3; ++restore) {
      Vector direction = e->gradient_g;
      for (std::size_t a = 0; a < nf; ++a) {
        const bool at_lower = x[a] <= lower_[a] && direction(static_cast<Eigen::Index>(a)) * (v - e->g) < 0.0;
        const bool at_upper = x[a] >= upper_[a] && direction(static_cast<Eigen::Index>(a)) * (v - e->g) > 0.0;
        if (at_lower || at_upper) direction(static_cast<Eigen::Index>(a)) = 0.0;
      }
      const double along = direction.dot(e->gradient_g);
      if (!(along > 0.0)) break;
      std::vector<double> trial(nf);
      for (std::size_t a = 0; a < nf; ++a)
        trial[a] = std::clamp(x[a] + direction(static_cast<Eigen::Index>(a)) * (v - e->g) / along, lower_[a], upper_[a]);
      std::optional<Evaluation> next = evaluate(target, trial);
      if (!next || !std::isfinite(next->cost)) break;
      x = trial;
      e = next;
    }
    if (gap() > 1e-7) return kNaN;  // g = v not reachable
    return 2.0 * (e->cost - cost_min_) / s2_;
  }

 private:
  // The KKT step [H + μ diag(H), ∇g; ∇gᵀ, 0] [Δ; λ] = [−Jᵀr; v − g] over the variables not held
  // (Δ = 0 for those).
  Vector kkt_step(const Evaluation& e, double v, const std::vector<double>&, const std::vector<bool>& held,
                  double damping, double& multiplier) const {
    multiplier = 0.0;
    const std::size_t nf = held.size();
    std::vector<std::size_t> active;
    for (std::size_t a = 0; a < nf; ++a)
      if (!held[a]) active.push_back(a);
    const auto na = static_cast<Eigen::Index>(active.size());
    Vector g_active(na);
    for (Eigen::Index i = 0; i < na; ++i) g_active(i) = e.gradient_g(static_cast<Eigen::Index>(active[i]));
    const bool constrained = g_active.lpNorm<Eigen::Infinity>() > 0.0;
    const Eigen::Index size = na + (constrained ? 1 : 0);
    Matrix kkt = Matrix::Zero(size, size);
    Vector rhs = Vector::Zero(size);
    for (Eigen::Index i = 0; i < na; ++i) {
      const auto ai = static_cast<Eigen::Index>(active[i]);
      for (Eigen::Index j = 0; j < na; ++j) kkt(i, j) = e.normal(ai, static_cast<Eigen::Index>(active[j]));
      kkt(i, i) += damping * std::max(e.normal(ai, ai), 1e-12);
      rhs(i) = -e.gradient_cost(ai);
    }
    if (constrained) {
      kkt.block(0, na, na, 1) = g_active;
      kkt.block(na, 0, 1, na) = g_active.transpose();
      rhs(na) = v - e.g;
    }
    Vector step = Vector::Zero(static_cast<Eigen::Index>(nf));
    // Every variable held (all on bounds): no step; nor where the model gave no finite derivatives.
    if (size == 0 || !kkt.allFinite() || !rhs.allFinite()) return step;
    const Vector solution = kkt.completeOrthogonalDecomposition().solve(rhs);
    for (Eigen::Index i = 0; i < na; ++i) step(static_cast<Eigen::Index>(active[i])) = solution(i);
    if (constrained && std::isfinite(solution(na))) multiplier = solution(na);
    return step;
  }

  const FitProblem& fp_;
  double cost_min_, s2_;
  std::vector<double> lower_, upper_;
  std::vector<bool> log_scale_;
  mutable std::size_t evaluations_ = 0;
  // The lowest cost any profile point reached, and where (internal coordinates).
  mutable double lowest_cost_ = kInf;
  mutable std::vector<double> lowest_x_;

 public:
  double lowest_cost() const { return lowest_cost_; }
  const std::vector<double>& lowest_x() const { return lowest_x_; }
};

struct Side {
  double end = kNaN;  // the interval's end (g units), NaN when open
  bool open = false;
  bool lower_cost = false;
};

// Walks from the optimum along one side (direction ±1) until the deviance reaches `threshold`,
// then refines the crossing on √deviance (linear in g for a linear model) by regula falsi.
Side walk(const Profiler& profiler, const Target& target, const std::vector<double>& best, double g_best,
          double direction, double first_step, const Vector& predictor, double threshold) {
  Side side;
  const double root = std::sqrt(threshold);
  const double limit = direction > 0 ? target.upper : target.lower;
  double v_in = g_best, root_in = 0.0;  // last point inside (√D below the threshold)
  std::vector<double> x_in = best;
  double step = first_step;
  std::optional<double> v_out, root_out;
  std::vector<double> x_out;
  auto solve = [&](double v, const std::vector<double>& from, double from_v, std::vector<double>& x) {
    x = from;
    for (std::size_t a = 0; a < x.size(); ++a) x[a] += predictor(static_cast<Eigen::Index>(a)) * (v - from_v);
    double d = profiler.deviance_at(target, v, x);
    // A point that claims to lie well outside (√D above 1.5 √threshold, where the walk aims at
    // √threshold) or fails is solved again from the last point inside
    // without the Wald predictor: along a weakly determined direction (μ and Λ of a hump above the
    // top size) the predictor's linear step runs far along the valley into the bounds, and the
    // constrained Gauss–Newton from there can stop above the profile (on 50 replicates of the
    // foreign cumulative-kinetic table, k_1's profile interval then missed the truth 3 times more
    // than its Wald interval). The lower deviance is the profile's.
    if (!(d < 2.25 * threshold)) {
      std::vector<double> again = from;
      const double d_again = profiler.deviance_at(target, v, again);
      if (d_again < d || std::isnan(d)) {
        d = d_again;
        x = std::move(again);
      }
    }
    if (d < -1e-6 * threshold) side.lower_cost = true;
    return std::sqrt(std::max(d, 0.0)) * (std::isnan(d) ? kNaN : 1.0);
  };
  for (int trial = 0; trial < 12 && !v_out; ++trial) {
    double v = v_in + direction * step;
    const bool at_limit = direction > 0 ? v >= limit : v <= limit;
    if (at_limit) v = limit;
    std::vector<double> x;
    const double r = solve(v, x_in, v_in, x);
    if (std::isnan(r)) {
      // Not reachable (a rate beyond what the bounds allow) or not evaluable: halve towards the
      // last point inside; after a few halvings the side is open.
      step *= 0.5;
      if (step < 1e-6 * std::max(1.0, std::abs(first_step))) break;
      continue;
    }
    // √D is linear in g for a linear model: where the first point lands within 10 % of the
    // threshold, the line through the optimum and it gives the end (an error of about a tenth of
    // the profile's departure from that line, which is small where the point is that close).
    if (trial == 0 && r > 0.9 * root && r < 1.1 * root && !at_limit) {
      side.end = v_in + (v - v_in) * root / r;
      return side;
    }
    if (r >= root) {
      v_out = v;
      root_out = r;
      x_out = x;
      break;
    }
    if (at_limit) {
      side.open = true;
      return side;
    }
    // Extrapolate √D linearly to the threshold, 1.5–4 times the last step.
    const double slope = (r - root_in) / std::abs(v - v_in);
    const double wanted = slope > 0.0 ? (root - r) / slope : 4.0 * step;
    v_in = v;
    root_in = r;
    x_in = x;
    step = std::clamp(wanted * 1.05, 0.25 * step, 4.0 * step);
  }
  if (!v_out) {
    side.open = true;
    return side;
  }
  // Regula falsi (Illinois) between the last point inside and the first outside.
  double a = v_in, ra = root_in, b = *v_out, rb = *root_out;
  std::vector<double> xa = x_in;
  int kept = 0;
  for (int refine = 0; refine < 8; ++refine) {
    const double v = a + (b - a) * (root - ra) / (rb - ra);
    std::vector<double> x;
    const double r = solve(v, xa, a, x);
    if (std::isnan(r)) break;
    // 1.5 % of t: the end then sits within about 1.5 % of the interval's half-width.
    if (std::abs(r - root) < 1.5e-2 * root) {
      side.end = v;
      return side;
    }
    if (r < root) {
      a = v;
      ra = r;
      xa = x;
      if (++kept >= 2) rb = root + (rb - root) / 2.0;  // Illinois: unstick the fixed end
    } else {
      b = v;
      rb = r;
      kept = 0;
    }
  }
  side.end = a + (b - a) * (root - ra) / (rb - ra);
  return side;
}

struct Interval {
  double low = kNaN, high = kNaN;  // g units
  std::string flags;
};

Interval profile(const Profiler& profiler, const Target& target, const std::vector<double>& best,
                 const Matrix& covariance, double threshold, double fallback_step) {
  Interval out;
  const std::optional<Evaluation> at = profiler.target_at(target, best);
  if (!at) {
    out.flags = "not evaluable";
    return out;
  }
  // The Wald direction: how the others move per unit of g along the quadratic approximation,
  // Σ∇g / (∇gᵀ Σ ∇g), and the Wald half-width as the first step.
  Vector predictor = Vector::Zero(static_cast<Eigen::Index>(best.size()));
  double first_step = fallback_step;
  const Vector sg = covariance * at->gradient_g;
  const double variance = at->gradient_g.dot(sg);
  if (std::isfinite(variance) && variance > 0.0 && sg.allFinite()) {
    predictor = sg / variance;
    first_step = std::sqrt(threshold * variance);
  } else if (target.free_k) {
    predictor(static_cast<Eigen::Index>(*target.free_k)) = 1.0;
  }
  if (!(first_step > 0.0) || !std::isfinite(first_step)) first_step = fallback_step;
  const Side down = walk(profiler, target, best, at->g, -1.0, first_step, predictor, threshold);
  const Side up = walk(profiler, target, best, at->g, +1.0, first_step, predictor, threshold);
  out.low = down.end;
  out.high = up.end;
  std::vector<std::string> flags;
  if (down.open && up.open)
    flags.emplace_back("not identifiable");
  else if (down.open)
    flags.emplace_back("open below");
  else if (up.open)
    flags.emplace_back("open above");
  if (down.lower_cost || up.lower_cost) flags.emplace_back("lower cost found");
  out.flags = fmt::format("{}", fmt::join(flags, ";"));
  return out;
}

// `flags` with the Wald verdict "not identifiable" replaced by the profile's words.
std::string with_profile_flags(const std::string& flags, const std::string& profile) {
  std::vector<std::string> words;
  for (std::size_t from = 0; from < flags.size();) {
    const std::size_t to = std::min(flags.find(';', from), flags.size());
    if (std::string w = flags.substr(from, to - from); !w.empty() && w != "not identifiable") words.push_back(w);
    from = to + 1;
  }
  if (!profile.empty()) words.push_back(profile);
  return fmt::format("{}", fmt::join(words, ";"));
}

}  // namespace

std::vector<double> profile_deviance(const FitProblem& problem, const std::vector<double>& best, std::size_t free_k,
                                     const std::vector<double>& values) {
  std::vector<double> r;
  if (!problem.evaluate(best, r, nullptr)) throw std::runtime_error("profile_deviance: the optimum is not evaluable");
  double ss = 0.0;
  for (double v : r) ss += v * v;
  const double s2 = ss / static_cast<double>(r.size() - best.size());
  const Profiler profiler(problem, 0.5 * ss, s2);
  Target target;
  target.free_k = free_k;
  std::vector<double> out;
  for (double v : values) {
    std::vector<double> x = best;
    out.push_back(profiler.deviance_at(target, v, x));
  }
  return out;
}

void add_profile_intervals(const MeasuredPsd& data, const FitOptions& options, FitResult& result) {
  const std::size_t np = result.parameters.size();
  for (ParameterEstimate& p : result.parameters) p.profile_low = p.profile_high = kNaN;
  const std::size_t nclasses = result.rate_per_min.size();
  result.rate_profile_low_per_min.assign(nclasses, kNaN);
  result.rate_profile_high_per_min.assign(nclasses, kNaN);
  result.rate_profile_flags.assign(nclasses, "");
  if (options.loss != LossType::kNone) {
    for (std::size_t k : result.free_index) {
      result.parameters[k].profile_flags = "no profile with a robust loss";
      result.parameters[k].flags = with_profile_flags(result.parameters[k].flags, "no profile with a robust loss");
    }
    return;
  }
  FitOptions o = options;
  o.profile_intervals = false;
  const FitProblem fp(data, o);
  if (fp.free_index() != result.free_index || fp.parameters().size() != np) return;
  std::vector<double> values;
  for (const ParameterEstimate& p : result.parameters) values.push_back(p.value);
  const std::vector<double> best = fp.to_internal(values);
  const std::size_t nf = best.size();
  const double s2 = result.residual_variance;
  if (!(s2 > 0.0) || result.degrees_of_freedom == 0) return;
  const double t = student_t_quantile(0.975, static_cast<double>(result.degrees_of_freedom));
  const double threshold = t * t;
  // The covariance of the internal coordinates (FitResult's is in file units: undo the chain rule).
  Matrix covariance(static_cast<Eigen::Index>(nf), static_cast<Eigen::Index>(nf));
  for (std::size_t a = 0; a < nf; ++a)
    for (std::size_t b = 0; b < nf; ++b) {
      const Parameter& pa = fp.parameters()[fp.free_index()[a]];
      const Parameter& pb = fp.parameters()[fp.free_index()[b]];
      const double ca = pa.log_scale ? values[fp.free_index()[a]] : 1.0;
      const double cb = pb.log_scale ? values[fp.free_index()[b]] : 1.0;
      covariance(static_cast<Eigen::Index>(a), static_cast<Eigen::Index>(b)) = result.covariance[a * nf + b] / (ca * cb);
    }
  // The targets: every free parameter, then ln k_i of every class that breaks.
  std::vector<Target> targets;
  std::vector<double> fallback;
  for (std::size_t k = 0; k < nf; ++k) {
    const Parameter& q = fp.parameters()[fp.free_index()[k]];
    Target target;
    target.free_k = k;
    target.lower = q.log_scale ? std::log(q.lower) : q.lower;
    target.upper = q.log_scale ? std::log(q.upper) : q.upper;
    targets.push_back(target);
    fallback.push_back(0.05 * (target.upper - target.lower));
  }
  // A k_i that is itself a log-scaled parameter (free-k's k_<i>_per_min, ∇ ln k_i a unit vector)
  // has that parameter's profile: copied, not walked again.
  std::vector<std::optional<std::size_t>> alias(nclasses);
  {
    const Profiler probe(fp, result.cost, s2);
    for (std::size_t i = 0; i < nclasses; ++i) {
      if (!(result.rate_per_min[i] > 0.0)) continue;
      Target target;
      target.rate_class = i;
      // ln k_i has no bounds of its own; the walk stops a factor 10⁴ either way of the estimate and
      // calls that side open, rather than reporting an "end" such as 7.9e76 /min (a two-population
      // fit's fast fraction, where only the parameters' bounds stop the rate).
      const double ln_k = std::log(result.rate_per_min[i]);
      target.lower = ln_k - std::log(kRateProfileSpan);
      target.upper = ln_k + std::log(kRateProfileSpan);
      if (const std::optional<Evaluation> at = probe.target_at(target, best)) {
        std::optional<std::size_t> only;
        bool unit = true;
        for (std::size_t a = 0; a < nf && unit; ++a) {
          const double d = at->gradient_g(static_cast<Eigen::Index>(a));
          if (d == 0.0) continue;
          unit = !only && std::abs(d - 1.0) < 1e-12 && fp.parameters()[fp.free_index()[a]].log_scale;
          only = a;
        }
        if (unit && only) {
          alias[i] = *only;
          continue;
        }
      }
      targets.push_back(target);
      fallback.push_back(0.1);
    }
  }
  // The profiles are independent: one worker per core, each with its own problem (FitProblem keeps
  // scratch state), taking the next target from a shared counter.
  std::vector<Interval> intervals(targets.size());
  std::atomic<std::size_t> next{0}, evaluations{0};
  std::mutex lowest_mutex;
  double lowest_cost = result.cost;
  std::vector<double> lowest_x;
  auto work = [&](const FitProblem& problem) {
    const Profiler profiler(problem, result.cost, s2);
    for (std::size_t q = next++; q < targets.size(); q = next++)
      intervals[q] = profile(profiler, targets[q], best, covariance, threshold, fallback[q]);
    evaluations += profiler.evaluations();
    const std::lock_guard<std::mutex> lock(lowest_mutex);
    if (profiler.lowest_cost() < lowest_cost) {
      lowest_cost = profiler.lowest_cost();
      lowest_x = profiler.lowest_x();
    }
  };
  const std::size_t workers =
      std::clamp<std::size_t>(std::thread::hardware_concurrency(), 1, std::min<std::size_t>(targets.size(), 8));
  std::vector<std::unique_ptr<FitProblem>> problems;
  for (std::size_t w = 1; w < workers; ++w) problems.push_back(std::make_unique<FitProblem>(data, o));
  std::vector<std::thread> threads;
  for (const auto& problem : problems) threads.emplace_back(work, std::cref(*problem));
  work(fp);
  for (std::thread& thread : threads) thread.join();

  bool lower_cost = false;
  for (std::size_t q = 0; q < targets.size(); ++q) {
    const Interval& in = intervals[q];
    lower_cost = lower_cost || in.flags.find("lower cost") != std::string::npos;
    if (targets[q].free_k) {
      const std::size_t k = *targets[q].free_k;
      const Parameter& par = fp.parameters()[fp.free_index()[k]];
      auto back = [&](double g) { return std::isnan(g) ? kNaN : (par.log_scale ? std::exp(g) : g); };
      ParameterEstimate& e = result.parameters[fp.free_index()[k]];
      e.profile_low = back(in.low);
      e.profile_high = back(in.high);
      e.profile_flags = in.flags;
      e.flags = with_profile_flags(e.flags, in.flags);
    } else {
      const std::size_t i = targets[q].rate_class;
      result.rate_profile_low_per_min[i] = std::isnan(in.low) ? kNaN : std::exp(in.low);
      result.rate_profile_high_per_min[i] = std::isnan(in.high) ? kNaN : std::exp(in.high);
      result.rate_profile_flags[i] = in.flags;
    }
  }
  for (std::size_t i = 0; i < nclasses; ++i) {
    if (!alias[i]) continue;
    const ParameterEstimate& e = result.parameters[fp.free_index()[*alias[i]]];
    result.rate_profile_low_per_min[i] = e.profile_low;
    result.rate_profile_high_per_min[i] = e.profile_high;
    result.rate_profile_flags[i] = e.profile_flags;
  }
  result.profile_evaluations = evaluations;
  // Where a profile went below the optimum by more than rounding (1e-6 of the threshold), the fit
  // can restart from there (fit() does, once).
  if (lowest_cost < result.cost - 1e-6 * threshold * s2 && !lowest_x.empty()) {
    result.profile_lower_cost = lowest_cost;
    result.profile_lower_values = fp.to_values(lowest_x);
  }
  if (lower_cost)
    result.warnings.push_back(
        "a profile found a lower cost than the fit's optimum: the fit stopped short of it (try --starts)");
}

}  // namespace millpbm::estimation
