// The CVODES set-up is src/cvode_session.h, shared with the forward solver; sensitivities come on top.
#include "estimation/sensitivities.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "src/cvode_session.h"
#include "src/cvode_vector_ops.h"

namespace millpbm::estimation {
namespace {

struct Context {
  ModelEvaluator evaluator;
  const ParameterDerivative* derivative = nullptr;
  const BatchedSensitivityTerms* batched = nullptr;  // set: interleaved layout
  std::vector<double> scratch;
  // Augmented system: n classes, `parameters` sensitivity blocks after the state.
  std::size_t n = 0, parameters = 0;
  bool first_order = true;
  ErrorWeightTolerances tolerances{};
  bool sensitivity_error_control = true;
};

int ewt_callback(N_Vector y, N_Vector ewt, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  if (ctx->sensitivity_error_control || ctx->parameters == 0) return error_weights(y, ewt, &ctx->tolerances);
  // Only the state steers the step size; the sensitivities follow its steps (see the header).
  // CVODES' WRMS norm divides by the whole length, (P + 1) n: the state's weights are scaled by
  // √(P + 1) so that the norm is the state's own WRMS norm and the state is integrated at the
  // requested tolerances, not √(P + 1) looser. The sensitivities' weights are zero.
  const double* yv = N_VGetArrayPointer(y);
  double* w = N_VGetArrayPointer(ewt);
  const std::size_t width = ctx->parameters + 1, n = ctx->n;
  const double scale = std::sqrt(static_cast<double>(width));
  const double rtol = ctx->tolerances.relative, atol = ctx->tolerances.absolute;
  // State entry i sits at i·width (interleaved, `batched`) or at i (blocks).
  const std::size_t state_stride = ctx->batched ? width : 1;
  std::fill(w, w + n * width, 0.0);
  for (std::size_t i = 0; i < n; ++i) {
    const double m = yv[i * state_stride];
    w[i * state_stride] = scale / (rtol * std::abs(m) + atol);
  }
  return 0;
}

// The augmented system y = [m, s_1, ..., s_P]: ṁ = f(m), ṡ_p = J(m) s_p + ∂f/∂θ_p(m).
int augmented_rhs(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  const std::size_t n = ctx->n;
  double* yv = N_VGetArrayPointer(y);
  double* dv = N_VGetArrayPointer(ydot);
  std::span<const double> m{yv, n};
  std::span<double> extra{ctx->scratch.data(), n};
  try {
    if (ctx->batched) {
      ctx->batched->augmented_rhs(yv, dv);
      return 0;
    }
    ctx->evaluator.rhs(t, m, {dv, n});
    for (std::size_t p = 0; p < ctx->parameters; ++p) {
      std::span<double> out{dv + n * (p + 1), n};
      ctx->evaluator.jacobian_times(t, m, {yv + n * (p + 1), n}, out);
      (*ctx->derivative)(p, t, m, extra);
      for (std::size_t i = 0; i < n; ++i) out[i] += extra[i];
    }
  } catch (...) {
    return -1;
  }
  return 0;
}

// Newton matrix of the augmented system, block lower triangular:
//   [M 0; −γ A_p M], M = I − γJ, A_p = ∂A/∂θ_p,
// solved block by block with the O(n) solve: x_0 = M⁻¹ b_0, x_p = M⁻¹ (b_p + γ A_p x_0). For
// first-order kinetics ∂f/∂θ_p = A_p m is linear in m, so A_p x_0 is that same derivative at x_0 and
// the matrix is exact; with κ(m) the coupling block is dropped (a Newton matrix that is not exact
// slows the iteration, it does not change the converged step).
int augmented_solve(Context* ctx, double tcur, double gamma, const double* prediction, const double* bv, double* xv) {
  if (ctx->batched) {
    ctx->batched->newton_solve(gamma, prediction, bv, xv);
    return 0;
  }
  const std::size_t n = ctx->n;
  std::span<const double> m_lin{prediction, n};
  std::span<double> extra{ctx->scratch.data(), n};
  ctx->evaluator.solve_newton(tcur, gamma, m_lin, {bv, n}, {xv, n});
  for (std::size_t p = 0; p < ctx->parameters; ++p) {
    double* xp = xv + n * (p + 1);
    const double* bp = bv + n * (p + 1);
    if (ctx->first_order) {
      (*ctx->derivative)(p, tcur, {xv, n}, extra);
      for (std::size_t i = 0; i < n; ++i) xp[i] = bp[i] + gamma * extra[i];
    } else {
      std::copy(bp, bp + n, xp);
    }
    ctx->evaluator.solve_newton(tcur, gamma, m_lin, {xp, n}, {xp, n});
  }
  return 0;
}

int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  const std::size_t n = static_cast<std::size_t>(N_VGetLength(y));
  ctx->evaluator.rhs(t, {N_VGetArrayPointer(y), n}, {N_VGetArrayPointer(ydot), n});
  return 0;
}

// All sensitivity right-hand sides at once: ṡ_p = J s_p + ∂f/∂θ_p.
int sensitivity_callback(int ns, sunrealtype t, N_Vector y, N_Vector, N_Vector* ys, N_Vector* ysdot, void* user_data,
                         N_Vector, N_Vector) {
  auto* ctx = static_cast<Context*>(user_data);
  const std::size_t n = static_cast<std::size_t>(N_VGetLength(y));
  std::span<const double> m{N_VGetArrayPointer(y), n};
  std::span<double> extra{ctx->scratch.data(), n};
  try {
    for (int p = 0; p < ns; ++p) {
      std::span<double> out{N_VGetArrayPointer(ysdot[p]), n};
      ctx->evaluator.jacobian_times(t, m, {N_VGetArrayPointer(ys[p]), n}, out);
      (*ctx->derivative)(static_cast<std::size_t>(p), t, m, extra);
      for (std::size_t i = 0; i < n; ++i) out[i] += extra[i];
    }
  } catch (...) {
    return -1;  // unrecoverable: CVODES stops and reports it
  }
  return 0;
}

}  // namespace

namespace {

SensitivityTrajectory solve_augmented(const BatchGrindingModel& model, std::span<const double> initial,
                                      std::span<const double> times_s, std::size_t parameters,
                                      const ParameterDerivative& derivative, const SensitivityOptions& options,
                                      const BatchedSensitivityTerms& batched) {
  const std::size_t n = model.size(), total = n * (parameters + 1);
  SensitivityTrajectory out;
  Context ctx{ModelEvaluator(model),          &derivative, nullptr, std::vector<double>(n), n, parameters,
              model.kinetics().first_order(), {}, true};
  if (batched) ctx.batched = &batched;
  const std::size_t width = parameters + 1;
  // Without error control the sensitivity blocks must converge with the state's Newton iteration,
  // which holds when the Newton matrix is exact: first-order kinetics only.
  ctx.sensitivity_error_control = options.sensitivity_error_control || !model.kinetics().first_order();
  std::vector<double> y0(total, 0.0);  // the feed does not depend on the parameters: s_p(0) = 0
  for (std::size_t i = 0; i < n; ++i) y0[ctx.batched ? i * width : i] = initial[i];
  CvodeSession session(y0, times_s[0], augmented_rhs, &ctx);
  ctx.tolerances = {options.relative_tolerance, options.absolute_tolerance};
  session.set_tolerances(options.relative_tolerance, options.absolute_tolerance, ewt_callback);
  session.use_newton_solve([&ctx](double t, double gamma, const double* prediction, const double* b, double* x) {
    return augmented_solve(&ctx, t, gamma, prediction, b, x);
  });
  for (double tout : times_s) {
    const double* data = (tout > times_s[0] ? session.advance(tout) : session.state()).data();
    std::vector<std::vector<double>> s(parameters);
    if (ctx.batched) {
      std::vector<double> m(n);
      for (std::size_t i = 0; i < n; ++i) m[i] = data[i * width];
      out.mass_fraction.push_back(std::move(m));
      for (std::size_t p = 0; p < parameters; ++p) {
        s[p].resize(n);
        for (std::size_t i = 0; i < n; ++i) s[p][i] = data[i * width + p + 1];
      }
    } else {
      out.mass_fraction.emplace_back(data, data + n);
      for (std::size_t p = 0; p < parameters; ++p) s[p].assign(data + n * (p + 1), data + n * (p + 2));
    }
    out.sensitivity.push_back(std::move(s));
  }
  CVodeGetNumSteps(session.memory(), &out.steps);
  CVodeGetNumRhsEvals(session.memory(), &out.rhs_evaluations);
  return out;
}

}  // namespace

SensitivityTrajectory solve_with_sensitivities(const BatchGrindingModel& model, std::span<const double> initial,
                                               std::span<const double> times_s, std::size_t parameters,
                                               const ParameterDerivative& derivative, const SensitivityOptions& options,
                                               const BatchedSensitivityTerms& batched) {
  if (initial.size() != model.size()) throw std::invalid_argument("initial state has the wrong size");
  if (times_s.empty()) return {};
  if (parameters > 0 && options.method == SensitivityMethod::augmented)
    return solve_augmented(model, initial, times_s, parameters, derivative, options, batched);
  const std::size_t n = model.size();
  if (initial.size() != n) throw std::invalid_argument("initial state has the wrong size");
  SensitivityTrajectory out;
  if (times_s.empty()) return out;
  const int ns = static_cast<int>(parameters);

  Context ctx{ModelEvaluator(model), nullptr, nullptr, {}, 0, 0, true, {}, true};
  ctx.derivative = &derivative;
  ctx.scratch.assign(n, 0.0);
  CvodeSession session(initial, times_s[0], rhs_callback, &ctx);
  session.set_tolerances(options.relative_tolerance, options.absolute_tolerance);
  // For the sensitivity corrections the matrix is the same I − γJ (SCIENCE.md §9); with κ(m) it is
  // linearised at the state prediction, which only affects the Newton convergence rate.
  session.use_newton_solve([&ctx, n](double t, double gamma, const double* prediction, const double* b, double* x) {
    ctx.evaluator.solve_newton(t, gamma, {prediction, n}, {b, n}, {x, n});
    return 0;
  });
  // Destroyed before the session, whose SUNDIALS context they were made in.
  struct VectorArray {
    N_Vector* v;
    int count;
    ~VectorArray() {
      if (v) N_VDestroyVectorArray(v, count);
    }
  } ys{ns > 0 ? N_VCloneVectorArray(ns, session.state_vector()) : nullptr, ns};
  for (int p = 0; p < ns; ++p) N_VConst(0.0, ys.v[p]);
  void* mem = session.memory();
  if (ns > 0) {
    CvodeSession::check(CVodeSensInit(mem, ns, CV_STAGGERED, sensitivity_callback, ys.v), "CVodeSensInit");
    std::vector<double> abstol(static_cast<std::size_t>(ns), options.absolute_tolerance);
    CvodeSession::check(CVodeSensSStolerances(mem, options.relative_tolerance, abstol.data()), "CVodeSensSStolerances");
    CvodeSession::check(CVodeSetSensErrCon(mem, SUNTRUE), "CVodeSetSensErrCon");
  }
  for (double tout : times_s) {
    if (tout > times_s[0]) {
      session.advance(tout);
      sunrealtype t = 0.0;
      if (ns > 0) CvodeSession::check(CVodeGetSens(mem, &t, ys.v), "CVodeGetSens");
    }
    const auto m = session.state();
    out.mass_fraction.emplace_back(m.begin(), m.end());
    std::vector<std::vector<double>> s(parameters);
    for (int p = 0; p < ns; ++p) {
      const double* sp = N_VGetArrayPointer(ys.v[p]);
      s[static_cast<std::size_t>(p)].assign(sp, sp + n);
    }
    out.sensitivity.push_back(std::move(s));
  }
  CVodeGetNumSteps(mem, &out.steps);
  CVodeGetNumRhsEvals(mem, &out.rhs_evaluations);
  return out;
}

}  // namespace millpbm::estimation
