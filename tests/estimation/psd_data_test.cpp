// Measured-PSD import: the layouts it accepts and the errors it must give (file, line, column).
#include "estimation/psd_data.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "src/common/input_error.h"

namespace millpbm::estimation {
namespace {

const std::string kGood =
    "# quantity: retained_fraction\n"
    "upper_um,lower_um,t_0_min,t_0.5_min,t_1_min\n"
    "2000,1414,1.0,0.78,0.61\n"
    "1414,1000,0.0,0.12,0.2\n"
    "1000,0,0.0,0.10,0.19\n";

std::string error_of(const std::string& text, PsdReadOptions o = {}) {
  try {
    parse_psd_text(text, "data.csv", o);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
  s.replace(s.find(from), from.size(), to);
  return s;
}

TEST(PsdImport, ReadsAClassTableInSiUnits) {
  const MeasuredPsd p = parse_psd_text(kGood, "data.csv");
  ASSERT_EQ(p.classes(), 3u);
  EXPECT_DOUBLE_EQ(p.upper_edges_m[0], 2000e-6);
  EXPECT_DOUBLE_EQ(p.times_s[1], 30.0);
  EXPECT_DOUBLE_EQ(p.mass_fraction[2][1], 0.2);
  EXPECT_TRUE(p.std_dev.empty());
}

TEST(PsdImport, PercentAndPassingGiveTheSameFractions) {
  const MeasuredPsd a = parse_psd_text(kGood, "a.csv");
  const MeasuredPsd b = parse_psd_text(
      "# quantity: "
      "passing_percent\nupper_um,lower_um,t_0_min,t_0.5_min,t_1_min\n2000,1414,0,22,39\n1414,1000,0,10,19\n1000,0,0,0,"
      "0\n",
      "b.csv");
  for (std::size_t t = 0; t < 3; ++t)
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(a.mass_fraction[t][i], b.mass_fraction[t][i], 1e-12);
}

TEST(PsdImport, ReadsALabSieveTableInGrams) {
  const MeasuredPsd p = parse_psd_text(
      "# quantity: retained_g\n# top_size_um: "
      "2000\naperture_um,t_0_min,t_0.5_min,t_1_min\n1414,50,39,30.5\n1000,0,6,10\n0,0,5,9.5\n",
      "sieve.csv");
  ASSERT_EQ(p.classes(), 3u);
  EXPECT_DOUBLE_EQ(p.upper_edges_m[1], 1414e-6);
  EXPECT_NEAR(p.mass_fraction[1][0], 0.78, 1e-12);
  EXPECT_NEAR(p.mass_fraction[2][2], 0.19, 1e-12);
}

TEST(PsdImport, StandardDeviationColumnsAreScaledWithTheValues) {
  const MeasuredPsd p = parse_psd_text(
      "# quantity: "
      "retained_percent\nupper_um,lower_um,t_0_min,t_1_min,sd_t_0_min,sd_t_1_min\n2000,1000,100,60,1,2\n1000,0,0,40,1,"
      "2\n",
      "sd.csv");
  ASSERT_FALSE(p.std_dev.empty());
  EXPECT_DOUBLE_EQ(p.std_dev[1][0], 0.02);
}

TEST(PsdImport, AMissingValueOfAMeasuredTimeGivesNoResidualButIsKept) {
  const MeasuredPsd p = parse_psd_text(replace(kGood, "0.12,0.2", "0.12,"), "data.csv");
  EXPECT_TRUE(std::isnan(p.mass_fraction[2][1]));
}

TEST(PsdImportErrors, NameFileLineAndColumn) {
  EXPECT_NE(error_of(replace(kGood, "0.78", "-0.78")).find("data.csv:3:4 (column t_0.5_min): negative amount"),
            std::string::npos)
      << error_of(replace(kGood, "0.78", "-0.78"));
  EXPECT_NE(error_of(replace(kGood, "0.78", "abc")).find("data.csv:3:4"), std::string::npos);
}

TEST(PsdImportErrors, OverlappingUnsortedAndGappedClasses) {
  EXPECT_NE(error_of(replace(kGood, "1414,1000,0.0", "1500,1000,0.0")).find("overlaps"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "1414,1000,0.0", "3000,1000,0.0")).find("not sorted"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "1414,1000,0.0", "1300,1000,0.0")).find("gap"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "1000,0,0.0", "1000,10,0.0")).find("pan"), std::string::npos);
}

TEST(PsdImportErrors, SumsOffByMoreThanTwoPercentUnlessNormalized) {
  const std::string off = replace(kGood, "0.78,0.61", "0.85,0.61");
  EXPECT_NE(error_of(off).find("--normalize"), std::string::npos);
  PsdReadOptions o;
  o.normalize = true;
  const MeasuredPsd p = parse_psd_text(off, "data.csv", o);
  EXPECT_NEAR(p.mass_fraction[1][0] + p.mass_fraction[1][1] + p.mass_fraction[1][2], 1.0, 1e-12);
}

TEST(PsdImportErrors, TimesNotIncreasingOrNoFeed) {
  EXPECT_NE(error_of(replace(kGood, "t_1_min", "t_0.2_min")).find("times must increase"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "t_0_min", "t_0.1_min")).find("no feed"), std::string::npos);
}

TEST(PsdImportErrors, ATimeOrAClassWithNoData) {
  EXPECT_NE(error_of(replace(replace(replace(kGood, "1.0,0.78,0.61", "1.0,,0.61"), "0.0,0.12,0.2", "0.0,,0.2"),
                             "0.0,0.10,0.19", "0.0,,0.19"))
                .find("has no data"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "1414,1000,0.0,0.12,0.2", "1414,1000,,,")).find("class 2"), std::string::npos);
}

TEST(PsdImportErrors, HeaderProblems) {
  EXPECT_NE(error_of(replace(kGood, "retained_fraction", "volume")).find("unknown quantity"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "# quantity: retained_fraction\n", "")).find("quantity"), std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "t_1_min", "time1")).find("unknown column"), std::string::npos);
}

}  // namespace
}  // namespace millpbm::estimation

#include <filesystem>

#include "src/common/hdf5_file.h"

namespace millpbm::estimation {
namespace {

std::filesystem::path write_h5(const std::string& name, const std::vector<double>& mass) {
  const auto path = std::filesystem::temp_directory_path() / name;
  Hdf5File h5(path);
  h5.create_group("/grid");
  h5.write("/grid/upper_m", {2e-3, 1.414e-3, 1e-3}, "m");  // the layout `millpbm predict` writes
  h5.write("/times_s", {0.0, 30.0, 60.0}, "s");
  h5.write("/mass_fraction", mass, "1", 3, 3);
  return path;
}

TEST(PsdImport, ReadsThePredictionLayoutOfHdf5) {
  const auto path = write_h5("millpbm_psd_ok.h5", {1.0, 0.0, 0.0, 0.78, 0.12, 0.10, 0.61, 0.2, 0.19});
  const MeasuredPsd p = read_psd_file(path);
  ASSERT_EQ(p.classes(), 3u);
  EXPECT_DOUBLE_EQ(p.upper_edges_m[1], 1.414e-3);
  EXPECT_DOUBLE_EQ(p.times_s[2], 60.0);
  EXPECT_DOUBLE_EQ(p.mass_fraction[1][2], 0.10);
  std::filesystem::remove(path);
}

TEST(PsdImportErrors, Hdf5ErrorsNameTheDatasetAndTheClass) {
  const auto path = write_h5("millpbm_psd_bad.h5", {1.0, 0.0, 0.0, 0.78, -0.12, 0.10, 0.61, 0.2, 0.19});
  try {
    read_psd_file(path);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("dataset mass_fraction, class 2"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("negative amount"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace millpbm::estimation
