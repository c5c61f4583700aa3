// Case files (src/pbm/case_file.h) as a specification: messages name file:line:key, unknown keys
// are refused, and `--params` overrides replace parameters by their registry names.
#include "src/pbm/case_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "src/common/input_error.h"
#include "tests/pbm/austin_case.h"

namespace millpbm {
namespace {

const std::string kAustinCase = test::kAustinCaseToml;

std::string replace(std::string text, const std::string& from, const std::string& to) {
  const std::size_t at = text.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? text : text.replace(at, from.size(), to);
}

// The message of the InputError that reading `text` raises ("" if it is accepted).
std::string refusal(const std::string& text, const CaseReadOptions& options = {}) {
  try {
    parse_case(text, "case.toml", options);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::vector<double> rates_per_min(const GrindingCase& c) {
  std::vector<double> k(c.model->size());
  c.model->selection().rates_per_s(0.0, k);
  for (double& v : k) v *= 60.0;
  return k;
}

CaseReadOptions overrides(std::vector<std::pair<std::string, double>> values) {
  CaseReadOptions o;
  o.parameter_overrides = std::move(values);
  o.overrides_source = "fit/params.csv";
  return o;
}

TEST(CaseFile, ReadsTheParametersInFileUnitsAndRecordsThemWithTheirUnits) {
  const GrindingCase c = parse_case(kAustinCase, "case.toml");
  EXPECT_EQ(c.selection_model, "austin");
  EXPECT_EQ(c.breakage_model, "austin");
  EXPECT_EQ(c.kinetics_model, "first-order");
  ASSERT_EQ(c.parameters.size(), 8u);  // a, α, μ, Λ, Φ, γ, β, δ
  EXPECT_EQ(std::get<0>(c.parameters[0]), "a_per_min");
  EXPECT_EQ(std::get<1>(c.parameters[0]), 0.8);
  EXPECT_EQ(std::get<2>(c.parameters[0]), "1/min");
  EXPECT_EQ(std::get<0>(c.parameters[2]), "mu_um");
  EXPECT_EQ(std::get<2>(c.parameters[2]), "um");
  EXPECT_EQ(std::get<0>(c.parameters[7]), "delta");
  EXPECT_EQ(std::get<1>(c.parameters[7]), 0.0);
  EXPECT_EQ(c.times_s, (std::vector<double>{0.0, 30.0, 120.0, 600.0}));
}

TEST(CaseFile, MessagesNameTheFileTheLineAndTheKey) {
  // alpha is on line 8.
  const std::string m = refusal(replace(kAustinCase, "alpha = 1.2", "alpha = \"1.2\""));
  EXPECT_NE(m.find("case.toml:8"), std::string::npos) << m;
  EXPECT_NE(m.find("selection.alpha"), std::string::npos) << m;
  // A value the model refuses names the key too: Φ_j outside [0, 1] is about phi (line 13).
  const std::string p = refusal(replace(kAustinCase, "phi = 0.55", "phi = 1.5"));
  EXPECT_NE(p.find("case.toml:13"), std::string::npos) << p;
  EXPECT_NE(p.find("breakage.phi"), std::string::npos) << p;
  // A domain from the registry: a negative rate constant.
  const std::string a = refusal(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = -0.8"));
  EXPECT_NE(a.find("case.toml:7"), std::string::npos) << a;
  EXPECT_NE(a.find("selection.a_per_min"), std::string::npos) << a;
}

TEST(CaseFile, UnknownKeysAndTablesAreRefused) {
  const std::string key = refusal(replace(kAustinCase, "lambda = 3.0", "lamda = 3.0"));
  EXPECT_NE(key.find("unknown key 'lamda' in [selection]; did you mean 'lambda'?"), std::string::npos) << key;
  const std::string table = refusal(kAustinCase + "[mill]\nspeed = 1\n");
  EXPECT_NE(table.find("unknown table [mill]"), std::string::npos) << table;
  EXPECT_EQ(table.find("did you mean"), std::string::npos) << table;  // nothing is close to "mill"
  // A key of another model is unknown to this one: q belongs to the vogel breakage.
  const std::string other = refusal(replace(kAustinCase, "beta = 4.5", "beta = 4.5\nq = 2"));
  EXPECT_NE(other.find("unknown key 'q' in [breakage]"), std::string::npos) << other;
}

// The misspelt name comes first, on its own line with its own line number, then the missing one.
TEST(CaseFile, TyposAreNamedFirstWithTheNearestKnownName) {
  const std::string key = refusal(replace(kAustinCase, "a_per_min = 0.8", "a_per_mn = 0.8"));
  const std::size_t nl = key.find('\n');
  ASSERT_NE(nl, std::string::npos) << key;
  EXPECT_EQ(key.substr(0, nl), "case.toml:7: unknown key 'a_per_mn' in [selection]; did you mean 'a_per_min'?");
  EXPECT_NE(key.find("missing key 'selection.a_per_min'", nl), std::string::npos) << key;

  const std::string table = refusal(replace(kAustinCase, "[selection]", "[selecton]"));
  EXPECT_EQ(table.substr(0, table.find('\n')), "case.toml:5: unknown table [selecton]; did you mean [selection]?");
  // An unknown key elsewhere in the file is reported before a missing key of a later table:
  // the top level's names are fixed, so [outptu] is named even though [feed] comes first.
  const std::string both = refusal(replace(replace(kAustinCase, "[output]", "[outptu]"), "mass_fraction", "mass_fractoin"));
  EXPECT_EQ(both.rfind("case.toml:", 0), 0u) << both;
  EXPECT_NE(both.find("unknown table [outptu]; did you mean [output]?"), std::string::npos) << both;
  EXPECT_EQ(both.find("mass_fraction"), std::string::npos) << both;
  // An optional key misspelt (nothing is missing): named with its suggestion, case differences too.
  const std::string opt = refusal(replace(kAustinCase, "lambda = 3.0", "lambda = 3.0\nLambda = 3"));
  EXPECT_NE(opt.find("unknown key 'Lambda' in [selection]; did you mean 'lambda'?"), std::string::npos) << opt;
}

// Sizes and rates plausible for a tumbling mill (case_file.cpp, check_grid_plausible): below the
// grinding limit (0.1 um) or above 1 m the top size is refused, above 100 mm warned about; a class
// breaking faster than about once per drum revolution of the fastest laboratory mill (200 /min) is warned about.
TEST(CaseFile, SizesAndRatesInTheWrongUnitAreRefusedOrWarnedAbout) {
  const std::string metres = refusal(replace(kAustinCase, "top_um = 4000", "top_um = 0.004"));
  EXPECT_NE(metres.find("case.toml:2: key 'grid.top_um': the top size 0.004 um is finer than any particle a mill "
                        "breaks (the grinding limit is about 0.1 um); sizes in [grid] are in micrometres: for 0.004 m "
                        "write 4000"),
            std::string::npos)
      << metres;
  EXPECT_EQ(refusal(replace(kAustinCase, "top_um = 4000", "top_um = 0.2")), "");  // above the limit: a (fine) case
  const std::string huge = refusal(replace(kAustinCase, "top_um = 4000", "top_um = 4e6"));
  EXPECT_NE(huge.find("key 'grid.top_um': the top size 4e+06 um is 4 m, coarser than any mill's feed"), std::string::npos) << huge;
  const std::string upper = refusal(replace(replace(kAustinCase, "top_um = 4000", "upper_um = [0.004, 0.002, 0.001]"),
                                            "ratio = 1.4142135623730951", ""));
  EXPECT_NE(upper.find("key 'grid.upper_um': the top size 0.004 um"), std::string::npos) << upper;

  const GrindingCase ok = parse_case(kAustinCase, "case.toml");
  EXPECT_TRUE(ok.warnings.empty());
  const GrindingCase coarse = parse_case(replace(kAustinCase, "top_um = 4000", "top_um = 200000"), "case.toml");
  ASSERT_EQ(coarse.warnings.size(), 1u);
  EXPECT_NE(coarse.warnings[0].find("case.toml:2: key 'grid.top_um': the top size is 200000 um, more than 100 mm"),
            std::string::npos)
      << coarse.warnings[0];
  // a = 0.8 /min at 1 mm, α = 1.2, μ = 2.5 mm, Λ = 3: the fastest class is class 2 (2-2.83 mm,
  // 1.52 /min, past the hump's top); a = 200 makes it 304 /min, above the bound; a = 80 (122 /min) stays below it.
  const GrindingCase fast = parse_case(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = 200"), "case.toml");
  ASSERT_EQ(fast.warnings.size(), 1u);
  EXPECT_NE(fast.warnings[0].find("case.toml:6: [selection] class 2 breaks at 304 /min"), std::string::npos) << fast.warnings[0];
  EXPECT_NE(fast.warnings[0].find("is a rate in 1/s or 1/h where the key says 1/min?"), std::string::npos);
  EXPECT_TRUE(parse_case(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = 80"), "case.toml").warnings.empty());
}

// The thresholds leave every shipped case alone (no refusal, no warning).
TEST(CaseFile, ShippedCasesArePlausible) {
  int cases = 0;
  for (const auto& e : std::filesystem::directory_iterator(std::string(MILLPBM_SOURCE_DIR) + "/datasets/cases")) {
    if (e.path().extension() != ".toml") continue;
    std::ifstream in(e.path());
    const std::string text((std::istreambuf_iterator<char>(in)), {});
    if (text.find("model = \"vogel-peukert\"") != std::string::npos) continue;  // needs the README's DEM run
    ++cases;
    const GrindingCase c = read_case_file(e.path());
    EXPECT_TRUE(c.warnings.empty()) << e.path() << ": " << c.warnings.front();
  }
  EXPECT_GE(cases, 5);
}

TEST(CaseFile, MuMayBeLeftOutOnlyWithoutTheHump) {
  EXPECT_EQ(refusal(replace(replace(kAustinCase, "mu_um = 2500\n", ""), "lambda = 3.0", "lambda = 0")), "");
  const std::string m = refusal(replace(kAustinCase, "mu_um = 2500\n", ""));
  EXPECT_NE(m.find("selection.mu_um"), std::string::npos) << m;
}

TEST(CaseFile, ParamsOverridesReplaceParametersByRegistryName) {
  // The same case with the values written into it gives the same model, rate for rate.
  const GrindingCase overridden =
      parse_case(kAustinCase, "case.toml", overrides({{"a_per_min", 1.6}, {"lambda", 0.0}}));
  const GrindingCase edited = parse_case(
      replace(replace(kAustinCase, "a_per_min = 0.8", "a_per_min = 1.6"), "lambda = 3.0", "lambda = 0"), "case.toml");
  EXPECT_EQ(rates_per_min(overridden), rates_per_min(edited));
  EXPECT_EQ(std::get<1>(overridden.parameters[0]), 1.6);
  // The breakage parameters too, and the kinetics' c by its params.csv name kinetics_c (case key c).
  const std::string cushioned = kAustinCase + "[kinetics]\nmodel = \"cushioning\"\nc = 0.5\nreference_um = 500\n";
  const GrindingCase k = parse_case(cushioned, "case.toml", overrides({{"gamma", 0.9}, {"kinetics_c", 2.0}}));
  EXPECT_EQ(k.model->kinetics().factor->value(0.5), 1.0 / 2.0);
  EXPECT_EQ(parse_case(replace(kAustinCase, "gamma = 0.85", "gamma = 0.9"), "case.toml").model->breakage().b(3, 1),
            k.model->breakage().b(3, 1));
}

TEST(CaseFile, AFitsRatesMakeTheSelectionARateTable) {
  const std::string case8 = replace(kAustinCase, "classes = 20", "classes = 8");
  std::vector<std::pair<std::string, double>> k;
  for (int i = 1; i <= 7; ++i) k.emplace_back("k_" + std::to_string(i) + "_per_min", 0.1 * i);
  const GrindingCase c = parse_case(case8, "case.toml", overrides(k));
  EXPECT_EQ(c.selection_model, "table");
  const std::vector<double> rates = rates_per_min(c);
  for (int i = 0; i < 7; ++i) EXPECT_NEAR(rates[i], 0.1 * (i + 1), 1e-15);
  EXPECT_EQ(rates[7], 0.0);  // the pan
  // One missing, or one beyond the grid: the fit was made on another grid.
  k.pop_back();
  const std::string missing = refusal(case8, overrides(k));
  EXPECT_NE(missing.find("fit/params.csv: the k_<i>_per_min of a free-k fit do not fit the case's grid"),
            std::string::npos)
      << missing;
  k.emplace_back("k_7_per_min", 0.7);
  k.emplace_back("k_8_per_min", 0.8);
  EXPECT_NE(refusal(case8, overrides(k)).find("k_8_per_min has no class here"), std::string::npos);
}

TEST(CaseFile, AnUnknownOrMisplacedParameterIsRefusedNamingParamsCsv) {
  const std::string unknown = refusal(kAustinCase, overrides({{"a_per_minute", 1.0}}));
  EXPECT_NE(unknown.find("fit/params.csv: unknown parameter 'a_per_minute'"), std::string::npos) << unknown;
  EXPECT_NE(unknown.find("a_per_min, alpha, mu_um, lambda, phi, gamma, beta, delta"), std::string::npos) << unknown;
  // A registry name of a model the case does not use: first-order kinetics have no c.
  const std::string misplaced = refusal(kAustinCase, overrides({{"kinetics_c", 1.0}}));
  EXPECT_NE(misplaced.find("fit/params.csv: unknown parameter 'kinetics_c'"), std::string::npos) << misplaced;
  // A value outside the parameter's domain names the file and the parameter, not the case.
  const std::string negative = refusal(kAustinCase, overrides({{"gamma", -1.0}}));
  EXPECT_NE(negative.find("fit/params.csv: parameter 'gamma': expected a positive number"), std::string::npos)
      << negative;
  const std::string twice = refusal(kAustinCase, overrides({{"alpha", 1.0}, {"alpha", 2.0}}));
  EXPECT_NE(twice.find("given twice"), std::string::npos) << twice;
}

TEST(CaseFile, AValueAnOverrideMakesInvalidNamesTheOverridesFile) {
  // Φ = 1.5 is a value the Austin B refuses: from params.csv, the message names params.csv.
  const std::string m = refusal(kAustinCase, overrides({{"phi", 1.5}}));
  EXPECT_NE(m.find("fit/params.csv: parameter 'phi'"), std::string::npos) << m;
}

}  // namespace
}  // namespace millpbm
