// The parameter registry as a specification: units agree with their SI factors, the docs hold the
// registry's table, and every component's derivatives are those of its values.
#include "src/pbm/parameters.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "src/particle/material_parameters.h"
#include "src/pbm/kinetics_table.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm {
namespace {

std::string read_text(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Every model of the tables with parameters of its own (a new model is checked without a line here).
std::vector<std::string> models_with_parameters(const auto& table) {
  std::vector<std::string> names;
  for (const auto& m : table)
    if (!m.parameters.empty()) names.push_back(m.name);
  return names;
}
const std::vector<std::string> kSelection = models_with_parameters(selection_models());
const std::vector<std::string> kBreakage = models_with_parameters(breakage_models());
const std::vector<std::string> kKinetics = models_with_parameters(kinetics_models());

std::vector<ParameterSpec> every_declaration() {
  std::vector<ParameterSpec> all;
  for (const std::string& m : kSelection)
    for (const auto& s : selection_declarations(m)) all.push_back(s);
  for (const std::string& m : kBreakage)
    for (const auto& s : breakage_declarations(m)) all.push_back(s);
  for (const std::string& m : kKinetics)
    for (const auto& s : kinetics_declarations(m)) all.push_back(s);
  for (const auto& s : ufrj_parameters()) all.push_back(s);
  return all;
}

TEST(ParameterRegistry, TheTablesNameEachModelOnceAndTheListsNameThem) {
  for (const auto* names : {&kSelection, &kBreakage, &kKinetics}) {
    std::set<std::string> seen(names->begin(), names->end());
    EXPECT_EQ(seen.size(), names->size());
  }
  for (const SelectionModel& m : selection_models()) {
    EXPECT_EQ(find_selection_model(m.name), &m);
    EXPECT_FALSE(m.summary.empty()) << m.name;
    EXPECT_NE(selection_model_list().find(m.name), std::string::npos) << m.name;
    // A model a case file gives by its parameters needs a closed form to build it from them.
    if (m.case_form == CaseForm::kParameters) {
      EXPECT_NE(m.build, nullptr) << m.name;
    }
  }
  for (const BreakageModel& m : breakage_models()) {
    EXPECT_EQ(find_breakage_model(m.name), &m);
    EXPECT_FALSE(m.summary.empty()) << m.name;
    EXPECT_EQ(breakage_model_list().find(m.name) != std::string::npos, m.case_form != CaseForm::kFitOnly) << m.name;
    if (!m.parameters.empty()) {
      EXPECT_NE(m.build, nullptr) << m.name;
      EXPECT_NE(m.cumulative_derivative, nullptr) << m.name;
    }
  }
}

TEST(ParameterRegistry, EveryUnitAgreesWithItsFactorToSiAndItsNameCarriesIt) {
  for (const ParameterSpec& s : every_declaration()) {
    const double expected = s.unit == "1/min" ? 1.0 / 60.0 : s.unit == "um" ? 1e-6 : 1.0;
    EXPECT_EQ(s.to_si, expected) << s.name;
    // Names carry their unit (STYLE.md): per minute and µm appear in the name.
    if (s.unit == "1/min") {
      EXPECT_NE(s.name.find("_per_min"), std::string::npos) << s.name;
    }
    if (s.unit == "um") {
      EXPECT_NE(s.name.find("_um"), std::string::npos) << s.name;
    }
    EXPECT_FALSE(s.meaning.empty()) << s.name;
    if (s.fitted) {
      EXPECT_LE(s.lower, s.upper) << s.name;
      if (s.log_scale) {
        EXPECT_GT(s.lower, 0.0) << s.name << ": ln θ needs a positive lower bound";
      }
    }
  }
}

TEST(ParameterRegistry, FitStartsLieInsideTheirBoundsOnAGrid) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, std::sqrt(2.0), 12);
  for (const std::string& m : kSelection)
    for (const auto& s : selection_parameters(m, grid)) {
      EXPECT_GE(s.start, s.lower) << s.name;
      EXPECT_LE(s.start, s.upper) << s.name;
    }
  for (const std::string& m : kBreakage)
    for (const auto& s : breakage_parameters(m, grid)) {
      EXPECT_GE(s.start, s.lower) << s.name;
      EXPECT_LE(s.start, s.upper) << s.name;
    }
  // μ's start and bounds follow the grid's top size (4000 µm).
  const auto austin = selection_parameters("austin", grid);
  EXPECT_DOUBLE_EQ(austin[2].start, 2000.0);
  EXPECT_DOUBLE_EQ(austin[2].lower, 4.0);
  EXPECT_DOUBLE_EQ(austin[2].upper, 4e6);
}

TEST(ParameterRegistry, FamiliesExpandToOneParameterPerBreakingClassOrDistance) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, 2.0, 6);
  const auto k = selection_parameters("table", grid);
  ASSERT_EQ(k.size(), 5u);  // the pan does not break
  EXPECT_EQ(k.front().name, "k_1_per_min");
  EXPECT_EQ(k.back().name, "k_5_per_min");
  const auto b = breakage_parameters("free", grid);
  ASSERT_EQ(b.size(), 4u);  // B_3_1 .. B_6_1 (B_2_1 = 1)
  EXPECT_EQ(b.front().name, "B_3_1");
  EXPECT_EQ(b.back().name, "B_6_1");
  EXPECT_EQ(family_index("k_<i>_per_min", "k_12_per_min"), 12u);
  EXPECT_EQ(family_index("B_<i>_1", "B_3_1"), 3u);
  EXPECT_FALSE(family_index("k_<i>_per_min", "k__per_min"));
  EXPECT_FALSE(family_index("k_<i>_per_min", "k_x_per_min"));
  EXPECT_FALSE(family_index("B_<i>_1", "a_per_min"));
}

TEST(ParameterRegistry, TheReadmeHoldsTheRegistrysTable) {
  const std::string readme = read_text(std::filesystem::path(MILLPBM_SOURCE_DIR) / "README.md");
  const std::string begin = "<!-- parameter table: generated by parameter_table_markdown() -->\n";
  const std::string end = "<!-- end of parameter table -->";
  const std::size_t a = readme.find(begin), b = readme.find(end);
  ASSERT_NE(a, std::string::npos) << "README.md has no parameter table";
  ASSERT_NE(b, std::string::npos);
  EXPECT_EQ(readme.substr(a + begin.size(), b - a - begin.size()), parameter_table_markdown())
      << "README.md's parameter table differs from the registry; paste this between the markers:\n"
      << parameter_table_markdown();
}

TEST(ParameterRegistry, TheEstimationReadmeNamesEveryParameterAFitCanHave) {
  // The fit's models (estimation/parametrised_model.h) are made of these registry models.
  const std::string text = read_text(std::filesystem::path(MILLPBM_SOURCE_DIR) / "estimation" / "README.md");
  std::vector<ParameterSpec> fit_parameters;
  for (const char* m : {"austin", "table", "vogel-peukert"})
    for (const auto& s : selection_declarations(m)) fit_parameters.push_back(s);
  for (const char* m : {"austin", "free"})
    for (const auto& s : breakage_declarations(m)) fit_parameters.push_back(s);
  for (const auto& s : kinetics_parameters("cushioning")) fit_parameters.push_back(s);
  for (const ParameterSpec& s : fit_parameters) EXPECT_NE(text.find("`" + s.name + "`"), std::string::npos) << s.name;
}

TEST(ParameterRegistry, TheMaterialFileKeysAreTheRegistrysNames) {
  // src/rates reads MATERIAL.toml below the PBM layer, so it cannot include the registry: a
  // material file written with the registry's names must read back.
  const auto& vp = selection_declarations("vogel-peukert");
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "millpbm_registry_material.toml";
  std::ofstream(path) << vp[0].name << " = 0.002\n" << vp[1].name << " = 0.03\n";
  const VogelPeukertMaterial m = load_vogel_peukert_material(path.string());
  EXPECT_EQ(m.f_mat_kg_per_J_m, 0.002);
  EXPECT_EQ(m.x_w_min_J_m_per_kg, 0.03);
  std::filesystem::remove(path);
}

// Central differences in file units: h relative 1e-6, truncation O(h²) ~ 1e-12, rounding
// ~1e-16/1e-6 = 1e-10 of the value, so 1e-7 of the largest entry holds with room.
TEST(SelectionParameters, DerivativesAreThoseOfTheRates) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, std::sqrt(2.0), 14);
  const std::vector<std::pair<const char*, std::vector<double>>> cases{
      {"austin", {0.8, 1.2, 2500.0, 3.0}}, {"power-law", {0.8, 1.2}}, {"table", std::vector<double>(13, 0.3)}};
  for (const auto& [model, values] : cases) {
    const SelectionWithDerivatives at = selection_with_derivatives(model, grid, values);
    ASSERT_EQ(at.d_rate_per_s.size(), values.size()) << model;
    for (std::size_t p = 0; p < values.size(); ++p) {
      std::vector<double> up = values, down = values;
      const double h = 1e-6 * std::abs(values[p]);
      up[p] += h;
      down[p] -= h;
      const auto ku = selection_with_derivatives(model, grid, up).rate_per_s;
      const auto kd = selection_with_derivatives(model, grid, down).rate_per_s;
      double scale = 0.0;
      for (double d : at.d_rate_per_s[p]) scale = std::max(scale, std::abs(d));
      for (std::size_t i = 0; i < grid.size(); ++i)
        EXPECT_NEAR(at.d_rate_per_s[p][i], (ku[i] - kd[i]) / (2.0 * h), 1e-7 * scale)
            << model << " " << selection_parameters(model, grid)[p].name << " class " << i;
    }
  }
}

TEST(SelectionParameters, AreInFileUnitsAndGiveTheSelectionFunctionsRates) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, std::sqrt(2.0), 10);
  const auto reg = selection_with_derivatives("austin", grid, std::vector<double>{0.8, 1.2, 2500.0, 3.0});
  std::vector<double> direct(grid.size());
  make_austin_selection(grid, {0.8 / 60.0, 1.2, 2.5e-3, 3.0})->rates_per_s(0.0, direct);
  for (std::size_t i = 0; i < grid.size(); ++i) EXPECT_EQ(reg.rate_per_s[i], direct[i]);
}

TEST(BreakageParameters, ClosedFormDerivativesAreThoseOfTheLibrarysCumulativeB) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, std::sqrt(2.0), 12);
  std::vector<double> free_b;
  for (const auto& s : breakage_parameters("free", grid)) free_b.push_back(s.start);
  const std::vector<std::pair<const char*, std::vector<double>>> cases{
      {"austin", {0.5, 0.9, 4.0, 0.1}}, {"vogel", {1.7}}, {"free", free_b}};
  for (const auto& [model, values] : cases) {
    std::vector<double> d(values.size());
    for (std::size_t p = 0; p < values.size(); ++p) {
      std::vector<double> up = values, down = values;
      // 1e-6 of a value of order one (absolute for δ, whose value may be near 0).
      const double h = 1e-6 * std::max(1e-2, std::abs(values[p]));
      up[p] += h;
      down[p] -= h;
      const BreakageDistribution bu = breakage_from_parameters(model, grid, up);
      const BreakageDistribution bd = breakage_from_parameters(model, grid, down);
      for (std::size_t j = 0; j + 1 < grid.size(); ++j)
        for (std::size_t i = j + 1; i < grid.size(); ++i) {
          cumulative_breakage_derivative(model, grid, values, i, j, d);
          // B is O(1) and smooth: truncation ~1e-12, rounding ~1e-16/h ~ 1e-8 at worst (h ~ 1e-8).
          EXPECT_NEAR(d[p], (bu.cumulative(i, j) - bd.cumulative(i, j)) / (2.0 * h), 1e-7)
              << model << " parameter " << p << " B_" << i + 1 << "," << j + 1;
        }
    }
  }
}

TEST(BreakageParameters, AFreeBThatIncreasesIsRefusedNamingTheValues) {
  const SizeGrid grid = SizeGrid::geometric(4e-3, 2.0, 5);
  try {
    breakage_from_parameters("free", grid, std::vector<double>{0.5, 0.6, 0.1});
    FAIL() << "an increasing B was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("B_4_1 > B_3_1"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace millpbm
