// Writes a TOML tree as text, for the mill files a study builds (study_file.h). toml++ 3.3's own
// toml_formatter estimates an array's width from log10 of each float, which for a float below 1
// converts a negative number to size_t (undefined behaviour, caught by UBSan on `[0.001]`), so
// the structure (tables, arrays, inline tables, keys) is written here and toml++ prints only the
// scalars. The text reads back as the same tree, value for value and type for type.
#pragma once

#include <string>

#include <toml++/toml.h>

namespace millpbm::study {

// A whole document: the root's plain keys, then [tables] and [[arrays of tables]], keys in
// toml++'s (sorted) order.
std::string toml_document_text(const toml::table& root);

// One value as it appears after "key = ": scalars as toml++ prints them with no format flags
// (basic strings with escapes, decimal integers, shortest round-trip floats), arrays as
// "[ a, b ]", tables inline as "{ k = v }".
std::string toml_value_text(const toml::node& node);

}  // namespace millpbm::study
