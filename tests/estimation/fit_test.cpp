// The fit as a specification: recovery of known parameters, honest intervals and flagged
// non-identifiable parameters. (Its Jacobians: sensitivities_test.cpp; the model and its kernel:
// parametrised_model_test.cpp.)
#include "estimation/fit.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <cmath>
#include <functional>
#include <string>
#include <utility>

#include "src/common/input_error.h"
#include "tests/estimation/synthetic.h"

namespace millpbm::estimation {
namespace {

using testing::AustinCase;
using testing::geometric_edges;
using testing::kTimesMin;
using testing::synthetic_psd;
using testing::tight_options;
using testing::with_relative_noise;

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

// The Vogel–Peukert model on 16 √2 classes from 4 mm with a synthetic DEM spectrum: exponential
// energies (mean 30 J/kg, as quantiles, so deterministic), 40 impacts/s on every class.
ModelDefinition vogel_peukert_definition() {
  ModelDefinition def;
  def.model = "vogel-peukert";
  def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), 16);
  for (std::size_t i = 0; i + 1 < 16; ++i) {
    def.spectrum.frequency_per_s.push_back(40.0);
    std::vector<double> e;
    for (int q = 0; q < 400; ++q) e.push_back(-30.0 * std::log(1.0 - (q + 0.5) / 400.0));
    def.spectrum.energies_J_per_kg.push_back(e);
  }
  return def;
}

TEST(Fit, NoiseFreeVogelPeukertDataGiveBackTheMaterialParameters) {
  const ModelDefinition def = vogel_peukert_definition();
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

// Issue 11, item 1: a start where no class breaks (here a threshold x·W_min above every impact)
// would "converge" at once with a zero Jacobian; it is an error that names the sizes.
TEST(Fit, AStartWithEveryRateZeroIsAnErrorNotAFit) {
  const ModelDefinition def = vogel_peukert_definition();
  ParametrisedModel model(def);
  std::vector<double> feed(16, 0.0);
  feed[0] = 1.0;
  const MeasuredPsd data = synthetic_psd(model, {0.002, 0.02, 0.55, 0.85, 4.5, 0.0}, feed, kTimesMin);
  FitOptions o = tight_options("vogel-peukert");
  o.spectrum = def.spectrum;
  // W_min = x·W_min / x̄ ≥ 9.9 / 4 mm ≈ 2500 J/kg, above the largest impact (about 200 J/kg).
  o.start = {{"f_mat_kg_per_J_m", 0.005}, {"x_w_min_J_m_per_kg", 9.9}};
  try {
    (void)fit(data, o);
    FAIL() << "a start without breakage was fitted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("every class has the breakage rate k_i = 0"), std::string::npos) << e.what();
  }
  o.start["x_w_min_J_m_per_kg"] = 0.01;
  EXPECT_NO_THROW((void)fit(data, o));
}

TEST(Fit, NoiseFreeNonFirstOrderDataGiveBackTheFactorFromTheDefaultStart) {
  // c = 2 (cushioning) and c = 1.5 (power) with F the mass below 250 um: from the default start
  // (c = 0.1) the fit used to slide to c = 0 with μ, Λ, Φ and β on their bounds (R² 0.98); it now
  // starts from the first-order fit of the same data.
  for (const auto& [form, c_true] : {std::pair{&cushioning_kinetics(), 2.0}, std::pair{&power_kinetics(), 1.5}}) {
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
          << res.parameters[p].name << (form == &cushioning_kinetics() ? " (cushioning)" : " (power)");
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
  cushioned.kinetics = &cushioning_kinetics();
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
  o.jacobian = JacobianType::kNumeric;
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
  // μ = 200 mm on a grid topping at 4 mm: (x/μ)^Λ ≤ 1e-5, so the data show a power law and k does
  // not see μ. With Λ kept in [0.5, 10] (no jump to the power law at Λ = 0) the Austin form can
  // only mimic a power law at an end of μ's range — μ far above the sizes, or far below them
  // (k ≈ a μ^Λ x^(α−Λ)) — so μ is named as undetermined (alone or with a) and ends on a bound or
  // with an open profile interval: the fit says the hump is not supported (use power-law).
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
  std::string table;
  for (const auto& p : res.parameters)
    table += fmt::format("{} = {} ± {}, profile [{}, {}], flags {}\n", p.name, p.value, p.std_error, p.profile_low,
                         p.profile_high, p.flags);
  EXPECT_NE(all.find("mu_um"), std::string::npos) << all << table;
  const ParameterEstimate& mu = res.parameters[2];
  EXPECT_TRUE(mu.flags.find("bound") != std::string::npos || mu.flags.find("open") != std::string::npos ||
              mu.flags.find("not identifiable") != std::string::npos)
      << table;
  EXPECT_TRUE(std::isnan(mu.std_error)) << table;
  // The power law it mimics is recovered: the slope α − Λ (μ below the sizes) or α (above) is 1.2.
  const double slope = mu.value < 4000.0 ? res.parameters[1].value - res.parameters[3].value : res.parameters[1].value;
  EXPECT_NEAR(slope, 1.2, 0.05) << table;
  // The breakage parameters keep their error bars.
  EXPECT_TRUE(res.parameters[4].identifiable);
  EXPECT_TRUE(std::isfinite(res.parameters[4].std_error));
}

TEST(FitOptions, ChoicesRoundTripThroughTheirNamesAndUnknownNamesAreRefused) {
  for (JacobianType t : {JacobianType::kSensitivities, JacobianType::kNumeric}) {
    JacobianType back = t == JacobianType::kNumeric ? JacobianType::kSensitivities : JacobianType::kNumeric;
    ASSERT_TRUE(StringToJacobianType(JacobianTypeToString(t), &back));
    EXPECT_EQ(back, t);
  }
  for (LossType t : {LossType::kNone, LossType::kHuber, LossType::kCauchy, LossType::kSoftL1}) {
    LossType back = LossType::kNone;
    ASSERT_TRUE(StringToLossType(LossTypeToString(t), &back));
    EXPECT_EQ(back, t);
  }
  LossType loss = LossType::kCauchy;
  EXPECT_FALSE(StringToLossType("l2", &loss));
  EXPECT_EQ(loss, LossType::kCauchy);  // unchanged
  JacobianType jacobian = JacobianType::kNumeric;
  EXPECT_FALSE(StringToJacobianType("analytic", &jacobian));
  EXPECT_EQ(jacobian, JacobianType::kNumeric);
}

TEST(FitOptions, ValidateNamesTheOptionOutOfRange) {
  EXPECT_TRUE(FitOptions{}.Validate(nullptr));
  std::string error;
  EXPECT_TRUE(FitOptions{}.Validate(&error)) << error;
  const std::vector<std::pair<std::function<void(FitOptions&)>, std::string>> cases{
      {[](FitOptions& o) { o.refine = 0; }, "--refine"},
      {[](FitOptions& o) { o.loss_scale = 0.0; }, "--loss-scale"},
      {[](FitOptions& o) { o.relative_error = -0.01; }, "--relative-error"},
      {[](FitOptions& o) { o.max_iterations = 0; }, "--max-iterations"},
      {[](FitOptions& o) { o.function_tolerance = 0.0; }, "--ftol"},
      {[](FitOptions& o) { o.parameter_tolerance = NAN; }, "--xtol"},
      {[](FitOptions& o) { o.integration.relative_tolerance = -1.0; }, "--rtol"},
      {[](FitOptions& o) { o.singular_value_floor = 1.0; }, "singular_value_floor"},
      {[](FitOptions& o) {
         o.loss = LossType::kHuber;
         o.jacobian = JacobianType::kNumeric;
       },
       "--loss needs --jacobian sensitivities"},
      {[](FitOptions& o) {
         o.loss = LossType::kHuber;
         o.robust_covariance = true;
       },
       "--robust-covariance and --loss"},
  };
  for (const auto& [spoil, option] : cases) {
    FitOptions o;
    spoil(o);
    error.clear();
    EXPECT_FALSE(o.Validate(&error)) << option;
    EXPECT_NE(error.find(option), std::string::npos) << error;
  }
  // fit() refuses them before any work, as an input error.
  AustinCase c;
  const MeasuredPsd data = synthetic_psd(ParametrisedModel(c.def), c.truth, c.feed, kTimesMin);
  FitOptions bad;
  bad.loss_scale = -1.0;
  EXPECT_THROW(fit(data, bad), InputError);
}

TEST(Fit, ARobustLossDownweightsAGrossOutlier) {
  // One measured value 50 % off (50 sd at 1 % relative error) pulls the least-squares fit; Huber's
  // loss (quadratic up to 1 sd, linear beyond) gives it the weight of a few sd and keeps the fit
  // near the noise-free truth. The loss is owned by the Ceres problem (no leak under ASan).
  AustinCase c;
  MeasuredPsd data = synthetic_psd(ParametrisedModel(c.def), c.truth, c.feed, kTimesMin);
  data.mass_fraction[2][1] *= 1.5;
  FitOptions o;
  o.relative_error = 0.01;
  const FitResult plain = fit(data, o);
  o.loss = LossType::kHuber;
  const FitResult robust = fit(data, o);
  double plain_error = 0.0, robust_error = 0.0;
  for (std::size_t p = 0; p < 7; ++p) {
    plain_error = std::max(plain_error, std::abs(plain.parameters[p].value / c.truth[p] - 1.0));
    robust_error = std::max(robust_error, std::abs(robust.parameters[p].value / c.truth[p] - 1.0));
  }
  EXPECT_LT(robust_error, 0.5 * plain_error) << "least squares " << plain_error << ", huber " << robust_error;
  RecordProperty("largest_relative_error_least_squares", std::to_string(plain_error));
  RecordProperty("largest_relative_error_huber", std::to_string(robust_error));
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

}  // namespace
}  // namespace millpbm::estimation

