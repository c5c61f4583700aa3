// OutputSet (src/common/output_set.h): a set appears whole or not at all, a rerun leaves no file of
// an earlier run of the same command, and another command's files in a shared folder stay.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <stdexcept>
#include <string>

#include "src/common/input_error.h"
#include "src/common/output_set.h"

namespace fs = std::filesystem;
using millpbm::OutputSet;

namespace {

class OutputSetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / ("millpbm_output_set_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(root_);
    fs::create_directories(root_);
  }
  void TearDown() override { fs::remove_all(root_); }

  static void write(const fs::path& p, const std::string& text) { std::ofstream(p) << text; }
  static std::string read(const fs::path& p) {
    std::ifstream in(p);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }
  static std::set<std::string> names(const fs::path& dir) {
    std::set<std::string> out;
    for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
    return out;
  }
  fs::path root_;
};

TEST_F(OutputSetTest, NothingAppearsBeforeCommitAndTheWholeSetAfter) {
  const fs::path dir = root_ / "out";
  {
    OutputSet set(dir, "predict");
    write(set.path("psd.csv"), "a");
    write(set.path("psd.h5"), "b");
    EXPECT_FALSE(fs::exists(dir));
    set.commit();
  }
  EXPECT_EQ(names(dir), (std::set<std::string>{"psd.csv", "psd.h5", ".millpbm-predict.files"}));
  EXPECT_EQ(read(dir / "psd.csv"), "a");
  EXPECT_EQ(names(root_), (std::set<std::string>{"out"}));  // no staging folder left
}

TEST_F(OutputSetTest, AnAbandonedSetLeavesTheFolderAsItWas) {
  const fs::path dir = root_ / "out";
  {
    OutputSet set(dir, "predict");
    write(set.path("psd.csv"), "old");
    set.commit();
  }
  try {
    OutputSet set(dir, "predict");
    write(set.path("psd.csv"), "new, half");
    throw std::runtime_error("solver failed");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(read(dir / "psd.csv"), "old");
  EXPECT_EQ(names(root_), (std::set<std::string>{"out"}));
}

TEST_F(OutputSetTest, ARerunLeavesNoFileOfTheEarlierRun) {
  const fs::path dir = root_ / "out";
  {
    OutputSet set(dir, "predict");
    write(set.path("psd.csv"), "1");
    write(set.path("psd_sieve.csv"), "1");
    set.commit();
  }
  {
    OutputSet set(dir, "predict");
    write(set.path("psd.csv"), "2");
    set.commit();
  }
  EXPECT_EQ(names(dir), (std::set<std::string>{"psd.csv", ".millpbm-predict.files"}));
  EXPECT_EQ(read(dir / "psd.csv"), "2");
}

TEST_F(OutputSetTest, AnotherCommandsFilesAndTheUsersStayInASharedFolder) {
  const fs::path dir = root_ / "dem";
  {
    OutputSet set(dir, "dem");
    write(set.path("spectra.h5"), "spectra");
    set.commit();
  }
  write(dir / "notes.txt", "mine");
  for (const char* run : {"1", "2"}) {
    OutputSet set(dir, "rates");
    write(set.path("rates.csv"), run);
    if (std::string(run) == "1") write(set.path("extra.csv"), run);
    set.commit();
  }
  EXPECT_EQ(names(dir), (std::set<std::string>{"spectra.h5", "notes.txt", "rates.csv", ".millpbm-dem.files",
                                               ".millpbm-rates.files"}));
  EXPECT_EQ(read(dir / "rates.csv"), "2");
  EXPECT_EQ(read(dir / "spectra.h5"), "spectra");
}

TEST_F(OutputSetTest, SubfoldersOfASetAreReplacedWhole) {
  const fs::path dir = root_ / "out";
  write(root_ / "keep.txt", "x");
  fs::create_directories(dir);
  write(dir / "user.txt", "u");  // forces the file-by-file path
  for (int run = 1; run <= 2; ++run) {
    OutputSet set(dir, "dem");
    fs::create_directories(set.path("vtk"));
    write(set.path("vtk") / ("frame_" + std::to_string(run) + ".vtk"), "v");
    set.commit();
  }
  EXPECT_EQ(names(dir / "vtk"), (std::set<std::string>{"frame_2.vtk"}));
  EXPECT_TRUE(fs::exists(dir / "user.txt"));
}

TEST_F(OutputSetTest, AFileWhereTheFolderShouldBeIsAnInputError) {
  write(root_ / "out", "a file");
  EXPECT_THROW(OutputSet(root_ / "out", "predict"), millpbm::InputError);
}

TEST_F(OutputSetTest, AtomicFileWriteReplacesOrKeepsTheTarget) {
  const fs::path target = root_ / "checkpoint.bin";
  millpbm::write_file_atomically(target, [](const fs::path& tmp) { write(tmp, "one"); });
  EXPECT_EQ(read(target), "one");
  EXPECT_THROW(millpbm::write_file_atomically(target,
                                              [](const fs::path& tmp) {
                                                write(tmp, "half");
                                                throw std::runtime_error("disk full");
                                              }),
               std::runtime_error);
  EXPECT_EQ(read(target), "one");
  EXPECT_EQ(names(root_), (std::set<std::string>{"checkpoint.bin"}));
}

}  // namespace
