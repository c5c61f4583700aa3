#include "app/study/toml_writer.h"

#include <sstream>

namespace millpbm::study {
namespace {

// A key bare when TOML allows it (A-Z a-z 0-9 _ -), else a quoted basic string.
std::string key_text(std::string_view key) {
  bool bare = !key.empty();
  for (char c : key)
    bare = bare && ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '-');
  if (bare) return std::string(key);
  std::ostringstream os;
  os << toml::toml_formatter(toml::value<std::string>(std::string(key)), toml::format_flags::none);
  return os.str();
}

bool is_table_array(const toml::node& node) {
  const toml::array* arr = node.as_array();
  return arr && !arr->empty() && arr->is_array_of_tables();
}

void write_value(std::ostringstream& os, const toml::node& node) {
  if (const toml::array* arr = node.as_array()) {
    os << "[";
    for (std::size_t i = 0; i < arr->size(); ++i) {
      os << (i ? ", " : " ");
      write_value(os, (*arr)[i]);
    }
    os << (arr->empty() ? "]" : " ]");
  } else if (const toml::table* t = node.as_table()) {
    os << "{";
    bool first = true;
    for (const auto& [k, v] : *t) {
      os << (first ? " " : ", ") << key_text(k.str()) << " = ";
      write_value(os, v);
      first = false;
    }
    os << (first ? "}" : " }");
  } else {
    node.visit([&](const auto& v) {
      if constexpr (toml::is_value<decltype(v)>) os << toml::toml_formatter(v, toml::format_flags::none);
    });
  }
}

// The plain keys of `table`, then its sub-tables and arrays of tables under their full headers.
void write_table(std::ostringstream& os, const toml::table& table, const std::string& path) {
  for (const auto& [k, v] : table)
    if (!v.is_table() && !is_table_array(v)) {
      os << key_text(k.str()) << " = ";
      write_value(os, v);
      os << "\n";
    }
  for (const auto& [k, v] : table) {
    const std::string sub = path.empty() ? key_text(k.str()) : path + "." + key_text(k.str());
    if (const toml::table* t = v.as_table()) {
      os << "\n[" << sub << "]\n";
      write_table(os, *t, sub);
    } else if (is_table_array(v)) {
      for (const toml::node& elem : *v.as_array()) {
        os << "\n[[" << sub << "]]\n";
        write_table(os, *elem.as_table(), sub);
      }
    }
  }
}

}  // namespace

std::string toml_document_text(const toml::table& root) {
  std::ostringstream os;
  write_table(os, root, "");
  return os.str();
}

std::string toml_value_text(const toml::node& node) {
  std::ostringstream os;
  write_value(os, node);
  return os.str();
}

}  // namespace millpbm::study
