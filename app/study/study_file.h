// A study: a family of DEM runs defined by one study file (issue 10, item 1). The file names a
// base mill file and a material file, relative to itself, and the mill-file keys that change:
//
//   mill = "../mills/lab_mill.toml"
//   material = "../materials/glass.toml"
//   [set]                                  # optional: applied to every variant
//   "run.record_s" = 0.5
//   [vary]                                 # one key: a sweep; several of equal length: zipped
//   "balls.diameter_m" = [0.004, 0.006, 0.008]
//   "balls.count" = [1480, 625, 264]
//
// Reading a study builds every variant's mill file and validates it with the mill reader, so a
// bad key or value is refused (InputError, naming the study file, the variant and the key) before
// anything is written or run. See app/study/README.md.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include <toml++/toml.h>

#include "app/study/toml_writer.h"  // toml_value_text: the spelling of Override::value_text

namespace millpbm::study {

// One override: a dotted mill-file key and its value as TOML text ("0.004", "1480",
// "[0.002, 0.001]", "\"auto\""), which is also the value's text in the variant's mill file.
struct Override {
  std::string key;
  std::string value_text;
  int line = 0;  // of the key in the study file (0 when unknown), for messages
};

// One member of the family.
struct StudyVariant {
  int index = 0;  // k, from 1: the folder DIR/variant_<k>/
  // The [vary] values of this variant, one per varied key in the study file's order (empty when the
  // study varies nothing). The [set] overrides, common to all variants, are StudyDefinition::set.
  std::vector<Override> overrides;
  // The variant's whole mill file: the base mill with [set] and this variant's [vary] applied,
  // written by toml++ (the base file's comments are not kept), under a header comment naming the
  // variant. Validated by dem::parse_mill_config.
  std::string mill_toml;

  // The study.csv columns `parameter` and `value`: the varied keys and their values, ';'-joined.
  std::string parameter_column() const;
  std::string value_column() const;
};

struct StudyDefinition {
  std::string source_path;             // the study file, for messages
  std::filesystem::path mill_path;     // the base mill file (resolved against the study's folder)
  std::filesystem::path material_path; // the material file (f_mat_kg_per_J_m, x_w_min_J_m_per_kg)
  std::vector<Override> set;           // [set], in the file's order
  std::vector<std::string> varied_keys;  // [vary]'s keys, in the file's order
  std::vector<StudyVariant> variants;  // at least one (one when [vary] is absent)
  // [evolution] (issue 10, item 3: the pseudo-coupled PSD evolution), kept as a table here and read
  // and checked by read_evolution (evolution.h) before anything is written.
  std::optional<toml::table> evolution;
};

// At most this many variants: a study is a family of DEM runs of minutes each, and the limit keeps
// a mistyped sweep (or a fuzzed one) from building thousands of mill files.
inline constexpr std::size_t kMaxVariants = 1000;

// Reads a study file; throws millpbm::InputError ("study.toml:7: key 'balls.diamter_m': ...").
StudyDefinition read_study_file(const std::filesystem::path& path);
// The same for study text in memory; `path` names it in messages and is the folder against which
// `mill` and `material` are resolved (both must exist as files).
StudyDefinition parse_study(const std::string& text, const std::filesystem::path& path);

// Whether `dotted` ("balls.diameter_m", "materials.glass.density_kg_m3") addresses a key of the
// mill file format (dem::mill_file_keys, where "*" stands for any one name).
bool is_mill_file_key(std::string_view dotted);

// DIR/variant_<k>/ and DIR/variant_<k>/mill.toml.
std::filesystem::path variant_folder(const std::filesystem::path& out_dir, int index);
std::filesystem::path variant_mill_path(const std::filesystem::path& out_dir, int index);

// The resume rule of issue 10: whether DIR/variant_<k>/mill.toml exists and is byte-identical to
// the variant's mill_toml (then the variant's outputs, if complete, were made from this very mill
// file and it need not be rerun).
bool variant_mill_unchanged(const StudyVariant& variant, const std::filesystem::path& out_dir);

// What write_variants did with one variant.
struct VariantWrite {
  int index = 0;
  std::filesystem::path mill_path;
  bool unchanged = false;  // mill.toml was already byte-identical: nothing was touched
};

// Writes DIR/variant_<k>/mill.toml for every variant, each atomically (write_file_atomically: a
// temporary file renamed onto it, so a mill.toml is never half-written). A variant whose mill.toml
// is unchanged is left alone, outputs included. A variant whose mill.toml is new or changed first
// loses everything else in its folder (the outputs of an earlier mill file: DIR/variant_<k>/ is the
// study's), then gets the new mill.toml; in that order, so an interruption never leaves old
// outputs beside a new mill file. Folders of variants beyond the study's count are left alone.
// Throws std::filesystem::filesystem_error when a folder or file cannot be written.
std::vector<VariantWrite> write_variants(const StudyDefinition& study, const std::filesystem::path& out_dir);

}  // namespace millpbm::study
