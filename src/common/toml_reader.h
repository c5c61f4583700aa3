// One TOML reader for every file millpbm reads (case, mill, material, study): every message
// names the file, the line and the dotted key, and says what was expected, in one style:
//   lab_mill.toml:12: key 'drum.diameter_m': expected a positive number, found -0.1
// A table refuses keys it was not asked for (finish()), so a misspelt key never passes silently.
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <set>
#include <string>
#include <vector>

#include <toml++/toml.h>

namespace millpbm {

// Parses TOML text; a syntax error becomes an InputError "file:line: not valid TOML: ...".
toml::table parse_toml(const std::string& text, const std::string& file);
// Reads and parses a file; "file: cannot open ..." when it cannot be read, also for a folder.
toml::table read_toml_file(const std::filesystem::path& path, std::string* text = nullptr);

class TableReader {
 public:
  // `table` may be null (an optional table that is absent): then has() is false and every
  // required key is reported missing. `path_name` is the table's dotted name ("" for the root).
  TableReader(const toml::table* table, std::string path_name, std::string file);

  bool present() const { return table_ != nullptr; }
  bool has(const std::string& key) const { return table_ && table_->contains(key); }
  const std::string& file() const { return file_; }
  std::string full(const std::string& key) const { return name_.empty() ? key : name_ + "." + key; }
  // The line of a key (or of the table when the key is absent); 0 when unknown.
  int line_of(const std::string& key) const;

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;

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

  // Every key of the table must have been read.
  void finish() const;

  // Numbers in messages: 10 significant digits.
  static std::string format(double v);

 private:
  const toml::node* require(const std::string& key);
  static std::string type_name(const toml::node& node);
  std::vector<double> numbers_of(const toml::array& arr, const std::string& key, const std::string& what);

  const toml::table* table_;
  std::string name_, file_;
  std::set<std::string> used_;
};

}  // namespace millpbm
