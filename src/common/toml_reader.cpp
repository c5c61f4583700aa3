#include "src/common/toml_reader.h"

#include <cmath>
#include <fstream>
#include <sstream>

#include "src/common/input_error.h"

namespace millpbm {

namespace {

// toml++ 3.3 (Debian 12) reaches __builtin_unreachable() -- undefined behaviour -- when it tests a
// code point in U+00A1..U+0499 for whitespace (upstream issues #190 and #295, fixed after 3.3).
// That happens only where TOML allows no non-ASCII character at all (outside strings and
// comments), or after the line-ending backslash of a multi-line basic string. Both are refused
// here, before toml++ sees the text (found by fuzzing, tests/fuzz).
void refuse_what_toml_plus_plus_mishandles(const std::string& text, const std::string& file) {
  enum class State { kNormal, kComment, kBasic, kLiteral, kMultiBasic, kMultiLiteral } state = State::kNormal;
  int line = 1;
  auto fail = [&](const char* what) {
    throw InputError(file + ":" + std::to_string(line) + ": not valid TOML: " + what);
  };
  const std::size_t n = text.size();
  auto starts = [&](std::size_t i, const char* token) { return text.compare(i, std::char_traits<char>::length(token), token) == 0; };
  // A quote opens a string only where TOML has one: at the start of a line (a key), after '=' (a
  // value), '[' or ',' (an array element, a table name), '{' (an inline table) or '.' (a dotted
  // key). Elsewhere (4'x) it is part of a bare token, which toml++ scans as a whole.
  char last = '\n';  // the last character outside strings that is not a space or a tab
  auto string_may_start = [&] { return last == '\n' || last == '=' || last == '[' || last == ',' || last == '{' || last == '.'; };
  std::size_t i = text.compare(0, 3, "\xEF\xBB\xBF") == 0 ? 3 : 0;  // a UTF-8 byte-order mark
  for (; i < n; ++i) {
    const char c = text[i];
    if (c == '\n') ++line;
    switch (state) {
      case State::kNormal:
        if (c == '#') {
          state = State::kComment;
        } else if ((c == '"' || c == '\'') && string_may_start()) {
          const bool multi = starts(i, c == '"' ? "\"\"\"" : "'''");
          state = c == '"' ? (multi ? State::kMultiBasic : State::kBasic) : (multi ? State::kMultiLiteral : State::kLiteral);
          if (multi) i += 2;
        } else if (static_cast<unsigned char>(c) >= 0x80) {
          fail("a non-ASCII character outside a string or a comment");
        }
        if (c != ' ' && c != '\t' && c != '\r') last = c;
        break;
      case State::kComment:
        if (c == '\n') state = State::kNormal, last = '\n';
        break;
      case State::kBasic:
        if (c == '\\') ++i;
        else if (c == '"' || c == '\n') state = State::kNormal, last = c;
        break;
      case State::kLiteral:
        if (c == '\'' || c == '\n') state = State::kNormal, last = c;
        break;
      case State::kMultiBasic:
        if (c == '\\') {
          std::size_t j = i + 1;
          while (j < n && (text[j] == ' ' || text[j] == '\t')) ++j;
          if (j < n && (text[j] == '\n' || text[j] == '\r')) {  // a line-ending backslash
            while (j < n && (text[j] == ' ' || text[j] == '\t' || text[j] == '\n' || text[j] == '\r')) {
              if (text[j] == '\n') ++line;
              ++j;
            }
            if (j < n && static_cast<unsigned char>(text[j]) >= 0x80)
              fail("a line-ending backslash followed by a non-ASCII character (put an ASCII character first)");
            i = j - 1;
          } else {
            ++i;  // an escape
          }
        } else if (starts(i, "\"\"\"")) {
          i += 2;
          while (i + 1 < n && text[i + 1] == '"') ++i;  // up to two quotes may end the string
          state = State::kNormal, last = '"';
        }
        break;
      case State::kMultiLiteral:
        if (starts(i, "'''")) {
          i += 2;
          while (i + 1 < n && text[i + 1] == '\'') ++i;
          state = State::kNormal, last = '\'';
        }
        break;
    }
  }
}

}  // namespace

toml::table parse_toml(const std::string& text, const std::string& file) {
  refuse_what_toml_plus_plus_mishandles(text, file);
  try {
    return toml::parse(text, file);
  } catch (const toml::parse_error& e) {
    throw InputError(file + ":" + std::to_string(e.source().begin.line) + ": not valid TOML: " + std::string(e.description()));
  }
}

toml::table read_toml_file(const std::filesystem::path& path, std::string* text) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec))
    throw InputError(path.string() + ": is a folder, expected a TOML file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the file for reading");
  std::ostringstream buffer;
  buffer << in.rdbuf();
  std::string contents = buffer.str();
  toml::table table = parse_toml(contents, path.string());
  if (text) *text = std::move(contents);
  return table;
}

TableReader::TableReader(const toml::table* table, std::string path_name, std::string file)
    : table_(table), name_(std::move(path_name)), file_(std::move(file)) {}

int TableReader::line_of(const std::string& key) const {
  const toml::node* node = table_ ? table_->get(key) : nullptr;
  return static_cast<int>(node ? node->source().begin.line : (table_ ? table_->source().begin.line : 0));
}

void TableReader::fail(const std::string& key, const std::string& what) const {
  std::string where = file_;
  const int line = line_of(key);
  if (line > 0) where += ":" + std::to_string(line);  // 0: the value came from --params or a study
  throw InputError(where + ": key '" + full(key) + "': " + what);
}

double TableReader::number(const std::string& key) {
  const toml::node* node = require(key);
  std::optional<double> v = node->value<double>();
  if (!v || node->is_boolean()) fail(key, "expected a number, found " + type_name(*node));
  if (!std::isfinite(*v)) fail(key, "expected a finite number, found " + format(*v));
  return *v;
}

double TableReader::positive(const std::string& key) {
  const double v = number(key);
  if (!(v > 0.0)) fail(key, "expected a positive number, found " + format(v));
  return v;
}

double TableReader::non_negative(const std::string& key) {
  const double v = number(key);
  if (v < 0.0) fail(key, "expected a number >= 0, found " + format(v));
  return v;
}

std::int64_t TableReader::integer(const std::string& key, std::int64_t lowest) {
  const toml::node* node = require(key);
  std::optional<std::int64_t> v = node->value_exact<std::int64_t>();
  if (!v) fail(key, "expected a whole number, found " + type_name(*node));
  if (*v < lowest) fail(key, "expected a whole number >= " + std::to_string(lowest) + ", found " + std::to_string(*v));
  return *v;
}

int TableReader::small_integer(const std::string& key, std::int64_t lowest) {
  const std::int64_t v = integer(key, lowest);
  if (v > INT32_MAX) fail(key, "expected a whole number of at most " + std::to_string(INT32_MAX) + ", found " + std::to_string(v));
  return static_cast<int>(v);
}

std::string TableReader::text(const std::string& key) {
  const toml::node* node = require(key);
  std::optional<std::string> v = node->value_exact<std::string>();
  if (!v) fail(key, "expected a string, found " + type_name(*node));
  return *v;
}

bool TableReader::flag(const std::string& key) {
  const toml::node* node = require(key);
  std::optional<bool> v = node->value_exact<bool>();
  if (!v) fail(key, "expected true or false, found " + type_name(*node));
  return *v;
}

std::string TableReader::choice(const std::string& key, std::initializer_list<const char*> allowed, const char* fallback) {
  if (!has(key)) return fallback;
  std::string v = text(key);
  std::string list;
  for (const char* a : allowed) {
    if (v == a) return v;
    list += std::string(list.empty() ? "" : ", ") + a;
  }
  fail(key, "expected one of " + list + ", found '" + v + "'");
}

std::vector<double> TableReader::numbers(const std::string& key) {
  const toml::node* node = require(key);
  const toml::array* arr = node->as_array();
  if (!arr) fail(key, "expected an array of numbers, found " + type_name(*node));
  return numbers_of(*arr, key, "");
}

std::vector<std::vector<double>> TableReader::matrix(const std::string& key) {
  const toml::node* node = require(key);
  const toml::array* arr = node->as_array();
  if (!arr) fail(key, "expected an array of arrays of numbers, found " + type_name(*node));
  std::vector<std::vector<double>> rows;
  for (std::size_t r = 0; r < arr->size(); ++r) {
    const toml::array* row = (*arr)[r].as_array();
    if (!row) fail(key, "row " + std::to_string(r + 1) + " is not an array");
    rows.push_back(numbers_of(*row, key, "row " + std::to_string(r + 1) + ": "));
  }
  return rows;
}

TableReader TableReader::table(const std::string& key) {
  if (!has(key)) return TableReader(nullptr, full(key), file_);
  const toml::node* n = require(key);
  if (!n->is_table()) fail(key, "expected a table [" + full(key) + "], found " + type_name(*n));
  return TableReader(n->as_table(), full(key), file_);
}

std::vector<TableReader> TableReader::tables(const std::string& key) {
  std::vector<TableReader> out;
  if (!has(key)) return out;
  const toml::node* n = require(key);
  const toml::array* arr = n->as_array();
  if (!arr) fail(key, "expected an array of tables [[" + full(key) + "]], found " + type_name(*n));
  for (std::size_t i = 0; i < arr->size(); ++i) {
    const toml::table* t = (*arr)[i].as_table();
    if (!t) fail(key, "element " + std::to_string(i + 1) + " is " + type_name((*arr)[i]) + ", expected a table");
    out.emplace_back(t, full(key) + "[" + std::to_string(i + 1) + "]", file_);
  }
  return out;
}

const toml::node* TableReader::node(const std::string& key) { return require(key); }

void TableReader::finish() const {
  if (!table_) return;
  for (const auto& [key, node] : *table_)
    if (!used_.count(std::string(key.str()))) {
      const auto line = node.source().begin.line;
      throw InputError(file_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": unknown key '" +
                       full(std::string(key.str())) + "'");
    }
}

std::string TableReader::format(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

const toml::node* TableReader::require(const std::string& key) {
  if (!table_) throw InputError(file_ + ": missing table [" + name_ + "] (needed for key '" + full(key) + "')");
  const toml::node* node = table_->get(key);
  if (!node) {
    const auto line = table_->source().begin.line;
    throw InputError(file_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": missing key '" + full(key) + "'");
  }
  used_.insert(key);
  return node;
}

std::string TableReader::type_name(const toml::node& node) {
  switch (node.type()) {
    case toml::node_type::string: return "a string";
    case toml::node_type::boolean: return "a boolean";
    case toml::node_type::array: return "an array";
    case toml::node_type::table: return "a table";
    case toml::node_type::integer: return "an integer";
    case toml::node_type::floating_point: return "a number";
    default: return "a date or time";
  }
}

std::vector<double> TableReader::numbers_of(const toml::array& arr, const std::string& key, const std::string& what) {
  std::vector<double> out;
  for (std::size_t i = 0; i < arr.size(); ++i) {
    std::optional<double> v = arr[i].value<double>();
    if (!v || arr[i].is_boolean()) fail(key, what + "element " + std::to_string(i + 1) + " is " + type_name(arr[i]) + ", expected a number");
    if (!std::isfinite(*v)) fail(key, what + "element " + std::to_string(i + 1) + " is not finite");
    out.push_back(*v);
  }
  return out;
}

}  // namespace millpbm
