// Issue 18 as a specification: every model is continuous in every fitted parameter over its
// whole bounds (its residuals and their Jacobian agree with finite differences at each bound),
// nested kinetics never end above first order, profile intervals stay inside the bounds and say
// when they are open, the error model is always stated, and a candidate pinned on a bound is named
// as such in the verdict.
#include <gtest/gtest.h>

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "estimation/fit.h"
#include "estimation/kinetics_comparison.h"
#include "estimation/psd_data.h"
#include "estimation/profile_likelihood.h"
#include "estimation/report.h"
#include "src/common/input_error.h"
#include "src/pbm/size_statistics.h"
#include "tests/estimation/synthetic.h"

namespace millpbm::estimation {
namespace {

using testing::AustinCase;
using testing::geometric_edges;
using testing::synthetic_psd;
using testing::with_relative_noise;

const std::vector<double> kTimesMin{0.0, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0};

// Austin data on a 12-class √2 series with 1 % noise: small enough to fit in milliseconds.
MeasuredPsd austin_data(KineticsForm form = &first_order_kinetics(), std::vector<double> kinetics = {},
                        unsigned seed = 5, double mu_um = 2500.0) {
  AustinCase c(mu_um, 12);
  c.def.kinetics = form;
  c.def.kinetics_reference_m = c.def.upper_edges_m[6];
  for (double v : kinetics) c.truth.push_back(v);
  ParametrisedModel model(c.def);
  MeasuredPsd data = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  return with_relative_noise(std::move(data), 0.01, seed);
}

FitOptions options_for(const std::string& model, KineticsForm form) {
  FitOptions o = testing::tight_options(model);
  o.integration.sensitivity_error_control = true;
  o.kinetics = form;
  o.relative_error = 0.01;
  o.kinetics_reference_m = AustinCase(2500.0, 12).def.upper_edges_m[6];
  return o;
}

// Residuals at `x` (internal coordinates), or an empty vector when the model cannot be evaluated.
std::vector<double> residuals(const FitProblem& fp, const std::vector<double>& x, std::vector<double>* jac = nullptr) {
  std::vector<double> r;
  if (!fp.evaluate(x, r, jac)) return {};
  return r;
}

double norm(const std::vector<double>& v) {
  double s = 0.0;
  for (double e : v) s += e * e;
  return std::sqrt(s);
}

// At each bound of every free parameter (the others at a typical point), the one-sided difference
// quotient of the residuals agrees with the Jacobian's column: the model has no jump there (a jump
// Δ would make the quotient Δ/h) and its derivative is the one the fit uses. With steps h1 = 1e-3
// and h2 = 1e-4 (internal units) the quotient at h2 errs by the curvature, about a ninth of the
// quotients' difference (Richardson), plus the solver's rounding, ε‖r‖/h2 with ε = 1e-9 (the
// integrations here run at rtol 1e-11), plus 2e-3 of the column (every model's Jacobian is exact
// now, the distributed strength's included: estimation/subclass_sensitivities.h).
void expect_continuous_at_bounds(const FitProblem& fp, const std::string& what, double jacobian_error) {
  const auto& params = fp.parameters();
  const auto& free = fp.free_index();
  std::vector<double> values;
  for (const Parameter& p : params) values.push_back(p.value);
  const std::vector<double> centre = fp.to_internal(values);
  for (std::size_t k = 0; k < free.size(); ++k) {
    const Parameter& p = params[free[k]];
    const double lo = p.log_scale ? std::log(p.lower) : p.lower, hi = p.log_scale ? std::log(p.upper) : p.upper;
    for (const double bound : {lo, hi}) {
      const double inward = bound == lo ? 1.0 : -1.0;
      std::vector<double> x = centre;
      x[k] = bound;
      std::vector<double> jac;
      const std::vector<double> r0 = residuals(fp, x, &jac);
      // δ's box is wider than its valid region: Φ_j = Φ (x̄_j/1 mm)^−δ must stay in [0, 1], which
      // couples δ to Φ and the sizes (the model refuses the point, and the optimiser steps back).
      // Likewise free-b's B_i1 must not increase with i (B_3_1 on its lower bound is below B_4_1).
      if (r0.empty() && (p.name == "delta" || p.name.rfind("B_", 0) == 0)) continue;
      // Known limit (estimation/README.md "Limits"): under power kinetics at the upper bound of a
      // rate scale (a = 1000/min, k_i, f_Mat = 1e4) every class empties within seconds and
      // κ = (1 − F)^c, whose derivative is infinite at F = 1, leaves CVODES accurate to about 1e-4
      // or failing: the derivative is not checked there.
      const bool rate_scale = p.name == "a_per_min" || p.name.rfind("k_", 0) == 0 || p.name == "f_mat_kg_per_J_m";
      if (what.find("power kinetics") != std::string::npos && bound == hi && rate_scale) continue;
      ASSERT_FALSE(r0.empty()) << what << ": " << p.name << " at its bound " << bound << " cannot be evaluated";
      const std::size_t nf = free.size();
      std::vector<double> column(r0.size());
      for (std::size_t o = 0; o < r0.size(); ++o) column[o] = jac[o * nf + k] * inward;
      std::vector<double> quotient[2];
      const double steps[2] = {1e-3, 1e-4};
      for (int q = 0; q < 2; ++q) {
        std::vector<double> xh = x;
        xh[k] = bound + inward * steps[q];
        const std::vector<double> rh = residuals(fp, xh);
        ASSERT_FALSE(rh.empty()) << what << ": " << p.name;
        for (std::size_t o = 0; o < r0.size(); ++o) quotient[q].push_back((rh[o] - r0[o]) / steps[q]);
      }
      std::vector<double> error(r0.size()), curvature(r0.size());
      for (std::size_t o = 0; o < r0.size(); ++o) {
        error[o] = quotient[1][o] - column[o];
        curvature[o] = quotient[0][o] - quotient[1][o];
      }
      const double allowed = jacobian_error * norm(column) + 0.25 * norm(curvature) + 2.0 * 1e-9 * norm(r0) / steps[1] + 1e-9;
      EXPECT_LE(norm(error), allowed) << what << ": parameter " << p.name << " at its "
                                      << (bound == lo ? "lower" : "upper") << " bound " << bound
                                      << " (internal): the difference quotient departs from the Jacobian by "
                                      << norm(error) << " against a column of size " << norm(column)
                                      << " (curvature " << norm(curvature) << ")";
    }
  }
}

TEST(Continuity, EveryModelAndKineticsIsContinuousWithExactDerivativesAtEveryBound) {
  const MeasuredPsd data = austin_data();
  for (const std::string model : {"austin", "power-law", "free-k", "free-b", "vogel-peukert"})
    for (KineticsForm form : kinetics_forms()) {
      if (model == "free-b" && form != &first_order_kinetics()) continue;  // free-b is first order only
      FitOptions o = options_for(model, form);
      if (model == "vogel-peukert") {
        o.spectrum = testing::synthetic_spectrum(data.upper_edges_m);
        // A typical point: k of about 0.7/min at 1 mm (the registry's start, f_Mat = 1, is 70/min
        // on this spectrum, where every class empties within seconds).
        o.start["f_mat_kg_per_J_m"] = 0.01;
      }
      // Every parameter free, δ included, so that its bounds are checked too.
      if (model != "free-k") o.freed = {"delta"};
      if (model == "free-b") o.freed.clear();
      const FitProblem fp(data, o);
      expect_continuous_at_bounds(fp, model + " with " + KineticsFormToString(form) + " kinetics", 2e-3);
    }
}

TEST(Continuity, AustinHumpIsBoundedAwayFromItsJumpAtLambdaZero) {
  // 1/(1 + (x/μ)^Λ) tends to ½ as Λ → 0⁺ while Λ = 0 is the power law (factor 1): the fit's bounds
  // keep Λ where the hump is continuous, a fixed Λ = 0 is refused with the model to use instead.
  const FitProblem fp(austin_data(), options_for("austin", &first_order_kinetics()));
  const Parameter& lambda = fp.parameters()[fp.model().index_of("lambda")];
  EXPECT_GE(lambda.lower, 0.5);
  FitOptions fixed = options_for("austin", &first_order_kinetics());
  fixed.fixed["lambda"] = 0.0;
  try {
    (void)fit(austin_data(), fixed);
    ADD_FAILURE() << "a fixed lambda = 0 was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("power-law"), std::string::npos) << e.what();
  }
}

TEST(Continuity, APointOnALogScaledBoundMapsBackInsideTheBounds) {
  // exp(ln u) exceeds u by an ulp for many u (2.36e6, μ's upper bound for a 2360 µm top size, is
  // one): a profile point on that bound became a restart "outside its bounds", and the fit failed
  // on 4 of 18 replicates of the foreign cumulative-kinetic table.
  const MeasuredPsd data = austin_data();
  int rounding_past_the_bound = 0;
  for (double upper : {2.36e6, 1.7e6, 3.3e5, 4.1e4, 123456.789, 9.99e6}) {
    FitOptions o = options_for("austin", &first_order_kinetics());
    o.bounds["mu_um"] = {2.36, upper};
    const FitProblem fp(data, o);
    const auto& params = fp.parameters();
    std::vector<double> values;
    for (const Parameter& p : params) values.push_back(p.value);
    std::vector<double> x = fp.to_internal(values);
    for (std::size_t k = 0; k < fp.free_index().size(); ++k) {
      const Parameter& p = params[fp.free_index()[k]];
      if (!p.log_scale) continue;
      for (double bound : {p.lower, p.upper}) {
        rounding_past_the_bound += std::exp(std::log(bound)) > p.upper || std::exp(std::log(bound)) < p.lower;
        std::vector<double> at = x;
        at[k] = std::log(bound);
        const double back = fp.to_values(at)[fp.free_index()[k]];
        EXPECT_GE(back, p.lower) << p.name;
        EXPECT_LE(back, p.upper) << p.name;
        EXPECT_NEAR(back, bound, 1e-14 * bound) << p.name;  // ulp(ln u) × u
      }
    }
  }
  EXPECT_GT(rounding_past_the_bound, 0) << "no bound here rounds past itself: the test would not catch the bug";
}

TEST(KineticsComparison, NoNestedCandidateEndsAboveFirstOrderOnFirstOrderOrNonFirstOrderData) {
  for (const MeasuredPsd& data :
       {austin_data(), austin_data(&power_kinetics(), {2.0}, 7), austin_data(&two_population_kinetics(), {0.4, 0.05}, 9)}) {
    FitOptions o = options_for("austin", &first_order_kinetics());
    o.profile_intervals = false;
    const KineticsComparison c = compare_kinetics(data, o);
    const double first = c.candidates.front().result.cost;
    for (const KineticsCandidate& k : c.candidates) {
      ASSERT_TRUE(k.fitted) << KineticsFormToString(k.kinetics);
      EXPECT_LE(k.result.cost, first * (1.0 + 1e-9)) << KineticsFormToString(k.kinetics) << " ended above first order";
    }
    // A single nested fit (--kinetics X) starts from its parent too.
    for (KineticsForm form : {&cushioning_kinetics(), &power_kinetics()}) {
      FitOptions single = options_for("austin", form);
      single.profile_intervals = false;
      EXPECT_LE(fit(data, single).cost, first * (1.0 + 1e-9)) << KineticsFormToString(form);
    }
  }
}

TEST(ProfileIntervals, StayInsideTheBoundsAndMatchWaldWhereTheModelIsNearlyLinear) {
  const MeasuredPsd data = austin_data();
  const FitResult r = fit(data, options_for("austin", &first_order_kinetics()));
  const FitProblem fp(data, options_for("austin", &first_order_kinetics()));
  ASSERT_TRUE(r.converged);
  for (std::size_t k : r.free_index) {
    const ParameterEstimate& p = r.parameters[k];
    const Parameter& q = fp.parameters()[k];
    SCOPED_TRACE(p.name);
    if (std::isfinite(p.profile_low)) {
      EXPECT_GE(p.profile_low, q.lower);
      EXPECT_LE(p.profile_low, p.value);
    }
    if (std::isfinite(p.profile_high)) {
      EXPECT_LE(p.profile_high, q.upper);
      EXPECT_GE(p.profile_high, p.value);
    }
    // With 1 % noise on 72 values the well-determined parameters' profiles are close to quadratic:
    // each end within 15 % of the Wald half-width (the walk's own tolerance is 1.5 %).
    if (p.identifiable && std::isfinite(p.profile_low) && std::isfinite(p.profile_high) &&
        std::abs(p.std_error / p.value) < 0.05) {
      const double wald = p.ci95_high - p.ci95_low, profile = p.profile_high - p.profile_low;
      EXPECT_NEAR(profile / wald, 1.0, 0.15);
    }
  }
  // The deviance at each profile end is the threshold t² (to the walk's tolerance): the interval is
  // what it claims to be.
  std::vector<double> values;
  for (const ParameterEstimate& p : r.parameters) values.push_back(p.value);
  const std::vector<double> best = fp.to_internal(values);
  for (std::size_t a = 0; a < r.free_index.size(); ++a) {
    const ParameterEstimate& p = r.parameters[r.free_index[a]];
    if (!std::isfinite(p.profile_low) || !std::isfinite(p.profile_high)) continue;
    const Parameter& q = fp.parameters()[r.free_index[a]];
    auto internal = [&](double v) { return q.log_scale ? std::log(v) : v; };
    const std::vector<double> d =
        profile_deviance(fp, best, a, {internal(p.profile_low), internal(p.profile_high)});
    const double t2 = 1.96 * 1.96;  // dof ≈ 63: t² = 3.99, within the tolerance below
    for (double v : d) EXPECT_NEAR(std::sqrt(v), std::sqrt(t2), 0.06 * std::sqrt(t2)) << p.name;
  }
  // Every breaking class has its k_i profile, inside the Wald one's neighbourhood.
  ASSERT_EQ(r.rate_profile_low_per_min.size(), r.rate_per_min.size());
  for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
    EXPECT_LT(r.rate_profile_low_per_min[i], r.rate_per_min[i]) << i;
    EXPECT_GT(r.rate_profile_high_per_min[i], r.rate_per_min[i]) << i;
  }
}

TEST(ProfileIntervals, OfTheTopRateOnForeignReplicatesAgreeWithWaldWhereTheRateIsNearlyLinear) {
  // Two replicates of the foreign cumulative-kinetic table (scripts/make_foreign_psd.py
  // --replicate-seed 1010 1043) with μ and Λ of the hump weakly determined near their bounds. The
  // data see k_1 through m_1(t) = exp(−k_1 t) alone, so its profile interval is its Wald interval
  // to a few per cent of the half-width (observed 0.96–1.01 over 50 replicates). Before the profile
  // walk was mended, seed 1010's lower side came out at 0.07 of the Wald half-width (the merit
  // weight refused every step towards g = v) and seed 1043's was "open below" (the constraint
  // missed by 1e-6 counted as unreachable).
  for (int seed : {1010, 1043}) {
    const std::string file = fmt::format("{}/tests/estimation/data/foreign_cumulative_kinetic_seed{}.csv", MILLPBM_SOURCE_DIR, seed);
    const MeasuredPsd data = read_psd_file(file);
    FitOptions o;
    o.model = "austin";
    o.relative_error = 0.02;
    o.absolute_error = 1e-4;
    const FitResult r = fit(data, o);
    ASSERT_TRUE(r.converged) << seed;
    const double k = r.rate_per_min[0], wald_low = r.rate_ci95_low_per_min[0], wald_high = r.rate_ci95_high_per_min[0];
    const double low = r.rate_profile_low_per_min[0], high = r.rate_profile_high_per_min[0];
    ASSERT_TRUE(std::isfinite(wald_low) && std::isfinite(wald_high)) << seed << ": " << r.rate_flags(0);
    ASSERT_TRUE(std::isfinite(low) && std::isfinite(high)) << seed << ": k_1 profile " << r.rate_flags(0);
    EXPECT_NEAR((k - low) / (k - wald_low), 1.0, 0.25) << seed << ": profile [" << low << ", " << high << "], Wald ["
                                                      << wald_low << ", " << wald_high << "]";
    EXPECT_NEAR((high - k) / (wald_high - k), 1.0, 0.25) << seed << ": profile [" << low << ", " << high << "], Wald ["
                                                        << wald_low << ", " << wald_high << "]";
  }
}

TEST(ProfileIntervals, AreOpenAndFlaggedWhereTheDataDoNotDetermineAParameter) {
  // The hump sits far above the top size (μ = 1 m): the data show a power law, so μ and Λ are not
  // determined; their profiles never rise to the threshold inside the bounds.
  const MeasuredPsd data = austin_data(&first_order_kinetics(), {}, 5, 1e6);
  const FitResult r = fit(data, options_for("austin", &first_order_kinetics()));
  bool open = false;
  for (const ParameterEstimate& p : r.parameters) {
    if (p.name != "mu_um" && p.name != "lambda") continue;
    const bool this_open = !std::isfinite(p.profile_low) || !std::isfinite(p.profile_high);
    open = open || this_open;
    if (this_open) {
      EXPECT_TRUE(p.flags.find("open") != std::string::npos || p.flags.find("not identifiable") != std::string::npos)
          << p.name << ": " << p.flags;
    }
  }
  EXPECT_TRUE(open) << "neither mu_um nor lambda has an open profile";
  // params.csv leaves an open end empty and names it in flags.
  const std::string csv = params_csv(r, options_for("austin", &first_order_kinetics()), data);
  EXPECT_NE(csv.find("name,value,std_error,ci95_low,ci95_high,unit,profile_low,profile_high,flags,lower_bound,upper_bound\n"), std::string::npos);
}

TEST(WaldIntervals, OfARateAreGivenWhereTheDataDetermineTheRateAndFlaggedWhereTheyAreNot) {
  // μ and Λ are not determined one by one (the hump far above the top size), yet every k_i is: the
  // data see k_i = a x̄_i^α S_i through each class's loss. So each k_i has a Wald interval, which
  // holds its profile interval's ends to within the width of the wider (the Wald interval is the
  // linearisation along the weak μ–Λ direction, the profile follows its curve).
  {
    const MeasuredPsd data = austin_data(&first_order_kinetics(), {}, 5, 1e6);
    const FitResult r = fit(data, options_for("austin", &first_order_kinetics()));
    ASSERT_FALSE(r.non_identifiable.empty()) << "the case must have parameters the data do not determine";
    for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
      const double lo = r.rate_ci95_low_per_min[i], hi = r.rate_ci95_high_per_min[i];
      ASSERT_TRUE(std::isfinite(lo) && std::isfinite(hi)) << "k_" << i + 1 << ": " << r.rate_wald_flags[i];
      EXPECT_TRUE(r.rate_wald_flags[i].empty()) << r.rate_wald_flags[i];
      EXPECT_LT(lo, r.rate_per_min[i]);
      EXPECT_GT(hi, r.rate_per_min[i]);
      const double plo = r.rate_profile_low_per_min[i], phi = r.rate_profile_high_per_min[i];
      ASSERT_TRUE(std::isfinite(plo) && std::isfinite(phi)) << "k_" << i + 1 << " profile " << r.rate_profile_flags[i];
      const double width = std::max(hi - lo, phi - plo);
      EXPECT_NEAR(lo, plo, width) << "k_" << i + 1;
      EXPECT_NEAR(hi, phi, width) << "k_" << i + 1;
    }
  }
  // free-k with the top class empty at every time: nothing in the data depends on k_1, so its Wald
  // interval is NaN and k_fit.csv says why; every other k_j keeps its interval.
  {
    ModelDefinition def;
    def.model = "free-k";
    def.upper_edges_m = geometric_edges(4e-3, std::sqrt(2.0), 10);
    ParametrisedModel model(def);
    std::vector<double> truth;
    for (std::size_t i = 0; i + 1 < 10; ++i) truth.push_back(0.9 * std::pow(std::sqrt(2.0), -static_cast<double>(i) * 1.1));
    for (double b : {0.55, 0.85, 4.5, 0.0}) truth.push_back(b);
    std::vector<double> feed(10, 0.0);
    feed[1] = 1.0;
    const MeasuredPsd data = with_relative_noise(testing::synthetic_psd(model, truth, feed, kTimesMin), 0.01, 3);
    FitOptions o = testing::tight_options("free-k");
    o.relative_error = 0.01;
    const FitResult r = fit(data, o);
    EXPECT_TRUE(std::isnan(r.rate_ci95_low_per_min[0]) && std::isnan(r.rate_ci95_high_per_min[0]));
    EXPECT_NE(r.rate_wald_flags[0].find("Wald not determined (moves with k_1"), std::string::npos) << r.rate_wald_flags[0];
    for (std::size_t i = 1; i + 1 < r.rate_per_min.size(); ++i) {
      EXPECT_TRUE(std::isfinite(r.rate_ci95_low_per_min[i])) << "k_" << i + 1 << ": " << r.rate_wald_flags[i];
      EXPECT_TRUE(r.rate_wald_flags[i].empty()) << "k_" << i + 1 << ": " << r.rate_wald_flags[i];
    }
    const std::string csv = rates_csv(r, nullptr);
    EXPECT_NE(csv.find("\n1,4000,"), std::string::npos) << csv.substr(0, 400);
    EXPECT_NE(csv.substr(0, csv.find("\n2,")).find(",Wald not determined (moves with k_1"), std::string::npos)
        << csv.substr(0, 400);
  }
}

TEST(WaldIntervals, AreCutToTheBoundsAndTheCutSideIsFlagged) {
  // Two-population data (40 % of each class 20 times slower) fitted as first order with a 20 %
  // error model: Φ ends near 1 with a standard error of about 0.1, so θ̂ ± t·se reaches past Φ = 1
  // (and the profile interval opens there). The same fit with 1 % cuts nothing.
  const MeasuredPsd data = austin_data(&two_population_kinetics(), {0.4, 0.05}, 7);
  int cuts = 0;
  for (const double relative_error : {0.2, 0.01}) {
    FitOptions o = options_for("austin", &first_order_kinetics());
    o.relative_error = relative_error;
    const FitResult r = fit(data, o);
    const FitProblem fp(data, o);
    // t of the Wald intervals, from a linear-scale parameter that was not cut.
    double t95 = std::numeric_limits<double>::quiet_NaN();
    for (std::size_t k : r.free_index) {
      const ParameterEstimate& p = r.parameters[k];
      if (!fp.parameters()[k].log_scale && std::isfinite(p.std_error) && p.flags.find("Wald cut") == std::string::npos)
        t95 = (p.ci95_high - p.value) / p.std_error;
    }
    ASSERT_TRUE(std::isfinite(t95));
    EXPECT_GT(t95, 1.95);
    EXPECT_LT(t95, 2.1);
    for (std::size_t k : r.free_index) {
      const ParameterEstimate& p = r.parameters[k];
      const Parameter& q = fp.parameters()[k];
      SCOPED_TRACE(p.name + " at relative error " + std::to_string(relative_error));
      EXPECT_EQ(p.lower_bound, q.lower);
      EXPECT_EQ(p.upper_bound, q.upper);
      if (!std::isfinite(p.std_error)) continue;
      EXPECT_GE(p.ci95_low, q.lower);
      EXPECT_LE(p.ci95_high, q.upper);
      EXPECT_LE(p.ci95_low, p.value);
      EXPECT_GE(p.ci95_high, p.value);
      if (q.log_scale) continue;
      // A side is cut, and flagged, exactly where θ̂ ∓ t·se leaves the bounds.
      const bool low_out = p.value - t95 * p.std_error < q.lower - 1e-9 * std::abs(q.upper - q.lower);
      const bool high_out = p.value + t95 * p.std_error > q.upper + 1e-9 * std::abs(q.upper - q.lower);
      EXPECT_EQ(p.flags.find("Wald cut at lower bound") != std::string::npos, low_out) << p.flags;
      EXPECT_EQ(p.flags.find("Wald cut at upper bound") != std::string::npos, high_out) << p.flags;
      if (low_out) {
        EXPECT_EQ(p.ci95_low, q.lower);
      }
      if (high_out) {
        EXPECT_EQ(p.ci95_high, q.upper);
      }
      cuts += (low_out ? 1 : 0) + (high_out ? 1 : 0);
    }
    // The model's band stays a mass fraction.
    for (std::size_t t = 0; t < r.predicted_ci95_low.size(); ++t)
      for (std::size_t i = 0; i < r.predicted_ci95_low[t].size(); ++i) {
        if (!std::isfinite(r.predicted_ci95_low[t][i])) continue;
        EXPECT_GE(r.predicted_ci95_low[t][i], 0.0);
        EXPECT_LE(r.predicted_ci95_high[t][i], 1.0);
        EXPECT_LE(r.predicted_ci95_low[t][i], r.predicted[t][i]);
        EXPECT_GE(r.predicted_ci95_high[t][i], r.predicted[t][i]);
      }
    if (relative_error == 0.2) {
      EXPECT_GT(cuts, 0) << "no Wald interval reached past a bound: the case no longer tests the cut";
    }
  }
}

TEST(WaldIntervals, ACutIsNotMistakenForAParameterOnItsBound) {
  ParameterEstimate p;
  p.flags = "Wald cut at upper bound;open above";
  EXPECT_FALSE(p.has_flag("at upper bound"));
  EXPECT_TRUE(p.has_flag("Wald cut at upper bound"));
  EXPECT_TRUE(p.has_flag("open above"));
  EXPECT_FALSE(p.has_flag(""));
  // In a comparison, "<parameter> on its upper bound" (kinetics.csv) only where it is on it (with
  // a 20 % error model, wide Wald intervals; tests/estimation/foreign_data_test.py has the case
  // where a kinetic parameter's Wald interval was cut and read as the parameter on its bound).
  const MeasuredPsd data = austin_data(&two_population_kinetics(), {0.4, 0.05}, 7);
  FitOptions o = options_for("austin", &first_order_kinetics());
  o.relative_error = 0.2;
  o.profile_intervals = false;
  const KineticsComparison c = compare_kinetics(data, o);
  for (const KineticsCandidate& k : c.candidates) {
    if (!k.fitted) continue;
    const FitProblem fp(data, options_for("austin", k.kinetics));
    for (std::size_t q = 0; q < k.result.parameters.size(); ++q) {
      const ParameterEstimate& e = k.result.parameters[q];
      const Parameter& bounds = fp.parameters()[q];
      ASSERT_EQ(e.name, bounds.name);
      const double tolerance = 1e-6 * (bounds.upper - bounds.lower);
      if (k.flags.find(e.name + " on its upper bound") != std::string::npos) {
        EXPECT_GE(e.value, bounds.upper - tolerance) << KineticsFormToString(k.kinetics) << " " << k.flags;
      }
      if (k.flags.find(e.name + " on its lower bound") != std::string::npos) {
        EXPECT_LE(e.value, bounds.lower + tolerance) << KineticsFormToString(k.kinetics) << " " << k.flags;
      }
    }
  }
}

TEST(ErrorModel, TheSandwichCovarianceHoldsItsCoverageWhereOneCommonSigmaDoesNot) {
  // Relative scatter (5 %) fitted without an error model: one common σ, estimated, is too large
  // for the small values and too small for the large ones, so the Wald intervals of the rates are
  // wrong in width; the sandwich (HC3) takes each residual's own scatter. Over 40 replicates of a
  // PBM-made case (truth known exactly) k_1 ... k_11 pooled: the sandwich covers within the
  // binomial spread of 95 % (≥ 88 %: 440 correlated trials, ~ 6 SE of 40 independent ones below),
  // the common σ does not (observed 74 %, and 76 % on seeds 3000 ...; the sandwich 97 and 95 %); the sandwich must also beat it by 15 points.
  const AustinCase c(2500.0, 12);
  ParametrisedModel model(c.def);
  const MeasuredPsd clean = synthetic_psd(model, c.truth, c.feed, kTimesMin);
  const ModelInstance truth = model.instantiate(c.truth);
  FitOptions common;
  common.model = "austin";
  common.profile_intervals = false;
  FitOptions sandwich = common;
  sandwich.robust_covariance = true;
  int trials = 0, common_hits = 0, sandwich_hits = 0;
  for (unsigned r = 0; r < 40; ++r) {
    const MeasuredPsd data = with_relative_noise(clean, 0.05, 2000u + r);
    const FitResult a = fit(data, common), b = fit(data, sandwich);
    ASSERT_EQ(a.rate_per_min, b.rate_per_min) << "the covariance must not change the estimate";
    for (std::size_t i = 0; i + 1 < a.rate_per_min.size(); ++i) {
      const double k = truth.rate_per_s[i] * 60.0;
      ++trials;
      common_hits += a.rate_ci95_low_per_min[i] <= k && k <= a.rate_ci95_high_per_min[i];
      sandwich_hits += b.rate_ci95_low_per_min[i] <= k && k <= b.rate_ci95_high_per_min[i];
    }
  }
  const double common_coverage = static_cast<double>(common_hits) / trials;
  const double sandwich_coverage = static_cast<double>(sandwich_hits) / trials;
  EXPECT_GE(sandwich_coverage, 0.88) << "common σ " << common_coverage;
  EXPECT_LE(sandwich_coverage, 0.995);
  EXPECT_GE(sandwich_coverage - common_coverage, 0.15) << "sandwich " << sandwich_coverage << ", common σ " << common_coverage;
}

TEST(ErrorModel, IsAlwaysStatedAndEstimatedWhenNoneIsGiven) {
  const MeasuredPsd data = austin_data();
  FitOptions none = options_for("austin", &first_order_kinetics());
  none.relative_error = 0.0;
  none.profile_intervals = false;
  const FitResult r = fit(data, none);
  EXPECT_TRUE(r.error_model_estimated);
  EXPECT_NE(r.error_model.find("estimated from the residuals"), std::string::npos) << r.error_model;
  EXPECT_NE(summary_text(r).find("error model: none given"), std::string::npos);
  FitOptions relative = options_for("austin", &first_order_kinetics());
  relative.profile_intervals = false;
  const FitResult g = fit(data, relative);
  EXPECT_FALSE(g.error_model_estimated);
  EXPECT_NE(g.error_model.find("--relative-error"), std::string::npos) << g.error_model;
  // Against the stated error, χ² = Σ r²: with the 1 % the data were made with it is an ordinary
  // χ² draw (p above 1e-3, no warning); told 0.3 %, the residuals are ~3.3 times the error, χ²
  // ≈ 11 dof (p far below 1e-6) and a warning says so; told 5 %, they are 0.2 times it (χ² ≈ 0.04
  // dof) and a warning says that too. Without an error model there is no χ² (σ comes from them).
  EXPECT_TRUE(std::isnan(r.chi_square) && std::isnan(r.chi_square_p));
  EXPECT_NEAR(g.chi_square, 2.0 * g.cost, 1e-12 * g.cost);
  EXPECT_GT(g.chi_square_p, 1e-3);
  auto warned = [](const FitResult& f, const char* what) {
    for (const std::string& w : f.warnings)
      if (w.find(what) != std::string::npos) return true;
    return false;
  };
  EXPECT_FALSE(warned(g, "times the stated error"));
  relative.relative_error = 0.003;
  const FitResult small = fit(data, relative);
  EXPECT_LT(small.chi_square_p, 1e-6);
  EXPECT_NEAR(small.chi_square / static_cast<double>(small.degrees_of_freedom), 11.0, 6.0);
  EXPECT_TRUE(warned(small, "too small for the scatter")) << small.error_model;
  relative.relative_error = 0.05;
  const FitResult large = fit(data, relative);
  EXPECT_GT(large.chi_square_p, 1.0 - 1e-3);
  EXPECT_TRUE(warned(large, "larger than the scatter")) << large.error_model;
  // Without one, the residuals of these 1 %-relative data grow with the value (slope of ln|e|
  // against ln m near 1), and a warning suggests the relative error they show; data with one
  // common absolute scatter (σ = 1e-3 in mass fraction) get no such warning.
  EXPECT_GT(r.scatter_slope, 0.5);
  EXPECT_TRUE(warned(r, "the residuals grow with the value"));
  EXPECT_GT(r.suggested_relative_error, 0.007);
  EXPECT_LT(r.suggested_relative_error, 0.015);
  AustinCase c(2500.0, 12);
  c.def.kinetics_reference_m = c.def.upper_edges_m[6];
  MeasuredPsd absolute = synthetic_psd(ParametrisedModel(c.def), c.truth, c.feed, kTimesMin);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> normal(0.0, 1e-3);
  for (std::size_t t = 1; t < absolute.mass_fraction.size(); ++t)
    for (double& v : absolute.mass_fraction[t]) v += normal(rng);
  const FitResult common = fit(absolute, none);
  EXPECT_LT(common.scatter_slope, 0.5);
  EXPECT_FALSE(warned(common, "the residuals grow with the value"));
}

TEST(KineticsComparison, TheTopSizeAloneIsTestedForFirstOrderAndTheVerdictSaysWhereItDisagrees) {
  // Power kinetics c = 2 on PBM-made data: the top size slows down (ln m_1 bends towards 0), which
  // the quadratic term of ln m_1(t) = −k t + c t² finds with c > 0; first-order data give no
  // significant curvature (the test's level is 1 %: seeds chosen at random, not tuned).
  FitOptions o = options_for("austin", &first_order_kinetics());
  o.profile_intervals = false;
  {
    const KineticsComparison c = compare_kinetics(austin_data(&power_kinetics(), {2.0}, 7), o);
    ASSERT_TRUE(std::isfinite(c.top_size_curvature_p));
    EXPECT_GT(c.top_size_curvature, 0.0);
    EXPECT_LT(c.top_size_curvature_p, kTopSizeCurvatureP);
    EXPECT_EQ(c.top_size_curvature_dof, kTimesMin.size() - 3);  // times after t = 0, less two coefficients
  }
  {
    const KineticsComparison c = compare_kinetics(austin_data(&first_order_kinetics(), {}, 7), o);
    ASSERT_TRUE(std::isfinite(c.top_size_curvature_p));
    EXPECT_GE(c.top_size_curvature_p, kTopSizeCurvatureP) << "t = " << c.top_size_curvature_t;
  }
  // A foreign replicate whose whole-distribution comparison rejects first order (two populations
  // absorb the PBM's lack of fit to the cumulative kinetic model) while its top size is exactly
  // first order: the verdict says so in words.
  {
    const MeasuredPsd data = read_psd_file(fmt::format("{}/tests/estimation/data/foreign_cumulative_kinetic_seed1010.csv",
                                                       MILLPBM_SOURCE_DIR));
    FitOptions f;
    f.model = "austin";
    f.relative_error = 0.02;
    f.absolute_error = 1e-4;
    f.profile_intervals = false;
    const KineticsComparison c = compare_kinetics(data, f);
    ASSERT_TRUE(std::isfinite(c.top_size_curvature_p));
    EXPECT_GE(c.top_size_curvature_p, kTopSizeCurvatureP) << "t = " << c.top_size_curvature_t;
    const std::string verdict = c.verdict();
    EXPECT_EQ(verdict.find("yet the top size alone decays as first order") != std::string::npos, c.first_order_rejected)
        << verdict;
    // The reported candidate's k_i: a Wald interval wider than a factor e either way is not given
    // as a number (the two-population fast fraction's reached [0.003, 49000] /min) but flagged.
    const FitResult& r = c.reported_candidate().result;
    for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
      const double lo = r.rate_ci95_low_per_min[i], hi = r.rate_ci95_high_per_min[i];
      if (std::isnan(lo)) {
        EXPECT_NE(r.rate_wald_flags[i].find("Wald not determined"), std::string::npos) << "k_" << i + 1;
      } else {
        EXPECT_LE(std::log(hi / r.rate_per_min[i]), 1.0 + 1e-12) << "k_" << i + 1;
        EXPECT_LE(std::log(r.rate_per_min[i] / lo), 1.0 + 1e-12) << "k_" << i + 1;
      }
    }
  }
}

TEST(KineticsComparison, ACandidatePinnedOnABoundIsFlaggedAndNotNamedAsADescription) {
  // Cushioning with c = 200, far beyond its upper bound 50: the fit can only pin c there.
  const MeasuredPsd data = austin_data(&cushioning_kinetics(), {200.0}, 13);
  FitOptions o = options_for("austin", &first_order_kinetics());
  o.profile_intervals = false;
  const KineticsComparison c = compare_kinetics(data, o);
  const KineticsCandidate* cushioning = nullptr;
  for (const KineticsCandidate& k : c.candidates)
    if (k.kinetics == &cushioning_kinetics()) cushioning = &k;
  ASSERT_NE(cushioning, nullptr);
  EXPECT_NE(cushioning->flags.find("kinetics_c on its upper bound"), std::string::npos) << cushioning->flags;
  const std::string verdict = c.verdict();
  EXPECT_NE(verdict.find("REJECTED"), std::string::npos) << verdict;
  if (!c.reported_candidate().kinetics_flags.empty()) {
    EXPECT_NE(verdict.find("no candidate describes the data"), std::string::npos) << verdict;
  } else if (c.preferred_is_flagged()) {
    // The lowest AIC is pinned: the verdict names it, flagged, beside the candidate that describes the data.
    EXPECT_NE(verdict.find(std::string("the lowest AIC, ") + KineticsFormToString(c.best().kinetics) + ", is flagged"),
              std::string::npos)
        << verdict;
  }
  // The pinned candidate's outputs are not handed on while an unflagged candidate is there.
  bool any_clean = false;
  for (const KineticsCandidate& k : c.candidates) any_clean = any_clean || (k.fitted && k.kinetics_flags.empty());
  if (any_clean) {
    EXPECT_TRUE(c.reported_candidate().kinetics_flags.empty()) << c.reported_because << "\n" << kinetics_csv(c);
  }
  // kinetics.csv carries the flags after the original columns.
  const std::string csv = kinetics_csv(c);
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "kinetics,free_parameters,cost,aic,bic,r2,delta_aic,flags");
  EXPECT_NE(csv.find("kinetics_c on its upper bound"), std::string::npos);
}

TEST(Report, LeadsWithTheAnswer) {
  const MeasuredPsd data = austin_data();
  const FitOptions o = options_for("austin", &first_order_kinetics());
  const FitResult r = fit(data, o);
  const std::string html = report_html(data, o, r, nullptr, nullptr, {"millpbm fit x.csv --out y", "millpbm 0.1.0", "2026-12-20T18:00:00Z", ""});
  const std::size_t answer = html.find("class='answer'"), warnings = html.find("<h2>Warnings"),
                    parameters = html.find("<h2>Parameters"), rates = html.find("Breakage rates k<sub>i</sub>");
  ASSERT_NE(answer, std::string::npos);
  EXPECT_NE(html.find("<title>millpbm fit: austin selection, first-order kinetics</title>"), std::string::npos);
  for (const char* needed : {"R²", "RMSE", "AIC", "error model", "converged", "millpbm fit x.csv --out y",
                             "millpbm 0.1.0", "2026-12-20T18:00:00Z"})
    EXPECT_NE(html.find(needed), std::string::npos) << needed;
  EXPECT_LT(answer, parameters);
  EXPECT_LT(parameters, rates);
  if (warnings != std::string::npos) {
    EXPECT_LT(rates, warnings);
  }
}

// Issue 19, item 7: x10/x50/x80 measured beside fitted in µm (psd_fit_stats.csv's numbers), the P80
// chart with measured markers and a fitted line on a log size axis, charts from the shared module
// (viewBox, "µm", no "1e0" ticks), and the DEM section in words, no source path.
TEST(Report, TablesTheCharacteristicSizesAndSpeaksOfTheDemInWords) {
  const MeasuredPsd data = austin_data();
  const FitOptions o = options_for("austin", &first_order_kinetics());
  const FitResult r = fit(data, o);
  DemRates dem;
  dem.rate_per_min.assign(r.rate_per_min.size(), 0.1);
  dem.rate_no_threshold_per_min.assign(r.rate_per_min.size(), 0.2);
  dem.extrapolated.assign(r.rate_per_min.size(), true);
  dem.extrapolated[0] = false;
  dem.f_mat_kg_per_J_m = 1.0;
  dem.x_w_min_J_m_per_kg = 1e-5;
  const std::string html = report_html(data, o, r, &dem);
  const std::size_t table = html.find("<h2>Characteristic sizes x10, x50, x80</h2>");
  ASSERT_NE(table, std::string::npos);
  EXPECT_LT(html.find("Breakage rates k<sub>i</sub>"), table);  // after the answer, before the details
  for (const char* head : {"<th colspan='2'>x10 (µm)</th>", "<th colspan='2'>x50 (µm)</th>",
                           "<th colspan='2'>x80 (µm)</th>", "<th>measured</th><th>fitted</th>"})
    EXPECT_NE(html.find(head, table), std::string::npos) << head;
  // The last time's row: x10, x50, x80 measured and fitted as psd_fit_stats.csv has them (to 4 digits).
  const std::size_t last = r.times_s.size() - 1;
  std::string row = fmt::format("<tr><td>{:g}</td>", r.times_s[last] / 60.0);
  for (double p : kCharacteristicPassing)
    for (const auto* table_of : {&r.measured, &r.predicted}) {
      const double x = size_at_passing_m(r.sieve_upper_edges_m, (*table_of)[last], p);
      row += std::isfinite(x) ? fmt::format("<td>{:.4g}</td>", x * 1e6) : "<td>–</td>";
    }
  EXPECT_NE(html.find(row + "</tr>", table), std::string::npos) << row;
  // The P80 chart: measured as circles, fitted as a line, on a log µm axis.
  const std::size_t p80 = html.find("x80 (P80) against grinding time");
  ASSERT_NE(p80, std::string::npos);
  const std::string chart = html.substr(html.rfind("<svg ", p80), html.find("</svg>", p80) - html.rfind("<svg ", p80));
  EXPECT_NE(chart.find("viewBox='0 0 640 "), std::string::npos);
  EXPECT_NE(chart.find(">x80 (µm)</text>"), std::string::npos);
  EXPECT_NE(chart.find("<circle"), std::string::npos);
  EXPECT_NE(chart.find("<path d='M"), std::string::npos);
  EXPECT_EQ(html.find("1e0<"), std::string::npos);
  EXPECT_EQ(html.find("(um)"), std::string::npos);
  EXPECT_NE(html.find(">size (µm)</text>"), std::string::npos);
  // The DEM: in words, no file path; extrapolated classes apart.
  const std::size_t dem_text = html.find("DEM-predicted rates:");
  ASSERT_NE(dem_text, std::string::npos);
  const std::string paragraph = html.substr(dem_text, html.find("</p>", dem_text) - dem_text);
  EXPECT_EQ(paragraph.find("src/"), std::string::npos) << paragraph;
  EXPECT_EQ(paragraph.find(".h"), std::string::npos) << paragraph;
  EXPECT_NE(paragraph.find("damage accumulates"), std::string::npos) << paragraph;
  EXPECT_NE(html.find(">DEM, extrapolated</text>"), std::string::npos);
}

}  // namespace
}  // namespace millpbm::estimation
