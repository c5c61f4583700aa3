// The shared TOML reader (src/common/toml_reader.h): every message names file, line and dotted key.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "src/common/input_error.h"
#include "src/common/toml_reader.h"

namespace {

using millpbm::TableReader;

std::string message_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const millpbm::InputError& e) {
    return e.what();
  }
  return "(no error)";
}

const char* kText = R"(# a comment
[drum]
diameter_m = -0.1
name = "lab"
count = 2.5
[[interactions]]
pair = ["steel", "glass"]
)";

TEST(TomlReader, BadValueNamesFileLineAndDottedKey) {
  toml::table root = millpbm::parse_toml(kText, "mill.toml");
  TableReader top(&root, "", "mill.toml");
  TableReader drum = top.table("drum");
  EXPECT_EQ(message_of([&] { drum.positive("diameter_m"); }),
            "mill.toml:3: key 'drum.diameter_m': expected a positive number, found -0.1");
  EXPECT_EQ(message_of([&] { drum.number("name"); }), "mill.toml:4: key 'drum.name': expected a number, found a string");
  EXPECT_EQ(message_of([&] { drum.count("count"); }),
            "mill.toml:5: key 'drum.count': expected a whole number, found a number");
}

TEST(TomlReader, MissingKeyNamesTheTablesLine) {
  toml::table root = millpbm::parse_toml(kText, "mill.toml");
  TableReader top(&root, "", "mill.toml");
  TableReader drum = top.table("drum");
  EXPECT_EQ(message_of([&] { drum.number("length_m"); }), "mill.toml:2: missing key 'drum.length_m'");
  TableReader absent = top.table("feed");
  EXPECT_FALSE(absent.present());
  EXPECT_EQ(message_of([&] { absent.number("count"); }), "mill.toml: missing table [feed] (needed for key 'feed.count')");
}

TEST(TomlReader, UnknownKeysAreRefused) {
  toml::table root = millpbm::parse_toml(kText, "mill.toml");
  TableReader top(&root, "", "mill.toml");
  TableReader drum = top.table("drum");
  drum.number_or("diameter_m", 1.0);
  drum.text("name");
  EXPECT_EQ(message_of([&] { drum.finish(); }), "mill.toml:5: unknown key 'drum.count'");
  drum.node("count");
  EXPECT_EQ(message_of([&] { drum.finish(); }), "(no error)");
}

TEST(TomlReader, ArraysOfTablesAndChoices) {
  toml::table root = millpbm::parse_toml(kText + std::string("[run]\nmode = \"fast\"\n"), "m.toml");
  TableReader top(&root, "", "m.toml");
  auto list = top.tables("interactions");
  ASSERT_EQ(list.size(), 1u);
  EXPECT_EQ(message_of([&] { list[0].number("pair"); }),
            "m.toml:7: key 'interactions[1].pair': expected a number, found an array");
  TableReader run = top.table("run");
  EXPECT_EQ(message_of([&] { run.choice("mode", {"slow", "exact"}, "slow"); }),
            "m.toml:9: key 'run.mode': expected one of slow, exact, found 'fast'");
}

TEST(TomlReader, SyntaxErrorsNameTheLine) {
  const std::string msg = message_of([] { millpbm::parse_toml("[a]\nx = = 1\n", "bad.toml"); });
  EXPECT_TRUE(std::regex_search(msg, std::regex("^bad\\.toml:2: not valid TOML: "))) << msg;
}

TEST(TomlReader, AFolderIsNotAFile) {
  const std::string msg = message_of([] { millpbm::read_toml_file("/tmp"); });
  EXPECT_EQ(msg, "/tmp: is a folder, expected a TOML file");
}

}  // namespace

namespace {

std::string parse_message(const std::string& text) {
  try {
    millpbm::parse_toml(text, "f.toml");
  } catch (const millpbm::InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

// toml++ 3.3 reaches undefined behaviour on some non-ASCII characters where TOML allows none; the
// reader refuses those texts itself and passes every valid one on.
TEST(TomlReader, NonAsciiOnlyInStringsAndComments) {
  EXPECT_EQ(parse_message("# diameters in \xc2\xb5m\na = \"\xc2\xb5m\" # \xc2\xa7 6\nb = '\xc2\xb0'\n"
                          "c = \"\"\"\n\xc2\xb5 \"quoted\" \\\"\"\"\"\nd = '''\xc2\xb5''''\n"),
            "(accepted)");
  EXPECT_EQ(parse_message("\xef\xbb\xbf" "a = 1\n"), "(accepted)");  // a byte-order mark
  EXPECT_EQ(parse_message("a = 1\nb = 1.5e3\xc2\xb5\n"),
            "f.toml:2: not valid TOML: a non-ASCII character outside a string or a comment");
  EXPECT_EQ(parse_message("[breakage\xc2\xa7]\n"),
            "f.toml:1: not valid TOML: a non-ASCII character outside a string or a comment");
  EXPECT_EQ(parse_message("s = \"\"\"\\\n\xc2\xa7\"\"\"\n"),
            "f.toml:2: not valid TOML: a line-ending backslash followed by a non-ASCII character (put an ASCII "
            "character first)");
  EXPECT_EQ(parse_message("s = \"\"\"\\\n  x\xc2\xa7\"\"\"\n"), "(accepted)");
  // A quote inside a bare value opens no string: what follows is still outside one.
  EXPECT_EQ(parse_message("a = [4'\xca\xa7" "000]\n"),
            "f.toml:1: not valid TOML: a non-ASCII character outside a string or a comment");
  EXPECT_EQ(parse_message("[\"t \xc2\xb5\"]\nx.\"\xc2\xb5\" = { \"k\" = ['\xc2\xb0', \"\xc2\xb0\"] }\n"), "(accepted)");
}

}  // namespace
