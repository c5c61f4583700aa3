// The streamed per-class summary (src/spectra/impact_summary.h) against the raw energies it replaces: both
// Vogel–Peukert forms at any threshold within the error bound the evaluation reports
// (docs/science.md §6, "Rates from the summary"), that bound far below 1e-3 where the threshold
// lies in the bulk of the spectrum, and a size that does not grow with the number of impacts.
#include "src/spectra/impact_summary.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "src/rates/vogel_peukert_rates.h"

namespace millpbm {
namespace {

// A synthetic spectrum: exponential energies of mean 1 J/kg (docs/science.md §6 oracle's shape)
// on particles of 0.9 to 1.1 mm, with one impact in 50 of zero energy (a resting contact).
struct Synthetic {
  std::vector<double> energy, diameter;
  dem::EnergySummary summary;
  explicit Synthetic(std::size_t n, std::uint64_t seed = 7) {
    std::mt19937_64 rng(seed);
    std::exponential_distribution<double> e(1.0);
    std::uniform_real_distribution<double> d(0.9e-3, 1.1e-3);
    for (std::size_t k = 0; k < n; ++k) {
      energy.push_back(k % 50 == 0 ? 0.0 : e(rng));
      diameter.push_back(d(rng));
      summary.add(energy.back(), diameter.back());
    }
  }
};

ClassImpacts raw_impacts(const Synthetic& s) {
  ClassImpacts in;
  in.particles = 100;
  in.window_s = 1.0;
  in.representative_m = 1e-3;
  in.energy_J_per_kg = s.energy;
  in.diameter_m = s.diameter;
  return in;
}

ClassImpacts summary_impacts(const Synthetic& s, const dem::LogMoments& m, double x_m) {
  ClassImpacts in = raw_impacts(s);
  in.energy_J_per_kg = {};
  in.diameter_m = {};
  in.summary = &m;
  in.summary_x_m = x_m;
  return in;
}

TEST(ImpactSummary, BothFormsAgreeWithTheRawEnergiesWithinTheReportedBoundAtAnyThreshold) {
  const Synthetic s(200000);
  // Thresholds x W_min from none to beyond the largest impact (x E up to ~0.013 J m/kg here).
  for (double xw = 0.0; xw < 0.016; xw = xw * 1.37 + 1e-6) {
    for (const RateForm form : {RateForm::kA, RateForm::kB}) {
      for (const double f : {0.5, 500.0, 5000.0}) {  // f x (E - W_min) from 1e-4 to 10
        const VogelPeukertMaterial m{f, xw};
        const RateOptions o{form, ImpactEnergy::kWork, true};
        const ClassRate raw = vogel_peukert_rate(raw_impacts(s), m, o);
        const ClassRate sum = vogel_peukert_rate(summary_impacts(s, s.summary.by_x_energy, 0.0), m, o);
        // The bound is a proof (the raw rate lies within it), up to the rounding of the sums.
        EXPECT_LE(std::abs(sum.rate_per_s - raw.rate_per_s), sum.rate_error_bound_per_s + 1e-12 * raw.rate_per_s)
            << "x W_min " << xw << " form " << (form == RateForm::kA ? "A" : "B") << " f " << f;
        EXPECT_EQ(sum.collision_freq_per_s, raw.collision_freq_per_s);
        // Where at least a thousand impacts lie above the threshold, the summary is within 1e-3.
        if (raw.above_threshold_freq_per_s * 100 >= 1000.0) {
          EXPECT_LE(sum.rate_error_bound_per_s, 1e-3 * raw.rate_per_s) << "x W_min " << xw;
          EXPECT_NEAR(sum.rate_per_s / raw.rate_per_s, 1.0, 1e-3) << "x W_min " << xw;
          EXPECT_NEAR(sum.above_threshold_freq_per_s / raw.above_threshold_freq_per_s, 1.0, 2e-2);
        }
      }
    }
  }
}

TEST(ImpactSummary, FormAIsExactWhenNoBinStraddlesTheThreshold) {
  const Synthetic s(20000);
  const RateOptions o{RateForm::kA, ImpactEnergy::kWork, false};  // x W_min = 0: every bin lies above
  const VogelPeukertMaterial m{2.0, 0.01};
  const ClassRate raw = vogel_peukert_rate(raw_impacts(s), m, o);
  const ClassRate sum = vogel_peukert_rate(summary_impacts(s, s.summary.by_x_energy, 0.0), m, o);
  EXPECT_NEAR(sum.rate_per_s / raw.rate_per_s, 1.0, 1e-12);
  EXPECT_EQ(sum.rate_error_bound_per_s, 0.0);
  EXPECT_NEAR(sum.share_energy_above, raw.share_energy_above, 1e-12);
}

// A model class that uses a DEM class's spectrum at its own x̄ (src/pbm/dem_selection.h) takes the
// summary by E: the same as the raw energies with every diameter x̄.
TEST(ImpactSummary, SummaryByEnergyAtOneDiameterMatchesTheRawEnergiesAtThatDiameter) {
  const Synthetic s(50000);
  const double x_bar = 0.8e-3;
  std::vector<double> same(s.energy.size(), x_bar);
  ClassImpacts raw = raw_impacts(s);
  raw.diameter_m = same;
  for (const RateForm form : {RateForm::kA, RateForm::kB}) {
    const VogelPeukertMaterial m{10.0, 0.002};
    const RateOptions o{form, ImpactEnergy::kWork, true};
    const ClassRate r = vogel_peukert_rate(raw, m, o);
    const ClassRate q = vogel_peukert_rate(summary_impacts(s, s.summary.by_energy, x_bar), m, o);
    EXPECT_LE(std::abs(q.rate_per_s - r.rate_per_s), q.rate_error_bound_per_s + 1e-12 * r.rate_per_s);
    EXPECT_NEAR(q.rate_per_s / r.rate_per_s, 1.0, 1e-4);
  }
}

// The fit's form A (value and derivatives) from the summary: ∂k/∂(x W_min) is the slope of the
// summary's own estimate, so Ceres sees a consistent model.
TEST(ImpactSummary, FormADerivativesAreThoseOfTheSummaryEstimate) {
  const Synthetic s(20000);
  const double w = 1e-3, xw = 0.0021, f = 3.0;
  const FormARate r = vogel_peukert_form_a(s.summary.by_x_energy, 0.0, w, {f, xw});
  EXPECT_NEAR(r.d_rate_d_f_mat, r.rate_per_s / f, 1e-15 * r.rate_per_s);
  const double h = 1e-9;
  const double up = vogel_peukert_form_a(s.summary.by_x_energy, 0.0, w, {f, xw + h}).rate_per_s;
  const double down = vogel_peukert_form_a(s.summary.by_x_energy, 0.0, w, {f, xw - h}).rate_per_s;
  EXPECT_NEAR(r.d_rate_d_x_w_min, (up - down) / (2 * h), 1e-6 * std::abs(r.d_rate_d_x_w_min));
}

// The point of the summary: 100 times the impacts, the same bins.
TEST(ImpactSummary, SizeDoesNotGrowWithTheNumberOfImpacts) {
  dem::LogMoments small, large;
  for (int k = 0; k < 10000; ++k) small.add(std::exp(-3.0 + 6.0 * (k + 0.5) / 10000), 1.0);  // spans 6/ln 10 decades
  for (int k = 0; k < 1000000; ++k) large.add(std::exp(-3.0 + 6.0 * (k + 0.5) / 1000000), 1.0);
  EXPECT_EQ(small.count.size(), large.count.size());
  EXPECT_LE(large.count.size(), static_cast<std::size_t>(dem::LogMoments::kBinsPerDecade * 6.0 / std::log(10.0)) + 2);
  EXPECT_EQ(large.impacts(), 1000000);
}

}  // namespace
}  // namespace millpbm
