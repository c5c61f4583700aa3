#include "src/pbm/batch_grinding.h"

namespace millpbm {

BatchGrindingModel::BatchGrindingModel(SizeGrid grid, std::shared_ptr<const SelectionFunction> selection,
                                       BreakageDistribution breakage, PopulationKinetics kinetics)
    : grid_(std::move(grid)), selection_(std::move(selection)), breakage_(std::move(breakage)), kinetics_(std::move(kinetics)) {
  if (!selection_) throw std::invalid_argument("a model needs a selection function");
  if (breakage_.size() != grid_.size()) throw std::invalid_argument("breakage distribution and grid differ in size");
}

ModelEvaluator::ModelEvaluator(const BatchGrindingModel& model)
    : model_(model), rate_per_s_(model.size()), rate_time_s_(0.0), scratch_a_(model.size()), scratch_b_(model.size()),
      scratch_c_(model.size()) {}

std::span<const double> ModelEvaluator::rates_per_s(double time_s) {
  const bool time_variant = model_.selection().time_variant();
  if (!rates_valid_ || (time_variant && time_s != rate_time_s_)) {
    model_.selection().rates_per_s(time_s, rate_per_s_);
    rate_time_s_ = time_s;
    rates_valid_ = true;
  }
  return rate_per_s_;
}

void ModelEvaluator::rhs(double time_s, std::span<const double> m, std::span<double> dmdt) {
  const auto k = rates_per_s(time_s);
  const PopulationKinetics& kin = model_.kinetics();
  const double kappa = kin.first_order() ? 1.0 : kin.factor->value(kin.finer_fraction(m));
  const std::size_t n = m.size();
  std::vector<double>& v = scratch_a_;
  for (std::size_t i = 0; i < n; ++i) v[i] = kappa * k[i] * m[i];
  model_.breakage().birth(v, dmdt);
  for (std::size_t i = 0; i < n; ++i) dmdt[i] -= v[i];
}

void ModelEvaluator::solve_newton(double time_s, double gamma, std::span<const double> m_lin, std::span<const double> c,
                                  std::span<double> y) {
  const auto k = rates_per_s(time_s);
  const PopulationKinetics& kin = model_.kinetics();
  const std::size_t n = k.size();
  std::vector<double>& s = scratch_a_;
  if (kin.first_order()) {
    for (std::size_t i = 0; i < n; ++i) s[i] = gamma * k[i];
    model_.breakage().solve_lower(s, c, y);
    return;
  }
  const double f = kin.finer_fraction(m_lin);
  const double kappa = kin.factor->value(f);
  const double dkappa = kin.factor->derivative(f);
  std::vector<double>& u = scratch_b_;
  apply_rate_matrix(time_s, m_lin, u);
  // M = I − γκA; w = M⁻¹u, z = M⁻¹c; y = z + γ w (vᵀz) / (1 − γ vᵀw), v = κ' 1_fine.
  for (std::size_t i = 0; i < n; ++i) s[i] = gamma * kappa * k[i];
  std::vector<double>& w = scratch_c_;
  model_.breakage().solve_lower(s, u, w);
  model_.breakage().solve_lower(s, c, y);
  double vz = 0.0, vw = 0.0;
  for (std::size_t i = kin.first_fine_class; i < n; ++i) {
    vz += y[i];
    vw += w[i];
  }
  vz *= dkappa;
  vw *= dkappa;
  const double factor = gamma * vz / (1.0 - gamma * vw);
  for (std::size_t i = 0; i < n; ++i) y[i] += factor * w[i];
}

void ModelEvaluator::apply_rate_matrix(double time_s, std::span<const double> m, std::span<double> out) {
  const auto k = rates_per_s(time_s);
  std::vector<double>& v = scratch_c_;
  for (std::size_t i = 0; i < k.size(); ++i) v[i] = k[i] * m[i];
  model_.breakage().birth(v, out);
  for (std::size_t i = 0; i < k.size(); ++i) out[i] -= v[i];
}

void ModelEvaluator::jacobian_times(double time_s, std::span<const double> m_lin, std::span<const double> x,
                                    std::span<double> y) {
  const auto k = rates_per_s(time_s);
  const PopulationKinetics& kin = model_.kinetics();
  const std::size_t n = k.size();
  const double kappa = kin.first_order() ? 1.0 : kin.factor->value(kin.finer_fraction(m_lin));
  std::vector<double>& v = scratch_a_;
  for (std::size_t i = 0; i < n; ++i) v[i] = kappa * k[i] * x[i];
  model_.breakage().birth(v, y);
  for (std::size_t i = 0; i < n; ++i) y[i] -= v[i];
  if (kin.first_order()) return;
  const double dkappa_dot_x = kin.factor->derivative(kin.finer_fraction(m_lin)) * kin.finer_fraction(x);
  std::vector<double>& u = scratch_b_;
  apply_rate_matrix(time_s, m_lin, u);
  for (std::size_t i = 0; i < n; ++i) y[i] += u[i] * dkappa_dot_x;
}

}  // namespace millpbm
