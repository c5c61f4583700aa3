// spectra.h5 round trip and the histogram / frequency bookkeeping on a short lab-mill run, then
// rates from the file agree with rates from memory.
#include "dem/spectra.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <numeric>

#include "dem/simulation.h"
#include "src/vogel_peukert_rates.h"

namespace millpbm::dem {
namespace {

TEST(Spectra, FileRoundTripKeepsCountsEnergiesAndBalance) {
  MillConfig c = load_mill_config(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
  c.balls.count = 150;
  c.feed[0].count = 150;
  Simulation sim(c, 1.5e-6, insert_charge(c));
  sim.run(40000);
  sim.start_recording();
  sim.run(20000);
  sim.stop_recording();
  const Spectra s = build_spectra(sim, c, 0.0);
  ASSERT_EQ(s.classes.size(), 1u);
  const auto& cs = s.classes[0];
  EXPECT_EQ(cs.particles, 150);
  const std::int64_t n = cs.impacts[0] + cs.impacts[1] + cs.impacts[2];
  EXPECT_EQ(static_cast<std::size_t>(n), sim.impacts().size());
  EXPECT_GT(n, 100);
  // Every impact lands in a histogram bin or an under/overflow counter.
  const std::int64_t binned = std::accumulate(cs.onset_histogram.begin(), cs.onset_histogram.end(), std::int64_t{0});
  const std::int64_t outside = cs.onset_underflow[0] + cs.onset_underflow[1] + cs.onset_underflow[2] +
                               cs.onset_overflow[0] + cs.onset_overflow[1] + cs.onset_overflow[2];
  EXPECT_EQ(binned + outside, n);
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_spectra_test.h5").string();
  write_spectra_h5(s, path);
  const Spectra r = read_spectra_h5(path);
  std::filesystem::remove(path);
  EXPECT_EQ(r.window_s, s.window_s);
  EXPECT_EQ(r.classes[0].onset_J_per_kg, cs.onset_J_per_kg);
  EXPECT_EQ(r.classes[0].contact_work_J_per_kg, cs.contact_work_J_per_kg);
  EXPECT_EQ(r.classes[0].upper_m, cs.upper_m);
  EXPECT_EQ(r.drum_work_J, s.drum_work_J);
  const VogelPeukertMaterial m{1.0, 1e-5};
  for (auto energy : {ImpactEnergy::kOnset, ImpactEnergy::kWork}) {
    const RateOptions o{RateForm::kA, energy, true};
    EXPECT_EQ(vogel_peukert_rates(r, m, o)[0].rate_per_s, vogel_peukert_rates(s, m, o)[0].rate_per_s);
  }
  // Class edges straddle the diameter by sqrt(2) for a single class.
  EXPECT_NEAR(cs.upper_m / 0.001, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(cs.lower_m / 0.001, 1 / std::sqrt(2.0), 1e-12);
}

TEST(Spectra, PolydisperseClassEdgesChainCoarsestFirst) {
  std::vector<SizeClass> feed{{0.004, 1, 0.3}, {0.002, 1, 0.4}, {0.001, 1, 0.3}};
  std::vector<double> up, lo;
  feed_class_edges(feed, up, lo);
  for (std::size_t i = 0; i + 1 < feed.size(); ++i) EXPECT_EQ(lo[i], up[i + 1]);
  for (std::size_t i = 0; i < feed.size(); ++i) {
    EXPECT_GT(up[i], feed[i].diameter_m);
    EXPECT_LT(lo[i], feed[i].diameter_m);
  }
}

}  // namespace
}  // namespace millpbm::dem
