// spectra.h5 round trip and the histogram / frequency bookkeeping on a short lab-mill run, then
// rates from the file agree with rates from memory.
#include "dem/spectra_recording.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <algorithm>
#include <fstream>
#include <numeric>
#include <string>

#include "dem/impact_table.h"
#include "dem/mill_run.h"
#include "dem/simulation.h"
#include "dem_test_util.h"
#include "src/common/input_error.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm::dem {
namespace {

TEST(Spectra, FileRoundTripKeepsCountsEnergiesAndBalance) {
  MillConfig c = load_mill_config(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
  c.balls.count = 150;
  c.feed[0].count = 150;
  c.spectra.raw_impacts = true;  // the raw energies' round trip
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
  EXPECT_EQ(r.steps, s.steps);
  EXPECT_EQ(r.particles, 300);
  EXPECT_EQ(r.feed_particles, 150);
  EXPECT_EQ(r.balls, 150);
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
  std::vector<SizeClass> feed{testing::size_class(0.004, 1, 0.3), testing::size_class(0.002, 1, 0.4),
                              testing::size_class(0.001, 1, 0.3)};
  std::vector<double> up, lo;
  feed_class_edges(feed, up, lo);
  for (std::size_t i = 0; i + 1 < feed.size(); ++i) EXPECT_EQ(lo[i], up[i + 1]);
  for (std::size_t i = 0; i < feed.size(); ++i) {
    EXPECT_GT(up[i], feed[i].diameter_m);
    EXPECT_LT(lo[i], feed[i].diameter_m);
  }
}


// A short lab-mill window (150 balls, 300 feed particles, 0.06 s), run twice from the same state:
// with raw impacts, and streamed into the summary (the default) with a checkpoint and restart half-way.
struct TwoWindows {
  MillConfig cfg;
  Spectra raw, streamed;
  std::vector<Impact> impacts;
  TwoWindows() {
    cfg = load_mill_config(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
    cfg.balls.count = 150;
    cfg.feed[0].count = 300;
    MillConfig raw_cfg = cfg;
    raw_cfg.spectra.raw_impacts = true;
    Simulation a(raw_cfg, 1.5e-6, insert_charge(raw_cfg));
    a.run(30000);
    a.start_recording();
    a.run(40000);
    a.stop_recording();
    raw = build_spectra(a, raw_cfg, 0.0);
    impacts = a.impacts();

    cfg.spectra.raw_impacts = false;
    const auto ckpt = (std::filesystem::temp_directory_path() / "millpbm_streamed_window.bin").string();
    {
      SpectraAccumulator acc(cfg, false);
      Simulation b(cfg, 1.5e-6, insert_charge(cfg));
      b.set_impact_sink([&acc](const Impact& im) { acc.add(im); });
      b.run(30000);
      b.start_recording();
      b.run(20000);
      b.save_checkpoint(ckpt, [&acc](CheckpointWriter& w) { acc.save(w); });
    }
    SpectraAccumulator acc(cfg, false);
    Simulation b(cfg, 1.5e-6, insert_charge(cfg));
    b.set_impact_sink([&acc](const Impact& im) { acc.add(im); });
    b.load_checkpoint(ckpt, [&acc](CheckpointReader& r) { acc.load(r); });
    std::filesystem::remove(ckpt);
    b.run(20000);
    b.stop_recording();
    EXPECT_TRUE(b.impacts().empty());  // everything was handed to the summary
    streamed = build_spectra(b, cfg, 0.0, &acc);
  }
};

const TwoWindows& two_windows() {
  static const TwoWindows w;
  return w;
}

// Thresholds x W_min with none, about 50, 10, 1 and 0.1 % of the impacts' x E above (the last may
// leave none above: then both rates are zero).
std::vector<double> thresholds(const ClassSpectrum& c, const std::vector<double>& energy) {
  std::vector<double> xe;
  for (std::size_t k = 0; k < energy.size(); ++k) xe.push_back(energy[k] * c.diameter_m[k]);
  std::sort(xe.begin(), xe.end());
  std::vector<double> out{0.0};
  for (const double share : {0.5, 0.1, 0.01, 0.001}) out.push_back(xe[static_cast<std::size_t>((1 - share) * static_cast<double>(xe.size()))]);
  return out;
}

TEST(StreamedSpectra, MatchTheRawRunAndGiveItsRatesWithin1e3) {
  const TwoWindows& w = two_windows();
  const ClassSpectrum &r = w.raw.classes[0], &s = w.streamed.classes[0];
  EXPECT_TRUE(s.onset_J_per_kg.empty());
  EXPECT_FALSE(s.raw_energies);
  EXPECT_EQ(s.impacts, r.impacts);  // the same impacts, through checkpoint and restart
  EXPECT_EQ(s.onset_histogram, r.onset_histogram);
  EXPECT_EQ(s.work_histogram, r.work_histogram);
  EXPECT_EQ(s.work_summary.by_x_energy.count, r.work_summary.by_x_energy.count);
  EXPECT_GT(r.impacts[0] + r.impacts[1] + r.impacts[2], 300);
  for (const ImpactEnergy energy : {ImpactEnergy::kOnset, ImpactEnergy::kWork}) {
    const auto& e = energy == ImpactEnergy::kWork ? r.contact_work_J_per_kg : r.onset_J_per_kg;
    for (const double xw : thresholds(r, e)) {
      for (const RateForm form : {RateForm::kA, RateForm::kB}) {
        const RateOptions o{form, energy, true};
        const VogelPeukertMaterial m{1.0, xw};
        const double exact = vogel_peukert_rates(w.raw, m, o)[0].rate_per_s;  // from the raw energies
        const ClassRate summary = vogel_peukert_rates(w.streamed, m, o)[0];
        EXPECT_LE(std::abs(summary.rate_per_s - exact), summary.rate_error_bound_per_s + 1e-12 * exact);
        EXPECT_NEAR(summary.rate_per_s, exact, 1e-3 * exact) << "x W_min " << xw;
        // The raw run's own summary (other summation order) gives the same to rounding.
        EXPECT_NEAR(vogel_peukert_rates_from_summary(w.raw, m, o)[0].rate_per_s, summary.rate_per_s,
                    1e-12 * summary.rate_per_s);
      }
    }
  }
  // And spectra.h5 keeps the summary, not the raw energies.
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_streamed_spectra.h5").string();
  write_spectra_h5(w.streamed, path);
  const Spectra back = read_spectra_h5(path);
  std::filesystem::remove(path);
  EXPECT_FALSE(back.classes[0].raw_energies);
  const RateOptions o{RateForm::kA, ImpactEnergy::kWork, true};
  EXPECT_EQ(vogel_peukert_rates(back, {1.0, 1e-5}, o)[0].rate_per_s,
            vogel_peukert_rates(w.streamed, {1.0, 1e-5}, o)[0].rate_per_s);
}

// The built-in engine's impacts exported as an impact table and imported back (`millpbm impacts`):
// the same spectra, and the same rates to 1e-12.
TEST(ImpactTableRoundTrip, BuiltInImpactsExportedAndImportedGiveTheSameSpectra) {
  const TwoWindows& w = two_windows();
  ImpactTableHeader h;
  h.engine = "millpbm builtin";
  h.window_s = w.raw.window_s;
  h.particles = w.raw.particles;
  h.balls = w.raw.balls;
  h.class_particles = {w.raw.classes[0].particles};
  h.class_representative_m = {w.raw.classes[0].representative_m};
  h.dt_s = w.raw.dt_s;
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_round_trip_impacts.csv").string();
  write_impact_table(path, h, w.impacts);
  MillConfig raw_cfg = w.cfg;
  raw_cfg.spectra.raw_impacts = true;
  const Spectra t = import_impact_table(path, raw_cfg);
  std::filesystem::remove(path);
  const ClassSpectrum &r = w.raw.classes[0], &c = t.classes[0];
  EXPECT_EQ(t.window_s, w.raw.window_s);
  EXPECT_EQ(c.particles, r.particles);
  EXPECT_EQ(c.representative_m, r.representative_m);
  EXPECT_EQ(c.impacts, r.impacts);
  EXPECT_EQ(c.onset_histogram, r.onset_histogram);
  EXPECT_EQ(c.work_histogram, r.work_histogram);
  EXPECT_EQ(c.onset_J_per_kg, r.onset_J_per_kg);  // the same convention, bit for bit
  EXPECT_EQ(c.contact_work_J_per_kg, r.contact_work_J_per_kg);
  for (const ImpactEnergy energy : {ImpactEnergy::kOnset, ImpactEnergy::kWork})
    for (const double xw : thresholds(r, r.contact_work_J_per_kg))
      for (const RateForm form : {RateForm::kA, RateForm::kB}) {
        const RateOptions o{form, energy, true};
        const double a = vogel_peukert_rates(w.raw, {1.0, xw}, o)[0].rate_per_s;
        EXPECT_NEAR(vogel_peukert_rates(t, {1.0, xw}, o)[0].rate_per_s, a, 1e-12 * a);
        const double b = vogel_peukert_rates_from_summary(w.raw, {1.0, xw}, o)[0].rate_per_s;
        EXPECT_NEAR(vogel_peukert_rates_from_summary(t, {1.0, xw}, o)[0].rate_per_s, b, 1e-12 * b);
      }
}

// `millpbm dem` with [spectra] impact_table = true: DIR/impacts.csv holds every impact of
// spectra.h5, with its time inside the window and its particle's id, and imported back
// (`millpbm impacts`) it gives the file's counts and raw energies bit for bit (two feed classes).
TEST(ImpactTableRoundTrip, ImpactsCsvOfARunHoldsTheImpactsOfItsSpectra) {
  const std::string text = millpbm::dem::testing::tiny_lab_mill_text(MILLPBM_SOURCE_DIR, 0.1, 0.1,
                                                             "[spectra]\nraw_impacts = true\nimpact_table = true\n");
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("millpbm_impacts_csv_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string mill = (dir / "tiny.toml").string();
  std::ofstream(mill) << text;
  const PreparedRun run = prepare_mill_run(mill);
  const MillRunSummary sum = run_mill(run, {(dir / "out").string(), "", true, false, {}});
  const Spectra s = read_spectra_h5((dir / "out" / "spectra.h5").string());
  const Spectra t = import_impact_table((dir / "out" / "impacts.csv").string(), run.config);
  ASSERT_EQ(s.classes.size(), 2u);
  ASSERT_EQ(t.classes.size(), 2u);
  EXPECT_GT(sum.impacts, 100u);
  std::size_t rows = 0;
  for (std::size_t c = 0; c < 2; ++c) {
    EXPECT_EQ(t.classes[c].impacts, s.classes[c].impacts);
    EXPECT_EQ(t.classes[c].particles, s.classes[c].particles);
    EXPECT_EQ(t.classes[c].onset_J_per_kg, s.classes[c].onset_J_per_kg);
    EXPECT_EQ(t.classes[c].contact_work_J_per_kg, s.classes[c].contact_work_J_per_kg);
    rows += t.classes[c].onset_J_per_kg.size();
  }
  EXPECT_EQ(rows, sum.impacts);
  EXPECT_EQ(t.window_s, s.window_s);
  EXPECT_EQ(t.particles, static_cast<std::int64_t>(sum.particles));
  // Each row's time lies in the recording window and its particle is a feed particle (ids after
  // the balls'), as in spectra.h5's /impacts table.
  std::ifstream csv(dir / "out" / "impacts.csv");
  std::string line;
  std::size_t data = 0;
  const double t0 = 0.1, t1 = 0.2;
  while (std::getline(csv, line)) {
    if (line.empty() || line[0] == '#' || line.rfind("time_s", 0) == 0) continue;
    const double time = std::stod(line);
    const long id = std::stol(line.substr(line.find(',') + 1));
    EXPECT_GE(time, t0 - run.dt_s);  // the window starts and ends on a step
    EXPECT_LE(time, t1 + run.dt_s);
    EXPECT_GE(id, static_cast<long>(sum.particles - sum.feed_particles));
    EXPECT_LT(id, static_cast<long>(sum.particles));
    ++data;
  }
  EXPECT_EQ(data, sum.impacts);
  fs::remove_all(dir);
}

// A version 1 spectra.h5 (written before the summary; the fuzz seed of tests/fuzz/corpus/spectra/):
// still read, its summary made from its raw energies, and its rates from the raw energies as before.
TEST(SpectraFile, Version1FilesReadWithTheirSummaryMadeFromTheRawEnergies) {
  const Spectra s = read_spectra_h5(std::string(MILLPBM_SOURCE_DIR) + "/tests/fuzz/corpus/spectra/two_classes.h5");
  ASSERT_EQ(s.classes.size(), 2u);
  EXPECT_EQ(s.engine, "builtin");
  for (const auto& c : s.classes) {
    EXPECT_TRUE(c.raw_energies);
    ASSERT_FALSE(c.onset_J_per_kg.empty());
    EXPECT_EQ(c.work_summary.by_x_energy.impacts(), static_cast<std::int64_t>(c.contact_work_J_per_kg.size()));
  }
  const RateOptions o{RateForm::kA, ImpactEnergy::kWork, false};  // no threshold: the summary is exact
  const auto raw = vogel_peukert_rates(s, {1.0, 0.0}, o), summary = vogel_peukert_rates_from_summary(s, {1.0, 0.0}, o);
  for (std::size_t c = 0; c < raw.size(); ++c) {
    EXPECT_GT(raw[c].rate_per_s, 0.0);
    EXPECT_NEAR(summary[c].rate_per_s, raw[c].rate_per_s, 1e-12 * raw[c].rate_per_s);
  }
}

// A checkpoint of a streamed run holds the impacts already folded into the summary: a run that keeps
// raw impacts (and so would lose them) refuses it, naming the file.
TEST(StreamedSpectra, ACheckpointWithASummaryIsRefusedByARunWithoutOne) {
  MillConfig cfg = load_mill_config(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
  cfg.balls.count = 20;
  cfg.feed[0].count = 20;
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_summary_checkpoint.bin").string();
  SpectraAccumulator acc(cfg, false);
  Simulation a(cfg, 1.5e-6, insert_charge(cfg));
  a.set_impact_sink([&acc](const Impact& im) { acc.add(im); });
  a.run(20000);
  a.start_recording();
  a.run(20000);
  EXPECT_GT(acc.impacts(), 0);
  a.save_checkpoint(path, [&acc](CheckpointWriter& w) { acc.save(w); });
  Simulation b(cfg, 1.5e-6, insert_charge(cfg));
  try {
    b.load_checkpoint(path);
    ADD_FAILURE() << "accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(path + ": checkpoint of a run that streamed its impacts"), std::string::npos)
        << e.what();
  }
  SpectraAccumulator back(cfg, false);
  Simulation c(cfg, 1.5e-6, insert_charge(cfg));
  c.load_checkpoint(path, [&back](CheckpointReader& r) { back.load(r); });  // with the summary: accepted
  EXPECT_EQ(back.impacts(), acc.impacts());
  std::filesystem::remove(path);
}
}  // namespace
}  // namespace millpbm::dem

namespace millpbm::dem {
namespace {

// [feed] particle_diameters_m with class_edges_m: particles of one class differ in size, each
// impact keeps its own particle's diameter (docs/science.md §6), the class edges are the given ones and
// the representative size is the mean diameter.
TEST(Spectra, ListOfDiametersIsGroupedByTheGivenClassEdges) {
  std::ifstream is(std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml");
  std::string text((std::istreambuf_iterator<char>(is)), {});
  const std::string from = "diameter_m = [0.001]\nmass_fraction = [1.0]\ncount = 500";
  ASSERT_NE(text.find(from), std::string::npos);
  text.replace(text.find(from), from.size(),
               "particle_diameters_m = [0.0016, 0.0013, 0.0012, 0.0011, 0.0009, 0.0008]\n"
               "class_edges_m = [0.002, 0.001, 0.0005]");
  text.replace(text.find("count = 625"), 11, "count = 60");
  const auto path = (std::filesystem::temp_directory_path() / "millpbm_list_of_diameters.toml").string();
  std::ofstream(path) << text;
  MillConfig c = load_mill_config(path);
  ASSERT_EQ(c.feed.size(), 2u);
  EXPECT_EQ(c.feed[0].count, 4u);
  EXPECT_EQ(c.feed[1].count, 2u);
  EXPECT_EQ(c.feed[0].diameter_m, 0.0011);  // the smallest sets the time step
  c.spectra.raw_impacts = true;              // each impact's own diameter, checked below
  Simulation sim(c, 1.5e-6, insert_charge(c));
  sim.run(20000);
  sim.start_recording();
  sim.run(40000);
  sim.stop_recording();
  const Spectra s = build_spectra(sim, c, 0.0);
  EXPECT_EQ(s.classes[0].upper_m, 0.002);
  EXPECT_EQ(s.classes[0].lower_m, 0.001);
  EXPECT_EQ(s.classes[1].upper_m, 0.001);
  EXPECT_NEAR(s.classes[0].representative_m, (0.0016 + 0.0013 + 0.0012 + 0.0011) / 4, 1e-15);
  EXPECT_NEAR(s.classes[1].representative_m, 0.00085, 1e-15);
  for (std::size_t k = 0; k < s.classes[0].diameter_m.size(); ++k)
    EXPECT_TRUE(s.classes[0].diameter_m[k] > 0.001 && s.classes[0].diameter_m[k] < 0.002);
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace millpbm::dem

// Damaged files on which libhdf5 1.10.8 itself crashes (found by fuzzing, tests/fuzz/upstream/):
// read_spectra_h5 reads them first in a child process and refuses them with an error naming the
// file, instead of taking the process down.
TEST(SpectraFile, FilesThatCrashLibhdf5AreRefusedNotFatal) {
  const std::filesystem::path dir = std::filesystem::path(MILLPBM_SOURCE_DIR) / "tests/fuzz/upstream/spectra";
  int files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir)) {
    if (entry.path().extension() != ".h5") continue;
    ++files;
    try {
      (void)millpbm::dem::read_spectra_h5(entry.path().string());
      ADD_FAILURE() << entry.path() << " was accepted";
    } catch (const millpbm::InputError& e) {
      EXPECT_NE(std::string(e.what()).find(entry.path().filename().string()), std::string::npos) << e.what();
    }
  }
  EXPECT_GE(files, 4);
}
