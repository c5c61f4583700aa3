// The study file reader and the variant writer (app/study/study_file.h, issue 10 items 1 and 4):
// overrides land in their keys with their types, sweeps and zipped keys give the right variants, a
// bad key, value or length is refused naming the study file and the key before anything is
// written, and an unchanged variant is recognised (the resume rule).
#include <gtest/gtest.h>

#include <toml++/toml.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>

#include "dem/mill_config.h"
#include "src/common/input_error.h"
#include "app/study/study_file.h"

namespace millpbm::study {
namespace {

namespace fs = std::filesystem;

const fs::path kSource = MILLPBM_SOURCE_DIR;
const fs::path kLabMill = kSource / "datasets/mills/lab_mill.toml";

std::string read_text(const fs::path& path) {
  std::ifstream is(path, std::ios::binary);
  std::ostringstream s;
  s << is.rdbuf();
  return s.str();
}

// A fresh folder per test with the lab mill and a material file beside the study file, so the
// study's relative paths resolve; study.toml holds `text` (after the two path lines).
class StudyFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("millpbm_study_test_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(dir_);
    fs::create_directories(dir_ / "mills");
    fs::copy_file(kLabMill, dir_ / "mills/lab_mill.toml");
    fs::copy_file(kSource / "datasets/materials/lab_mill_illustrative.toml", dir_ / "glass.toml");
  }
  void TearDown() override { fs::remove_all(dir_); }

  static std::string header() { return "mill = \"mills/lab_mill.toml\"\nmaterial = \"glass.toml\"\n"; }
  fs::path write(const std::string& text) {
    std::ofstream(dir_ / "study.toml", std::ios::binary) << text;
    return dir_ / "study.toml";
  }
  StudyDefinition read(const std::string& body) { return read_study_file(write(header() + body)); }
  // The InputError message of reading `text` (whole file), or "" when it was accepted.
  std::string refusal(const std::string& text) {
    try {
      (void)read_study_file(write(text));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  }
  std::string study_name() const { return (dir_ / "study.toml").string(); }

  fs::path dir_;
};

const toml::node* at(const toml::table& t, const std::string& dotted) {
  return t.at_path(dotted).node();
}

TEST_F(StudyFile, ZippedKeysGiveOneVariantPerValueWithTypesAndUnitsKept) {
  const StudyDefinition s = read(
      "[set]\n\"run.record_s\" = 0.5\n\"spectra.bins_per_decade\" = 8\n"
      "[vary]\n\"balls.diameter_m\" = [0.004, 0.006, 0.008]\n\"balls.count\" = [1480, 625, 264]\n");
  ASSERT_EQ(s.variants.size(), 3u);
  EXPECT_EQ(s.mill_path, dir_ / "mills/lab_mill.toml");
  EXPECT_EQ(s.material_path, dir_ / "glass.toml");
  // The file's order, not toml++'s (alphabetical) one.
  ASSERT_EQ(s.varied_keys, (std::vector<std::string>{"balls.diameter_m", "balls.count"}));
  const double d[3] = {0.004, 0.006, 0.008};
  const std::int64_t n[3] = {1480, 625, 264};
  for (int k = 0; k < 3; ++k) {
    const StudyVariant& v = s.variants[k];
    EXPECT_EQ(v.index, k + 1);
    const toml::table mill = toml::parse(v.mill_toml);
    // Types kept: an integer stays an integer, a float a float; the other keys are the base's.
    ASSERT_TRUE(at(mill, "balls.count")->is_integer());
    EXPECT_EQ(at(mill, "balls.count")->value<std::int64_t>(), n[k]);
    ASSERT_TRUE(at(mill, "balls.diameter_m")->is_floating_point());
    EXPECT_EQ(at(mill, "balls.diameter_m")->value<double>(), d[k]);
    EXPECT_TRUE(at(mill, "run.record_s")->is_floating_point());
    EXPECT_EQ(at(mill, "run.record_s")->value<double>(), 0.5);
    EXPECT_TRUE(at(mill, "spectra.bins_per_decade")->is_integer());  // [spectra] created
    EXPECT_EQ(at(mill, "drum.diameter_m")->value<double>(), 0.10);
    EXPECT_EQ(at(mill, "run.dt_s")->value<double>(), 1.5e-6);
    // The mill reader sees the same.
    const dem::MillConfig cfg = dem::parse_mill_config(v.mill_toml, "variant");
    EXPECT_EQ(cfg.balls.count, static_cast<std::size_t>(n[k]));
    EXPECT_EQ(cfg.balls.diameter_m, d[k]);
    EXPECT_EQ(cfg.run.record_s, 0.5);
    EXPECT_EQ(cfg.spectra.bins_per_decade, 8);
    EXPECT_EQ(cfg.feed.size(), 1u);
  }
  EXPECT_EQ(s.variants[1].parameter_column(), "balls.diameter_m;balls.count");
  EXPECT_EQ(s.variants[1].value_column(), "0.006;625");
  ASSERT_EQ(s.set.size(), 2u);
  EXPECT_EQ(s.set[0].key, "run.record_s");
  EXPECT_EQ(s.set[0].value_text, "0.5");
}

TEST_F(StudyFile, OneKeyIsASweepAndArrayValuedKeysTakeOneArrayPerVariant) {
  const StudyDefinition s = read(
      "[set]\n\"drum.lifters.count\" = 4\n\"drum.lifters.height_m\" = 0.005\n\"drum.lifters.width_m\" = 0.004\n"
      "[vary]\n\"feed.diameter_m\" = [[0.0012], [0.001]]\n");
  ASSERT_EQ(s.variants.size(), 2u);
  for (const StudyVariant& v : s.variants) {
    const toml::table mill = toml::parse(v.mill_toml);
    ASSERT_TRUE(at(mill, "feed.diameter_m")->is_array());
    EXPECT_TRUE(at(mill, "drum.lifters")->is_table());  // created: the base has no [drum.lifters]
    const dem::MillConfig cfg = dem::parse_mill_config(v.mill_toml, "variant");
    EXPECT_EQ(cfg.drum.lifters.count, 4);
    EXPECT_EQ(cfg.drum.lifters.height_m, 0.005);
  }
  EXPECT_EQ(dem::parse_mill_config(s.variants[0].mill_toml, "v").feed[0].diameter_m, 0.0012);
  EXPECT_EQ(dem::parse_mill_config(s.variants[1].mill_toml, "v").feed[0].diameter_m, 0.001);
  EXPECT_EQ(s.variants[0].overrides.size(), 1u);
  EXPECT_EQ(s.variants[0].value_column(), "[ 0.0012 ]");
}

TEST_F(StudyFile, WithoutVaryTheStudyIsOneVariantThatKeepsEveryValueOfTheBase) {
  const StudyDefinition s = read("");
  ASSERT_EQ(s.variants.size(), 1u);
  EXPECT_TRUE(s.variants[0].overrides.empty());
  // Written by toml++ and read back, the tree is the base's, value for value (1.5e-6, 1.0e8, ...).
  EXPECT_EQ(toml::parse(s.variants[0].mill_toml), toml::parse(read_text(kLabMill)));
}

TEST_F(StudyFile, AnUnknownKeyIsRefusedNamingTheStudyFileLineAndKey) {
  const std::string msg = refusal(header() + "[vary]\n\"balls.diamter_m\" = [0.004, 0.006]\n");
  EXPECT_NE(msg.find(study_name() + ":4: key 'balls.diamter_m': not a key of the mill file format; did you mean "
                              "'balls.diameter_m'?"),
            std::string::npos)
      << msg;
  // A "*" of the format (a material's name) stands for the study's own name.
  EXPECT_NE(refusal(header() + "[set]\n\"materials.steel.densty_kg_m3\" = 7000\n")
                .find("did you mean 'materials.steel.density_kg_m3'?"),
            std::string::npos);
  // An unknown key of the study file itself, with the nearest of its names.
  EXPECT_NE(refusal(header() + "[vray]\n\"balls.count\" = [1]\n").find("unknown table [vray]; did you mean [vary]?"),
            std::string::npos);
  for (const char* key : {"\"drum\"", "\"interactions.friction\"", "\"speed_rpm\"", "\"materials.steel\"",
                          "\"materials..poisson_ratio\"", "\"run.record_s.x\""})
    EXPECT_NE(refusal(header() + "[set]\n" + key + " = 1\n").find("not a key of the mill file format"),
              std::string::npos)
        << key;
  // An unquoted dotted key makes a table in TOML: refused with the quoted form as the hint.
  EXPECT_NE(refusal(header() + "[set]\nrun.record_s = 0.5\n").find("expected a quoted dotted mill-file key"),
            std::string::npos);
  // A material's keys are addressed by its name.
  EXPECT_EQ(refusal(header() + "[set]\n\"materials.glass.density_kg_m3\" = 2600\n"), "");
}

TEST_F(StudyFile, ABadValueIsRefusedNamingTheStudyFileVariantAndKey) {
  std::string msg = refusal(header() + "[vary]\n\"balls.diameter_m\" = [0.004, -0.006]\n");
  EXPECT_NE(msg.find(study_name() + ":4: variant 2 (balls.diameter_m = -0.006): key 'balls.diameter_m': expected a "
                     "positive number, found -0.006"),
            std::string::npos)
      << msg;
  // Types are kept, so a fractional count is refused rather than rounded.
  msg = refusal(header() + "[set]\n\"balls.count\" = 625.5\n");
  EXPECT_NE(msg.find(study_name() + ":4: variant 1: key 'balls.count': expected a whole number"), std::string::npos)
      << msg;
  // A value that breaks a rule of another key names the key the mill reader names.
  msg = refusal(header() + "[vary]\n\"balls.diameter_m\" = [0.006, 0.012]\n");
  EXPECT_NE(msg.find("variant 2 (balls.diameter_m = 0.012): the mill file lab_mill.toml as changed: key 'balls.count'"),
            std::string::npos)
      << msg;
  // A rule on a table ("exactly one of count or filling_J") points at the override inside it.
  msg = refusal(header() + "[set]\n\"balls.filling_J\" = 0.3\n");
  EXPECT_NE(msg.find(study_name() + ":4: variant 1: key 'balls': expected exactly one of count or filling_J"),
            std::string::npos)
      << msg;
}

TEST_F(StudyFile, ZippedKeysOfUnequalLengthAreRefusedNamingBothKeysAndLengths) {
  const std::string msg =
      refusal(header() + "[vary]\n\"balls.diameter_m\" = [0.004, 0.006, 0.008]\n\"balls.count\" = [1480, 625]\n");
  EXPECT_NE(msg.find(study_name() + ":5: key 'balls.count': expected as many values as 'balls.diameter_m'"),
            std::string::npos)
      << msg;
  EXPECT_NE(msg.find("'balls.diameter_m' has 3, 'balls.count' has 2"), std::string::npos) << msg;
}

TEST_F(StudyFile, TheFileItselfIsChecked) {
  // Paths must exist, relative to the study file.
  EXPECT_NE(refusal("mill = \"lab_mill.toml\"\nmaterial = \"glass.toml\"\n")
                .find(study_name() + ":1: key 'mill': file '" + (dir_ / "lab_mill.toml").string() + "' not found"),
            std::string::npos);
  EXPECT_NE(refusal("mill = \"mills/lab_mill.toml\"\nmaterial = \"mills\"\n").find(":2: key 'material': "),
            std::string::npos);
  EXPECT_NE(refusal("material = \"glass.toml\"\n").find("missing key 'mill'"), std::string::npos);
  // No other top-level key or table.
  EXPECT_NE(refusal(header() + "threads = 2\n").find(":3: unknown key 'threads'"), std::string::npos);
  EXPECT_NE(refusal(header() + "[sweep]\n\"balls.count\" = [1]\n").find("unknown table [sweep]"), std::string::npos);
  // [vary] values are arrays, not empty, and a key is not both set and varied.
  EXPECT_NE(refusal(header() + "[vary]\n\"balls.count\" = 625\n").find("key 'balls.count': expected an array"),
            std::string::npos);
  EXPECT_NE(refusal(header() + "[vary]\n\"balls.count\" = []\n").find("expected at least one value"),
            std::string::npos);
  EXPECT_NE(refusal(header() + "[set]\n\"balls.count\" = 600\n[vary]\n\"balls.count\" = [500, 625]\n")
                .find(":6: key 'balls.count': given in both [set] (line 4) and [vary]"),
            std::string::npos);
  // [evolution] is kept unparsed for the code that will read it.
  const StudyDefinition s = read("[evolution]\nsteps = 3\n");
  ASSERT_TRUE(s.evolution.has_value());
  EXPECT_EQ(s.evolution->at_path("steps").value<int>(), 3);
  EXPECT_NE(refusal(header() + "evolution = 3\n").find("key 'evolution': expected a table"), std::string::npos);
}

TEST_F(StudyFile, EveryKeyOfTheShippedMillFilesCanBeAddressed) {
  int keys = 0;
  for (const auto& entry : fs::directory_iterator(kSource / "datasets/mills")) {
    const toml::table mill = toml::parse_file(entry.path().string());
    std::function<void(const toml::table&, const std::string&)> walk = [&](const toml::table& t, const std::string& at) {
      for (const auto& [k, node] : t) {
        const std::string key = at.empty() ? std::string(k.str()) : at + "." + std::string(k.str());
        if (key == "interactions") continue;  // an array of tables: no dotted key
        if (node.is_table()) {
          walk(*node.as_table(), key);
        } else {
          ++keys;
          EXPECT_TRUE(is_mill_file_key(key)) << entry.path() << ": " << key;
        }
      }
    };
    walk(mill, "");
  }
  EXPECT_GT(keys, 40);
}

TEST_F(StudyFile, NothingIsWrittenWhenTheStudyIsRefused) {
  const fs::path out = dir_ / "out";
  const fs::path study = write(header() + "[vary]\n\"balls.diameter_m\" = [0.004, -0.006]\n");
  EXPECT_THROW(write_variants(read_study_file(study), out), InputError);
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(StudyFile, VariantsAreWrittenAndAnUnchangedOneIsLeftAloneWithItsOutputs) {
  const fs::path out = dir_ / "out";
  const std::string body = "[vary]\n\"balls.diameter_m\" = [0.004, 0.006]\n\"balls.count\" = [1480, 625]\n";
  StudyDefinition s = read(body);
  std::vector<VariantWrite> w = write_variants(s, out);
  ASSERT_EQ(w.size(), 2u);
  for (int k = 1; k <= 2; ++k) {
    EXPECT_FALSE(w[k - 1].unchanged);
    EXPECT_EQ(w[k - 1].mill_path, out / ("variant_" + std::to_string(k)) / "mill.toml");
    EXPECT_EQ(read_text(w[k - 1].mill_path), s.variants[k - 1].mill_toml);
    EXPECT_TRUE(variant_mill_unchanged(s.variants[k - 1], out));
    std::ofstream(variant_folder(out, k) / "spectra.h5") << "outputs of variant " << k;
  }
  // Read again and written again: byte-identical, so nothing is touched, outputs included.
  s = read(body);
  w = write_variants(s, out);
  EXPECT_TRUE(w[0].unchanged && w[1].unchanged);
  EXPECT_TRUE(fs::exists(variant_folder(out, 1) / "spectra.h5"));
  // One value changed: that variant loses its old outputs and gets the new mill file; the other
  // keeps everything.
  s = read("[vary]\n\"balls.diameter_m\" = [0.004, 0.007]\n\"balls.count\" = [1480, 400]\n");
  EXPECT_TRUE(variant_mill_unchanged(s.variants[0], out));
  EXPECT_FALSE(variant_mill_unchanged(s.variants[1], out));
  w = write_variants(s, out);
  EXPECT_TRUE(w[0].unchanged);
  EXPECT_FALSE(w[1].unchanged);
  EXPECT_TRUE(fs::exists(variant_folder(out, 1) / "spectra.h5"));
  EXPECT_FALSE(fs::exists(variant_folder(out, 2) / "spectra.h5"));
  EXPECT_EQ(read_text(variant_mill_path(out, 2)), s.variants[1].mill_toml);
  std::size_t files = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(variant_folder(out, 2))) ++files;
  EXPECT_EQ(files, 1u);  // no temporary file left beside mill.toml
}

}  // namespace
}  // namespace millpbm::study
