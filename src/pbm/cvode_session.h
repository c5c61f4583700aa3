// One CVODES BDF integration: owns the SUNDIALS context, the state vector (with the fast kernels of
// cvode_vector_ops.h), the integrator memory and its linear solver, and frees them in order. The
// usual linear solver is matrix-embedded: it hands CVODES' current t, γ and predicted state to a
// NewtonSolve, which solves (I − γJ) x = b exactly (the O(n) structured solve, docs/science.md §9).
// Used by the forward solver (cvode_solver.cpp) and the sensitivities of estimation/.
#pragma once

#include <cvodes/cvodes.h>
#include <sundials/sundials_linearsolver.h>
#include <sundials/sundials_matrix.h>

#include <functional>
#include <span>

namespace millpbm {

class CvodeSession {
 public:
  // x = (I − γJ(t, prediction))⁻¹ b; returns 0, or non-zero for an unrecoverable failure.
  using NewtonSolve =
      std::function<int(double time_s, double gamma, const double* prediction, const double* b, double* x)>;

  // CVodeInit at t0 with `initial` (its length is the system size) and the right-hand side `rhs`,
  // which receives `user_data`; at most 10⁶ steps. Throws std::runtime_error on failure.
  CvodeSession(std::span<const double> initial, double t0, CVRhsFn rhs, void* user_data);
  ~CvodeSession();
  CvodeSession(const CvodeSession&) = delete;
  CvodeSession& operator=(const CvodeSession&) = delete;

  // Scalar tolerances; with `weights`, CVodeWFtolerances (it receives the user data), else
  // CVodeSStolerances.
  void set_tolerances(double relative, double absolute, CVEwtFn weights = nullptr);
  // The matrix-embedded solver calling `solve`.
  void use_newton_solve(NewtonSolve solve);
  // A SUNDIALS linear solver and matrix (e.g. KLU), owned by the session from now on.
  void use_linear_solver(SUNLinearSolver solver, SUNMatrix matrix);

  // Integrates to tout (CV_NORMAL: interpolated output) and returns the state there.
  std::span<const double> advance(double tout);
  std::span<const double> state() const;

  void* memory() const { return memory_; }
  SUNContext context() const { return context_; }
  N_Vector state_vector() const { return state_; }

  // Throws std::runtime_error naming the call and CVODES' flag when flag < 0.
  static void check(int flag, const char* call);

 private:
  void release();
  static int solve_callback(SUNLinearSolver ls, SUNMatrix, N_Vector x, N_Vector b, sunrealtype);
  SUNContext context_ = nullptr;
  N_Vector state_ = nullptr;
  void* memory_ = nullptr;
  SUNLinearSolver solver_ = nullptr;
  SUNMatrix matrix_ = nullptr;
  NewtonSolve newton_solve_;
};

}  // namespace millpbm
