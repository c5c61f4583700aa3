#include "src/pbm/case_file.h"

#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "src/pbm/dem_selection.h"
#include "src/common/input_error.h"
#include "src/common/toml_reader.h"

namespace millpbm {
namespace {

constexpr double kMicrometre = 1e-6;
constexpr double kMinute = 60.0;
// More classes than any grid needs (the largest run so far has 200 000); a larger count is a typing
// error, refused before the grid's vectors are allocated.
constexpr std::size_t kMaxClasses = 10'000'000;

// A class number of a parameter name (k_<i>_per_min, B_<i>_1): digits only, 1..kMaxClasses, else 0.
std::size_t class_number(const std::string& digits) {
  if (digits.empty() || digits.size() > 8 || digits.find_first_not_of("0123456789") != std::string::npos) return 0;
  const std::size_t i = std::stoul(digits);
  return i <= kMaxClasses ? i : 0;
}

SizeGrid read_grid(TableReader& t) {
  try {
    if (t.has("upper_um")) {
      std::vector<double> upper = t.numbers("upper_um");
      for (double& x : upper) x *= kMicrometre;
      return SizeGrid::from_upper_edges(std::move(upper));
    }
    const double top_m = t.positive("top_um") * kMicrometre;
    const std::size_t classes = t.count("classes");
    if (classes > kMaxClasses)
      t.fail("classes", "expected at most " + std::to_string(kMaxClasses) + " classes, found " + std::to_string(classes));
    if (t.has("classes_per_octave")) return SizeGrid::per_octave(top_m, t.positive("classes_per_octave"), classes);
    const double ratio = t.number("ratio");
    if (!(ratio > 1.0)) t.fail("ratio", "expected a ratio above 1 (x_i / x_{i+1}), found " + TableReader::format(ratio));
    return SizeGrid::geometric(top_m, ratio, classes);
  } catch (const std::invalid_argument& e) {
    t.fail(t.has("upper_um") ? "upper_um" : "top_um", e.what());
  }
}

// The parameter key an invalid_argument from a model constructor is about (its message starts with
// the parameter's name), so that the error names the key the user must change.
std::string key_of_message(const std::string& message, std::initializer_list<std::pair<const char*, const char*>> names,
                           const std::string& fallback) {
  for (const auto& [prefix, key] : names)
    if (message.rfind(prefix, 0) == 0) return key;
  return fallback;
}

// Writes fitted parameter values into the parsed case before it is read, so every check that
// applies to the case file applies to them too.
void apply_overrides(toml::table& root, const CaseReadOptions& options, const std::string& file) {
  if (options.parameter_overrides.empty()) return;
  static const std::set<std::string> selection_keys = {"a_per_min", "alpha", "mu_um", "lambda", "f_mat_kg_per_J_m",
                                                       "x_w_min_J_m_per_kg"};
  static const std::set<std::string> breakage_keys = {"phi", "gamma", "beta", "delta", "q"};
  const std::string source = options.overrides_source.empty() ? "parameter overrides" : options.overrides_source;
  auto table_of = [&](const char* name) -> toml::table& {
    if (!root.contains(name)) root.insert(name, toml::table{});
    toml::table* t = root[name].as_table();
    if (!t) throw InputError(file + ": [" + std::string(name) + "] is not a table");
    return *t;
  };
  std::vector<std::pair<std::size_t, double>> rates;
  std::map<std::size_t, double> cumulative;  // free-b's B_<i>_1, i >= 3 (B_2_1 = 1)
  for (const auto& [name, value] : options.parameter_overrides) {
    if (!std::isfinite(value)) throw InputError(source + ": parameter '" + name + "' is not finite");
    if (selection_keys.count(name)) {
      table_of("selection").insert_or_assign(name, value);
    } else if (breakage_keys.count(name)) {
      table_of("breakage").insert_or_assign(name, value);
    } else if (name == "kinetics_c") {
      table_of("kinetics").insert_or_assign("c", value);
    } else if (name.rfind("k_", 0) == 0 && name.size() > 9 && name.substr(name.size() - 8) == "_per_min") {
      const std::size_t index = class_number(name.substr(2, name.size() - 10));
      if (index == 0)
        throw InputError(source + ": parameter '" + name + "': expected k_<class>_per_min with class counted from 1 (at most " +
                         std::to_string(kMaxClasses) + ")");
      rates.emplace_back(index - 1, value);
    } else if (name.size() > 4 && name.rfind("B_", 0) == 0 && name.substr(name.size() - 2) == "_1") {
      const std::size_t index = class_number(name.substr(2, name.size() - 4));
      if (index < 3)
        throw InputError(source + ": parameter '" + name + "': expected B_<i>_1 with 3 <= i <= " + std::to_string(kMaxClasses) +
                         " (B_2_1 is 1)");
      cumulative[index] = value;
    } else {
      throw InputError(source + ": unknown parameter '" + name +
                       "'; expected a_per_min, alpha, mu_um, lambda, phi, gamma, beta, delta, k_<i>_per_min, "
                       "B_<i>_1 or kinetics_c");
    }
  }
  if (!cumulative.empty()) {
    // A free-b fit (estimation/): B_i1 for i = 3..n on a geometric grid, normalisable, so
    // b_ij = B(i − j) − B(i − j + 1) with B(d) = B_(d+1),1, B(1) = 1, and the pan b_nj = B(n − j).
    const std::size_t n = cumulative.rbegin()->first;
    for (std::size_t i = 3; i <= n; ++i)
      if (!cumulative.count(i)) throw InputError(source + ": B_" + std::to_string(i) + "_1 is missing");
    auto cum = [&](std::size_t d) { return d == 1 ? 1.0 : (d + 1 <= n ? cumulative.at(d + 1) : 0.0); };
    toml::array b;
    for (std::size_t i = 0; i < n; ++i) {
      toml::array row;
      for (std::size_t j = 0; j < n; ++j)
        row.push_back(j >= i ? 0.0 : (i + 1 < n ? cum(i - j) - cum(i - j + 1) : cum(i - j)));
      b.push_back(std::move(row));
    }
    toml::table& brk = table_of("breakage");
    brk.clear();
    brk.insert("model", "table");
    brk.insert("b", std::move(b));
  }
  if (!rates.empty()) {
    // By class, so that a missing class is found before anything is allocated for the largest.
    std::map<std::size_t, double> k;
    for (const auto& [i, v] : rates) k[i] = v;
    toml::array arr;
    std::size_t i = 0;
    for (const auto& [index, v] : k) {
      if (index != i) throw InputError(source + ": k_" + std::to_string(i + 1) + "_per_min is missing");
      arr.push_back(v);
      ++i;
    }
    toml::table& sel = table_of("selection");
    sel.clear();
    sel.insert("model", "table");
    sel.insert("rate_per_min", std::move(arr));
  }
}

// [selection] model = "vogel-peukert": DEM spectra (a path relative to the case file) and the two
// material constants give k_i for every class (src/dem_selection.h).
std::shared_ptr<const SelectionFunction> read_vogel_peukert_selection(
    TableReader& sel, const SizeGrid& grid, const std::filesystem::path& case_path,
    std::vector<std::tuple<std::string, double, std::string>>& params) {
  VogelPeukertMaterial material;
  material.f_mat_kg_per_J_m = sel.positive("f_mat_kg_per_J_m");
  material.x_w_min_J_m_per_kg = sel.non_negative("x_w_min_J_m_per_kg");
  RateOptions options;
  options.form = sel.choice("form", {"A", "B"}, "A") == "A" ? RateForm::kA : RateForm::kB;
  options.energy = sel.choice("energy", {"work", "onset"}, "work") == "work" ? ImpactEnergy::kWork : ImpactEnergy::kOnset;
  options.threshold = sel.has("threshold") ? sel.flag("threshold") : true;
  const std::string outside = sel.choice("outside", {"nearest", "zero", "error"}, "nearest");
  std::filesystem::path spectra_path = sel.text("spectra");
  if (spectra_path.is_relative()) spectra_path = case_path.parent_path() / spectra_path;
  const dem::Spectra spectra = dem::read_spectra_h5(spectra_path.string());
  params.insert(params.end(), {{"f_mat_kg_per_J_m", material.f_mat_kg_per_J_m, "kg/(J m)"},
                               {"x_w_min_J_m_per_kg", material.x_w_min_J_m_per_kg, "J m/kg"}});
  try {
    return make_vogel_peukert_selection(grid, spectra, material, options,
                                        outside == "nearest" ? OutsideSpectrum::kNearest
                                        : outside == "zero"  ? OutsideSpectrum::kZero
                                                             : OutsideSpectrum::kError);
  } catch (const std::invalid_argument& e) {
    sel.fail("spectra", e.what());
  }
}

}  // namespace

GrindingCase parse_case(const std::string& text, const std::filesystem::path& path, const CaseReadOptions& options) {
  const std::string file = path.string();
  toml::table root = parse_toml(text, file);
  apply_overrides(root, options, file);
  GrindingCase out;
  out.source = path;
  out.source_text = text;
  auto& params = out.parameters;

  TableReader top(&root, "", file);
  auto section = [&](const char* name) {
    const toml::node* node = root.get(name);
    if (node && !node->is_table()) top.fail(name, "expected a table [" + std::string(name) + "]");
    if (node) top.has(name);
    return TableReader(node ? node->as_table() : nullptr, name, file);
  };

  TableReader grid_t = section("grid");
  SizeGrid grid = read_grid(grid_t);
  grid_t.finish();
  const std::size_t n = grid.size();

  TableReader sel = section("selection");
  const std::string sel_model = sel.text("model");
  std::shared_ptr<const SelectionFunction> selection;
  try {
    if (sel_model == "austin") {
      AustinSelectionParams p;
      p.a_per_s = sel.non_negative("a_per_min") / kMinute;
      p.alpha = sel.number("alpha");
      p.lambda = sel.has("lambda") ? sel.non_negative("lambda") : 0.0;
      p.mu_m = p.lambda > 0.0 ? sel.positive("mu_um") * kMicrometre : (sel.has("mu_um") ? sel.positive("mu_um") * kMicrometre : 0.0);
      params.insert(params.end(), {{"a_per_min", p.a_per_s * kMinute, "1/min"}, {"alpha", p.alpha, "1"},
                                   {"mu_um", p.mu_m / kMicrometre, "um"}, {"lambda", p.lambda, "1"}});
      selection = make_austin_selection(grid, p);
    } else if (sel_model == "power-law") {
      const double a = sel.non_negative("a_per_min");
      const double alpha = sel.number("alpha");
      params.insert(params.end(), {{"a_per_min", a, "1/min"}, {"alpha", alpha, "1"}});
      selection = make_power_law_selection(grid, a / kMinute, alpha);
    } else if (sel_model == "table") {
      std::vector<double> k = sel.numbers("rate_per_min");
      for (double& v : k) v /= kMinute;
      for (std::size_t i = 0; i < k.size(); ++i) params.emplace_back("k_" + std::to_string(i + 1) + "_per_min", k[i] * kMinute, "1/min");
      selection = make_table_selection(grid, std::move(k));
    } else if (sel_model == "time-table") {
      std::vector<double> times = sel.numbers("times_min");
      for (double& v : times) v *= kMinute;
      auto rows = sel.matrix("rate_per_min");
      for (auto& row : rows)
        for (double& v : row) v /= kMinute;
      selection = make_time_table_selection(grid, std::move(times), std::move(rows));
    } else if (sel_model == "vogel-peukert") {
      selection = read_vogel_peukert_selection(sel, grid, path, params);
    } else {
      sel.fail("model", "unknown selection model '" + sel_model +
                            "'; expected austin, power-law, table, time-table or vogel-peukert");
    }
  } catch (const std::invalid_argument& e) {
    sel.fail(sel_model == "table" || sel_model == "time-table"
                 ? "rate_per_min"
                 : key_of_message(e.what(), {{"alpha", "alpha"}, {"a ", "a_per_min"}, {"lambda", "lambda"}, {"mu", "mu_um"}}, "model"),
             e.what());
  }
  sel.finish();

  TableReader brk = section("breakage");
  const std::string brk_model = brk.text("model");
  std::optional<BreakageDistribution> breakage;
  try {
    if (brk_model == "austin") {
      AustinBreakageParams p;
      p.phi = brk.number("phi");
      p.gamma = brk.number("gamma");
      p.beta = brk.number("beta");
      p.delta = brk.number_or("delta", 0.0);
      params.insert(params.end(), {{"phi", p.phi, "1"}, {"gamma", p.gamma, "1"}, {"beta", p.beta, "1"}, {"delta", p.delta, "1"}});
      breakage = BreakageDistribution::austin(grid, p);
    } else if (brk_model == "vogel") {
      const double q = brk.positive("q");
      params.emplace_back("q", q, "1");
      breakage = BreakageDistribution::vogel(grid, q);
    } else if (brk_model == "table") {
      breakage = BreakageDistribution::tabulated(grid, brk.matrix("b"));
    } else {
      brk.fail("model", "unknown breakage model '" + brk_model + "'; expected austin, vogel or table");
    }
  } catch (const std::invalid_argument& e) {
    // A b rebuilt from a free-b fit's B_<i>_1 (apply_overrides): the fit, not the case, is at issue.
    bool from_fit = false;
    for (const auto& entry : options.parameter_overrides) from_fit = from_fit || entry.first.rfind("B_", 0) == 0;
    if (from_fit)
      throw InputError((options.overrides_source.empty() ? std::string("parameter overrides") : options.overrides_source) +
                       ": the B_<i>_1 of a free-b fit do not fit the case's grid (" + e.what() +
                       "); predict on the grid the fit was made on");
    brk.fail(brk_model == "table"
                 ? "b"
                 : key_of_message(e.what(), {{"Phi", "phi"}, {"phi", "phi"}, {"gamma", "gamma"}, {"beta", "beta"},
                                             {"delta", "delta"}, {"q ", "q"}}, "model"),
             e.what());
  }
  brk.finish();

  PopulationKinetics kinetics;
  std::string kin_model = "first-order";
  if (root.contains("kinetics")) {
    TableReader kin = section("kinetics");
    kin_model = kin.text("model");
    if (kin_model != "first-order") {
      const double c = kin.non_negative("c");
      const double ref_m = kin.positive("reference_um") * kMicrometre;
      std::shared_ptr<const EffectivenessFactor> factor;
      if (kin_model == "cushioning") factor = make_cushioning_factor(c);
      else if (kin_model == "power") factor = make_power_factor(c);
      else kin.fail("model", "unknown kinetics model '" + kin_model + "'; expected first-order, cushioning or power");
      try {
        kinetics = make_population_kinetics(grid, factor, ref_m);
      } catch (const std::invalid_argument& e) {
        kin.fail("reference_um", e.what());
      }
      params.insert(params.end(), {{"kinetics_c", c, "1"}, {"kinetics_reference_um", ref_m / kMicrometre, "um"}});
    }
    kin.finish();
  }

  TableReader feed = section("feed");
  std::vector<double> m0 = feed.numbers("mass_fraction");
  if (m0.size() > n) feed.fail("mass_fraction", "has " + std::to_string(m0.size()) + " values but the grid has " + std::to_string(n) + " classes");
  double sum = 0.0;
  for (std::size_t i = 0; i < m0.size(); ++i) {
    if (m0[i] < 0.0) feed.fail("mass_fraction", "element " + std::to_string(i + 1) + " is negative");
    sum += m0[i];
  }
  if (!(sum > 0.0)) feed.fail("mass_fraction", "the feed is empty");
  if (std::abs(sum - 1.0) > 1e-9 && !options.normalize_feed)
    feed.fail("mass_fraction", "sums to " + TableReader::format(sum) + ", expected 1 (use --normalize-feed to rescale)");
  m0.resize(n, 0.0);
  for (double& v : m0) v /= sum;  // exact unit mass, also when the sum was 1 within 1e-9
  feed.finish();

  TableReader output = section("output");
  std::vector<double> times = output.numbers("times_min");
  if (times.empty()) output.fail("times_min", "expected at least one output time");
  for (std::size_t i = 0; i < times.size(); ++i) {
    if (times[i] < 0.0) output.fail("times_min", "element " + std::to_string(i + 1) + " is negative");
    if (i > 0 && !(times[i] > times[i - 1]))
      output.fail("times_min", "times must increase strictly; element " + std::to_string(i + 1) + " is not above element " + std::to_string(i));
  }
  for (double& t : times) t *= kMinute;
  if (output.has("sieve_upper_um")) {
    std::vector<double> sieve = output.numbers("sieve_upper_um");
    for (double& x : sieve) x *= kMicrometre;
    try {
      SizeGrid sieve_grid = SizeGrid::from_upper_edges(std::move(sieve));
      grid.aggregation_map(sieve_grid);  // every sieve edge must be a model edge
      out.sieve_grid = std::move(sieve_grid);
    } catch (const std::invalid_argument& e) {
      output.fail("sieve_upper_um", e.what());
    }
  }
  output.finish();
  if (times[0] != 0.0) times.insert(times.begin(), 0.0);  // the feed is the state at t = 0

  for (const auto& [key, node] : root)
    if (!node.is_table() || (key != "grid" && key != "selection" && key != "breakage" && key != "kinetics" &&
                             key != "feed" && key != "output"))
      throw InputError(file + ":" + std::to_string(node.source().begin.line) + ": unknown key or table '" +
                       std::string(key.str()) + "'; expected [grid], [selection], [breakage], [kinetics], [feed], [output]");

  out.model = std::make_shared<BatchGrindingModel>(std::move(grid), std::move(selection), std::move(*breakage), std::move(kinetics));
  out.feed_mass_fraction = std::move(m0);
  out.times_s = std::move(times);
  out.selection_model = sel_model;
  out.breakage_model = brk_model;
  out.kinetics_model = kin_model;
  return out;
}

GrindingCase read_case_file(const std::filesystem::path& path, const CaseReadOptions& options) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw InputError(path.string() + ": is a folder, expected a case file (TOML)");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string() + ": cannot open the case file for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse_case(text.str(), path, options);
}

}  // namespace millpbm
