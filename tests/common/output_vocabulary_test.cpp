// Issue 19, the shared pieces of one vocabulary across the chain: every command's file names are
// distinct (src/common/output_names.h), an output set refuses to replace another command's file of
// the same name unless forced, CSV numbers are the shortest text that reads back exactly (in the
// file's unit, so that typed edges print as typed), and SHA-256 is the standard one (sha256sum).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <set>
#include <string>

#include "src/common/csv_number.h"
#include "src/common/input_error.h"
#include "src/common/output_names.h"
#include "src/common/output_set.h"
#include "src/common/sha256.h"
#include "src/common/units.h"

namespace fs = std::filesystem;
using namespace millpbm;

namespace {

std::string read(const fs::path& p) {
  std::ifstream in(p);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

TEST(OutputNames, NoTwoCommandsShareAFileNameExceptOneFormatWrittenByBoth) {
  std::map<std::string, std::set<std::string>> writers;  // file name -> the commands writing it
  std::set<std::string> commands;
  for (const CommandFiles& c : command_files()) {
    EXPECT_TRUE(commands.insert(std::string(c.command)).second) << "command listed twice: " << c.command;
    for (std::string_view f : c.files) writers[std::string(f)].insert(std::string(c.command));
  }
  EXPECT_EQ(commands, (std::set<std::string>{"dem", "impacts", "rates", "predict", "fit", "study"}));
  const std::set<std::string> shared(std::begin(kSharedFormatFiles), std::end(kSharedFormatFiles));
  for (const auto& [file, by] : writers) {
    if (shared.count(file)) continue;
    EXPECT_EQ(by.size(), 1U) << file << " is written by " << by.size() << " commands";
  }
  // The two shared names are exactly one format each: spectra.h5 (dem, impacts), report.html.
  EXPECT_EQ(writers["spectra.h5"], (std::set<std::string>{"dem", "impacts"}));
  EXPECT_EQ(writers["report.html"], (std::set<std::string>{"fit", "study"}));
  // The renames of issue 19: the DEM's rates and the fit's k_i, predict's and the fit's statistics.
  EXPECT_EQ(writers["dem_rates.csv"], (std::set<std::string>{"rates"}));
  EXPECT_EQ(writers["k_fit.csv"], (std::set<std::string>{"fit"}));
  EXPECT_EQ(writers["psd_stats.csv"], (std::set<std::string>{"predict"}));
  EXPECT_EQ(writers["psd_fit_stats.csv"], (std::set<std::string>{"fit"}));
  EXPECT_EQ(writers.count("rates.csv"), 0U);
}

class ForeignFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("millpbm_foreign_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    OutputSet fit(dir_, "fit");
    std::ofstream(fit.path("report.html")) << "fit report";
    std::ofstream(fit.path("params.csv")) << "name,value\n";
    fit.commit();
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
};

TEST_F(ForeignFiles, AnotherCommandsFileOfTheSameNameIsRefusedNamingItAndForce) {
  // study writes report.html too: refused before anything (the early check and the constructor).
  try {
    check_foreign_files(dir_, "study");
    FAIL() << "study into a fit folder was not refused";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("report.html: written by `millpbm fit`"), std::string::npos) << m;
    EXPECT_NE(m.find("--force"), std::string::npos) << m;
  }
  EXPECT_THROW(OutputSet(dir_, "study"), InputError);
  // A staged name outside the table is checked at commit too.
  {
    OutputSet predict(dir_, "predict");
    std::ofstream(predict.path("params.csv")) << "not the fit's";
    EXPECT_THROW(predict.commit(), InputError);
  }
  EXPECT_EQ(read(dir_ / "params.csv"), "name,value\n");  // untouched
  EXPECT_EQ(read(dir_ / "report.html"), "fit report");
  // Names of its own and the command's own previous set are no conflict.
  EXPECT_NO_THROW(check_foreign_files(dir_, "predict"));
  EXPECT_NO_THROW(check_foreign_files(dir_, "fit"));
}

TEST_F(ForeignFiles, ForceReplacesTheFileAndTakesItOffTheOtherList) {
  {
    OutputSet study(dir_, "study", true);
    std::ofstream(study.path("report.html")) << "study report";
    std::ofstream(study.path("study.csv")) << "variant\n";
    study.commit();
  }
  EXPECT_EQ(read(dir_ / "report.html"), "study report");
  EXPECT_EQ(read(dir_ / ".millpbm-fit.files"), "params.csv\n");
  EXPECT_EQ(read(dir_ / ".millpbm-study.files"), "report.html\nstudy.csv\n");
  // Now the study owns it: a rerun of the fit is the one refused.
  EXPECT_THROW(check_foreign_files(dir_, "fit"), InputError);
}

TEST(CsvNumber, ShortestTextThatReadsBackExactly) {
  for (double v : {0.1, 1.0 / 3.0, 2000.0, 1e-7, 6.02214076e23, -0.0, 0.8021238084987981, 5e-324}) {
    const std::string s = csv_number(v);
    EXPECT_EQ(std::strtod(s.c_str(), nullptr), v) << s;
  }
  EXPECT_EQ(csv_number(2000.0), "2000");
  EXPECT_EQ(csv_number(0.1), "0.1");
  EXPECT_EQ(csv_number(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(csv_number(-std::numeric_limits<double>::infinity()), "-inf");
}

TEST(CsvNumber, ValuesTypedInAFileUnitPrintAsTyped) {
  // A 2000 µm edge is 2000 × 1e-6 m inside; dividing back gives 1999.9999999999998 for some
  // values, so the text is the shortest that the reader's conversion turns into the same metres.
  for (const char* typed : {"2000", "2828.43", "62.5", "7.8125", "0.004", "1414.21", "353.553", "4000"}) {
    const double metres = units::um_to_m(std::strtod(typed, nullptr));
    EXPECT_EQ(csv_number_um(metres), typed);
  }
  for (const char* typed : {"0.5", "15", "30", "0.1", "2.5"}) {
    EXPECT_EQ(csv_number_min(units::minutes_to_s(std::strtod(typed, nullptr))), typed);
    EXPECT_EQ(csv_number_per_min(units::per_minute_to_per_s(std::strtod(typed, nullptr))), typed);
  }
  // Any value that came from the file unit reads back to the same SI double through the conversion
  // (not every double is such a value: then the text is the shortest of the value in the unit).
  for (double typed = 1.234567e-1; typed < 1e6; typed *= 1.37) {
    const double m = units::um_to_m(typed), s = units::minutes_to_s(typed);
    EXPECT_EQ(units::um_to_m(std::strtod(csv_number_um(m).c_str(), nullptr)), m) << typed;
    EXPECT_EQ(units::minutes_to_s(std::strtod(csv_number_min(s).c_str(), nullptr)), s) << typed;
    EXPECT_LE(csv_number_um(m).size(), csv_number(typed).size()) << typed;
  }
}

TEST(Sha256, KnownVectorsAsSha256sumPrintsThem) {
  EXPECT_EQ(sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  // Two blocks (the padding does not fit the first) and a multiple of 64 bytes.
  EXPECT_EQ(sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(sha256_hex(std::string(64, 'a')), "ffe054fe7ae0cb6dc65c3af9b61d5209f439851db43d0ba5997337df154668eb");
  EXPECT_EQ(sha256_hex(std::string(1000000, 'a')), "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

}  // namespace
