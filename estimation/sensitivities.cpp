// The SUNLinearSolver pattern is that of src/cvode_solver.cpp; sensitivities come on top.
#include "estimation/sensitivities.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>
#include <sundials/sundials_context.h>
#include <sundials/sundials_linearsolver.h>

#include <stdexcept>
#include <string>

#include "src/cvode_vector_ops.h"

namespace millpbm::estimation {
namespace {

struct Context {
  ModelEvaluator evaluator;
  const ParameterDerivative* derivative = nullptr;
  const SensitivityRhs* fused = nullptr;
  void* cvode_memory = nullptr;
  std::vector<double> scratch;
  // Augmented system: n classes, `parameters` sensitivity blocks after the state.
  std::size_t n = 0, parameters = 0;
  bool first_order = true;
  ErrorWeightTolerances tolerances{};
  bool sensitivity_error_control = true;
};

int ewt_callback(N_Vector y, N_Vector ewt, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  const int flag = error_weights(y, ewt, &ctx->tolerances);
  if (flag == 0 && !ctx->sensitivity_error_control && ctx->parameters > 0) {
    // Only the state steers the step size; the sensitivities follow its steps (see the header).
    double* w = N_VGetArrayPointer(ewt);
    std::fill(w + ctx->n, w + ctx->n * (ctx->parameters + 1), 0.0);
  }
  return flag;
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
    ctx->evaluator.rhs(t, m, {dv, n});
    for (std::size_t p = 0; p < ctx->parameters; ++p) {
      std::span<double> out{dv + n * (p + 1), n};
      if (ctx->fused && *ctx->fused) {
        (*ctx->fused)(p, t, m, {yv + n * (p + 1), n}, out);
        continue;
      }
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
int augmented_solve(SUNLinearSolver ls, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  auto* ctx = static_cast<Context*>(ls->content);
  sunrealtype tcur, gamma, rl1;
  N_Vector ypred, yn, fn, zn1;
  void* user_data;
  if (CVodeGetNonlinearSystemData(ctx->cvode_memory, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &user_data) !=
      CV_SUCCESS)
    return -1;
  const std::size_t n = ctx->n;
  const double* bv = N_VGetArrayPointer(b);
  double* xv = N_VGetArrayPointer(x);
  std::span<const double> m_lin{N_VGetArrayPointer(ypred), n};
  std::span<double> extra{ctx->scratch.data(), n};
  try {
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
  } catch (...) {
    return -1;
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

SUNLinearSolver_Type linear_solver_type(SUNLinearSolver) { return SUNLINEARSOLVER_MATRIX_EMBEDDED; }

int linear_solver_solve(SUNLinearSolver ls, SUNMatrix, N_Vector x, N_Vector b, sunrealtype) {
  auto* ctx = static_cast<Context*>(ls->content);
  sunrealtype tcur, gamma, rl1;
  N_Vector ypred, yn, fn, zn1;
  void* user_data;
  if (CVodeGetNonlinearSystemData(ctx->cvode_memory, &tcur, &ypred, &yn, &fn, &gamma, &rl1, &zn1, &user_data) !=
      CV_SUCCESS)
    return -1;
  const std::size_t n = static_cast<std::size_t>(N_VGetLength(x));
  // For the sensitivity corrections the matrix is the same I − γJ (SCIENCE.md §9); with κ(m) it is
  // linearised at the state prediction, which only affects the Newton convergence rate.
  ctx->evaluator.solve_newton(tcur, gamma, {N_VGetArrayPointer(ypred), n}, {N_VGetArrayPointer(b), n},
                              {N_VGetArrayPointer(x), n});
  return 0;
}

int linear_solver_free(SUNLinearSolver ls) {
  ls->content = nullptr;
  SUNLinSolFreeEmpty(ls);
  return 0;
}

void check(int flag, const char* call) {
  if (flag < 0) throw std::runtime_error(std::string("CVODES: ") + call + " failed: " + CVodeGetReturnFlagName(flag));
}

}  // namespace

namespace {

SensitivityTrajectory solve_augmented(const BatchGrindingModel& model, std::span<const double> initial,
                                      std::span<const double> times_s, std::size_t parameters,
                                      const ParameterDerivative& derivative, const SensitivityOptions& options,
                                      const SensitivityRhs& fused) {
  const std::size_t n = model.size(), total = n * (parameters + 1);
  SensitivityTrajectory out;
  SUNContext sun = nullptr;
  if (SUNContext_Create(nullptr, &sun) != 0) throw std::runtime_error("CVODES: cannot create a SUNDIALS context");
  Context ctx{ModelEvaluator(model),          &derivative, nullptr, nullptr, std::vector<double>(n), n, parameters,
              model.kinetics().first_order(), {},          true};
  if (fused && model.kinetics().first_order()) ctx.fused = &fused;
  // Without error control the sensitivity blocks must converge with the state's Newton iteration,
  // which holds when the Newton matrix is exact: first-order kinetics only.
  ctx.sensitivity_error_control = options.sensitivity_error_control || !model.kinetics().first_order();
  N_Vector y = N_VNew_Serial(static_cast<sunindextype>(total), sun);
  // src/'s vectorised kernels: with O(n) solves the integrator's own vector work dominates.
  install_fast_vector_ops(y);
  N_VConst(0.0, y);  // the feed does not depend on the parameters: s_p(0) = 0
  std::copy(initial.begin(), initial.end(), N_VGetArrayPointer(y));
  void* mem = CVodeCreate(CV_BDF, sun);
  ctx.cvode_memory = mem;
  SUNLinearSolver ls = SUNLinSolNewEmpty(sun);
  ls->content = &ctx;
  ls->ops->gettype = linear_solver_type;
  ls->ops->solve = augmented_solve;
  ls->ops->free = linear_solver_free;
  auto release = [&] {
    CVodeFree(&mem);
    SUNLinSolFree(ls);
    N_VDestroy(y);
    SUNContext_Free(&sun);
  };
  try {
    check(CVodeInit(mem, augmented_rhs, times_s[0], y), "CVodeInit");
    check(CVodeSetUserData(mem, &ctx), "CVodeSetUserData");
    ctx.tolerances = {options.relative_tolerance, options.absolute_tolerance};
    check(CVodeWFtolerances(mem, ewt_callback), "CVodeWFtolerances");
    check(CVodeSetMaxNumSteps(mem, 1000000), "CVodeSetMaxNumSteps");
    check(CVodeSetLinearSolver(mem, ls, nullptr), "CVodeSetLinearSolver");
    for (double tout : times_s) {
      if (tout > times_s[0]) {
        sunrealtype t = 0.0;
        check(CVode(mem, tout, y, &t, CV_NORMAL), "CVode");
      }
      const double* data = N_VGetArrayPointer(y);
      out.mass_fraction.emplace_back(data, data + n);
      std::vector<std::vector<double>> s(parameters);
      for (std::size_t p = 0; p < parameters; ++p) s[p].assign(data + n * (p + 1), data + n * (p + 2));
      out.sensitivity.push_back(std::move(s));
    }
    CVodeGetNumSteps(mem, &out.steps);
    CVodeGetNumRhsEvals(mem, &out.rhs_evaluations);
  } catch (...) {
    release();
    throw;
  }
  release();
  return out;
}

}  // namespace

SensitivityTrajectory solve_with_sensitivities(const BatchGrindingModel& model, std::span<const double> initial,
                                               std::span<const double> times_s, std::size_t parameters,
                                               const ParameterDerivative& derivative, const SensitivityOptions& options,
                                               const SensitivityRhs& fused) {
  if (initial.size() != model.size()) throw std::invalid_argument("initial state has the wrong size");
  if (times_s.empty()) return {};
  if (parameters > 0 && options.method == SensitivityMethod::augmented)
    return solve_augmented(model, initial, times_s, parameters, derivative, options, fused);
  const std::size_t n = model.size();
  if (initial.size() != n) throw std::invalid_argument("initial state has the wrong size");
  SensitivityTrajectory out;
  if (times_s.empty()) return out;
  const int ns = static_cast<int>(parameters);

  SUNContext sun = nullptr;
  if (SUNContext_Create(nullptr, &sun) != 0) throw std::runtime_error("CVODES: cannot create a SUNDIALS context");
  Context ctx{ModelEvaluator(model), nullptr, nullptr, nullptr, {}, 0, 0, true, {}, true};
  ctx.derivative = &derivative;
  ctx.scratch.assign(n, 0.0);
  N_Vector y = N_VNew_Serial(static_cast<sunindextype>(n), sun);
  std::copy(initial.begin(), initial.end(), N_VGetArrayPointer(y));
  N_Vector* ys = ns > 0 ? N_VCloneVectorArray(ns, y) : nullptr;
  for (int p = 0; p < ns; ++p) N_VConst(0.0, ys[p]);
  void* mem = CVodeCreate(CV_BDF, sun);
  ctx.cvode_memory = mem;
  SUNLinearSolver ls = SUNLinSolNewEmpty(sun);
  ls->content = &ctx;
  ls->ops->gettype = linear_solver_type;
  ls->ops->solve = linear_solver_solve;
  ls->ops->free = linear_solver_free;
  auto release = [&] {
    CVodeFree(&mem);
    SUNLinSolFree(ls);
    if (ys) N_VDestroyVectorArray(ys, ns);
    N_VDestroy(y);
    SUNContext_Free(&sun);
  };
  try {
    check(CVodeInit(mem, rhs_callback, times_s[0], y), "CVodeInit");
    check(CVodeSetUserData(mem, &ctx), "CVodeSetUserData");
    check(CVodeSStolerances(mem, options.relative_tolerance, options.absolute_tolerance), "CVodeSStolerances");
    check(CVodeSetMaxNumSteps(mem, 1000000), "CVodeSetMaxNumSteps");
    check(CVodeSetLinearSolver(mem, ls, nullptr), "CVodeSetLinearSolver");
    if (ns > 0) {
      check(CVodeSensInit(mem, ns, CV_STAGGERED, sensitivity_callback, ys), "CVodeSensInit");
      std::vector<double> abstol(static_cast<std::size_t>(ns), options.absolute_tolerance);
      check(CVodeSensSStolerances(mem, options.relative_tolerance, abstol.data()), "CVodeSensSStolerances");
      check(CVodeSetSensErrCon(mem, SUNTRUE), "CVodeSetSensErrCon");
    }
    for (double tout : times_s) {
      if (tout > times_s[0]) {
        sunrealtype t = 0.0;
        check(CVode(mem, tout, y, &t, CV_NORMAL), "CVode");
        if (ns > 0) check(CVodeGetSens(mem, &t, ys), "CVodeGetSens");
      }
      const double* data = N_VGetArrayPointer(y);
      out.mass_fraction.emplace_back(data, data + n);
      std::vector<std::vector<double>> s(parameters);
      for (int p = 0; p < ns; ++p) {
        const double* sp = N_VGetArrayPointer(ys[p]);
        s[static_cast<std::size_t>(p)].assign(sp, sp + n);
      }
      out.sensitivity.push_back(std::move(s));
    }
    CVodeGetNumSteps(mem, &out.steps);
    CVodeGetNumRhsEvals(mem, &out.rhs_evaluations);
  } catch (...) {
    release();
    throw;
  }
  release();
  return out;
}

}  // namespace millpbm::estimation
