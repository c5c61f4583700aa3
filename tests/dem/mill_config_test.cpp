// The mill TOML file (dem/mill_config.h) on the shared reader: every refusal names the file, the
// line and the dotted key; unknown keys are refused; the keys and defaults users' files rely on
// keep their values.
#include "dem/mill_config.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

namespace fs = std::filesystem;

const std::string kLabMill = std::string(MILLPBM_SOURCE_DIR) + "/datasets/mills/lab_mill.toml";

std::string read_text(const std::string& path) {
  std::ifstream is(path);
  std::ostringstream s;
  s << is.rdbuf();
  return s.str();
}

// The lab mill with one textual substitution, written to a temp file; `line` gets the 1-based
// line where the substitution starts.
std::string mutated(const std::string& name, const std::string& from, const std::string& to, int* line = nullptr) {
  std::string text = read_text(kLabMill);
  const auto pos = text.find(from);
  EXPECT_NE(pos, std::string::npos) << from;
  if (pos == std::string::npos) return "";
  text.replace(pos, from.size(), to);
  if (line) *line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + static_cast<long>(pos), '\n'));
  const fs::path dir = fs::temp_directory_path() / "millpbm_mill_config_test";
  fs::create_directories(dir);
  const std::string path = (dir / (name + ".toml")).string();
  std::ofstream(path) << text;
  return path;
}

std::string refusal(const std::string& path) {
  try {
    load_mill_config(path);
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << path << " was accepted";
  return "";
}

TEST(MillConfig, BadValueNamesFileLineAndDottedKey) {
  int line = 0;
  const std::string path = mutated("negative_diameter", "diameter_m = 0.10", "diameter_m = -0.10", &line);
  EXPECT_EQ(refusal(path),
            path + ":" + std::to_string(line) + ": key 'drum.diameter_m': expected a positive number, found -0.1");
}

TEST(MillConfig, WrongTypeNamesFileLineAndDottedKey) {
  int line = 0;
  const std::string path = mutated("facets_text", "facets = 64", "facets = \"many\"", &line);
  EXPECT_EQ(refusal(path),
            path + ":" + std::to_string(line) + ": key 'drum.facets': expected a whole number, found a string");
}

TEST(MillConfig, BadValueInAnArrayOfTablesNamesTheElement) {
  int line = 0;
  const std::string path =
      mutated("restitution", "restitution = 0.8", "restitution = 1.5", &line);  // the first [[interactions]]
  EXPECT_EQ(refusal(path),
            path + ":" + std::to_string(line) + ": key 'interactions[1].restitution': expected 0 < e <= 1, got 1.5");
}

TEST(MillConfig, UnknownKeyIsRefusedWithItsLine) {
  int line = 0;
  const std::string path = mutated("unknown", "facets = 64", "facets = 64\nfacet = 64", &line);
  EXPECT_EQ(refusal(path), path + ":" + std::to_string(line + 1) + ": unknown key 'facet' in [drum]; did you mean 'facets'?");
}

TEST(MillConfig, UnknownKeyInANestedTableAndAnUnknownTableAreRefused) {
  EXPECT_NE(refusal(mutated("unknown_feed", "count = 500", "count = 500\nmass_fraction_typo = 1"))
                .find("unknown key 'mass_fraction_typo' in [feed]"),
            std::string::npos);
  EXPECT_NE(refusal(mutated("unknown_table", "[run]", "[runs]\nx = 1\n[run]")).find("unknown table [runs]; did you mean [run]?"),
            std::string::npos);
}

// A misspelt name is reported first, alone on its line, also when it leaves a required key missing
// (the issue: "lenght_m" once gave only "drum.length_m: missing"), and a misspelt table too.
TEST(MillConfig, TyposAreNamedFirstWithTheNearestName) {
  int line = 0;
  const std::string path = mutated("typo_first", "length_m = 0.05", "lenght_m = 0.05", &line);
  const std::string m = refusal(path);
  EXPECT_EQ(m.substr(0, m.find('\n')), path + ":" + std::to_string(line) + ": unknown key 'lenght_m' in [drum]; did you mean 'length_m'?");
  // Also before a missing key of an earlier table ([materials] is read first).
  const std::string both = refusal(mutated("typo_first2", "[drum]", "[drum]\nfacetz = 8"));
  EXPECT_NE(both.find("unknown key 'facetz' in [drum]; did you mean 'facets'?"), std::string::npos) << both;
  const std::string sub = refusal(mutated("typo_sub", "[run]", "[drum.lifter]\ncount = 2\n[run]"));
  EXPECT_NE(sub.find("unknown table [drum.lifter]; did you mean [drum.lifters]?"), std::string::npos) << sub;
  const std::string top = refusal(mutated("typo_top", "[drum]", "[drumm]"));
  EXPECT_NE(top.substr(0, top.find('\n')).find(":4: unknown table [drumm]; did you mean [drum]?"), std::string::npos) << top;
}

// A drum outside what tumbling mills are (0.01 m to 15 m across, at most 30 m long) is a unit slip,
// refused with a message about the drum, not about the time step the DEM would derive from it.
TEST(MillConfig, ADrumOfImplausibleSizeIsRefusedAboutTheDrum) {
  int line = 0;
  const std::string big = mutated("drum_100m", "diameter_m = 0.10", "diameter_m = 100", &line);
  EXPECT_EQ(refusal(big), big + ":" + std::to_string(line) +
                              ": key 'drum.diameter_m': a drum 100 m across is larger than any tumbling mill (at most "
                              "15 m; the largest, SAG mills, are about 12.8 m); the diameter is in metres (is it in mm or cm?)");
  EXPECT_NE(refusal(mutated("drum_small", "diameter_m = 0.10", "diameter_m = 0.005")).find("smaller than any laboratory mill"),
            std::string::npos);
  EXPECT_NE(refusal(mutated("drum_long", "length_m = 0.05", "length_m = 50")).find("a drum 50 m long is longer than any"),
            std::string::npos);
  std::string sag;  // a SAG mill's 12 m is a drum (whatever else the lab mill's charge makes of it)
  try {
    load_mill_config(mutated("drum_sag", "diameter_m = 0.10", "diameter_m = 12"));
  } catch (const InputError& e) {
    sag = e.what();
  }
  EXPECT_EQ(sag.find("key 'drum.diameter_m'"), std::string::npos) << sag;
}

TEST(MillConfig, MissingKeyNamesTheKeyAndTheTableLine) {
  const std::string path = mutated("missing_length", "length_m = 0.05\n", "");
  // [drum] is on line 4 of the lab mill.
  EXPECT_EQ(refusal(path), path + ":4: key 'drum.length_m': missing (required)");
}

// The impact table is written from the kept impacts: asking for it without them is refused.
TEST(MillConfig, ImpactTableWithoutRawImpactsIsRefusedNamingTheKey) {
  int line = 0;
  const std::string path = mutated("impact_table", "[run]", "[spectra]\nimpact_table = true\n[run]", &line);
  EXPECT_EQ(refusal(path), path + ":" + std::to_string(line + 1) +
                               ": key 'spectra.impact_table': the impact table is written from the kept impacts: set "
                               "raw_impacts = true too");
  EXPECT_TRUE(load_mill_config(mutated("impact_table_raw", "[run]",
                                       "[spectra]\nraw_impacts = true\nimpact_table = true\n[run]"))
                  .spectra.impact_table);
}

TEST(MillConfig, LabMillKeepsItsValuesAndTheDocumentedDefaults) {
  const MillConfig c = load_mill_config(kLabMill);
  EXPECT_EQ(c.drum.diameter_m, 0.10);
  EXPECT_EQ(c.drum.facets, 64);
  EXPECT_EQ(c.drum.material, c.material_index("steel"));  // default drum material
  EXPECT_EQ(c.balls.count, 625u);
  ASSERT_EQ(c.feed.size(), 1u);
  EXPECT_EQ(c.feed[0].count, 500u);
  EXPECT_EQ(c.run.settle_s, 0.5);
  ASSERT_TRUE(c.run.dt_s.has_value());
  EXPECT_EQ(*c.run.dt_s, 1.5e-6);
  // Not in the file: the defaults of dem/mill_config.h.
  EXPECT_EQ(c.run.threads, 1);
  EXPECT_EQ(c.run.progress_interval_s, 2.0);
  EXPECT_EQ(c.gravity_m_s2, 9.81);
  EXPECT_EQ(c.spectra.bins_per_decade, 4);
  EXPECT_EQ(c.spectra.onset_convention, "reduced_mass");
  EXPECT_EQ(c.pair_table[0][1].rolling_friction, 0.01);
  // 0.70 of n_c = sqrt(2 g / (D - d)) / 2π with the 6 mm balls.
  EXPECT_NEAR(c.drum.speed_rev_per_s, 0.70 * std::sqrt(2.0 * 9.81 / 0.094) / (2.0 * std::numbers::pi), 1e-12);
}

TEST(MillConfig, OneFeedDiameterMayBeANumberOrAnArray) {
  const MillConfig array = load_mill_config(kLabMill);
  const MillConfig scalar =
      load_mill_config(mutated("scalar_feed", "diameter_m = [0.001]\nmass_fraction = [1.0]", "diameter_m = 0.001"));
  ASSERT_EQ(scalar.feed.size(), 1u);
  EXPECT_EQ(scalar.feed[0].diameter_m, array.feed[0].diameter_m);
  EXPECT_EQ(scalar.feed[0].count, array.feed[0].count);
}

}  // namespace
}  // namespace millpbm::dem
