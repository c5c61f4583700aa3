#include "dem/mill_config.h"

#include <fmt/format.h>
#include <toml++/toml.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <set>

#include "src/common/input_error.h"

namespace millpbm::dem {
namespace {

// Bulk porosity of a ball bed, used to turn fillings J and U into counts (Austin's convention:
// J and U are fractions of the drum volume / of the bed voids at porosity 0.4).
constexpr double kBedPorosity = 0.4;

[[noreturn]] void fail(const std::string& file, const std::string& key, const std::string& what) {
  throw InputError(fmt::format("{}: key '{}': {}", file, key, what));
}

// Reads tables strictly: every key is consumed or reported as unknown, so typos do not pass silently.
class Reader {
 public:
  Reader(std::string file, const toml::table& table, std::string prefix)
      : file_(std::move(file)), table_(table), prefix_(std::move(prefix)) {}

  std::string key(const std::string& k) const { return prefix_.empty() ? k : prefix_ + "." + k; }
  bool has(const std::string& k) const { return table_.contains(k); }

  double number(const std::string& k, std::optional<double> fallback = std::nullopt) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) {
      if (fallback) return *fallback;
      fail(file_, key(k), "missing; expected a number");
    }
    if (auto v = n->value<double>()) {
      if (!std::isfinite(*v)) fail(file_, key(k), "expected a finite number");
      return *v;
    }
    fail(file_, key(k), "expected a number");
  }
  double positive(const std::string& k, std::optional<double> fallback = std::nullopt) {
    const double v = number(k, fallback);
    if (!(v > 0.0)) fail(file_, key(k), fmt::format("expected a positive number, got {}", v));
    return v;
  }
  double non_negative(const std::string& k, std::optional<double> fallback = std::nullopt) {
    const double v = number(k, fallback);
    if (v < 0.0) fail(file_, key(k), fmt::format("expected a number >= 0, got {}", v));
    return v;
  }
  std::int64_t integer(const std::string& k, std::optional<std::int64_t> fallback = std::nullopt) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) {
      if (fallback) return *fallback;
      fail(file_, key(k), "missing; expected an integer");
    }
    if (auto v = n->as_integer()) return v->get();
    fail(file_, key(k), "expected an integer");
  }
  // An integer stored in an int (facets, lifters, threads, bins): out of range is refused, not wrapped.
  int int32(const std::string& k, std::optional<std::int64_t> fallback = std::nullopt) {
    const std::int64_t v = integer(k, fallback);
    if (v < std::numeric_limits<int>::min() || v > std::numeric_limits<int>::max())
      fail(file_, key(k), fmt::format("expected an integer of at most {}, got {}", std::numeric_limits<int>::max(), v));
    return static_cast<int>(v);
  }
  std::string string(const std::string& k, std::optional<std::string> fallback = std::nullopt) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) {
      if (fallback) return *fallback;
      fail(file_, key(k), "missing; expected a string");
    }
    if (auto v = n->value<std::string>()) return *v;
    fail(file_, key(k), "expected a string");
  }
  bool boolean(const std::string& k, bool fallback) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) return fallback;
    if (auto v = n->value<bool>()) return *v;
    fail(file_, key(k), "expected true or false");
  }
  // A number or an array of numbers.
  std::vector<double> numbers(const std::string& k) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) fail(file_, key(k), "missing; expected a number or an array of numbers");
    std::vector<double> out;
    if (auto v = n->value<double>()) {
      out.push_back(*v);
    } else if (const toml::array* a = n->as_array()) {
      for (const auto& e : *a) {
        auto v2 = e.value<double>();
        if (!v2) fail(file_, key(k), "expected an array of numbers");
        out.push_back(*v2);
      }
    } else {
      fail(file_, key(k), "expected a number or an array of numbers");
    }
    if (out.empty()) fail(file_, key(k), "expected at least one value");
    return out;
  }
  const toml::table* subtable(const std::string& k) {
    used_.insert(k);
    const toml::node* n = table_.get(k);
    if (!n) return nullptr;
    if (const toml::table* t = n->as_table()) return t;
    fail(file_, key(k), "expected a table");
  }
  void mark_used(const std::string& k) { used_.insert(k); }
  void finish() const {
    for (const auto& [k, v] : table_) {
      const std::string name(k.str());
      if (!used_.count(name)) fail(file_, key(name), "unknown key (misspelt?)");
    }
  }

 private:
  std::string file_;
  const toml::table& table_;
  std::string prefix_;
  std::set<std::string> used_;
};

double sphere_volume_m3(double d) { return std::numbers::pi / 6.0 * d * d * d; }

void read_box(Reader& r, const std::string& file, InsertionBox& box) {
  const char* keys[3] = {"insert_x_m", "insert_y_m", "insert_z_m"};
  for (int d = 0; d < 3; ++d) {
    if (!r.has(keys[d])) continue;
    const std::vector<double> v = r.numbers(keys[d]);
    if (v.size() != 2 || !(v[0] < v[1])) fail(file, r.key(keys[d]), "expected [lo, hi] with lo < hi");
    box.lo_m[d] = v[0];
    box.hi_m[d] = v[1];
  }
  if (r.has("insert_max_radius_m")) box.max_radius_m = r.positive("insert_max_radius_m");
}

}  // namespace

int MillConfig::material_index(const std::string& name) const {
  for (std::size_t i = 0; i < materials.size(); ++i)
    if (materials[i].name == name) return static_cast<int>(i);
  return -1;
}

double critical_speed_rev_per_s(double drum_diameter_m, double ball_diameter_m, double gravity_m_s2) {
  return std::sqrt(2.0 * gravity_m_s2 / (drum_diameter_m - ball_diameter_m)) / (2.0 * std::numbers::pi);
}

MillConfig load_mill_config(const std::string& path) {
  toml::table root;
  try {
    root = toml::parse_file(path);
  } catch (const toml::parse_error& e) {
    throw InputError(fmt::format("{}: line {}: {}", path, e.source().begin.line, e.description()));
  }
  MillConfig cfg;
  cfg.source_path = path;
  Reader top(path, root, "");

  auto require_table = [&](const std::string& k) -> const toml::table& {
    const toml::table* t = top.subtable(k);
    if (!t) fail(path, k, "missing table [" + k + "]");
    return *t;
  };

  // Materials first: the other sections refer to them by name.
  {
    const toml::table& mats = require_table("materials");
    for (const auto& [name, node] : mats) {
      const std::string n(name.str());
      const toml::table* t = node.as_table();
      if (!t) fail(path, "materials." + n, "expected a table [materials." + n + "]");
      Reader r(path, *t, "materials." + n);
      Material m;
      m.name = n;
      m.density_kg_m3 = r.positive("density_kg_m3");
      m.youngs_modulus_Pa = r.positive("youngs_modulus_Pa");
      m.poisson_ratio = r.number("poisson_ratio");
      if (m.poisson_ratio <= -1.0 || m.poisson_ratio >= 0.5)
        fail(path, r.key("poisson_ratio"), fmt::format("expected -1 < nu < 0.5, got {}", m.poisson_ratio));
      r.finish();
      cfg.materials.push_back(m);
    }
    if (cfg.materials.empty()) fail(path, "materials", "expected at least one material");
  }
  const std::size_t nm = cfg.materials.size();
  cfg.pair_table.assign(nm, std::vector<Interaction>(nm));
  cfg.pair_defined.assign(nm, std::vector<bool>(nm, false));
  auto material_of = [&](Reader& r, const std::string& k, std::optional<std::string> fallback) {
    const std::string name = r.string(k, fallback);
    const int idx = cfg.material_index(name);
    if (idx < 0) fail(path, r.key(k), "material '" + name + "' is not defined in [materials]");
    return idx;
  };

  {
    top.mark_used("interactions");
    const toml::array* arr = root["interactions"].as_array();
    if (!arr) fail(path, "interactions", "missing; expected [[interactions]] tables");
    int idx = 0;
    for (const auto& node : *arr) {
      ++idx;
      const toml::table* t = node.as_table();
      const std::string prefix = fmt::format("interactions[{}]", idx);
      if (!t) fail(path, prefix, "expected a table");
      Reader r(path, *t, prefix);
      r.mark_used("pair");
      const toml::array* pair = t->get_as<toml::array>("pair");
      if (!pair || pair->size() != 2 || !(*pair)[0].is_string() || !(*pair)[1].is_string())
        fail(path, r.key("pair"), "expected two material names, e.g. pair = [\"steel\", \"glass\"]");
      const std::string a = *(*pair)[0].value<std::string>(), b = *(*pair)[1].value<std::string>();
      const int ia = cfg.material_index(a), ib = cfg.material_index(b);
      if (ia < 0) fail(path, r.key("pair"), "material '" + a + "' is not defined in [materials]");
      if (ib < 0) fail(path, r.key("pair"), "material '" + b + "' is not defined in [materials]");
      Interaction in;
      in.restitution = r.number("restitution");
      if (!(in.restitution > 0.0 && in.restitution <= 1.0))
        fail(path, r.key("restitution"), fmt::format("expected 0 < e <= 1, got {}", in.restitution));
      in.friction = r.non_negative("friction");
      in.rolling_friction = r.non_negative("rolling_friction", 0.0);
      r.finish();
      cfg.pair_table[ia][ib] = cfg.pair_table[ib][ia] = in;
      cfg.pair_defined[ia][ib] = cfg.pair_defined[ib][ia] = true;
    }
  }

  // Balls.
  double ball_bulk_fraction_J = 0.0;
  double drum_volume_m3 = 0.0;
  {
    const toml::table& d = require_table("drum");
    Reader r(path, d, "drum");
    cfg.drum.diameter_m = r.positive("diameter_m");
    cfg.drum.length_m = r.positive("length_m");
    cfg.drum.facets = r.int32("facets", 64);
    if (cfg.drum.facets != 0 && cfg.drum.facets < 8)
      fail(path, r.key("facets"), fmt::format("expected 0 (exact cylinder) or >= 8, got {}", cfg.drum.facets));
    const int steel = cfg.material_index("steel");
    cfg.drum.material =
        material_of(r, "material", steel >= 0 ? std::optional<std::string>("steel") : std::optional<std::string>());
    if (const toml::table* lt = r.subtable("lifters")) {
      Reader lr(path, *lt, "drum.lifters");
      cfg.drum.lifters.count = lr.int32("count");
      if (cfg.drum.lifters.count < 0) fail(path, lr.key("count"), "expected >= 0");
      if (cfg.drum.lifters.count > 0) {
        cfg.drum.lifters.height_m = lr.positive("height_m");
        cfg.drum.lifters.width_m = lr.positive("width_m");
        if (cfg.drum.lifters.height_m >= 0.5 * cfg.drum.diameter_m)
          fail(path, lr.key("height_m"), "expected less than the drum radius");
      }
      lr.finish();
    }
    // The speed needs the ball diameter (critical speed); read it after [balls].
    r.mark_used("speed_fraction_critical");
    r.mark_used("speed_rpm");
    r.finish();
    drum_volume_m3 = std::numbers::pi / 4.0 * cfg.drum.diameter_m * cfg.drum.diameter_m * cfg.drum.length_m;
  }
  if (const toml::table* b = top.subtable("balls")) {
    Reader r(path, *b, "balls");
    cfg.ball_material = material_of(r, "material", std::nullopt);
    cfg.balls.diameter_m = r.positive("diameter_m");
    if (cfg.balls.diameter_m >= std::min(cfg.drum.diameter_m, cfg.drum.length_m))
      fail(path, r.key("diameter_m"),
           fmt::format("a ball of {} m cannot fit in a drum of diameter {} m and length {} m", cfg.balls.diameter_m,
                       cfg.drum.diameter_m, cfg.drum.length_m));
    const double vball = sphere_volume_m3(cfg.balls.diameter_m);
    if (r.has("count") == r.has("filling_J")) fail(path, "balls", "expected exactly one of count or filling_J");
    if (r.has("count")) {
      const auto c = r.integer("count");
      if (c < 0) fail(path, r.key("count"), "expected >= 0");
      cfg.balls.count = static_cast<std::size_t>(c);
    } else {
      const double j = r.positive("filling_J");
      if (j > 1.0) fail(path, r.key("filling_J"), fmt::format("filling above 100 %: J = {} (expected 0 < J <= 1)", j));
      cfg.balls.count = static_cast<std::size_t>(std::llround(j * drum_volume_m3 * (1.0 - kBedPorosity) / vball));
    }
    read_box(r, path, cfg.ball_box);
    ball_bulk_fraction_J = static_cast<double>(cfg.balls.count) * vball / ((1.0 - kBedPorosity) * drum_volume_m3);
    if (ball_bulk_fraction_J > 1.0)
      fail(path, r.key("count"),
           fmt::format("{} balls of {} m fill {:.0f} % of the drum as a bed (expected <= 100 %)", cfg.balls.count,
                       cfg.balls.diameter_m, 100.0 * ball_bulk_fraction_J));
    r.finish();
  }
  {
    const toml::table& d = require_table("drum");
    Reader r(path, d, "drum");
    const bool has_frac = r.has("speed_fraction_critical"), has_rpm = r.has("speed_rpm");
    if (has_frac == has_rpm) fail(path, "drum", "expected exactly one of speed_fraction_critical or speed_rpm");
    const double ball_d = cfg.balls.count > 0 ? cfg.balls.diameter_m : 0.0;
    const double nc = critical_speed_rev_per_s(cfg.drum.diameter_m, ball_d, 9.81);
    if (has_frac) {
      cfg.drum.speed_fraction_critical = r.non_negative("speed_fraction_critical");
      cfg.drum.speed_rev_per_s = cfg.drum.speed_fraction_critical * nc;
    } else {
      cfg.drum.speed_rev_per_s = r.non_negative("speed_rpm") / 60.0;
      cfg.drum.speed_fraction_critical = cfg.drum.speed_rev_per_s / nc;
    }
  }
  if (const toml::table* f = top.subtable("feed")) {
    Reader r(path, *f, "feed");
    cfg.feed_material = material_of(r, "material", std::nullopt);
    read_box(r, path, cfg.feed_box);
    if (r.has("particle_diameters_m")) {
      // A list of diameters, grouped into classes by explicit edges (coarsest first).
      const std::vector<double> list = r.numbers("particle_diameters_m");
      if (!r.has("class_edges_m"))
        fail(path, r.key("class_edges_m"),
             "missing; expected class edges [e0 > e1 > ... > en] for particle_diameters_m");
      const std::vector<double> edges = r.numbers("class_edges_m");
      if (edges.size() < 2) fail(path, r.key("class_edges_m"), "expected at least two edges");
      for (std::size_t i = 0; i + 1 < edges.size(); ++i)
        if (!(edges[i + 1] < edges[i]) || !(edges[i + 1] > 0.0))
          fail(path, r.key("class_edges_m"), "expected positive, strictly decreasing edges");
      for (const char* k : {"diameter_m", "mass_fraction", "count", "mass_kg", "powder_filling_U"})
        if (r.has(k)) fail(path, r.key(k), "not allowed together with particle_diameters_m");
      cfg.feed.resize(edges.size() - 1);
      for (std::size_t c = 0; c + 1 < edges.size(); ++c) {
        cfg.feed[c].upper_m = edges[c];
        cfg.feed[c].lower_m = edges[c + 1];
      }
      for (double d : list) {
        std::size_t c = 0;
        while (c < cfg.feed.size() && !(d >= cfg.feed[c].lower_m && d < cfg.feed[c].upper_m)) ++c;
        if (!(d > 0.0) || c == cfg.feed.size())
          fail(path, r.key("particle_diameters_m"),
               fmt::format("diameter {} m lies outside the class edges [{}, {})", d, edges.back(), edges.front()));
        if (d >= std::min(cfg.drum.diameter_m, cfg.drum.length_m))
          fail(path, r.key("particle_diameters_m"), "a feed particle does not fit in the drum");
        cfg.feed[c].particle_diameters_m.push_back(d);
      }
      double total_mass = 0.0;
      for (auto& sc : cfg.feed) {
        sc.count = sc.particle_diameters_m.size();
        if (sc.count == 0) fail(path, r.key("class_edges_m"), "a class without particles (remove the edge)");
        sc.diameter_m = *std::min_element(sc.particle_diameters_m.begin(), sc.particle_diameters_m.end());
        double m = 0.0;
        for (double d : sc.particle_diameters_m) m += sphere_volume_m3(d);
        sc.mass_fraction = m;
        total_mass += m;
      }
      for (auto& sc : cfg.feed) sc.mass_fraction /= total_mass;
      r.finish();
    } else {
      std::vector<double> d = r.numbers("diameter_m");
      std::vector<double> w = r.has("mass_fraction")
                                  ? r.numbers("mass_fraction")
                                  : std::vector<double>(d.size(), 1.0 / static_cast<double>(d.size()));
      if (w.size() != d.size())
        fail(path, r.key("mass_fraction"),
             fmt::format("expected {} values (one per diameter_m), got {}", d.size(), w.size()));
      double wsum = 0.0;
      for (std::size_t i = 0; i < d.size(); ++i) {
        if (!(d[i] > 0.0)) fail(path, r.key("diameter_m"), "expected positive diameters");
        if (i > 0 && !(d[i] < d[i - 1]))
          fail(path, r.key("diameter_m"), "expected strictly decreasing diameters (coarsest first)");
        if (w[i] < 0.0) fail(path, r.key("mass_fraction"), "expected mass fractions >= 0");
        wsum += w[i];
      }
      if (std::abs(wsum - 1.0) > 1e-6)
        fail(path, r.key("mass_fraction"), fmt::format("expected fractions summing to 1, got {}", wsum));
      if (d[0] >= std::min(cfg.drum.diameter_m, cfg.drum.length_m))
        fail(path, r.key("diameter_m"), "a feed particle does not fit in the drum");
      const double rho = cfg.materials[cfg.feed_material].density_kg_m3;
      const int nspec = int(r.has("count")) + int(r.has("mass_kg")) + int(r.has("powder_filling_U"));
      if (nspec != 1) fail(path, "feed", "expected exactly one of count, mass_kg or powder_filling_U");
      // Number per class follows the mass fractions: n_i proportional to w_i / d_i^3.
      double total_mass = 0.0;
      if (r.has("count")) {
        const auto c = r.integer("count");
        if (c <= 0) fail(path, r.key("count"), "expected a positive count");
        double sum_w_over_v = 0.0;
        for (std::size_t i = 0; i < d.size(); ++i) sum_w_over_v += w[i] / sphere_volume_m3(d[i]);
        total_mass = static_cast<double>(c) / sum_w_over_v * rho;
      } else if (r.has("mass_kg")) {
        total_mass = r.positive("mass_kg");
      } else {
        const double u = r.positive("powder_filling_U");
        if (u > 1.0)
          fail(path, r.key("powder_filling_U"), fmt::format("filling above 100 %: U = {} (expected 0 < U <= 1)", u));
        if (ball_bulk_fraction_J <= 0.0)
          fail(path, r.key("powder_filling_U"), "U needs balls (it is a fraction of the ball-bed voids)");
        total_mass = u * kBedPorosity * ball_bulk_fraction_J * drum_volume_m3 * (1.0 - kBedPorosity) * rho;
      }
      for (std::size_t i = 0; i < d.size(); ++i) {
        SizeClass sc;
        sc.diameter_m = d[i];
        sc.mass_fraction = w[i];
        sc.count = static_cast<std::size_t>(std::llround(total_mass * w[i] / (rho * sphere_volume_m3(d[i]))));
        if (w[i] > 0.0 && sc.count == 0) sc.count = 1;
        cfg.feed.push_back(sc);
      }
      r.finish();
    }
  }
  if (cfg.balls.count == 0 && cfg.feed.empty()) fail(path, "balls", "expected [balls] or [feed]");

  // Every pair that can meet must be defined: ball, feed and drum materials with each other.
  {
    std::set<int> used{cfg.drum.material};
    if (cfg.balls.count > 0) used.insert(cfg.ball_material);
    if (!cfg.feed.empty()) used.insert(cfg.feed_material);
    for (int a : used)
      for (int b : used)
        if (!cfg.pair_defined[a][b])
          fail(path, "interactions",
               fmt::format("pair [\"{}\", \"{}\"] is not defined", cfg.materials[a].name, cfg.materials[b].name));
  }

  // Solid volume: random insertion jams well below random close packing.
  {
    double solid = static_cast<double>(cfg.balls.count) * sphere_volume_m3(cfg.balls.diameter_m);
    for (const auto& c : cfg.feed) {
      if (c.particle_diameters_m.empty())
        solid += static_cast<double>(c.count) * sphere_volume_m3(c.diameter_m);
      else
        for (double d : c.particle_diameters_m) solid += sphere_volume_m3(d);
    }
    if (solid > 0.35 * drum_volume_m3)
      fail(path, cfg.balls.count > 0 ? "balls.count" : "feed",
           fmt::format("the charge's solid volume is {:.0f} % of the drum volume; random insertion needs <= 35 %",
                       100.0 * solid / drum_volume_m3));
  }

  if (const toml::table* t = top.subtable("run")) {
    Reader r(path, *t, "run");
    cfg.run.settle_s = r.non_negative("settle_s", 0.5);
    cfg.run.record_s = r.positive("record_s", 1.0);
    if (r.has("dt_s")) {
      const toml::node* n = t->get("dt_s");
      r.mark_used("dt_s");
      if (auto s = n->value<std::string>()) {
        if (*s != "auto") fail(path, r.key("dt_s"), "expected a positive number or \"auto\"");
      } else {
        cfg.run.dt_s = r.positive("dt_s");
      }
    }
    const auto seed = r.integer("seed", 1);
    if (seed < 0) fail(path, r.key("seed"), "expected a seed >= 0");
    cfg.run.seed = static_cast<std::uint64_t>(seed);
    cfg.run.max_impact_speed_m_per_s = r.non_negative("max_impact_speed_m_per_s", 0.0);
    cfg.run.threads = r.int32("threads", 1);
    if (cfg.run.threads < 1) fail(path, r.key("threads"), "expected >= 1");
    cfg.run.vtk_interval_s = r.non_negative("vtk_interval_s", 0.0);
    cfg.run.checkpoint_interval_s = r.non_negative("checkpoint_interval_s", 0.0);
    cfg.run.progress_interval_s = r.non_negative("progress_interval_s", 2.0);
    cfg.gravity_m_s2 = r.non_negative("gravity_m_s2", 9.81);
    r.finish();
  }
  if (const toml::table* t = top.subtable("spectra")) {
    Reader r(path, *t, "spectra");
    cfg.spectra.energy_min_J_per_kg = r.positive("energy_min_J_per_kg", 1e-8);
    cfg.spectra.energy_max_J_per_kg = r.positive("energy_max_J_per_kg", 10.0);
    if (cfg.spectra.energy_max_J_per_kg <= cfg.spectra.energy_min_J_per_kg)
      fail(path, r.key("energy_max_J_per_kg"), "expected energy_max_J_per_kg > energy_min_J_per_kg");
    cfg.spectra.bins_per_decade = r.int32("bins_per_decade", 4);
    if (cfg.spectra.bins_per_decade < 1 || cfg.spectra.bins_per_decade > 100)
      fail(path, r.key("bins_per_decade"), "expected 1 ... 100");
    cfg.spectra.raw_impacts = r.boolean("raw_impacts", false);
    cfg.spectra.onset_convention = r.string("onset_convention", "reduced_mass");
    if (cfg.spectra.onset_convention != "reduced_mass" && cfg.spectra.onset_convention != "pfm" &&
        cfg.spectra.onset_convention != "musen")
      fail(path, r.key("onset_convention"), "expected \"reduced_mass\", \"pfm\" or \"musen\"");
    r.finish();
  }
  top.finish();
  return cfg;
}

}  // namespace millpbm::dem
