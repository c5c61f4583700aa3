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
  EXPECT_EQ(message_of([&] { drum.finish(); }), "mill.toml:5: unknown key 'count' in [drum]");
  drum.node("count");
  EXPECT_EQ(message_of([&] { drum.finish(); }), "(no error)");
}

TEST(TomlReader, NearestNameFollowsTheEditDistance) {
  EXPECT_EQ(millpbm::edit_distance("a_per_mn", "a_per_min"), 1u);
  EXPECT_EQ(millpbm::edit_distance("selecton", "selection"), 1u);
  EXPECT_EQ(millpbm::edit_distance("lenght_m", "length_m"), 1u);  // a swap of neighbours is one edit
  EXPECT_EQ(millpbm::edit_distance("Alpha", "alpha"), 0u);
  EXPECT_EQ(millpbm::edit_distance("", "abc"), 3u);
  const std::vector<std::string> known = {"a_per_min", "alpha", "mu_um", "lambda", "model"};
  EXPECT_EQ(millpbm::nearest_name("a_per_mn", known), "a_per_min");
  EXPECT_EQ(millpbm::nearest_name("alpah", known), "alpha");
  EXPECT_EQ(millpbm::nearest_name("ALPHA", known), "alpha");
  EXPECT_EQ(millpbm::nearest_name("beta", known), "");        // 4 letters: at most 1 edit
  EXPECT_EQ(millpbm::nearest_name("threads", known), "");
  EXPECT_EQ(millpbm::nearest_name("mu_m", known), "mu_um");
  EXPECT_EQ(millpbm::nearest_name("a_pr_mn", known), "a_per_min");  // 7 letters: 2 edits
}

// A misspelt key is named first, on its own line, with its own line and the nearest name;
// the missing key follows. A misspelt table is found in the parent the same way.
TEST(TomlReader, TyposAreNamedBeforeWhatIsMissing) {
  const char* text = "[drum]\ndiamter_m = 0.1\nfacets = 8\n[feeed]\ncount = 1\n";
  toml::table root = millpbm::parse_toml(text, "mill.toml");
  TableReader top(&root, "", "mill.toml");
  TableReader drum = top.table("drum");
  EXPECT_EQ(message_of([&] { drum.positive("diameter_m"); }),
            "mill.toml:2: unknown key 'diamter_m' in [drum]; did you mean 'diameter_m'?\n"
            "mill.toml:1: missing key 'drum.diameter_m'");
  // A key already asked for is a known name, never a typo of another.
  drum.number("facets");
  EXPECT_EQ(message_of([&] { drum.number("facet"); }).find("facets"), std::string::npos);
  TableReader feed = top.table("feed");
  EXPECT_EQ(message_of([&] { feed.number("count"); }),
            "mill.toml:4: unknown table [feeed]; did you mean [feed]?\n"
            "mill.toml: missing table [feed] (needed for key 'feed.count')");
  EXPECT_EQ(message_of([&] { drum.fail_missing("length_m", "missing (required)"); }),
            "mill.toml:1: key 'drum.length_m': missing (required)");
  // finish() names every unknown key, each on its own line, with the names this reader asked for.
  toml::table r2 = millpbm::parse_toml("a_per_mn = 1\nalpah = 2\nzzz = 3\n", "c.toml");
  TableReader t2(&r2, "", "c.toml");
  (void)t2.has("a_per_min");
  (void)t2.has("alpha");
  EXPECT_EQ(message_of([&] { t2.finish(); }),
            "c.toml:1: unknown key 'a_per_mn'; did you mean 'a_per_min'?\n"
            "c.toml:2: unknown key 'alpah'; did you mean 'alpha'?\n"
            "c.toml:3: unknown key 'zzz'");
  EXPECT_EQ(message_of([&] { t2.only({"a_per_mn", "alpah", "zzz"}); }), "(no error)");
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

// toml++ 3.3 reaches TOML_UNREACHABLE (undefined behaviour) when it tests some non-ASCII
// characters for whitespace (found by the study fuzzer): those are refused before it parses, with
// the line; the same characters in comments and strings are read as before.
TEST(TomlReader, CharactersThatCrashTomlppAreRefusedWhereItWouldTestThemForWhitespace) {
  const auto message = [](const std::string& text) {
    try {
      (void)millpbm::parse_toml(text, "f.toml");
    } catch (const millpbm::InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_EQ(message("\xEF\xB9\xBF!ama ?ma\n"), "f.toml:1: not valid TOML: unexpected character U+FE7F (outside a "
                                                "string or comment, or after a line-ending backslash)");
  EXPECT_NE(message("a = 1\nb = 2\xC3\xA9\n").find("f.toml:2: not valid TOML: unexpected character U+00E9"),
            std::string::npos);
  EXPECT_NE(message("s = \"\"\"a \\\n  \xC3\xA9\"\"\"\n").find("U+00E9"), std::string::npos);
  // ... also after non-ASCII whitespace, which toml++ trims as well (U+00A0 here).
  EXPECT_NE(message("s = \"\"\"a \\\n \xC2\xA0\n \xC3\xA9\"\"\"\n").find("f.toml:3: not valid TOML: unexpected character U+00E9"),
            std::string::npos);
  // A quote glued to a bare value does not open a string for toml++ (it scans up to a terminator).
  EXPECT_NE(message("m = 0\"rn\xD2\x8A\"\n").find("f.toml:1: not valid TOML: unexpected character U+048A"),
            std::string::npos);
  // Comments, strings, literal and multi-line strings, a byte order mark: accepted.
  const toml::table t = millpbm::parse_toml(
      "\xEF\xBB\xBF# \xC2\xB5m, \xC3\xA9\na = \"\xC3\xA9\" # \xE3\x80\x80\nb = '\xC3\xA9'\n"
      "c = \"\"\"x\n\xC3\xA9\"\"\"\"\nd = '\'\'\xC3\xA9\'\'\'\n",
      "f.toml");
  EXPECT_EQ(t["a"].value<std::string>(), "\xC3\xA9");
  EXPECT_EQ(t["c"].value<std::string>(), "x\n\xC3\xA9\"");
  EXPECT_EQ(t["d"].value<std::string>(), "\xC3\xA9");
  const toml::table u = millpbm::parse_toml(
      "x = [ \"\xC3\xA9\", # \xC3\xA9\n  \"\xC3\xA9\" ]\ny = { a = \"\xC3\xA9\", b.\"\xC3\xA9\" = 1 }\n[\"\xC3\xA9\".z]\n", "f.toml");
  EXPECT_EQ(u["y"]["b"]["\xC3\xA9"].value<int>(), 1);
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
  EXPECT_EQ(parse_message("a = 1\nb = 1.5e3\xc2\xb5\n"), "f.toml:2: not valid TOML: unexpected character U+00B5 (outside a string or comment, or after a line-ending backslash)");
  EXPECT_EQ(parse_message("[breakage\xc2\xa7]\n"), "f.toml:1: not valid TOML: unexpected character U+00A7 (outside a string or comment, or after a line-ending backslash)");
  EXPECT_EQ(parse_message("s = \"\"\"\\\n\xc2\xa7\"\"\"\n"), "f.toml:2: not valid TOML: unexpected character U+00A7 (outside a string or comment, or after a line-ending backslash)");
  EXPECT_EQ(parse_message("s = \"\"\"\\\n  x\xc2\xa7\"\"\"\n"), "(accepted)");
  // A quote inside a bare value opens no string: what follows is still outside one.
  EXPECT_EQ(parse_message("a = [4'\xca\xa7" "000]\n"), "f.toml:1: not valid TOML: unexpected character U+02A7 (outside a string or comment, or after a line-ending backslash)");
  EXPECT_EQ(parse_message("[\"t \xc2\xb5\"]\nx.\"\xc2\xb5\" = { \"k\" = ['\xc2\xb0', \"\xc2\xb0\"] }\n"), "(accepted)");
}

}  // namespace
