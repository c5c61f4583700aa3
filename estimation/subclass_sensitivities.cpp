#include "estimation/subclass_sensitivities.h"

#include <cvodes/cvodes.h>
#include <nvector/nvector_serial.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "src/pbm/cvode_session.h"
#include "src/pbm/cvode_vector_ops.h"

namespace millpbm::estimation {

SubClassSensitivityKernel::SubClassSensitivityKernel(const ModelInstance& instance, std::vector<std::size_t> parameters,
                                                     std::vector<double> scale)
    : instance_(instance),
      evaluator_(*instance.model),
      parameters_(std::move(parameters)),
      scale_(std::move(scale)),
      n_(instance.model->size()),
      per_(instance.model->kinetics().sub_classes()),
      states_(instance.model->state_size()) {
  if (!instance.model->kinetics().distributed_strength())
    throw std::invalid_argument("SubClassSensitivityKernel: the model has no sub-classes");
  if (scale_.size() != parameters_.size())
    throw std::invalid_argument("SubClassSensitivityKernel: one scale per parameter");
  x0_.assign(states_, 0.0);
  coupling_.assign(states_, 0.0);
  v_.assign(n_, 0.0);
  birth_.assign(n_, 0.0);
  scratch_.assign(4 * n_, 0.0);
  strength_sum_.assign(n_, 0.0);
  loss_.assign(n_, 0.0);
  loss_birth_.assign(n_, 0.0);
  denominator_.assign(states_, 0.0);
  inverse_.assign(states_, 0.0);
  step_.assign(n_, 0.0);
  inverse_d_.assign(n_, 0.0);
  sum_d_.assign(n_, 0.0);
  scaled_c_.assign(n_, 0.0);
  z_.assign(n_, 0.0);
}

std::vector<double> SubClassSensitivityKernel::initial(std::span<const double> class_mass) const {
  const std::size_t np = parameters_.size();
  std::vector<double> y((np + 1) * states_, 0.0);
  const std::vector<double> x = instance_.model->initial_state(class_mass);
  std::copy(x.begin(), x.end(), y.begin());
  // x_im(0) = w_m m_i(0): only the weights' parameters move the initial state, f of two populations
  // (w = {f, 1 − f}) and cv of a distributed strength (∂w_m/∂cv).
  const StrengthDistribution& d = *instance_.model->kinetics().strength;
  for (std::size_t q = 0; q < np; ++q) {
    double* s = &y[(q + 1) * states_];
    if (parameters_[q] == instance_.two_population_first) {
      for (std::size_t i = 0; i < n_; ++i) {
        s[i * per_] = scale_[q] * class_mass[i];
        s[i * per_ + 1] = -scale_[q] * class_mass[i];
      }
    } else if (parameters_[q] == instance_.strength_parameter) {
      for (std::size_t i = 0; i < n_; ++i)
        for (std::size_t m = 0; m < per_; ++m) s[i * per_ + m] = scale_[q] * d.weight_derivative[m] * class_mass[i];
    }
  }
  return y;
}

void SubClassSensitivityKernel::prepare(const double* x) {
  const BatchGrindingModel& model = *instance_.model;
  const StrengthDistribution& d = *model.kinetics().strength;
  const std::vector<double>& k = instance_.rate_per_s;
  for (std::size_t j = 0; j < n_; ++j) {
    double sum = 0.0;
    for (std::size_t m = 0; m < per_; ++m) sum += d.node[m] * x[j * per_ + m];
    strength_sum_[j] = sum;
    loss_[j] = k[j] * sum;
  }
  model.breakage().birth(loss_, loss_birth_);
}

void SubClassSensitivityKernel::apply_parameter_derivative(std::size_t q, const double* x, double* out) {
  prepare(x);
  apply_prepared(q, x, out);
}

// S_j = Σ_m s_m x_jm, V_j = k_j S_j and Σ_j b_ij V_j of `x` come from prepare(x): the same for every
// parameter.
void SubClassSensitivityKernel::apply_prepared(std::size_t q, const double* x, double* out) {
  const ModelInstance& in = instance_;
  const BatchGrindingModel& model = *in.model;
  const StrengthDistribution& d = *model.kinetics().strength;
  const std::size_t n = n_, per = per_, p = parameters_[q];
  const std::vector<double>& k = in.rate_per_s;
  const std::vector<double>& dk = in.drate_per_s[p];
  std::fill(out, out + states_, 0.0);
  bool any_dk = false;
  for (std::size_t i = 0; i < n; ++i) any_dk = any_dk || dk[i] != 0.0;
  if (any_dk) {
    for (std::size_t j = 0; j < n; ++j) v_[j] = dk[j] * strength_sum_[j];
    model.breakage().birth(v_, birth_);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t m = 0; m < per; ++m)
        out[i * per + m] += d.weight[m] * birth_[i] - d.node[m] * dk[i] * x[i * per + m];
  }
  const bool breakage = p >= in.breakage_first && p < in.breakage_first + in.breakage_count;
  if (breakage) {
    // w_m Σ_j ∂b_ij V_j.
    ParametrisedModel::apply_breakage_derivative(in, model.grid(), p, loss_, birth_, scratch_);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t m = 0; m < per; ++m) out[i * per + m] += d.weight[m] * birth_[i];
  }
  if (p == in.two_population_first) {
    // f: ∂w_m Σ_j b_ij V_j with ∂w = {1, −1}.
    for (std::size_t i = 0; i < n; ++i) {
      out[i * per] += loss_birth_[i];
      out[i * per + 1] -= loss_birth_[i];
    }
  }
  // (two_population_first is npos without two populations: npos + 1 would wrap to parameter 0.)
  if (in.two_population_first < in.drate_per_s.size() && p == in.two_population_first + 1) {  // r: s = {1, r}, ∂s = {0, 1}
    for (std::size_t j = 0; j < n; ++j) v_[j] = k[j] * x[j * per + 1];
    model.breakage().birth(v_, birth_);
    for (std::size_t i = 0; i < n; ++i) {
      out[i * per] += d.weight[0] * birth_[i];
      out[i * per + 1] += d.weight[1] * birth_[i] - k[i] * x[i * per + 1];
    }
  }
  if (p == in.strength_parameter) {
    // cv moves the nodes and the weights: ∂w_m Σ_j b_ij V_j + w_m Σ_j b_ij k_j Σ_m' ∂s_m' x_jm'
    // − ∂s_m k_i x_im.
    for (std::size_t j = 0; j < n; ++j) {
      double s = 0.0;
      for (std::size_t m = 0; m < per; ++m) s += d.node_derivative[m] * x[j * per + m];
      v_[j] = k[j] * s;
    }
    model.breakage().birth(v_, birth_);
    for (std::size_t i = 0; i < n; ++i)
      for (std::size_t m = 0; m < per; ++m)
        out[i * per + m] += d.weight_derivative[m] * loss_birth_[i] + d.weight[m] * birth_[i] -
                            d.node_derivative[m] * k[i] * x[i * per + m];
  }
  for (std::size_t e = 0; e < states_; ++e) out[e] *= scale_[q];
}

void SubClassSensitivityKernel::augmented_rhs(double time_s, const double* y, double* ydot) {
  const std::size_t N = states_;
  evaluator_.rhs(time_s, {y, N}, {ydot, N});
  prepare(y);
  for (std::size_t q = 0; q < parameters_.size(); ++q) {
    const double* s = y + (q + 1) * N;
    double* out = ydot + (q + 1) * N;
    evaluator_.rhs(time_s, {s, N}, {out, N});  // A σ_q (the model is linear)
    apply_prepared(q, y, coupling_.data());
    for (std::size_t e = 0; e < N; ++e) out[e] += coupling_[e];
  }
}

// (I − γA) y = c block by block, as ModelEvaluator::solve_newton does for one state (row (i, m):
// y_im (1 + γ s_m k_i) − w_m T_i = c_im, T_i = Σ_{j<i} b_ij γ k_j Z_j, Z_j = Σ_m s_m y_jm), with
// the factors that depend on γ and k alone computed once for all P + 1 blocks.
void SubClassSensitivityKernel::newton_solve(double time_s, double gamma, const double* b, double* x) {
  const std::size_t N = states_, n = n_, per = per_;
  const StrengthDistribution& d = *instance_.model->kinetics().strength;
  const std::span<const double> k = evaluator_.rates_per_s(time_s);
  for (std::size_t i = 0; i < n; ++i) {
    double sum_d = 0.0;
    for (std::size_t m = 0; m < per; ++m) {
      const double denominator = 1.0 + gamma * d.node[m] * k[i];
      denominator_[i * per + m] = denominator;
      inverse_[i * per + m] = 1.0 / denominator;
      sum_d += d.node[m] * d.weight[m] * inverse_[i * per + m];
    }
    step_[i] = gamma * k[i];
    inverse_d_[i] = 1.0 / sum_d;
    sum_d_[i] = sum_d;
  }
  auto solve = [&](const double* c, double* y) {
    for (std::size_t i = 0; i < n; ++i) {
      double sum_c = 0.0;
      for (std::size_t m = 0; m < per; ++m) sum_c += d.node[m] * c[i * per + m] * inverse_[i * per + m];
      scaled_c_[i] = sum_c / sum_d_[i];
    }
    instance_.model->breakage().solve_lower_from(0, step_, inverse_d_, scaled_c_, z_);
    for (std::size_t i = 0; i < n; ++i) {
      const double total = z_[i] * inverse_d_[i] - scaled_c_[i];  // T_i = (Z_i − C_i)/D_i
      for (std::size_t m = 0; m < per; ++m)
        y[i * per + m] = (c[i * per + m] + d.weight[m] * total) / denominator_[i * per + m];
    }
  };
  solve(b, x0_.data());
  prepare(x0_.data());
  for (std::size_t q = 0; q < parameters_.size(); ++q) {
    apply_prepared(q, x0_.data(), coupling_.data());
    const double* bq = b + (q + 1) * N;
    double* xq = x + (q + 1) * N;
    for (std::size_t e = 0; e < N; ++e) coupling_[e] = bq[e] + gamma * coupling_[e];
    solve(coupling_.data(), xq);
  }
  std::copy(x0_.begin(), x0_.end(), x);
}

namespace {

struct Context {
  SubClassSensitivityKernel* kernel = nullptr;
  std::size_t states = 0, width = 1;  // N per block, P + 1 blocks
  ErrorWeightTolerances tolerances{};
  bool sensitivity_error_control = true;
};

int ewt_callback(N_Vector y, N_Vector ewt, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  if (ctx->sensitivity_error_control) return error_weights(y, ewt, &ctx->tolerances);
  // As estimation/sensitivities.cpp: the state's weights scaled by √(P + 1), the sensitivities' 0.
  const double* yv = N_VGetArrayPointer(y);
  double* w = N_VGetArrayPointer(ewt);
  const double scale = std::sqrt(static_cast<double>(ctx->width));
  std::fill(w, w + ctx->states * ctx->width, 0.0);
  for (std::size_t e = 0; e < ctx->states; ++e)
    w[e] = scale / (ctx->tolerances.relative * std::abs(yv[e]) + ctx->tolerances.absolute);
  return 0;
}

int rhs_callback(sunrealtype t, N_Vector y, N_Vector ydot, void* user_data) {
  auto* ctx = static_cast<Context*>(user_data);
  try {
    ctx->kernel->augmented_rhs(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  } catch (...) {
    return -1;
  }
  return 0;
}

}  // namespace

SensitivityTrajectory solve_subclass_sensitivities(const ModelInstance& instance,
                                                   std::span<const std::size_t> parameters,
                                                   std::span<const double> scale, std::span<const double> initial,
                                                   std::span<const double> times_s,
                                                   const SensitivityOptions& options) {
  const BatchGrindingModel& model = *instance.model;
  if (initial.size() != model.size()) throw std::invalid_argument("initial state has the wrong size");
  if (times_s.empty()) return {};
  SubClassSensitivityKernel kernel(instance, {parameters.begin(), parameters.end()}, {scale.begin(), scale.end()});
  const std::size_t n = model.size(), N = kernel.state_size(), np = parameters.size(), per = N / n;
  Context ctx{&kernel, N, np + 1, {options.relative_tolerance, options.absolute_tolerance},
              options.sensitivity_error_control};
  CvodeSession session(kernel.initial(initial), times_s[0], rhs_callback, &ctx);
  session.set_tolerances(options.relative_tolerance, options.absolute_tolerance, ewt_callback);
  session.use_newton_solve([&kernel](double t, double gamma, const double*, const double* b, double* x) {
    kernel.newton_solve(t, gamma, b, x);
    return 0;
  });
  SensitivityTrajectory out;
  for (double tout : times_s) {
    const double* data = (tout > times_s[0] ? session.advance(tout) : session.state()).data();
    out.mass_fraction.push_back(model.class_masses({data, N}));
    std::vector<std::vector<double>> s(np, std::vector<double>(n, 0.0));
    for (std::size_t q = 0; q < np; ++q)
      for (std::size_t i = 0; i < n; ++i)
        for (std::size_t m = 0; m < per; ++m) s[q][i] += data[(q + 1) * N + i * per + m];
    out.sensitivity.push_back(std::move(s));
  }
  CVodeGetNumSteps(session.memory(), &out.steps);
  CVodeGetNumRhsEvals(session.memory(), &out.rhs_evaluations);
  return out;
}

}  // namespace millpbm::estimation
