// Measured-PSD import: the layouts it accepts and the errors it must give (file, line, column).
#include "estimation/psd_data.h"

#include <gtest/gtest.h>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numeric>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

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
  // --normalize says what it did, per time it rescaled, with the factor (1/sum; here the 0.5 min
  // time summed to 1.07).
  const double sum = p.raw_sums[1];
  bool said = false;
  for (const std::string& w : p.warnings)
    if (w.find("--normalize rescaled time 0.5 min by " + fmt::format("{:.6g}", 1.0 / sum)) != std::string::npos)
      said = true;
  EXPECT_TRUE(said) << (p.warnings.empty() ? std::string("no warning") : p.warnings.front());
  for (const std::string& w : p.warnings) EXPECT_EQ(w.find("time 1 min"), std::string::npos) << w;  // summed to 1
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

// ---- Dialects labs export (issue 11, item 1) -------------------------------------------------
// One table of numbers, written canonically and in every dialect; each must read to the same
// MeasuredPsd bit for bit, so that the fit (deterministic in its input) gives the same parameters.

const std::string kCanonical =
    "# quantity: retained_percent\n"
    "upper_um,lower_um,t_0_min,t_0.5_min,t_2_min,t_4_min,sd_t_0.5_min,sd_t_2_min,sd_t_4_min\n"
    "2828.43,2000,70,50.5,20.25,6.125,1,1,1\n"
    "2000,1414.21,30,31.5,30.5,22.5,1,1,1\n"
    "1414.21,1000,0,10,25,31,1,1,1\n"
    "1000,707.107,0,5,14.25,22.375,1,1,1\n"
    "707.107,0,0,3,10,18,1,1,1\n";

void expect_same_psd(const MeasuredPsd& a, const MeasuredPsd& b, const std::string& dialect) {
  SCOPED_TRACE(dialect);
  EXPECT_EQ(a.upper_edges_m, b.upper_edges_m);
  EXPECT_EQ(a.times_s, b.times_s);
  EXPECT_EQ(a.mass_fraction, b.mass_fraction);
  ASSERT_EQ(a.std_dev.size(), b.std_dev.size());
  for (std::size_t t = 0; t < a.std_dev.size(); ++t)
    for (std::size_t i = 0; i < a.std_dev[t].size(); ++i)
      EXPECT_TRUE(a.std_dev[t][i] == b.std_dev[t][i] || (std::isnan(a.std_dev[t][i]) && std::isnan(b.std_dev[t][i])))
          << "t " << t << " class " << i;
  EXPECT_TRUE(b.warnings.empty());
}

std::string replace_all(std::string s, const std::string& from, const std::string& to) {
  for (std::size_t at = s.find(from); at != std::string::npos; at = s.find(from, at + to.size()))
    s.replace(at, from.size(), to);
  return s;
}

TEST(PsdDialects, EveryDialectReadsToTheSameNumbersAsTheCanonicalTable) {
  const MeasuredPsd canonical = parse_psd_text(kCanonical, "canonical.csv");
  // BOM and CRLF (Excel on Windows).
  expect_same_psd(canonical, parse_psd_text("\xEF\xBB\xBF" + replace_all(kCanonical, "\n", "\r\n"), "bom.csv"),
                  "BOM + CRLF");
  // Semicolons with decimal commas (a German or French Excel), and the comment cell padded.
  {
    // Every field separator of kCanonical becomes ';', every decimal point of a number a ','.
    std::string out;
    std::istringstream rows(kCanonical);
    for (std::string line; std::getline(rows, line);) {
      if (line[0] == '#') {
        out += line + ";;;\n";
        continue;
      }
      std::string converted;
      for (char c : line) converted += c == ',' ? ';' : (c == '.' && line.rfind("upper_", 0) != 0 ? ',' : c);
      out += converted + ";;\n";  // two trailing empty columns
    }
    out += ";;;;;;;;;;;\n";  // an all-empty row
    expect_same_psd(canonical, parse_psd_text(out, "semicolon.csv"), "semicolon, decimal comma, empty columns");
  }
  // Tabs, quoted fields, blank rows.
  {
    std::string t = replace_all(kCanonical, ",", "\t");
    t = replace_all(t, "upper_um\t", "\"upper_um\"\t");
    t = replace_all(t, "\n1414.21\t1000", "\n\n\"1414.21\"\t\"1000\"");
    expect_same_psd(canonical, parse_psd_text(t, "tabs.txt"), "tab, quotes, blank row");
  }
  // Sizes in mm and in m, times in seconds and hours (the column names say so).
  {
    std::string t = replace_all(kCanonical, "upper_um,lower_um", "upper_mm,lower_mm");
    for (const auto& [um, mm] :
         {std::pair{"2828.43", "2.82843"}, std::pair{"2000", "2"}, std::pair{"1414.21", "1.41421"},
          std::pair{"1000", "1"}, std::pair{"707.107", "0.707107"}})
      t = replace_all(t, std::string("\n") + um + ",", std::string("\n") + mm + ","),
      t = replace_all(t, std::string(",") + um + ",", std::string(",") + mm + ",");
    expect_same_psd(canonical, parse_psd_text(t, "mm.csv"), "mm");
    std::string m = replace_all(kCanonical, "upper_um,lower_um", "upper_m,lower_m");
    for (const auto& [um, metres] :
         {std::pair{"2828.43", "0.00282843"}, std::pair{"2000", "2e-3"}, std::pair{"1414.21", "1.41421E-3"},
          std::pair{"1000", "0.001"}, std::pair{"707.107", "7.07107e-4"}})
      m = replace_all(m, std::string("\n") + um + ",", std::string("\n") + metres + ","),
      m = replace_all(m, std::string(",") + um + ",", std::string(",") + metres + ",");
    expect_same_psd(canonical, parse_psd_text(m, "m.csv"), "m");
    std::string s = replace_all(kCanonical, "t_0_min,t_0.5_min,t_2_min,t_4_min", "t_0_s,t_30_s,t_120_s,t_240_s");
    s = replace_all(s, "sd_t_0.5_min,sd_t_2_min,sd_t_4_min", "sd_t_30_s,sd_t_120_s,sd_t_240_s");
    expect_same_psd(canonical, parse_psd_text(s, "s.csv"), "seconds");
    std::string h = replace_all(kCanonical, "t_0_min,t_0.5_min,t_2_min,t_4_min", "t_0_h,t_0.5_min,t_2_min,t_4_min");
    expect_same_psd(canonical, parse_psd_text(h, "h.csv"), "t_0_h");
  }
  // Finest class first (laser diffraction software), and no quantity line but --quantity.
  {
    std::istringstream in(kCanonical);
    std::vector<std::string> lines;
    for (std::string line; std::getline(in, line);) lines.push_back(line);
    std::string t = lines[1] + "\n";
    for (std::size_t k = lines.size(); k-- > 2;) t += lines[k] + "\n";
    PsdReadOptions o;
    o.quantity = "retained_percent";
    expect_same_psd(canonical, parse_psd_text(t, "fine_first.csv", o), "fine first, --quantity");
  }
  // A delimiter given explicitly overrides the detection (a header with commas inside quotes).
  {
    PsdReadOptions o;
    o.delimiter = ',';
    expect_same_psd(canonical, parse_psd_text(kCanonical, "explicit.csv", o), "--delimiter ,");
  }
}

TEST(PsdDialects, HoursAreSixtyMinutes) {
  const MeasuredPsd p = parse_psd_text(replace(kGood, "t_0.5_min,t_1_min", "t_0.5_h,t_1_h"), "h.csv");
  EXPECT_DOUBLE_EQ(p.times_s[1], 1800.0);
  EXPECT_DOUBLE_EQ(p.times_s[2], 3600.0);
}

TEST(PsdDialects, TheFeedNeedsNoStandardDeviations) {
  const MeasuredPsd p = parse_psd_text(
      "# quantity: retained_fraction\nupper_um,lower_um,t_0_min,t_1_min,t_2_min,sd_t_1_min\n"
      "2000,1000,1,0.6,0.4,0.01\n1000,0,0,0.4,0.6,0.01\n",
      "sd.csv");
  ASSERT_EQ(p.std_dev.size(), 3u);
  EXPECT_TRUE(std::isnan(p.std_dev[0][0]));
  EXPECT_DOUBLE_EQ(p.std_dev[1][1], 0.01);
  EXPECT_TRUE(std::isnan(p.std_dev[2][0]));  // t = 2 min: weighted by the error model in the fit
}

TEST(PsdDialects, QuantityOptionMustAgreeWithTheFile) {
  PsdReadOptions o;
  o.quantity = "passing_fraction";
  EXPECT_NE(error_of(kGood, o).find("declares '# quantity: retained_fraction' but --quantity says passing_fraction"),
            std::string::npos);
  EXPECT_NE(error_of(replace(kGood, "# quantity: retained_fraction\n", "")).find("--quantity"), std::string::npos);
}

TEST(PsdDialects, UnknownSizeUnitIsRefusedNamingTheColumn) {
  EXPECT_NE(error_of(replace(kGood, "upper_um,lower_um", "upper_in,lower_in")).find("data.csv:2:1"), std::string::npos);
}

TEST(PsdPlausibility, AFewMicrometreTopSizeBreakingAtOnePerMinuteIsFlagged) {
  // kGood in mm written as if in µm: 2 µm top size, m_1 falls from 1 to 0.61 in 1 min.
  const MeasuredPsd wrong = parse_psd_text(
      replace(replace(replace(kGood, "2000,1414", "2,1.414"), "1414,1000", "1.414,1"), "1000,0,", "1,0,"),
      "wrong_unit.csv");
  ASSERT_EQ(wrong.warnings.size(), 1u);
  EXPECT_NE(wrong.warnings[0].find("wrong_unit.csv: the top size is 2 um"), std::string::npos) << wrong.warnings[0];
  EXPECT_NE(wrong.warnings[0].find("upper_mm"), std::string::npos);
  EXPECT_TRUE(parse_psd_text(kGood, "data.csv").warnings.empty());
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

// Percentages under a fraction's name: the hint names the quantity to declare, not --normalize.
TEST(PsdImportErrors, PercentValuesInAFractionFileGetTheHintToDeclarePercent) {
  const std::string percent =
      replace(replace(replace(kGood, "1.0,0.78,0.61", "100,78,61"), "0.0,0.12,0.2", "0,12,20"), "0.0,0.10,0.19", "0,10,19");
  const std::string m = error_of(percent);
  EXPECT_NE(m.find("data.csv:2:3 (column t_0_min): values sum to 100, not 1: they look like percentages; declare "
                   "'# quantity: retained_percent' (or --quantity retained_percent)"),
            std::string::npos)
      << m;
  EXPECT_EQ(m.find("--normalize"), std::string::npos) << m;
  // A sum that is merely off (not 100) keeps the --normalize advice.
  EXPECT_NE(error_of(replace(kGood, "1.0,0.78,0.61", "1.5,0.78,0.61")).find("--normalize"), std::string::npos);
  const std::string passing = error_of(
      "# quantity: passing_fraction\nupper_um,lower_um,t_0_min,t_1_min\n2000,1414,0,85\n1414,1000,0,40\n1000,0,0,0\n");
  EXPECT_NE(passing.find("look like percentages; declare '# quantity: passing_percent'"), std::string::npos) << passing;
}

// A decimal comma in a time header (a European sheet's t_0,5_min) is a decimal point: in a ';'
// file, and quoted in a ',' file.
TEST(PsdDialects, ADecimalCommaInATimeHeaderIsRead) {
  const MeasuredPsd a = parse_psd_text(
      "# quantity: retained_fraction\nupper_um;lower_um;t_0_min;t_0,5_min;t_1_min\n2000;1414;1,0;0,78;0,61\n"
      "1414;1000;0;0,12;0,2\n1000;0;0;0,10;0,19\n",
      "eu.csv");
  ASSERT_EQ(a.times_s.size(), 3u);
  EXPECT_DOUBLE_EQ(a.times_s[1], 30.0);
  const MeasuredPsd b = parse_psd_text(replace(kGood, "t_0.5_min", "\"t_0,5_min\""), "q.csv");
  EXPECT_DOUBLE_EQ(b.times_s[1], 30.0);
  EXPECT_DOUBLE_EQ(b.mass_fraction[1][0], 0.78);
  // The standard deviation's header may use the comma too and still meet its time.
  const MeasuredPsd c = parse_psd_text(
      "# quantity: retained_fraction\nupper_um;lower_um;t_0_min;t_0,5_min;sd_t_0,5_min\n2000;1000;1;0,8;0,01\n"
      "1000;0;0;0,2;0,01\n",
      "sd.csv");
  ASSERT_EQ(c.std_dev.size(), 2u);
  EXPECT_DOUBLE_EQ(c.std_dev[1][0], 0.01);
}

// A passing table without a pan row: the pan is the finest row's passing value (what passes the
// finest sieve), i.e. 100 % minus what the classes above retain; the same fractions as with the row.
TEST(PsdImport, APassingTableWithoutAPanRowGetsThePanFromTheFinestPassingValue) {
  const std::string with_pan =
      "# quantity: passing_percent\nupper_um,lower_um,t_0_min,t_0.5_min,t_1_min\n2000,1414,0,22,39\n"
      "1414,1000,0,10,19\n1000,0,0,0,0\n";
  const MeasuredPsd a = parse_psd_text(with_pan, "a.csv");
  // Without the pan row: classes 2000-1414 and 1414-1000 um, passing at 1000 um = 10 and 19 %.
  const MeasuredPsd b = parse_psd_text(
      "# quantity: passing_percent\nupper_um,lower_um,t_0_min,t_0.5_min,t_1_min\n2000,1414,0,22,39\n"
      "1414,1000,0,10,19\n",
      "b.csv");
  ASSERT_EQ(b.classes(), 3u);
  EXPECT_DOUBLE_EQ(b.upper_edges_m[2], 1000e-6);
  for (std::size_t t = 0; t < 3; ++t)
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(a.mass_fraction[t][i], b.mass_fraction[t][i], 1e-15);
  EXPECT_NEAR(b.mass_fraction[2][2], 0.19, 1e-15);
  ASSERT_EQ(b.warnings.size(), 1u);
  EXPECT_NE(b.warnings[0].find("no pan row: the pan (below 1000 um) is the finest row's cumulative passing"),
            std::string::npos);
  // A sieve table too: apertures 1414 and 1000 without aperture 0.
  const MeasuredPsd c = parse_psd_text(
      "# quantity: passing_percent\n# top_size_um: 2000\naperture_um,t_0_min,t_0.5_min,t_1_min\n1414,0,22,39\n"
      "1000,0,10,19\n",
      "c.csv");
  for (std::size_t t = 0; t < 3; ++t)
    for (std::size_t i = 0; i < 3; ++i) EXPECT_NEAR(a.mass_fraction[t][i], c.mass_fraction[t][i], 1e-15);
  // A retained table cannot leave its pan out: the pan's mass is a measurement.
  EXPECT_NE(error_of(replace(kGood, "1000,0,0.0,0.10,0.19\n", "")).find("only a passing table may leave it out"),
            std::string::npos);
}

// A laser-diffraction export (tests/estimation/data/laser_diffraction_synthetic.txt, synthetic, made
// as its header says: 101 log edges 0.01-10000 um, tab-separated, CRLF, finest first, volume % per
// bin on the row of its lower edge, the last edge's values empty, zeros at both ends):
//   import math; edges=[0.01*10**(6*k/100) for k in range(101)]; sigma_ln = 0.7, medians 400, 250,
//   150, 90 um; value_k = 100 (Phi(ln(e_{k+1}/med)/s) - Phi(ln(e_k/med)/s)) printed with "{:.2f}".
// Bins 47..96 (5.754 to 5754 um) hold volume at some time: 50 classes and the pan below 5.754 um.
TEST(PsdLaserDiffraction, AVolumePercentExportOpensAsItsClassTable) {
  PsdReadOptions o;
  o.quantity = "volume_percent";
  const MeasuredPsd p = read_psd_file(std::string(MILLPBM_SOURCE_DIR) + "/tests/estimation/data/laser_diffraction_synthetic.txt", o);
  EXPECT_EQ(p.quantity, "volume_percent");
  ASSERT_EQ(p.classes(), 51u);
  EXPECT_NEAR(p.upper_edges_m[0], 5754e-6, 1e-12);      // the coarsest bin with volume: 5012-5754 um
  EXPECT_NEAR(p.upper_edges_m[50], 5.754e-6, 1e-15);    // the pan: below the finest bin with volume
  ASSERT_EQ(p.times_s, (std::vector<double>{0.0, 120.0, 300.0, 600.0}));
  EXPECT_NEAR(p.mass_fraction[0][0], 0.0001, 1e-15);    // 0.01 % in the 5012-5754 um bin at t = 0
  EXPECT_EQ(p.mass_fraction[0][50], 0.0);
  for (std::size_t t = 0; t < 4; ++t) {
    const double sum = std::accumulate(p.mass_fraction[t].begin(), p.mass_fraction[t].end(), 0.0);
    EXPECT_NEAR(sum, 1.0, 5e-4) << t;  // 2-decimal rounding of 50 values: at most 50 × 0.005 % off
  }
  // The same table coarsest first, comma-separated, reads to the same numbers.
  std::ifstream in(std::string(MILLPBM_SOURCE_DIR) + "/tests/estimation/data/laser_diffraction_synthetic.txt");
  std::vector<std::string> lines;
  std::string header, line;
  while (std::getline(in, line)) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::replace(line.begin(), line.end(), '\t', ',');
    if (header.empty()) header = line; else lines.push_back(line);
  }
  std::string reversed = header + "\n";
  for (auto it = lines.rbegin(); it != lines.rend(); ++it) reversed += *it + "\n";
  const MeasuredPsd q = parse_psd_text(reversed, "rev.csv", o);
  EXPECT_EQ(q.upper_edges_m, p.upper_edges_m);
  EXPECT_EQ(q.mass_fraction, p.mass_fraction);
  // Without --quantity (no '# quantity:' line) the file is refused naming the choices.
  EXPECT_NE(error_of(reversed).find("volume_percent"), std::string::npos);
  // The coarsest edge closes the last bin: a value there is an error, and a retained table's layout is not a size column.
  EXPECT_NE(error_of("size_um,t_0_min\n1,0\n2,50\n4,50\n8,1\n", o).find("the coarsest edge closes the last bin"),
            std::string::npos);
  EXPECT_NE(error_of("upper_um,t_0_min\n1,0\n2,50\n4,50\n", o).find("starts with one column of bin edges, size_um"),
            std::string::npos);
}

// Data without a t = 0 column: refused, or with --feed-from-first-time the earliest time is the feed
// and every time is shifted by it (and a warning says so).
TEST(PsdImport, FeedFromFirstTimeShiftsTheTimes) {
  const std::string late = replace(replace(replace(kGood, "t_0_min", "t_2_min"), "t_0.5_min", "t_2.5_min"), "t_1_min", "t_3_min");
  EXPECT_NE(error_of(late).find("--feed-from-first-time takes the earliest measured time as the feed"), std::string::npos);
  PsdReadOptions o;
  o.feed_from_first_time = true;
  const MeasuredPsd p = parse_psd_text(late, "late.csv", o);
  EXPECT_EQ(p.times_s, (std::vector<double>{0.0, 30.0, 60.0}));
  EXPECT_DOUBLE_EQ(p.time_shift_s, 120.0);
  EXPECT_EQ(p.mass_fraction, parse_psd_text(kGood, "data.csv").mass_fraction);
  ASSERT_EQ(p.warnings.size(), 1u);
  EXPECT_NE(p.warnings[0].find("the earliest measured time, 2 min, is the feed (--feed-from-first-time)"), std::string::npos);
  // A file that has t = 0 is read as it is.
  EXPECT_EQ(parse_psd_text(kGood, "data.csv", o).time_shift_s, 0.0);
}

}  // namespace
}  // namespace millpbm::estimation
