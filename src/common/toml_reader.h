// One TOML reader for every file millpbm reads (case, mill, material, study): every message
// names the file, the line and the dotted key, and says what was expected, in one style:
//   lab_mill.toml:12: key 'drum.diameter_m': expected a positive number, found -0.1
// A table refuses keys it was not asked for (finish()), so a misspelt key never passes silently;
// a misspelt name is reported first, on its own line, with the nearest known name:
//   case.toml:7: unknown key 'a_per_mn' in [selection]; did you mean 'a_per_min'?
//   case.toml:5: missing key 'selection.a_per_min'
//   case.toml:5: unknown table [selecton]; did you mean [selection]?
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <set>
#include <string_view>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace millpbm {

// Parses TOML text; a syntax error becomes an InputError "file:line: not valid TOML: ...".
toml::table parse_toml(const std::string& text, const std::string& file);
// Reads and parses a file; "file: cannot open ..." when it cannot be read, also for a folder.
toml::table read_toml_file(const std::filesystem::path& path, std::string* text = nullptr);

// Edit distance of two names (optimal string alignment: insertions, deletions, substitutions and
// swaps of neighbours, each 1), comparing letters without regard to case.
std::size_t edit_distance(std::string_view a, std::string_view b);
// The name of `known` nearest to `typo`, or "" when none is close. Close: at most 1 edit for a
// name of up to 4 characters, 2 up to 8, 3 beyond (the length of the shorter of the two), so
// that one slip of the finger in a short key and two in a long one are found, and 'alpha' never
// suggests 'beta'; a name that differs only in case is always close. Ties go to the first in `known`.
std::string nearest_name(std::string_view typo, const std::vector<std::string>& known);
// "unknown key 'a_per_mn' in [selection]; did you mean 'a_per_min'?" (or without the suggestion,
// "in [selection]" left out at the top level); `table_name` is the dotted table ("" for the root).
std::string unknown_key_text(const std::string& key, const std::string& table_name, const std::string& suggestion);
// "unknown table [selecton]; did you mean [selection]?" (`dotted` the full name of the table).
std::string unknown_table_text(const std::string& dotted, const std::string& suggestion_dotted);

class TableReader {
 public:
  // `table` may be null (an optional table that is absent): then has() is false and every
  // required key is reported missing. `path_name` is the table's dotted name ("" for the root).
  TableReader(const toml::table* table, std::string path_name, std::string file);

  bool present() const { return table_ != nullptr; }
  bool has(const std::string& key) const {
    asked_->insert(key);
    return table_ && table_->contains(key);
  }
  const std::string& file() const { return file_; }
  std::string full(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }
  // The line of a key (or of the table when the key is absent); 0 when unknown.
  int line_of(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  // The error for a required key that is absent: "file:line: key 'table.key': <what>", after the
  // line naming a key or table of the file that looks like its misspelling, if there is one.
  [[noreturn]] void fail_missing(const std::string& key, const std::string& what) const;
  // "file:line: unknown key ...; did you mean ...?\n" for an unread key (or, for an absent table,
  // an unread table of the parent) within the edit distance of nearest_name() of `missing`;
  // "" when there is none.
  std::string typo_line(const std::string& missing) const;

  double number(const std::string& key);
  double positive(const std::string& key);
  double non_negative(const std::string& key);
  double number_or(const std::string& key, double fallback) { return has(key) ? number(key) : fallback; }
  double positive_or(const std::string& key, double fallback) { return has(key) ? positive(key) : fallback; }
  double non_negative_or(const std::string& key, double fallback) { return has(key) ? non_negative(key) : fallback; }
  // A whole number >= lowest.
  std::int64_t integer(const std::string& key, std::int64_t lowest = INT64_MIN);
  std::int64_t integer_or(const std::string& key, std::int64_t fallback, std::int64_t lowest = INT64_MIN) {
    return has(key) ? integer(key, lowest) : fallback;
  }
  // A whole number that fits an int (a count of facets, threads, bins): larger is refused, not wrapped.
  int small_integer(const std::string& key, std::int64_t lowest = INT32_MIN);
  int small_integer_or(const std::string& key, int fallback, std::int64_t lowest = INT32_MIN) {
    return has(key) ? small_integer(key, lowest) : fallback;
  }
  // A whole number >= 1.
  std::size_t count(const std::string& key) { return static_cast<std::size_t>(integer(key, 1)); }
  std::string text(const std::string& key);
  std::string text_or(const std::string& key, const std::string& fallback) { return has(key) ? text(key) : fallback; }
  bool flag(const std::string& key);
  bool flag_or(const std::string& key, bool fallback) { return has(key) ? flag(key) : fallback; }
  std::string choice(const std::string& key, std::initializer_list<const char*> allowed, const char* fallback);
  std::vector<double> numbers(const std::string& key);
  std::vector<std::vector<double>> matrix(const std::string& key);
  // The sub-table `key`, or a reader of an absent table when it is missing (present() false).
  // A key that is not a table is an error.
  TableReader table(const std::string& key);
  // The array of tables `key` ([[key]]); empty when absent.
  std::vector<TableReader> tables(const std::string& key);
  // Marks a key as read without reading it (a caller that inspects the node itself).
  const toml::node* node(const std::string& key);

  // Every key of the table must have been read: the first other one is refused as unknown, with the
  // nearest of the keys this reader asked for (read, or tested with has()) as the suggestion.
  void finish() const;
  // Refuses, first, every key of the table not among `known` (a table whose names are fixed
  // before any is read, as the top level of a case file), with the nearest known name.
  void only(const std::vector<std::string>& known) const;

  // Numbers in messages: 10 significant digits.
  static std::string format(double v);

 private:
  const toml::node* require(const std::string& key);
  static std::string type_name(const toml::node& node);
  std::vector<double> numbers_of(const toml::array& arr, const std::string& key, const std::string& what);

  [[noreturn]] void fail_unknown(const std::vector<std::string>& unknown, const std::vector<std::string>& known) const;
  std::string where(int line) const;

  const toml::table* table_;
  std::string name_, file_;
  std::set<std::string> used_;
  // Every key asked for (read or tested with has()), shared by copies: the names this table knows.
  std::shared_ptr<std::set<std::string>> asked_ = std::make_shared<std::set<std::string>>();
  // For an absent table read through table(): the parent table, the names the parent asked for
  // and this table's key in it, so that a misspelt table is found in the parent.
  const toml::table* parent_ = nullptr;
  std::shared_ptr<std::set<std::string>> parent_asked_;
  std::string key_;
};

}  // namespace millpbm
