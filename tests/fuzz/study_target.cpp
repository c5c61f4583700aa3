#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

#include <toml++/toml.h>

#include "src/common/input_error.h"
#include "app/study/study_file.h"
#include "tests/fuzz/fuzz_targets.h"

namespace {

namespace fs = std::filesystem;

// The study reader needs its `mill` and `material` files to exist. The target writes a base mill
// (datasets/mills/lab_mill.toml without its comments, plus [spectra] and a lifter-free
// [drum.lifters] for more keys to hit) and a material file once per process into a folder of its
// own, and reads the fuzzed text as "<folder>/study.toml" there: the seeds (corpus/study/) name
// them as `mill = "mill.toml"` and `material = "material.toml"`, so the fuzzer mutates real paths,
// which resolve relative to that folder as they would beside a real study file.
const char* const kMill = R"([drum]
diameter_m = 0.10
length_m = 0.05
speed_fraction_critical = 0.70
facets = 64
[drum.lifters]
count = 0
[materials.steel]
density_kg_m3 = 7800
youngs_modulus_Pa = 1.0e8
poisson_ratio = 0.3
[materials.glass]
density_kg_m3 = 2500
youngs_modulus_Pa = 1.0e8
poisson_ratio = 0.3
[[interactions]]
pair = ["steel", "steel"]
restitution = 0.8
friction = 0.4
rolling_friction = 0.01
[[interactions]]
pair = ["steel", "glass"]
restitution = 0.6
friction = 0.5
rolling_friction = 0.01
[[interactions]]
pair = ["glass", "glass"]
restitution = 0.6
friction = 0.5
rolling_friction = 0.01
[balls]
material = "steel"
diameter_m = 0.006
count = 625
[feed]
material = "glass"
diameter_m = [0.001]
mass_fraction = [1.0]
count = 500
[run]
settle_s = 0.5
record_s = 1.0
dt_s = 1.5e-6
seed = 1
[spectra]
bins_per_decade = 4
)";
const char* const kMaterial = "f_mat_kg_per_J_m = 1.0\nx_w_min_J_m_per_kg = 1.0e-5\n";

const fs::path& study_folder() {
  static const fs::path dir = [] {
    const fs::path d = fs::temp_directory_path() / ("millpbm_fuzz_study_" + std::to_string(::getpid()));
    fs::create_directories(d);
    std::ofstream(d / "mill.toml", std::ios::binary) << kMill;
    std::ofstream(d / "material.toml", std::ios::binary) << kMaterial;
    return d;
  }();
  return dir;
}

// What the reader promises beyond "no crash": each override's value is, in the variant's mill
// text, exactly the value the study gave (the writer neither loses nor re-types a value).
void check_overrides_land(const millpbm::study::StudyDefinition& study) {
  for (const auto& variant : study.variants) {
    const toml::table mill = toml::parse(variant.mill_toml);
    auto check = [&](const millpbm::study::Override& o) {
      // Segment by segment: at_path() would read "[0]" in a material's name as an index.
      const toml::node* node = &mill;
      std::size_t start = 0;
      while (node && start <= o.key.size()) {
        const std::size_t dot = std::min(o.key.find('.', start), o.key.size());
        node = node->is_table() ? node->as_table()->get(std::string_view(o.key).substr(start, dot - start)) : nullptr;
        start = dot + 1;
      }
      const std::string found = node ? millpbm::study::toml_value_text(*node) : "(absent)";
      if (found != o.value_text)
        throw std::logic_error("variant " + std::to_string(variant.index) + ": key '" + o.key + "' is '" + found +
                               "' in the mill text, the study gave '" + o.value_text + "'");
    };
    for (const auto& o : study.set) check(o);
    for (const auto& o : variant.overrides) check(o);
  }
}

}  // namespace

bool millpbm::fuzz::study_toml(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  millpbm::study::StudyDefinition study;
  try {
    study = millpbm::study::parse_study(text, study_folder() / "study.toml");
  } catch (const millpbm::InputError&) {
    return true;
  }
  check_overrides_land(study);
  return false;
}
