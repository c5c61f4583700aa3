#include "src/common/toml_reader.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <utility>
#include <fstream>
#include <sstream>

#include "src/common/input_error.h"

namespace millpbm {
namespace {

// toml++ 3.3's is_non_ascii_horizontal_whitespace() reaches TOML_UNREACHABLE (undefined
// behaviour, found by the study fuzzer, tests/fuzz) for a code point in three of its lookup
// blocks other than the one whitespace each holds: U+00A1..U+0499, U+2E6E..U+3267 (but U+3000)
// and U+FBC6..U+FEFE. The parser asks it only where whitespace may stand: outside strings and
// comments (where any non-ASCII character is invalid TOML anyway) and, inside a multi-line basic
// string, after a line-ending backslash. unsafe_codepoint() finds such a code point in such a
// place before toml++ sees the text, so that it is refused with a message instead.
bool reaches_toml_unreachable(char32_t c) {
  if (c < 0xA0 || c > 0xFEFF || c == 0xA0 || c == 0x3000 || c == 0xFEFF) return false;
  const auto block = (static_cast<std::uint64_t>(c) - 0xA0u) / 0x3FAu;
  return block == 0 || block == 11 || block == 63;
}

// toml++'s non-ASCII whitespace (is_non_ascii_horizontal_whitespace and the line separators).
bool non_ascii_whitespace(char32_t c) {
  return c == 0xA0 || c == 0x1680 || c == 0x180E || (c >= 0x2000 && c <= 0x200B) || c == 0x2028 || c == 0x2029 ||
         c == 0x202F || c == 0x205F || c == 0x2060 || c == 0x3000 || c == 0xFEFF;
}

// The code point of the UTF-8 sequence at text[i] (0 when it is not one: toml++ refuses that).
char32_t decode_utf8(const std::string& text, std::size_t i, std::size_t* length) {
  const auto byte = [&](std::size_t k) { return static_cast<unsigned char>(k < text.size() ? text[k] : 0); };
  const unsigned char b0 = byte(i);
  std::size_t n = b0 >= 0xF0 ? 4 : b0 >= 0xE0 ? 3 : b0 >= 0xC0 ? 2 : 1;
  char32_t c = n == 4 ? (b0 & 0x07u) : n == 3 ? (b0 & 0x0Fu) : n == 2 ? (b0 & 0x1Fu) : 0;
  for (std::size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0u) != 0x80u) {
      n = k;
      c = 0;
      break;
    }
    c = (c << 6) | (byte(i + k) & 0x3Fu);
  }
  *length = n;
  return c;
}

// The 1-based line and the code point of the first such character, or {0, 0}.
std::pair<int, char32_t> unsafe_codepoint(const std::string& text) {
  enum class In { code, comment, basic, literal, ml_basic, ml_literal, ml_trim };
  In in = In::code;
  int line = 1;
  // Where a quote opens a string for toml++: anywhere in a key (a."b"), but in a value only at
  // its start; glued to a bare value (0"x) it is part of what toml++ scans up to a value
  // terminator, testing each character for whitespace. `nest` holds the open [ and { of values.
  bool in_value = false;
  char prev = '\n';  // the last character of code that is not a space or tab
  std::string nest;
  std::size_t i = 0;
  if (text.rfind("\xEF\xBB\xBF", 0) == 0) i = 3;  // a byte order mark, which toml++ skips
  const auto at = [&](std::size_t k, const char* s) { return text.compare(k, std::strlen(s), s) == 0; };
  while (i < text.size()) {
    const char ch = text[i];
    if (static_cast<unsigned char>(ch) >= 0x80) {
      std::size_t n = 1;
      const char32_t c = decode_utf8(text, i, &n);
      if ((in == In::code || in == In::ml_trim) && reaches_toml_unreachable(c)) return {line, c};
      // toml++ trims the whitespace it knows beyond ASCII too (U+00A0, U+2000..., U+3000, ...).
      if (in == In::ml_trim && !non_ascii_whitespace(c)) in = In::ml_basic;
      i += n;
      continue;
    }
    if (ch == '\n') ++line;
    std::size_t n = 1;
    switch (in) {
      case In::code: {
        const bool opens = !in_value || prev == '=' || prev == '[' || prev == ',';
        if (ch == '#') {
          in = In::comment;
        } else if ((ch == '"' || ch == '\'') && opens) {
          const bool multi = at(i, ch == '"' ? "\"\"\"" : "'''");
          in = ch == '"' ? (multi ? In::ml_basic : In::basic) : (multi ? In::ml_literal : In::literal);
          n = multi ? 3 : 1;
        } else if (ch == '=') {
          in_value = true;
        } else if (ch == '{' && in_value) {
          nest += '{';
          in_value = false;
        } else if (ch == '[' && in_value) {
          nest += '[';
        } else if ((ch == ']' || ch == '}') && !nest.empty()) {
          nest.pop_back();
          in_value = true;
        } else if (ch == ',' && !nest.empty()) {
          in_value = nest.back() == '[';
        } else if (ch == '\n' && nest.empty()) {
          in_value = false;
        }
        if (ch != ' ' && ch != '\t' && ch != '\r' && ch != '#' && !(ch == '\n' && !nest.empty())) prev = ch;
        break;
      }
      case In::comment:
        if (ch == '\n') {
          in = In::code;
          if (nest.empty()) in_value = false, prev = '\n';  // in an array, a line break is a space
        }
        break;
      case In::basic:
        if (ch == '\\') n = 2;
        else if (ch == '"' || ch == '\n') in = In::code, prev = '"';
        break;
      case In::literal:
        if (ch == '\'' || ch == '\n') in = In::code, prev = '"';
        break;
      case In::ml_basic:
      case In::ml_trim:
        if (ch == '\\') {
          // A backslash then whitespace up to the end of the line: toml++ skips the whitespace
          // that follows, newlines included, and tests the first other character.
          // toml++ also tests the character right after a backslash.
          std::size_t k = i + 1;
          while (k < text.size() && (text[k] == ' ' || text[k] == '\t')) ++k;
          if (k < text.size() && (text[k] == '\n' || text[k] == '\r')) {
            in = In::ml_trim;
          } else if (i + 1 < text.size() && static_cast<unsigned char>(text[i + 1]) >= 0x80) {
            const char32_t c = decode_utf8(text, i + 1, &n);
            if (reaches_toml_unreachable(c)) return {line, c};
            n += 1;
            in = In::ml_basic;
          } else {
            n = 2;
            in = In::ml_basic;
          }
        } else if (at(i, "\"\"\"")) {
          n = 3;
          while (n < 5 && i + n < text.size() && text[i + n] == '"') ++n;  // """" ends with a quote
          in = In::code;
          prev = '"';
        } else if (in == In::ml_trim && ch != ' ' && ch != '\t' && ch != '\n' && ch != '\r') {
          in = In::ml_basic;
        }
        break;
      case In::ml_literal:
        if (at(i, "'''")) {
          n = 3;
          while (n < 5 && i + n < text.size() && text[i + n] == '\'') ++n;
          in = In::code;
          prev = '"';
        }
        break;
    }
    for (std::size_t k = 1; k < n && i + k < text.size(); ++k)
      if (text[i + k] == '\n') ++line;
    i += n;
  }
  return {0, 0};
}

}  // namespace

std::size_t edit_distance(std::string_view a, std::string_view b) {
  const auto lower = [](char c) { return static_cast<char>(std::tolower(static_cast<unsigned char>(c))); };
  const std::size_t n = a.size(), m = b.size();
  // d[i][j]: the distance of a[0, i) and b[0, j); three rows suffice for the swap of neighbours.
  std::vector<std::size_t> prev2(m + 1), prev(m + 1), row(m + 1);
  for (std::size_t j = 0; j <= m; ++j) prev[j] = j;
  for (std::size_t i = 1; i <= n; ++i) {
    row[0] = i;
    for (std::size_t j = 1; j <= m; ++j) {
      const bool same = lower(a[i - 1]) == lower(b[j - 1]);
      row[j] = std::min({prev[j] + 1, row[j - 1] + 1, prev[j - 1] + (same ? 0 : 1)});
      if (i > 1 && j > 1 && lower(a[i - 1]) == lower(b[j - 2]) && lower(a[i - 2]) == lower(b[j - 1]))
        row[j] = std::min(row[j], prev2[j - 2] + 1);
    }
    std::swap(prev2, prev);
    std::swap(prev, row);
  }
  return prev[m];
}

std::string nearest_name(std::string_view typo, const std::vector<std::string>& known) {
  std::string best;
  std::size_t best_d = SIZE_MAX;
  for (const std::string& k : known) {
    if (k == typo) continue;
    const std::size_t shorter = std::min(k.size(), typo.size());
    const std::size_t limit = shorter <= 4 ? 1 : shorter <= 8 ? 2 : 3;
    const std::size_t d = edit_distance(typo, k);
    if (d <= limit && d < best_d) best = k, best_d = d;
  }
  return best;
}

std::string unknown_key_text(const std::string& key, const std::string& table_name, const std::string& suggestion) {
  std::string s = "unknown key '" + key + "'";
  if (!table_name.empty()) s += " in [" + table_name + "]";
  if (!suggestion.empty()) s += "; did you mean '" + suggestion + "'?";
  return s;
}

std::string unknown_table_text(const std::string& dotted, const std::string& suggestion_dotted) {
  std::string s = "unknown table [" + dotted + "]";
  if (!suggestion_dotted.empty()) s += "; did you mean [" + suggestion_dotted + "]?";
  return s;
}

toml::table parse_toml(const std::string& text, const std::string& file) {
  if (const auto [line, c] = unsafe_codepoint(text); line > 0) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "U+%04X", static_cast<unsigned>(c));
    throw InputError(file + ":" + std::to_string(line) + ": not valid TOML: unexpected character " + hex +
                     " (outside a string or comment, or after a line-ending backslash)");
  }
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
  if (!has(key)) {
    TableReader absent(nullptr, full(key), file_);
    absent.parent_ = table_;
    absent.parent_asked_ = asked_;
    absent.key_ = key;
    return absent;
  }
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

std::string TableReader::where(int line) const {
  return file_ + (line > 0 ? ":" + std::to_string(line) : std::string()) + ": ";
}

std::string TableReader::typo_line(const std::string& missing) const {
  const toml::table* in = table_ ? table_ : parent_;
  const std::set<std::string>* asked = table_ ? asked_.get() : parent_asked_.get();
  const std::string& wanted = table_ ? missing : key_;
  if (!in || !asked) return "";
  // The dotted name of the table `in`: this one, or the parent of this absent one.
  const std::string in_name =
      table_ ? name_ : (name_.size() > key_.size() ? name_.substr(0, name_.size() - key_.size() - 1) : std::string());
  for (const auto& [key, node] : *in) {
    const std::string k(key.str());
    if ((table_ && used_.count(k)) || asked->count(k) || nearest_name(k, {wanted}).empty()) continue;
    const std::string dotted = in_name.empty() ? k : in_name + "." + k;
    const std::string wanted_dotted = in_name.empty() ? wanted : in_name + "." + wanted;
    return where(static_cast<int>(node.source().begin.line)) +
           (node.is_table() ? unknown_table_text(dotted, wanted_dotted) : unknown_key_text(k, in_name, wanted)) + "\n";
  }
  return "";
}

void TableReader::fail_missing(const std::string& key, const std::string& what) const {
  const std::string typo = typo_line(key);
  try {
    fail(key, what);
  } catch (const InputError& e) {
    throw InputError(typo + e.what());
  }
}

void TableReader::fail_unknown(const std::vector<std::string>& unknown, const std::vector<std::string>& known) const {
  std::vector<std::pair<int, std::string>> lines;  // in the file's order (toml++ sorts the keys)
  for (const auto& [k, node] : *table_) {
    const std::string name(k.str());
    if (std::find(unknown.begin(), unknown.end(), name) == unknown.end()) continue;
    const std::string suggestion = nearest_name(name, known);
    const int line = static_cast<int>(node.source().begin.line);
    lines.emplace_back(line, where(line) + (node.is_table() ? unknown_table_text(full(name), suggestion.empty() ? "" : full(suggestion))
                                                            : unknown_key_text(name, name_, suggestion)));
  }
  std::stable_sort(lines.begin(), lines.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::string text;
  for (const auto& [line, what] : lines) text += (text.empty() ? "" : "\n") + what;
  throw InputError(text);
}

void TableReader::finish() const {
  if (!table_) return;
  std::vector<std::string> unknown;
  for (const auto& [key, node] : *table_)
    if (!used_.count(std::string(key.str()))) unknown.emplace_back(key.str());
  if (unknown.empty()) return;
  std::vector<std::string> known(used_.begin(), used_.end());
  for (const std::string& k : *asked_)
    if (!used_.count(k) && std::find(unknown.begin(), unknown.end(), k) == unknown.end()) known.push_back(k);
  fail_unknown(unknown, known);
}

void TableReader::only(const std::vector<std::string>& known) const {
  if (!table_) return;
  std::vector<std::string> unknown;
  for (const auto& [key, node] : *table_)
    if (std::find(known.begin(), known.end(), std::string(key.str())) == known.end()) unknown.emplace_back(key.str());
  if (!unknown.empty()) fail_unknown(unknown, known);
}

std::string TableReader::format(double v) {
  std::ostringstream s;
  s.precision(10);
  s << v;
  return s.str();
}

const toml::node* TableReader::require(const std::string& key) {
  asked_->insert(key);
  if (!table_)
    throw InputError(typo_line(key) + file_ + ": missing table [" + name_ + "] (needed for key '" + full(key) + "')");
  const toml::node* node = table_->get(key);
  if (!node) throw InputError(typo_line(key) + where(static_cast<int>(table_->source().begin.line)) + "missing key '" + full(key) + "'");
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
