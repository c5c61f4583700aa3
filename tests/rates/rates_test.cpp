// Vogel–Peukert rates (docs/science.md §6): the closed-form oracle for an exponential spectrum, for
// both forms, and the threshold bookkeeping.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "src/common/input_error.h"
#include "src/particle/vogel_peukert.h"
#include "src/rates/sequence_rates.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm {
namespace {

// Oracle numbers of docs/science.md §6: x = 1 mm, f_Mat = 1 kg/(J m), x W_min = 0.02 J m/kg (W_min =
// 20 J/kg), theta = 10 J/kg, nu = 50 /s.
constexpr double kX = 1e-3, kF = 1.0, kWmin = 20.0, kTheta = 10.0, kNu = 50.0;

// The one Vogel–Peukert probability (src/particle/vogel_peukert.h), which the DEM's breakage and
// both rate forms call: its derivatives against central differences (the step h = 1e-6 relative
// leaves a truncation error of order h² and a rounding error of order 1e-16/h, both below 1e-8
// relative), and its threshold: zero at and below x E = x·W_min, positive just above.
TEST(VogelPeukertProbability, DerivativesMatchDifferencesAndTheThresholdIsSharp) {
  for (double f : {0.3, 1.0, 80.0}) {
    for (double z : {1e-4, 0.02, 0.5, 3.0}) {
      const VogelPeukertProbability p = vogel_peukert_probability_with_derivatives(f, z);
      EXPECT_DOUBLE_EQ(p.value, vogel_peukert_probability_of_excess(f, z));
      EXPECT_NEAR(p.value, 1.0 - std::exp(-f * z), 1e-15);
      const double hf = 1e-6 * f;
      const double df = (vogel_peukert_probability_of_excess(f + hf, z) - vogel_peukert_probability_of_excess(f - hf, z)) /
                        (2.0 * hf);
      EXPECT_NEAR(p.d_f_mat, df, 1e-7 * std::abs(df) + 1e-12) << "f " << f << " z " << z;
      // z = x E − x·W_min: ∂/∂(x·W_min) = −∂/∂z.
      const double hz = 1e-6 * z;
      const double dz = (vogel_peukert_probability_of_excess(f, z + hz) - vogel_peukert_probability_of_excess(f, z - hz)) /
                        (2.0 * hz);
      EXPECT_NEAR(p.d_x_w_min, -dz, 1e-7 * std::abs(dz) + 1e-12) << "f " << f << " z " << z;
    }
  }
  // x = 2 mm, x·W_min = 0.02 J m/kg: the threshold is E = 10 J/kg.
  EXPECT_EQ(vogel_peukert_probability(1.0, 0.02, 2e-3, 10.0), 0.0);
  EXPECT_EQ(vogel_peukert_probability(1.0, 0.02, 2e-3, 9.0), 0.0);
  EXPECT_GT(vogel_peukert_probability(1.0, 0.02, 2e-3, 10.0 * (1.0 + 1e-12)), 0.0);
  const VogelPeukertProbability below = vogel_peukert_probability_with_derivatives(1.0, -1e-3);
  EXPECT_EQ(below.value, 0.0);
  EXPECT_EQ(below.d_f_mat, 0.0);
  EXPECT_EQ(below.d_x_w_min, 0.0);
}

TEST(VogelPeukertOracle, ClosedFormsGiveTheDocumentedNumbers) {
  EXPECT_NEAR(exponential_spectrum_rate_A_per_s(kX, kF, kWmin, kTheta, kNu), 0.06767, 5e-6);
  EXPECT_NEAR(exponential_spectrum_rate_B_per_s(kX, kF, kWmin, kTheta, kNu), 0.06700, 5e-6);
}

// An exponential spectrum sampled at its exact quantiles (deterministic, no Monte Carlo noise):
// E_k = -theta ln(1 - (k - 1/2)/n). The midpoint quantile rule's error on the mean of a smooth
// function is O(1/n^2) away from the tail; 4e5 samples put it below 1e-4 relative.
struct Sampled {
  std::vector<double> energy, diameter;
  ClassImpacts impacts;
};
Sampled exponential_spectrum(std::size_t n) {
  Sampled s;
  for (std::size_t k = 1; k <= n; ++k) {
    s.energy.push_back(-kTheta * std::log(1.0 - (static_cast<double>(k) - 0.5) / static_cast<double>(n)));
    s.diameter.push_back(kX);
  }
  // nu = n / (N T) = 50 /s with N = 100 particles: T = n / (50 * 100).
  s.impacts.particles = 100;
  s.impacts.window_s = static_cast<double>(n) / (kNu * 100.0);
  s.impacts.representative_m = kX;
  s.impacts.energy_J_per_kg = s.energy;
  s.impacts.diameter_m = s.diameter;
  return s;
}

TEST(VogelPeukertOracle, FormAFromAnExponentialSpectrumMatchesTheClosedForm) {
  Sampled s = exponential_spectrum(400000);
  const ClassRate r = vogel_peukert_rate(s.impacts, {kF, kWmin * kX}, {RateForm::kA, ImpactEnergy::kWork, true});
  EXPECT_NEAR(r.collision_freq_per_s, kNu, 1e-9);
  EXPECT_NEAR(r.rate_per_s / 0.0676676, 1.0, 2e-4);
  // Share above threshold: exp(-W_min / theta).
  EXPECT_NEAR(r.share_impacts_above, std::exp(-2.0), 1e-5);
  EXPECT_NEAR(r.above_threshold_freq_per_s, kNu * std::exp(-2.0), 1e-3);
}

TEST(VogelPeukertOracle, FormBFromAnExponentialSpectrumMatchesTheClosedForm) {
  Sampled s = exponential_spectrum(400000);
  const ClassRate r = vogel_peukert_rate(s.impacts, {kF, kWmin * kX}, {RateForm::kB, ImpactEnergy::kWork, true});
  EXPECT_NEAR(r.rate_per_s / exponential_spectrum_rate_B_per_s(kX, kF, kWmin, kTheta, kNu), 1.0, 2e-4);
  EXPECT_NEAR(r.rate_per_s, 0.06700, 5e-5);
}

TEST(VogelPeukertOracle, NoThresholdCountsEveryImpact) {
  Sampled s = exponential_spectrum(100000);
  const ClassRate r = vogel_peukert_rate(s.impacts, {kF, kWmin * kX}, {RateForm::kA, ImpactEnergy::kWork, false});
  EXPECT_NEAR(r.share_impacts_above, 1.0, 1e-12);
  EXPECT_NEAR(r.rate_per_s / (kF * kX * kNu * kTheta), 1.0, 1e-3);  // f x nu <E>
}

// Each impact uses its own particle's diameter: a particle twice the size has half the threshold
// and twice the f x factor.
TEST(VogelPeukertRates, EachImpactUsesItsOwnParticleDiameter) {
  std::vector<double> e{30.0, 30.0}, d{1e-3, 2e-3};
  ClassImpacts in;
  in.particles = 1;
  in.window_s = 1.0;
  in.energy_J_per_kg = e;
  in.diameter_m = d;
  const ClassRate r = vogel_peukert_rate(in, {1.0, 0.02}, {RateForm::kA, ImpactEnergy::kWork, true});
  EXPECT_NEAR(r.rate_per_s, 1e-3 * (30 - 20) + 2e-3 * (30 - 10), 1e-12);
}

}  // namespace
}  // namespace millpbm

// Material files go through the shared TOML reader: file, line and key in every message.
TEST(MaterialFile, MessagesNameFileLineAndKey) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("millpbm_material_" + std::to_string(::getpid()) + ".toml");
  auto message_for = [&](const std::string& text) -> std::string {
    std::ofstream(path) << text;
    try {
      millpbm::load_vogel_peukert_material(path.string());
    } catch (const millpbm::InputError& e) {
      return e.what();
    }
    return "(accepted)";
  };
  const std::string p = path.string();
  EXPECT_EQ(message_for("name = \"glass\"\nf_mat_kg_per_J_m = -1\nx_w_min_J_m_per_kg = 1e-5\n"),
            p + ":2: key 'f_mat_kg_per_J_m': expected a positive number, found -1");
  EXPECT_EQ(message_for("f_mat_kg_per_J_m = 1\nx_w_min_J_m_per_kg = 1e-5\nx_wmin = 3\n"), p + ":3: unknown key 'x_wmin'");
  EXPECT_EQ(message_for("f_mat_kg_per_J_m = 1\n"), p + ":1: missing key 'x_w_min_J_m_per_kg'");
  EXPECT_EQ(message_for("f_mat_kg_per_J_m = 2.5\nx_w_min_J_m_per_kg = 0\nsource = \"illustrative\"\n"), "(accepted)");
  std::filesystem::remove(path);
}

// Every reader of the material constants takes them through their one declaration
// (src/particle/material_parameters.h): the same bad value gets the same rule and the same
// message from a MATERIAL.toml for form A/B and for the sequence form, for every constant.
TEST(MaterialFile, EveryConstantHasOneRuleInEveryReader) {
  const std::filesystem::path path = std::filesystem::temp_directory_path() /
                                     ("millpbm_material_rule_" + std::to_string(::getpid()) + ".toml");
  auto messages_for = [&](const std::string& text) {
    std::ofstream(path) << text;
    std::vector<std::string> out;
    for (int reader = 0; reader < 2; ++reader) {
      try {
        if (reader == 0) millpbm::load_vogel_peukert_material(path.string());
        else millpbm::load_sequence_material(path.string());
        out.emplace_back("(accepted)");
      } catch (const millpbm::InputError& e) {
        out.emplace_back(e.what());
      }
    }
    return out;
  };
  for (const millpbm::ParameterSpec& s : millpbm::vogel_peukert_parameters()) {
    // Just outside the domain: 0 for a positive constant, −1 for a non-negative one.
    const bool positive = s.domain == millpbm::ParameterDomain::kPositive;
    std::string text;
    for (const millpbm::ParameterSpec& other : millpbm::vogel_peukert_parameters())
      text += other.case_key + " = " + (other.name == s.name ? (positive ? "0" : "-1") : "1") + "\n";
    const std::vector<std::string> m = messages_for(text);
    EXPECT_EQ(m[0], m[1]) << s.name;
    EXPECT_NE(m[0].find("key '" + s.case_key + "': expected a " + (positive ? "positive number" : "number >= 0")),
              std::string::npos)
        << m[0];
  }
  std::filesystem::remove(path);
}
