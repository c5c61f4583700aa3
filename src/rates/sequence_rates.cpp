#include "src/rates/sequence_rates.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <stdexcept>

#include "src/common/csv_number.h"
#include "src/common/hdf5_file.h"
#include "src/common/input_error.h"
#include "src/common/toml_reader.h"
#include "src/spectra/spectra.h"

namespace millpbm {

SequenceMaterial load_sequence_material(const std::string& path) {
  const toml::table root = read_toml_file(path);
  TableReader t(&root, "", path);
  SequenceMaterial m;
  const std::string model = t.choice("model", {"vogel_peukert", "ufrj"}, "vogel_peukert");
  m.ufrj = model == "ufrj";
  if (m.ufrj) {
    m.ufrj_material = read_ufrj_material(t);
  } else {
    m.vogel_peukert = read_vogel_peukert_constants(t);
  }
  t.text_or("name", "");  // free text for the user, not used
  t.text_or("source", "");
  t.finish();
  return m;
}

double fit_first_order_per_s(const std::vector<double>& times_s, const std::vector<double>& survival) {
  double t_max = 0.0;
  for (double t : times_s) t_max = std::max(t_max, t);
  if (!(t_max > 0.0)) return NAN;
  auto cost = [&](double k) {
    double c = 0.0;
    for (std::size_t j = 0; j < times_s.size(); ++j)
      if (times_s[j] > 0.0) {
        const double r = survival[j] - std::exp(-k * times_s[j]);
        c += r * r;
      }
    return c;
  };
  // Golden-section search on [0, 50 / t_max] (exposure.py's bracket), to 1e-12 relative.
  constexpr double g = 0.6180339887498949;
  double a = 0.0, b = 50.0 / t_max;
  double c = b - g * (b - a), d = a + g * (b - a), fc = cost(c), fd = cost(d);
  for (int it = 0; it < 300 && b - a > 1e-13 * (1.0 + std::abs(a)); ++it) {
    if (fc < fd) {
      b = d;
      d = c;
      fd = fc;
      c = b - g * (b - a);
      fc = cost(c);
    } else {
      a = c;
      c = d;
      fc = fd;
      d = a + g * (b - a);
      fd = cost(d);
    }
  }
  return 0.5 * (a + b);
}

namespace {

// Per feed particle: its class and (UFRJ) the slot of its nodes; −1 before its first impact.
struct ParticleState {
  std::vector<std::int32_t> klass;
  std::vector<double> hazard;        // Vogel–Peukert: A_p
  std::vector<std::int32_t> slot;    // UFRJ: index into the node arrays
  std::vector<std::int32_t> first_alive;  // UFRJ: nodes below this index have broken
  std::vector<double> strength;      // UFRJ: K current strengths per hit particle, ascending
};

}  // namespace

SequenceResult sequence_survival(const std::string& spectra_path, const SequenceMaterial& material,
                                 const SequenceOptions& options) {
  dem::ImpactStream stream(spectra_path, options.chunk);
  const dem::Spectra& h = stream.header();
  const bool work = options.energy == ImpactEnergy::kWork;
  if (work && !h.has_contact_work)
    throw InputError(spectra_path + ": no contact work in these spectra; use --energy onset");
  SequenceResult out;
  out.window_s = h.window_s;
  out.window_start_s = std::isfinite(options.window_start_s) ? options.window_start_s : h.window_start_s;
  if (!std::isfinite(out.window_start_s))
    throw InputError(spectra_path + ": '/@window_start_s': missing (a spectra.h5 of an older millpbm): give "
                                    "--window-start-s (the run's settle_s)");
  out.times_s = options.times_s;
  if (out.times_s.empty()) {
    if (options.points < 1) throw InputError("--points: expected at least 1");
    for (int j = 0; j <= options.points; ++j) out.times_s.push_back(h.window_s * j / options.points);
  }
  for (std::size_t j = 0; j < out.times_s.size(); ++j)
    if (!(out.times_s[j] >= 0.0) || (j > 0 && !(out.times_s[j] > out.times_s[j - 1])) ||
        out.times_s[j] > h.window_s * (1.0 + 1e-12))
      throw InputError(fmt::format("--times: expected increasing times in [0, {}] s (the recording window), got {}",
                                   h.window_s, out.times_s[j]));
  const std::size_t nc = h.classes.size(), nt = out.times_s.size();
  if (!(h.particles > 0)) throw InputError(spectra_path + ": '/@particles': expected the run's particle count");
  const auto np = static_cast<std::size_t>(h.particles);
  const dem::UfrjMaterial& um = material.ufrj_material;
  const int nodes = !material.ufrj ? 0 : um.sigma_ln > 0.0 ? std::max(1, options.strength_nodes) : 1;
  out.strength_nodes = nodes;
  const auto K = static_cast<std::size_t>(nodes);
  std::vector<double> node_u(K);
  for (std::size_t j = 0; j < K; ++j) node_u[j] = (static_cast<double>(j) + 0.5) / static_cast<double>(K);

  ParticleState st;
  st.klass.assign(np, -1);
  if (material.ufrj) {
    st.slot.assign(np, -1);
  } else {
    st.hazard.assign(np, 0.0);
  }
  out.classes.resize(nc);
  for (std::size_t c = 0; c < nc; ++c) {
    SequenceClass& sc = out.classes[c];
    sc.upper_m = h.classes[c].upper_m;
    sc.lower_m = h.classes[c].lower_m;
    sc.representative_m = h.classes[c].representative_m;
    sc.particles = h.classes[c].particles;
    sc.survival.assign(nt, 1.0);
  }
  // S_seq of every class now, into column j.
  auto snapshot = [&](std::size_t j) {
    std::vector<double> sum(nc, 0.0);
    std::vector<std::int64_t> hit(nc, 0);
    for (std::size_t p = 0; p < np; ++p) {
      const std::int32_t c = st.klass[p];
      if (c < 0) continue;
      const auto cu = static_cast<std::size_t>(c);
      ++hit[cu];
      if (material.ufrj)
        sum[cu] += static_cast<double>(K - static_cast<std::size_t>(st.first_alive[static_cast<std::size_t>(st.slot[p])])) /
                   static_cast<double>(K);
      else
        sum[cu] += std::exp(-st.hazard[p]);
    }
    for (std::size_t c = 0; c < nc; ++c) {
      SequenceClass& sc = out.classes[c];
      if (hit[c] > sc.particles)
        throw InputError(fmt::format("{}: class {}: {} particles hit, the file counts {}", spectra_path, c + 1, hit[c],
                                     sc.particles));
      sc.survival[j] = sc.particles > 0 ? (sum[c] + static_cast<double>(sc.particles - hit[c])) /
                                               static_cast<double>(sc.particles)
                                         : NAN;
      if (j + 1 == nt) sc.particles_hit = hit[c];
    }
  };

  const double f = material.vogel_peukert.f_mat_kg_per_J_m, xw = material.vogel_peukert.x_w_min_J_m_per_kg;
  std::size_t j = 0;
  double previous = -INFINITY;
  std::uint64_t index = 0;
  dem::ImpactChunk chunk;
  while (stream.next(chunk)) {
    for (std::size_t k = 0; k < chunk.size(); ++k, ++index) {
      if (chunk.time_s[k] < previous)
        throw InputError(fmt::format("{}: '/impacts/time_s': impact {} began at {} s, before impact {} ({} s): the "
                                     "table is not in the order the impacts began",
                                     spectra_path, index, chunk.time_s[k], index - 1, previous));
      previous = chunk.time_s[k];
      const double t = chunk.time_s[k] - out.window_start_s;
      while (j < nt && t > out.times_s[j]) snapshot(j++);
      if (j == nt) continue;  // after the last time: read, not used
      const std::int32_t p = chunk.particle[k], c = chunk.size_class[k] - 1;
      if (p < 0 || static_cast<std::size_t>(p) >= np || c < 0 || static_cast<std::size_t>(c) >= nc)
        throw InputError(fmt::format("{}: '/impacts': impact {}: particle {} of class {} outside the run's {} particles "
                                     "and {} classes",
                                     spectra_path, index, p, c + 1, np, nc));
      const auto pu = static_cast<std::size_t>(p);
      if (st.klass[pu] >= 0 && st.klass[pu] != c)
        throw InputError(fmt::format("{}: '/impacts': particle {} is in classes {} and {}", spectra_path, p,
                                     st.klass[pu] + 1, c + 1));
      st.klass[pu] = c;
      ++out.classes[static_cast<std::size_t>(c)].impacts;
      ++out.impacts_read;
      const double x = chunk.diameter_m[k];
      const double e = work ? chunk.contact_work_J_per_kg[k] : chunk.onset_J_per_kg[k];
      if (!material.ufrj) {
        // exposure.py's a_i = f_Mat (x_i E_i − x·W_min)⁺, in its operation order.
        st.hazard[pu] += f * std::max(x * e - xw, 0.0);
        continue;
      }
      if (st.slot[pu] < 0) {  // first impact: the particle's K nodes of F at its own diameter
        st.slot[pu] = static_cast<std::int32_t>(st.first_alive.size());
        st.first_alive.push_back(0);
        for (std::size_t q = 0; q < K; ++q) st.strength.push_back(dem::ufrj_strength_at_J_per_kg(um, x, node_u[q]));
      }
      const auto s = static_cast<std::size_t>(st.slot[pu]);
      double* node = st.strength.data() + s * K;
      auto alive = static_cast<std::size_t>(st.first_alive[s]);
      // The strength map E → E(1 − D(e/E)) is increasing, so the nodes stay in ascending order and
      // those that break are the weakest: a prefix.
      while (alive < K && e >= node[alive]) ++alive;
      st.first_alive[s] = static_cast<std::int32_t>(alive);
      if (e > 0.0)
        for (std::size_t q = alive; q < K; ++q) node[q] = dem::ufrj_weakened_strength(node[q], e, um.gamma_damage);
    }
  }
  while (j < nt) snapshot(j++);
  out.state_bytes = st.klass.capacity() * sizeof(std::int32_t) + st.hazard.capacity() * sizeof(double) +
                    st.slot.capacity() * sizeof(std::int32_t) + st.first_alive.capacity() * sizeof(std::int32_t) +
                    st.strength.capacity() * sizeof(double);
  for (SequenceClass& sc : out.classes) {
    const double T = out.times_s.back();
    const double s_end = sc.survival.back();
    sc.k_window_per_s = T > 0.0 ? -std::log(s_end) / T : NAN;
    double sty = 0.0, stt = 0.0;
    for (std::size_t q = 0; q < nt; ++q)
      if (out.times_s[q] > 0.0) {
        sty += out.times_s[q] * -std::log(sc.survival[q]);
        stt += out.times_s[q] * out.times_s[q];
      }
    sc.k_slope_per_s = stt > 0.0 ? sty / stt : NAN;
    sc.k_fit_per_s = fit_first_order_per_s(out.times_s, sc.survival);
  }
  return out;
}

void write_sequence_csv(const SequenceResult& r, const std::string& curve_path, const std::string& rates_path,
                        const std::string& header_comment) {
  {
    std::ofstream os(curve_path, std::ios::trunc);
    if (!os) throw std::runtime_error("cannot write " + curve_path);
    os << "# " << header_comment << "\n# survival: the unbroken share of each feed class's particles, S_seq(t)\n";
    os << "time_s";
    for (std::size_t c = 0; c < r.classes.size(); ++c) os << fmt::format(",survival_class_{}_fraction", c + 1);
    os << "\n";
    for (std::size_t j = 0; j < r.times_s.size(); ++j) {
      os << csv_number(r.times_s[j]);
      for (const SequenceClass& c : r.classes) os << "," << csv_number(c.survival[j]);
      os << "\n";
    }
    if (!os) throw std::runtime_error("error writing " + curve_path);
  }
  std::ofstream os(rates_path, std::ios::trunc);
  if (!os) throw std::runtime_error("cannot write " + rates_path);
  os << "# " << header_comment << "\n";
  os << "class,upper_um,lower_um,representative_um,particles,particles_hit,impacts,k_window_per_s,k_slope_per_s,"
        "k_fit_per_s\n";
  for (std::size_t i = 0; i < r.classes.size(); ++i) {
    const SequenceClass& c = r.classes[i];
    os << fmt::format("{},{},{},{},{},{},{},{},{},{}\n", i + 1, csv_number_um(c.upper_m), csv_number_um(c.lower_m),
                      csv_number_um(c.representative_m), c.particles, c.particles_hit, c.impacts,
                      csv_number(c.k_window_per_s), csv_number(c.k_slope_per_s), csv_number(c.k_fit_per_s));
  }
  if (!os) throw std::runtime_error("error writing " + rates_path);
}

void write_sequence_h5(const SequenceResult& r, const std::string& path, const std::string& header_comment) {
  Hdf5File h5(path);
  h5.attribute("/", "format", "millpbm-sequence-rates");
  h5.attribute("/", "version", 1.0);
  h5.attribute("/", "description", header_comment);
  h5.attribute("/", "window_s", r.window_s);
  h5.attribute("/", "window_start_s", r.window_start_s);
  h5.attribute("/", "strength_nodes", static_cast<double>(r.strength_nodes));
  h5.write("times_s", r.times_s, "s");
  const std::size_t nc = r.classes.size(), nt = r.times_s.size();
  std::vector<double> s(nc * nt), upper, lower, rep, kw, ks, kf;
  std::vector<long long> particles, hit, impacts;
  for (std::size_t c = 0; c < nc; ++c) {
    const SequenceClass& sc = r.classes[c];
    for (std::size_t j = 0; j < nt; ++j) s[c * nt + j] = sc.survival[j];
    upper.push_back(sc.upper_m);
    lower.push_back(sc.lower_m);
    rep.push_back(sc.representative_m);
    kw.push_back(sc.k_window_per_s);
    ks.push_back(sc.k_slope_per_s);
    kf.push_back(sc.k_fit_per_s);
    particles.push_back(sc.particles);
    hit.push_back(sc.particles_hit);
    impacts.push_back(sc.impacts);
  }
  h5.write("survival_fraction", s, "1", nc, nt);
  h5.create_group("classes");
  h5.write("classes/upper_m", upper, "m");
  h5.write("classes/lower_m", lower, "m");
  h5.write("classes/representative_m", rep, "m");
  h5.write_ints("classes/particles", particles);
  h5.write_ints("classes/particles_hit", hit);
  h5.write_ints("classes/impacts", impacts);
  h5.write("classes/k_window_per_s", kw, "1/s");
  h5.write("classes/k_slope_per_s", ks, "1/s");
  h5.write("classes/k_fit_per_s", kf, "1/s");
}

}  // namespace millpbm
