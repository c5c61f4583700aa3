// The fit as a specification: exact Jacobians, recovery of known parameters, honest intervals and
// flagged non-identifiable parameters.
#include "estimation/fit.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/estimation/synthetic.h"

namespace millpbm::estimation {
namespace {

using testing::geometric_edges;
using testing::synthetic_psd;
using testing::with_relative_noise;

const std::vector<double> kTimesMin{0.0, 0.5, 1.0, 2.0, 4.0, 8.0, 15.0};

// Austin truth on a 20-class √2 series (datasets/cases/austin_20.toml's values).
struct AustinCase {
  ModelDefinition def;
  std::vector<double> truth;
  std::vector<double> feed;
  AustinCase(double mu_um = 2500.0, std::size_t classes = 20) {
    def.model = "austin";
    def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), classes);
    truth = {0.8, 1.2, mu_um, 3.0, 0.55, 0.85, 4.5, 0.0};
    feed.assign(classes, 0.0);
    feed[0] = 0.7;
    feed[1] = 0.3;
  }
};

FitOptions tight_options(const std::string& model) {
  FitOptions o;
  o.model = model;
  o.integration.relative_tolerance = 1e-11;
  o.integration.absolute_tolerance = 1e-15;
  // Recovery to 1e-6 needs convergence far below the defaults, which are set for noisy data.
  o.function_tolerance = 1e-15;
  o.gradient_tolerance = 1e-15;
  o.parameter_tolerance = 1e-12;
  return o;
}

// Every Jacobian column of `problem` at `values` against central differences of its residuals, to
// 1e-5 of the column's largest entry. h = 1e-4 (relative): truncation O(h²) ~ 1e-8, integration
// noise ~ rtol/h ~ 1e-8 at rtol 1e-12, both below 1e-5.
void expect_jacobian_matches_central_differences(const FitProblem& problem, const std::vector<double>& values) {
  const std::vector<double> x = problem.to_internal(values);
  std::vector<double> r, jac;
  ASSERT_TRUE(problem.evaluate(x, r, &jac));
  const std::size_t nf = x.size(), nr = r.size();
  for (std::size_t k = 0; k < nf; ++k) {
    const double h = 1e-4 * std::max(1.0, std::abs(x[k]));
    std::vector<double> xp = x, xm = x, rp, rm;
    xp[k] += h;
    xm[k] -= h;
    ASSERT_TRUE(problem.evaluate(xp, rp, nullptr));
    ASSERT_TRUE(problem.evaluate(xm, rm, nullptr));
    double scale = 0.0, diff = 0.0;
    for (std::size_t q = 0; q < nr; ++q) {
      scale = std::max(scale, std::abs(jac[q * nf + k]));
      diff = std::max(diff, std::abs((rp[q] - rm[q]) / (2.0 * h) - jac[q * nf + k]));
    }
    EXPECT_LT(diff, 1e-5 * scale) << problem.parameters()[problem.free_index()[k]].name;
  }
}

TEST(Sensitivities, AgreeWithCentralDifferencesForEveryAustinParameter) {
  AustinCase c;
  ParametrisedModel model(c.def);
  MeasuredPsd data = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  FitOptions o = tight_options("austin");
  o.freed = {"delta"};
  o.integration.relative_tolerance = 1e-12;
  o.integration.absolute_tolerance = 1e-16;
  FitProblem problem(data, o);
  // Away from the truth, so that no residual is zero, and δ ≠ 0 so that Φ_j varies.
  std::vector<double> values{1.1, 1.0, 3000.0, 2.5, 0.5, 0.9, 4.0, 0.05};
  expect_jacobian_matches_central_differences(problem, values);
}

TEST(Sensitivities, AgreeWithCentralDifferencesForNonFirstOrderKinetics) {
  AustinCase c;
  c.def.kinetics = KineticsForm::cushioning;
  c.def.kinetics_reference_m = c.def.upper_edges_m[10];
  c.truth.push_back(0.7);
  ParametrisedModel model(c.def);
  MeasuredPsd data = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  FitOptions o = tight_options("austin");
  o.kinetics = KineticsForm::cushioning;
  o.kinetics_reference_m = c.def.kinetics_reference_m;
  o.integration.relative_tolerance = 1e-12;
  o.integration.absolute_tolerance = 1e-16;
  FitProblem problem(data, o);
  std::vector<double> values{1.1, 1.0, 3000.0, 2.5, 0.5, 0.9, 4.0, 0.0, 0.5};
  expect_jacobian_matches_central_differences(problem, values);
}

TEST(Fit, NoiseFreeAustinDataGiveBackTheTrueParameters) {
  AustinCase c;
  ParametrisedModel model(c.def);
  MeasuredPsd data = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  FitOptions o = tight_options("austin");
  const FitResult res = fit(data, o);
  for (std::size_t p = 0; p < c.truth.size(); ++p) {
    if (res.parameters[p].fixed) continue;
    EXPECT_NEAR(res.parameters[p].value, c.truth[p], 1e-6 * std::abs(c.truth[p])) << res.parameters[p].name;
  }
  EXPECT_TRUE(res.converged) << res.termination;
}

TEST(Fit, NoiseFreeFreeKDataGiveBackEveryRate) {
  ModelDefinition def;
  def.model = "free-k";
  def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), 12);
  ParametrisedModel model(def);
  std::vector<double> truth;
  for (std::size_t i = 0; i + 1 < 12; ++i)
    truth.push_back(0.9 * std::pow(std::sqrt(2.0), -static_cast<double>(i) * 1.1));
  for (double b : {0.55, 0.85, 4.5, 0.0}) truth.push_back(b);
  std::vector<double> feed(12, 0.0);
  feed[0] = 1.0;
  MeasuredPsd data = synthetic_psd(model, truth, feed, kTimesMin);
  const FitResult res = fit(data, tight_options("free-k"));
  for (std::size_t p = 0; p < truth.size(); ++p) {
    if (res.parameters[p].fixed) continue;
    EXPECT_NEAR(res.parameters[p].value, truth[p], 1e-6 * std::abs(truth[p])) << res.parameters[p].name;
  }
}

TEST(Fit, NoiseFreeVogelPeukertDataGiveBackTheMaterialParameters) {
  // A synthetic DEM spectrum: exponential energies (mean 30 J/kg, as quantiles, so deterministic),
  // 40 impacts/s on every class.
  ModelDefinition def;
  def.model = "vogel-peukert";
  def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), 16);
  for (std::size_t i = 0; i + 1 < 16; ++i) {
    def.spectrum.frequency_per_s.push_back(40.0);
    std::vector<double> e;
    for (int q = 0; q < 400; ++q) e.push_back(-30.0 * std::log(1.0 - (q + 0.5) / 400.0));
    def.spectrum.energies_J_per_kg.push_back(e);
  }
  ParametrisedModel model(def);
  const std::vector<double> truth{0.002, 0.02, 0.55, 0.85, 4.5, 0.0};  // f_Mat kg/(J m), xW_min J m/kg
  std::vector<double> feed(16, 0.0);
  feed[0] = 1.0;
  MeasuredPsd data = synthetic_psd(model, truth, feed, kTimesMin);
  FitOptions o = tight_options("vogel-peukert");
  o.spectrum = def.spectrum;
  o.start = {{"f_mat_kg_per_J_m", 0.005}, {"x_w_min_J_m_per_kg", 0.01}};
  const FitResult res = fit(data, o);
  for (std::size_t p = 0; p < truth.size(); ++p) {
    if (res.parameters[p].fixed) continue;
    EXPECT_NEAR(res.parameters[p].value, truth[p], 1e-6 * std::abs(truth[p])) << res.parameters[p].name;
  }
}

TEST(Fit, NoiseFreeNonFirstOrderDataGiveBackTheFactorFromTheDefaultStart) {
  // c = 2 (cushioning) and c = 1.5 (power) with F the mass below 250 um: from the default start
  // (c = 0.1) the fit used to slide to c = 0 with μ, Λ, Φ and β on their bounds (R² 0.98); it now
  // starts from the first-order fit of the same data.
  for (const auto& [form, c_true] : {std::pair{KineticsForm::cushioning, 2.0}, std::pair{KineticsForm::power, 1.5}}) {
    AustinCase c;
    c.def.kinetics = form;
    c.def.kinetics_reference_m = c.def.upper_edges_m[8];
    c.truth.push_back(c_true);
    ParametrisedModel model(c.def);
    const MeasuredPsd data = synthetic_psd(model, c.truth, c.feed, {0.0, 0.5, 2.0, 5.0, 10.0, 20.0, 30.0});
    FitOptions o = tight_options("austin");
    o.kinetics = form;
    o.kinetics_reference_m = c.def.kinetics_reference_m;
    const FitResult res = fit(data, o);
    EXPECT_EQ(res.start_fit, "first-order");
    for (std::size_t p = 0; p < c.truth.size(); ++p)
      EXPECT_NEAR(res.parameters[p].value, c.truth[p], 1e-6 * std::max(1.0, std::abs(c.truth[p])))
          << res.parameters[p].name << (form == KineticsForm::cushioning ? " (cushioning)" : " (power)");
  }
}

TEST(Fit, ANestedModelWithItsExtraParameterOnABoundFitsAtLeastAsWellAsTheSimplerOne) {
  // First-order data fitted with the cushioning factor κ = 1/(1 + c F): c = 0 is the first-order
  // model, so the best cushioning cost cannot exceed the first-order one. Ceres alone stopped at
  // c = 0 about 11 % above it (its projected steps shrink against the bound); the active-set
  // polish of fit() must reach it.
  AustinCase c;
  ParametrisedModel model(c.def);
  const MeasuredPsd data = with_relative_noise(synthetic_psd(model, c.truth, c.feed, kTimesMin), 0.01, 7);
  FitOptions first;
  first.relative_error = 0.01;
  const FitResult plain = fit(data, first);
  FitOptions cushioned = first;
  cushioned.kinetics = KineticsForm::cushioning;
  const FitResult nested = fit(data, cushioned);
  EXPECT_LE(nested.cost, plain.cost * (1.0 + 1e-6));
  EXPECT_NEAR(nested.parameters[0].value, plain.parameters[0].value, 1e-4 * plain.parameters[0].value);
}

TEST(Fit, NumericJacobianOptionReachesTheSameOptimum) {
  AustinCase c;
  ParametrisedModel model(c.def);
  MeasuredPsd data = with_relative_noise(synthetic_psd(model, c.truth, c.feed, kTimesMin), 0.01, 7);
  FitOptions o;
  o.relative_error = 0.01;
  const FitResult exact = fit(data, o);
  o.jacobian = "numeric";
  const FitResult numeric = fit(data, o);
  for (std::size_t p = 0; p < c.truth.size(); ++p)
    EXPECT_NEAR(numeric.parameters[p].value, exact.parameters[p].value,
                1e-4 * std::abs(exact.parameters[p].value) + 1e-8)
        << exact.parameters[p].name;
}

TEST(Uncertainty, NinetyFivePercentIntervalsCoverTheTruthOverFiftySeededReplicates) {
  AustinCase c;
  ParametrisedModel model(c.def);
  const MeasuredPsd clean = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  std::size_t covered = 0, intervals = 0, points_covered = 0, points = 0;
  for (unsigned seed = 1; seed <= 50; ++seed) {
    FitOptions o;
    o.relative_error = 0.01;
    const FitResult res = fit(with_relative_noise(clean, 0.01, seed), o);
    // The model's 95 % intervals at the measured points, against the noise-free model.
    for (std::size_t t = 1; t < clean.times_s.size(); ++t)
      for (std::size_t i = 0; i < clean.classes(); ++i) {
        ASSERT_TRUE(std::isfinite(res.predicted_ci95_low[t][i])) << t << " " << i;
        ++points;
        if (res.predicted_ci95_low[t][i] <= clean.mass_fraction[t][i] &&
            clean.mass_fraction[t][i] <= res.predicted_ci95_high[t][i])
          ++points_covered;
      }
    for (std::size_t p = 0; p < c.truth.size(); ++p) {
      const ParameterEstimate& e = res.parameters[p];
      if (e.fixed) continue;
      ASSERT_TRUE(e.identifiable) << e.name << " seed " << seed;
      ++intervals;
      if (e.ci95_low <= c.truth[p] && c.truth[p] <= e.ci95_high) ++covered;
    }
  }
  const double coverage = static_cast<double>(covered) / static_cast<double>(intervals);
  EXPECT_GE(coverage, 0.90);
  EXPECT_LE(coverage, 0.99);
  RecordProperty("coverage", std::to_string(coverage));
  const double point_coverage = static_cast<double>(points_covered) / static_cast<double>(points);
  EXPECT_GE(point_coverage, 0.90);
  EXPECT_LE(point_coverage, 0.99);
  RecordProperty("prediction_coverage", std::to_string(point_coverage));
}

TEST(Identifiability, MuAndLambdaWithNoSizeAboveMuAreFlaggedByName) {
  // μ = 200 mm on a grid topping at 4 mm: (x/μ)^Λ ≤ 1e-5, so k does not see μ or Λ.
  AustinCase c(200000.0);
  ParametrisedModel model(c.def);
  MeasuredPsd data = with_relative_noise(synthetic_psd(model, c.truth, c.feed, kTimesMin), 0.01, 3);
  FitOptions o;
  o.relative_error = 0.01;
  o.start = {{"mu_um", 100000.0}};
  const FitResult res = fit(data, o);
  ASSERT_FALSE(res.non_identifiable.empty());
  std::string all;
  for (const auto& s : res.non_identifiable) all += s + "\n";
  EXPECT_NE(all.find("mu_um"), std::string::npos) << all;
  EXPECT_NE(all.find("lambda"), std::string::npos) << all;
  EXPECT_TRUE(std::isnan(res.parameters[2].std_error));
  EXPECT_TRUE(std::isnan(res.parameters[3].std_error));
  // The identifiable ones keep their error bars.
  EXPECT_TRUE(res.parameters[1].identifiable);
  EXPECT_TRUE(std::isfinite(res.parameters[1].std_error));
}

TEST(ParametrisedModel, AnalyticBreakageDerivativesMatchTheLibrarysB) {
  // ∂b/∂θ is written out independently of src/breakage.cpp; a central difference of the library's
  // b(i, j) checks both the formula and the index convention.
  AustinCase c;
  ParametrisedModel model(c.def);
  std::vector<double> v{1.0, 1.0, 3000.0, 2.0, 0.5, 0.9, 4.0, 0.1};
  const ModelInstance base = model.instantiate(v);
  const std::size_t n = model.grid().size();
  for (std::size_t q = 4; q < 8; ++q) {
    std::vector<double> vp = v, vm = v;
    const double h = 1e-6;
    vp[q] += h;
    vm[q] -= h;
    const ModelInstance ip = model.instantiate(vp), im = model.instantiate(vm);
    std::vector<double> unit(n), column(n), scratch(4 * n);
    for (std::size_t j = 0; j + 1 < n; ++j) {
      std::fill(unit.begin(), unit.end(), 0.0);
      unit[j] = 1.0;
      ParametrisedModel::apply_breakage_derivative(base, model.grid(), q, unit, column, scratch);
      for (std::size_t i = 0; i < n; ++i) {
        const double fd = i > j ? (ip.model->breakage().b(i, j) - im.model->breakage().b(i, j)) / (2 * h) : 0.0;
        // h = 1e-6 on O(1) entries: truncation ~1e-12, rounding ~1e-16/h = 1e-10.
        EXPECT_NEAR(column[i], fd, 1e-8) << q << " " << i << " " << j;
      }
    }
  }
}

}  // namespace
}  // namespace millpbm::estimation

namespace millpbm::estimation {
namespace {

// The batched kernel (interleaved layout) against the per-parameter operators it replaces in the
// fit: the model's right-hand side, Jacobian product and Newton solve with rhs_parameter_derivative.
void expect_kernel_matches_per_parameter_operators(const ParametrisedModel& model, const std::vector<double>& values) {
  const ModelInstance in = model.instantiate(values);
  const std::size_t n = model.grid().size(), np = values.size(), w = np + 1;
  std::vector<std::size_t> which(np);
  std::vector<double> scale(np);
  for (std::size_t p = 0; p < np; ++p) {
    which[p] = p;
    scale[p] = 0.5 + 0.1 * static_cast<double>(p);  // stands in for the chain rule of ln θ
  }
  SensitivityKernel kernel(in, which, scale);
  ASSERT_EQ(kernel.width(), w);
  std::vector<double> y(w * n), ydot(y.size()), x(y.size());
  for (std::size_t j = 0; j < y.size(); ++j) y[j] = std::cos(0.37 * static_cast<double>(j)) + 1.1;
  // The state sums to 1/2, so that the finer fraction F of κ(F) stays inside [0, 1].
  double total = 0.0;
  for (std::size_t i = 0; i < n; ++i) total += y[i * w];
  for (std::size_t i = 0; i < n; ++i) y[i * w] *= 0.5 / total;
  auto lane = [&](const std::vector<double>& v, std::size_t l) {
    std::vector<double> out(n);
    for (std::size_t i = 0; i < n; ++i) out[i] = v[i * w + l];
    return out;
  };
  const double gamma = 0.7;
  kernel.augmented_rhs(y.data(), ydot.data());
  kernel.newton_solve(gamma, y.data(), y.data(), x.data());
  ModelEvaluator ev(*in.model);
  const std::vector<double> m = lane(y, 0);
  std::vector<double> f(n), js(n), dp(n), x0(n), xp(n), scratch(6 * n);
  ev.rhs(0.0, m, f);
  ev.solve_newton(0.0, gamma, m, m, x0);
  double size = 0.0, xsize = 0.0;
  for (double v : ydot) size = std::max(size, std::abs(v));
  for (double v : x) xsize = std::max(xsize, std::abs(v));
  const auto state_rhs = lane(ydot, 0), state_x = lane(x, 0);
  for (std::size_t i = 0; i < n; ++i) {
    EXPECT_NEAR(state_rhs[i], f[i], 1e-13 * size) << "state, class " << i;
    EXPECT_NEAR(state_x[i], x0[i], 1e-13 * xsize) << "state, class " << i;
  }
  for (std::size_t p = 0; p < np; ++p) {
    const std::string& name = model.default_parameters()[p].name;
    const std::vector<double> sp = lane(y, p + 1), rhs_p = lane(ydot, p + 1), x_p = lane(x, p + 1);
    ev.jacobian_times(0.0, m, sp, js);
    ParametrisedModel::rhs_parameter_derivative(in, p, m, dp, scratch);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(rhs_p[i], js[i] + scale[p] * dp[i], 1e-13 * size) << name;
    // x_p = M⁻¹ (b_p + γ scale_p ∂f/∂θ_p(x_0)); with κ(F) the coupling is dropped (modified Newton).
    const bool first_order = in.model->kinetics().first_order();
    ParametrisedModel::rhs_parameter_derivative(in, p, x0, dp, scratch);
    for (std::size_t i = 0; i < n; ++i) xp[i] = sp[i] + (first_order ? gamma * scale[p] * dp[i] : 0.0);
    ev.solve_newton(0.0, gamma, m, xp, xp);
    for (std::size_t i = 0; i < n; ++i) EXPECT_NEAR(x_p[i], xp[i], 1e-13 * xsize) << name;
  }
}

TEST(SensitivityKernel, EqualsThePerParameterOperatorsForEveryModel) {
  AustinCase c;
  {
    SCOPED_TRACE("austin, delta != 0");
    expect_kernel_matches_per_parameter_operators(ParametrisedModel(c.def), {1.1, 1.0, 3000.0, 2.5, 0.5, 0.9, 4.0, 0.05});
  }
  {
    SCOPED_TRACE("free-k");
    ModelDefinition def = c.def;
    def.model = "free-k";
    ParametrisedModel model(def);
    std::vector<double> v;
    for (std::size_t i = 0; i + 1 < def.upper_edges_m.size(); ++i) v.push_back(0.1 + 0.05 * static_cast<double>(i));
    for (double b : {0.5, 0.9, 4.0, 0.0}) v.push_back(b);
    expect_kernel_matches_per_parameter_operators(model, v);
  }
  for (const KineticsForm form : {KineticsForm::cushioning, KineticsForm::power}) {
    SCOPED_TRACE(form == KineticsForm::cushioning ? "austin, cushioning" : "austin, power");
    ModelDefinition def = c.def;
    def.kinetics = form;
    def.kinetics_reference_m = def.upper_edges_m[10];
    expect_kernel_matches_per_parameter_operators(ParametrisedModel(def),
                                                  {1.1, 1.0, 3000.0, 2.5, 0.5, 0.9, 4.0, 0.05, 0.7});
  }
  {
    SCOPED_TRACE("free-b");
    ModelDefinition def = c.def;
    def.model = "free-b";
    ParametrisedModel model(def);
    std::vector<double> v;
    for (const auto& p : model.default_parameters()) v.push_back(p.value);
    expect_kernel_matches_per_parameter_operators(model, v);
  }
}

TEST(Fit, NoiseFreeFreeBMonoSizeDataGiveBackTheAustinCumulativeBreakageFunction) {
  // Data from the Austin B (δ = 0 is normalisable on a geometric grid); the free B_i1 must come
  // back as Φ ρ^γ + (1 − Φ) ρ^β, ρ = x_i / x_2, and the selection parameters as the truth.
  AustinCase c(2500.0, 14);
  c.feed.assign(14, 0.0);
  c.feed[0] = 1.0;
  ParametrisedModel austin(c.def);
  MeasuredPsd data = synthetic_psd(austin, c.truth, c.feed, kTimesMin);
  FitOptions o = tight_options("free-b");
  const FitResult res = fit(data, o);
  for (std::size_t p = 0; p < 4; ++p)
    EXPECT_NEAR(res.parameters[p].value, c.truth[p], 1e-6 * std::abs(c.truth[p])) << res.parameters[p].name;
  for (std::size_t i = 2; i < 14; ++i) {
    const double rho = c.def.upper_edges_m[i] / c.def.upper_edges_m[1];
    const double expected = 0.55 * std::pow(rho, 0.85) + 0.45 * std::pow(rho, 4.5);
    EXPECT_NEAR(res.parameters[4 + i - 2].value, expected, 1e-6 * expected) << res.parameters[4 + i - 2].name;
  }
}

TEST(Sensitivities, AgreeWithCentralDifferencesForTheFreeBreakageValues) {
  AustinCase c(2500.0, 12);
  c.feed.assign(12, 0.0);
  c.feed[0] = 1.0;
  ParametrisedModel austin(c.def);
  MeasuredPsd data = synthetic_psd(austin, c.truth, c.feed, kTimesMin);
  FitOptions o = tight_options("free-b");
  o.integration.relative_tolerance = 1e-12;
  o.integration.absolute_tolerance = 1e-16;
  FitProblem problem(data, o);
  std::vector<double> values;
  for (const auto& p : problem.parameters()) values.push_back(p.value * 1.05);
  expect_jacobian_matches_central_differences(problem, values);
}

}  // namespace
}  // namespace millpbm::estimation

#include <numbers>

#include "estimation/student_t.h"

namespace millpbm::estimation {
namespace {

TEST(StudentT, QuantilesMatchTheTables) {
  // Two-sided 95 % points (any statistics table; 1 degree of freedom: tan(0.475 π)).
  EXPECT_NEAR(student_t_quantile(0.975, 1.0), std::tan(0.475 * std::numbers::pi), 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 10.0), 2.228138851986, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 30.0), 2.042272456301, 1e-9);
  EXPECT_NEAR(student_t_quantile(0.975, 1e7), 1.959963984540, 1e-6);
}

}  // namespace
}  // namespace millpbm::estimation
