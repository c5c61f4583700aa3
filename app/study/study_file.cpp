#include "app/study/study_file.h"

#include <algorithm>
#include <fstream>
#include <iterator>
#include <sstream>
#include <stdexcept>

#include "dem/mill_config.h"
#include "src/common/input_error.h"
#include "src/common/output_set.h"
#include "src/common/toml_reader.h"
#include "app/study/toml_writer.h"

namespace millpbm::study {
namespace fs = std::filesystem;

namespace {

std::vector<std::string_view> split_dotted(std::string_view dotted) {
  std::vector<std::string_view> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t dot = dotted.find('.', start);
    parts.push_back(dotted.substr(start, dot == std::string_view::npos ? std::string_view::npos : dot - start));
    if (dot == std::string_view::npos) return parts;
    start = dot + 1;
  }
}

// "study.toml:7: " (or "study.toml: " without a line), the start of every message.
std::string where(const std::string& file, int line) {
  std::string s = file;
  if (line > 0) s.append(":").append(std::to_string(line));
  return s.append(": ");
}

[[noreturn]] void fail(const std::string& file, int line, const std::string& key, const std::string& what) {
  throw InputError(where(file, line) + "key '" + key + "': " + what);
}

int line_of(const toml::node& node) { return static_cast<int>(node.source().begin.line); }

// The mill-file key nearest to `dotted` (nearest_name), a "*" of the format standing for the
// name `dotted` has there ("materials.steel.densty_kg_m3" -> "materials.steel.density_kg_m3"); "" when none is close.
std::string nearest_mill_file_key(const std::string& dotted) {
  const std::vector<std::string_view> parts = split_dotted(dotted);
  std::vector<std::string> known;
  for (const std::string& pattern : dem::mill_file_keys()) {
    const std::vector<std::string_view> want = split_dotted(pattern);
    std::string k;
    for (std::size_t i = 0; i < want.size(); ++i) {
      if (i > 0) k += '.';
      k += want[i] == "*" && i < parts.size() ? std::string(parts[i]) : std::string(want[i]);
    }
    known.push_back(k);
  }
  return nearest_name(dotted, known);
}

// The entries of a study table ([set] or [vary]) in the file's order (toml++ keeps them sorted by
// key). Each key is a quoted dotted mill-file key; an unquoted dotted key (`run.record_s = 0.5`)
// makes a sub-table in TOML and is refused with the quoted form as the hint.
std::vector<std::pair<std::string, const toml::node*>> entries_in_file_order(const toml::table& table,
                                                                             const std::string& table_name,
                                                                             const std::string& file) {
  std::vector<std::pair<std::string, const toml::node*>> out;
  for (const auto& [key, node] : table) {
    const std::string k(key.str());
    if (node.is_table())
      fail(file, line_of(node), table_name + "." + k,
           "expected a quoted dotted mill-file key with a value, e.g. \"" + k + ".key\" = ... (an unquoted "
           "dotted key makes a table)");
    if (!is_mill_file_key(k)) {
      const std::string near = nearest_mill_file_key(k);
      fail(file, line_of(node), k,
           "not a key of the mill file format" + (near.empty() ? std::string(" (see dem/README.md)") : "; did you mean '" + near + "'?"));
    }
    out.emplace_back(k, &node);
  }
  std::stable_sort(out.begin(), out.end(),
                   [](const auto& a, const auto& b) { return line_of(*a.second) < line_of(*b.second); });
  return out;
}

// Sets `key` (already checked by is_mill_file_key) in the mill tree to a copy of `value`, keeping its
// TOML type. Intermediate tables that the base mill lacks are created: by the key check they are
// tables of the mill format ([drum.lifters], [spectra], [materials.NAME], ...).
void apply(toml::table& mill, const std::string& key, const toml::node& value, const std::string& study_file,
           int line) {
  const std::vector<std::string_view> parts = split_dotted(key);
  toml::table* table = &mill;
  std::string prefix;
  for (std::size_t i = 0; i + 1 < parts.size(); ++i) {
    if (i > 0) prefix += '.';  // appended: GCC 12 warns falsely (-Wrestrict) on "." + std::string
    prefix += parts[i];
    toml::node* child = table->get(parts[i]);
    if (!child) child = &table->insert_or_assign(parts[i], toml::table{}).first->second;
    if (!child->is_table())
      fail(study_file, line, key, "the base mill file has '" + prefix + "' as a value, not as the table [" + prefix + "]");
    table = child->as_table();
  }
  value.visit([&](const auto& v) { table->insert_or_assign(parts.back(), v); });
}

// The study's line for a key named in a mill-reader message: the override of that key, or of a key
// inside that table ("balls" for "expected exactly one of count or filling_J").
int override_line(const std::vector<const Override*>& applied, const std::string& key) {
  for (const Override* o : applied)
    if (o->key == key) return o->line;
  for (const Override* o : applied)
    if (o->key.rfind(key + ".", 0) == 0) return o->line;
  return 0;
}

std::string describe(const StudyVariant& v) {
  std::string s = "variant " + std::to_string(v.index);
  if (v.overrides.empty()) return s;
  s += " (";
  for (std::size_t i = 0; i < v.overrides.size(); ++i)
    s.append(i ? ", " : "").append(v.overrides[i].key).append(" = ").append(v.overrides[i].value_text);
  return s + ")";
}

// Validates a variant's mill text with the mill reader. Its message names the variant's text
// ("variant_2/mill.toml:14: key 'balls.diameter_m': ..."); the line of that text means nothing to
// the user, so the message is rebuilt to name the study file, the line of the override, the variant
// and the key.
void validate_variant(const StudyVariant& variant, const std::vector<const Override*>& applied,
                      const StudyDefinition& study) {
  const std::string name = "variant_" + std::to_string(variant.index) + "/mill.toml";
  try {
    (void)dem::parse_mill_config(variant.mill_toml, name);
  } catch (const InputError& e) {
    std::string what = e.what();
    if (what.rfind(name, 0) == 0) {
      std::size_t pos = name.size();
      if (pos < what.size() && what[pos] == ':') {
        std::size_t digits = pos + 1;
        while (digits < what.size() && what[digits] >= '0' && what[digits] <= '9') ++digits;
        if (digits > pos + 1 && digits < what.size() && what[digits] == ':') pos = digits;
      }
      what = what.substr(std::min(what.size(), pos + 1));
      if (!what.empty() && what[0] == ' ') what.erase(0, 1);
    }
    // The text was written a moment ago (toml_writer.h): if the parser refuses it, the writer is
    // wrong. (Only the message's start tells: a key may contain any text.)
    if (what.rfind("not valid TOML: ", 0) == 0)
      throw std::logic_error("study: the mill text written for " + describe(variant) + " is not valid TOML: " + what);
    int line = 0;
    const std::size_t k = what.find("key '");
    if (k != std::string::npos) {
      const std::size_t end = what.find('\'', k + 5);
      if (end != std::string::npos) line = override_line(applied, what.substr(k + 5, end - k - 5));
    }
    std::string origin;
    if (line == 0) origin.append("the mill file ").append(study.mill_path.filename().string()).append(" as changed: ");
    throw InputError(where(study.source_path, line) + describe(variant) + ": " + origin + what);
  }
}

fs::path resolve(const fs::path& study_path, TableReader& top, const std::string& key) {
  const std::string given = top.text(key);
  if (given.empty()) top.fail(key, "expected a file name, found an empty string");
  fs::path p(given);
  if (p.is_relative()) p = study_path.parent_path() / p;
  std::error_code ec;
  if (!fs::exists(p, ec))
    top.fail(key, "file '" + p.string() + "' not found (the path is relative to the study file)");
  if (!fs::is_regular_file(p, ec)) top.fail(key, "'" + p.string() + "' is not a file");
  return p;
}

}  // namespace

std::string StudyVariant::parameter_column() const {
  std::string s;
  for (std::size_t i = 0; i < overrides.size(); ++i) s.append(i ? ";" : "").append(overrides[i].key);
  return s;
}

std::string StudyVariant::value_column() const {
  std::string s;
  for (std::size_t i = 0; i < overrides.size(); ++i) s.append(i ? ";" : "").append(overrides[i].value_text);
  return s;
}

bool is_mill_file_key(std::string_view dotted) {
  const std::vector<std::string_view> parts = split_dotted(dotted);
  for (const std::string& pattern : dem::mill_file_keys()) {
    const std::vector<std::string_view> want = split_dotted(pattern);
    if (want.size() != parts.size()) continue;
    bool match = true;
    for (std::size_t i = 0; i < want.size() && match; ++i)
      match = want[i] == "*" ? !parts[i].empty() : want[i] == parts[i];
    if (match) return true;
  }
  return false;
}

StudyDefinition read_study_file(const fs::path& path) {
  std::string text;
  (void)read_toml_file(path, &text);
  return parse_study(text, path);
}

StudyDefinition parse_study(const std::string& text, const fs::path& path) {
  const std::string file = path.string();
  toml::table root = parse_toml(text, file);  // not const: [evolution] is moved out below
  TableReader top(&root, "", file);
  StudyDefinition study;
  study.source_path = file;
  study.mill_path = resolve(path, top, "mill");
  study.material_path = resolve(path, top, "material");

  toml::table base;
  try {
    base = read_toml_file(study.mill_path);
  } catch (const InputError& e) {
    top.fail("mill", std::string("the base mill file is refused: ") + e.what());
  }

  std::vector<std::pair<std::string, const toml::node*>> set_entries, vary_entries;
  if (top.table("set").present()) set_entries = entries_in_file_order(*root["set"].as_table(), "set", file);
  if (top.table("vary").present()) vary_entries = entries_in_file_order(*root["vary"].as_table(), "vary", file);
  if (top.has("evolution")) {
    // [evolution] is read and checked by read_evolution (evolution.h), with the evolution itself.
    if (!top.table("evolution").present()) top.fail("evolution", "expected a table [evolution]");
    // Moved, not copied: toml++ keeps a node's source position (its line, for messages) only on a move.
    study.evolution = std::move(*root["evolution"].as_table());
  }
  top.finish();  // mill, material, [set], [vary], [evolution] and nothing else

  for (const auto& [key, node] : set_entries) study.set.push_back({key, toml_value_text(*node), line_of(*node)});

  // [vary]: arrays of one value per variant, all of one length.
  std::size_t count = 1;
  for (std::size_t i = 0; i < vary_entries.size(); ++i) {
    const auto& [key, node] = vary_entries[i];
    const toml::array* values = node->as_array();
    if (!values)
      fail(file, line_of(*node), key, "expected an array of values, one per variant, e.g. [0.004, 0.006]");
    if (values->empty()) fail(file, line_of(*node), key, "expected at least one value");
    if (values->size() > kMaxVariants)
      fail(file, line_of(*node), key,
           "expected at most " + std::to_string(kMaxVariants) + " values, found " + std::to_string(values->size()));
    if (i > 0 && values->size() != count)
      fail(file, line_of(*node), key,
           "expected as many values as '" + vary_entries[0].first + "' (zipped keys vary together): '" +
               vary_entries[0].first + "' has " + std::to_string(count) + ", '" + key + "' has " +
               std::to_string(values->size()));
    count = values->size();
    for (const auto& [set_key, set_node] : set_entries)
      if (set_key == key)
        fail(file, line_of(*node), key, "given in both [set] (line " + std::to_string(line_of(*set_node)) + ") and [vary]");
    study.varied_keys.push_back(key);
  }

  for (std::size_t v = 0; v < count; ++v) {
    StudyVariant variant;
    variant.index = static_cast<int>(v + 1);
    toml::table mill = base;
    std::vector<const Override*> applied;
    for (std::size_t i = 0; i < set_entries.size(); ++i) {
      apply(mill, set_entries[i].first, *set_entries[i].second, file, study.set[i].line);
      applied.push_back(&study.set[i]);
    }
    for (const auto& [key, node] : vary_entries) {
      const toml::node& value = *node->as_array()->get(v);
      apply(mill, key, value, file, line_of(*node));
      variant.overrides.push_back({key, toml_value_text(value), line_of(*node)});
    }
    for (const Override& o : variant.overrides) applied.push_back(&o);
    std::ostringstream os;
    std::string title = describe(variant);
    for (char& c : title)  // a key may hold any character ("materials.\n.x"): none may end the comment
      if (static_cast<unsigned char>(c) < 0x20 || c == 0x7F) c = '?';
    os << "# millpbm study, " << title << "\n"
       << "# The base mill file with the study's [set] and [vary] applied (its comments are not kept).\n"
       << toml_document_text(mill);
    variant.mill_toml = os.str();
    validate_variant(variant, applied, study);
    study.variants.push_back(std::move(variant));
  }
  return study;
}

fs::path variant_folder(const fs::path& out_dir, int index) { return out_dir / ("variant_" + std::to_string(index)); }

fs::path variant_mill_path(const fs::path& out_dir, int index) { return variant_folder(out_dir, index) / "mill.toml"; }

bool variant_mill_unchanged(const StudyVariant& variant, const fs::path& out_dir) {
  const fs::path path = variant_mill_path(out_dir, variant.index);
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return false;
  std::ifstream in(path, std::ios::binary);
  if (!in) return false;
  const std::string existing((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return existing == variant.mill_toml;
}

std::vector<VariantWrite> write_variants(const StudyDefinition& study, const fs::path& out_dir) {
  std::vector<VariantWrite> written;
  for (const StudyVariant& variant : study.variants) {
    VariantWrite w{variant.index, variant_mill_path(out_dir, variant.index), variant_mill_unchanged(variant, out_dir)};
    if (!w.unchanged) {
      const fs::path folder = variant_folder(out_dir, variant.index);
      fs::create_directories(folder);
      // Outputs of an earlier mill file go first (mill.toml last), see the header.
      std::vector<fs::path> stale;
      for (const auto& entry : fs::directory_iterator(folder))
        if (entry.path().filename() != "mill.toml") stale.push_back(entry.path());
      for (const fs::path& p : stale) fs::remove_all(p);
      write_file_atomically(w.mill_path, [&](const fs::path& tmp) {
        std::ofstream out(tmp, std::ios::binary);
        out << variant.mill_toml;
        out.close();
        if (!out) throw std::runtime_error(tmp.string() + ": cannot write the variant's mill file");
      });
    }
    written.push_back(w);
  }
  return written;
}

}  // namespace millpbm::study
