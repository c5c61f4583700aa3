#include "app/study/study_report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iterator>
#include <limits>

#include "src/common/html.h"

namespace millpbm::study {
namespace {

// One curve of a chart.
struct Series {
  std::string label, color;
  std::vector<double> x, y;
  bool line = true;
  bool dashed = false;
};

struct Axes {
  std::string title, xlabel, ylabel;
  bool log_x = true, log_y = true;
};

const char* const kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e",
                               "#8c564b", "#e377c2", "#17becf", "#7f7f7f", "#bcbd22"};
const char* color(std::size_t k) { return kColors[k % std::size(kColors)]; }

// Tick positions in axis units (log10 of the value on a log axis): round values 1, 2 or 5 times a
// power of ten apart on a linear axis; on a log axis whole decades, or 1, 2, 5 (and within one
// decade every digit) times a power of ten when the range spans under two decades, and round
// linear values under a third of a decade.
std::vector<double> ticks(double lo, double hi, bool log_axis) {
  std::vector<double> out;
  if (log_axis && hi - lo < 0.3) {
    // Under a third of a decade: round values on the linear scale, placed on the log axis.
    for (double v : ticks(std::pow(10.0, lo), std::pow(10.0, hi), false))
      if (v > 0.0) out.push_back(std::log10(v));
    return out;
  }
  if (log_axis && hi - lo < 2.0) {
    const std::vector<double> digits = hi - lo < 1.0 ? std::vector<double>{1, 2, 3, 4, 5, 6, 7, 8, 9}
                                                     : std::vector<double>{1, 2, 5};
    for (int d = static_cast<int>(std::floor(lo)); d <= static_cast<int>(std::ceil(hi)); ++d)
      for (double m : digits) {
        const double v = std::log10(m) + d;
        if (v >= lo - 1e-9 && v <= hi + 1e-9) out.push_back(v);
      }
    return out;
  }
  const double raw = (hi - lo) / 4.0;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  double step = magnitude;
  for (double f : {1.0, 2.0, 5.0, 10.0})
    if (f * magnitude >= raw) {
      step = f * magnitude;
      break;
    }
  if (log_axis) step = std::max(1.0, std::round(step));
  for (double v = std::ceil(lo / step - 1e-9) * step; v <= hi + 1e-9 * step; v += step) out.push_back(v);
  return out;
}

// An SVG chart of several series on log or linear axes (the fit report's chart, estimation/report.cpp,
// with a linear x axis too, for time and for variant numbers).
std::string svg_chart(const Axes& a, const std::vector<Series>& series) {
  const double W = 600, H = 340, L = 70, R = 190, T = 28, B = 46;
  auto usable = [&](double x, double y) {
    return std::isfinite(x) && std::isfinite(y) && (!a.log_x || x > 0.0) && (!a.log_y || y > 0.0);
  };
  auto tx = [&](double x) { return a.log_x ? std::log10(x) : x; };
  auto ty = [&](double y) { return a.log_y ? std::log10(y) : y; };
  double x0 = std::numeric_limits<double>::infinity(), x1 = -x0, y0 = x0, y1 = -x0;
  for (const Series& s : series)
    for (std::size_t k = 0; k < s.x.size(); ++k) {
      if (!usable(s.x[k], s.y[k])) continue;
      x0 = std::min(x0, tx(s.x[k]));
      x1 = std::max(x1, tx(s.x[k]));
      y0 = std::min(y0, ty(s.y[k]));
      y1 = std::max(y1, ty(s.y[k]));
    }
  if (!std::isfinite(x0)) return "<p>(nothing to plot: " + html_escape(a.title) + ")</p>";
  if (x1 - x0 < 1e-12) {
    x0 -= 0.5;
    x1 += 0.5;
  }
  if (!a.log_y) y0 = std::min(y0, 0.0);
  if (y1 - y0 < 1e-12 * std::max(1.0, std::abs(y1))) {
    y0 -= 0.5;
    y1 += 0.5;
  }
  const double pad_x = 0.04 * (x1 - x0);
  x0 -= pad_x;
  x1 += pad_x;
  auto px = [&](double x) { return L + (tx(x) - x0) / (x1 - x0) * (W - L - R); };
  auto py = [&](double y) { return H - B - (ty(y) - y0) / (y1 - y0) * (H - T - B); };
  std::string s = fmt::format(
      "<svg xmlns='http://www.w3.org/2000/svg' width='{0}' height='{1}' font-family='sans-serif' font-size='11'>"
      "<rect width='{0}' height='{1}' fill='white'/>",  // opaque, also when a chart is copied out (scripts/report_chart.py)
      W, H);
  s += fmt::format("<text x='{}' y='16' font-size='13'>{}</text>", L, html_escape(a.title));
  s += fmt::format("<rect x='{}' y='{}' width='{}' height='{}' fill='none' stroke='#444'/>", L, T, W - L - R,
                   H - T - B);
  auto label = [](double v, bool log_axis) {
    return log_axis ? fmt::format("{:g}", std::pow(10.0, v)) : fmt::format("{:g}", std::abs(v) < 1e-12 ? 0.0 : v);
  };
  for (double v : ticks(x0, x1, a.log_x)) {
    const double x = L + (v - x0) / (x1 - x0) * (W - L - R);
    s += fmt::format("<line x1='{0:.1f}' x2='{0:.1f}' y1='{1}' y2='{2}' stroke='#ddd'/><text x='{0:.1f}' y='{3}' "
                     "text-anchor='middle'>{4}</text>",
                     x, T, H - B, H - B + 14, label(v, a.log_x));
  }
  for (double v : ticks(y0, y1, a.log_y)) {
    const double y = H - B - (v - y0) / (y1 - y0) * (H - T - B);
    s += fmt::format("<line x1='{0}' x2='{1}' y1='{2:.1f}' y2='{2:.1f}' stroke='#eee'/>", L, W - R, y);
    s += fmt::format("<text x='{}' y='{:.1f}' text-anchor='end'>{}</text>", L - 4, y + 4, label(v, a.log_y));
  }
  s += fmt::format("<text x='{}' y='{}' text-anchor='middle'>{}</text>", L + (W - L - R) / 2, H - 8,
                   html_escape(a.xlabel));
  s += fmt::format("<text x='14' y='{0}' transform='rotate(-90 14 {0})' text-anchor='middle'>{1}</text>",
                   T + (H - T - B) / 2, html_escape(a.ylabel));
  for (std::size_t k = 0; k < series.size(); ++k) {
    const Series& se = series[k];
    std::string path;
    for (std::size_t q = 0; q < se.x.size(); ++q) {
      if (!usable(se.x[q], se.y[q])) continue;
      path += fmt::format("{}{:.1f},{:.1f} ", path.empty() ? "M" : "L", px(se.x[q]), py(se.y[q]));
      s += fmt::format("<circle cx='{:.1f}' cy='{:.1f}' r='2.6' fill='{}' stroke='{}'/>", px(se.x[q]), py(se.y[q]),
                       se.line ? se.color : "none", se.color);
    }
    if (se.line && !path.empty())
      s += fmt::format("<path d='{}' fill='none' stroke='{}' stroke-width='1.4'{}/>", path, se.color,
                       se.dashed ? " stroke-dasharray='5,3'" : "");
    // The legend: a line sample (dashed like its curve) and the label.
    const double ly = T + 12 + 13.0 * static_cast<double>(k);
    s += fmt::format("<line x1='{}' x2='{}' y1='{}' y2='{}' stroke='{}' stroke-width='1.4'{}/>", W - R + 6, W - R + 22,
                     ly - 4, ly - 4, se.color, se.dashed ? " stroke-dasharray='4,2'" : "");
    s += fmt::format("<text x='{}' y='{}' fill='{}'>{}</text>", W - R + 26, ly, se.color, html_escape(se.label));
  }
  return s + "</svg>";
}

// A legend entry: the variant's values when they are short, else its number (the table above the
// charts lists the values).
std::string variant_label(const VariantResult& v) {
  constexpr std::size_t kLegendChars = 22;
  if (v.value.empty() || v.value.size() > kLegendChars) return fmt::format("variant {}", v.index);
  return fmt::format("{}: {}", v.index, v.value);
}

std::vector<double> sizes_mm(const VariantResult& v) {
  std::vector<double> x;
  for (const ClassRate& r : v.rate_a) x.push_back(r.representative_m * 1e3);
  return x;
}

template <class F>
std::vector<Series> per_variant(const std::vector<VariantResult>& results, F value) {
  std::vector<Series> out;
  for (std::size_t k = 0; k < results.size(); ++k) {
    const VariantResult& v = results[k];
    Series s{variant_label(v), color(k), sizes_mm(v), {}};
    for (std::size_t i = 0; i < v.rate_a.size(); ++i) s.y.push_back(value(v, i));
    out.push_back(std::move(s));
  }
  return out;
}

std::string num(double v) { return std::isfinite(v) ? fmt::format("{:.4g}", v) : "nan"; }

}  // namespace

std::string study_report_html(const StudyDefinition& study, const StudySummary& summary) {
  const std::vector<VariantResult>& results = summary.results;
  std::string h =
      "<!DOCTYPE html><html><head><meta charset='utf-8'><title>millpbm study</title><style>"
      "body{font-family:sans-serif;max-width:1250px;margin:1em auto;color:#222}"
      "table{border-collapse:collapse;font-size:12px}td,th{border:1px solid #ccc;padding:2px 6px;text-align:right}"
      "th{background:#f4f4f4}.charts{display:flex;flex-wrap:wrap;gap:8px}p.note{font-size:13px;color:#444}"
      "</style></head><body>";
  h += fmt::format("<h1>millpbm study: {}</h1>", html_escape(study.source_path));
  h += fmt::format(
      "<p class='note'>Base mill {}, material {}. {} variant{}; {} DEM run{} made by the last call, {} done earlier. "
      "Rates are Vogel&ndash;Peukert form A (contact-work energy) unless stated; the numbers are in study.csv.</p>",
      html_escape(study.mill_path.string()), html_escape(study.material_path.string()), results.size(),
      results.size() == 1 ? "" : "s", summary.runs, summary.runs == 1 ? "" : "s", summary.reused);
  if (!study.set.empty()) {
    h += "<p class='note'>[set]: ";
    for (std::size_t i = 0; i < study.set.size(); ++i)
      h += (i ? ", " : "") + html_escape(study.set[i].key + " = " + study.set[i].value_text);
    h += "</p>";
  }

  h += "<h2>Variants: power and energy</h2><table><tr><th>variant</th><th>parameter</th><th>value</th>"
       "<th>window s</th><th>feed mass kg</th><th>drum power W</th><th>specific energy kWh/t per min</th></tr>";
  for (const VariantResult& v : results)
    h += fmt::format("<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>", v.index,
                     html_escape(v.parameter), html_escape(v.value), num(v.window_s), num(v.feed_mass_kg),
                     num(v.power_W), num(v.specific_energy_kWh_per_t_per_min()));
  h += "</table>";

  h += "<h2>Breakage rates</h2><div class='charts'>";
  {
    std::vector<Series> k = per_variant(results, [](const VariantResult& v, std::size_t i) { return v.rate_a[i].rate_per_s; });
    std::vector<Series> no = per_variant(
        results, [](const VariantResult& v, std::size_t i) { return v.rate_a_no_threshold[i].rate_per_s; });
    for (Series& s : no) {
      s.label += " (no thr.)";
      s.dashed = true;
      k.push_back(std::move(s));
    }
    h += svg_chart({"k_i against size (dashed: no threshold)", "class size x (mm)", "k_A (1/s)"}, k);
    h += svg_chart({"k_i form B (with threshold)", "class size x (mm)", "k_B (1/s)"},
                   per_variant(results, [](const VariantResult& v, std::size_t i) { return v.rate_b[i].rate_per_s; }));
    h += svg_chart({"Energy-specific rate k^E = k M_feed / P", "class size x (mm)", "k^E (t/kWh)"},
                   per_variant(results, [](const VariantResult& v, std::size_t i) {
                     return v.energy_specific_rate_t_per_kWh(v.rate_a[i].rate_per_s);
                   }));
    h += svg_chart({"Collision frequency", "class size x (mm)", "nu_i (1/s)"},
                   per_variant(results,
                               [](const VariantResult& v, std::size_t i) { return v.rate_a[i].collision_freq_per_s; }));
  }
  h += "</div>";

  h += "<h2>The threshold</h2><div class='charts'>";
  {
    std::vector<Series> shares = per_variant(
        results, [](const VariantResult& v, std::size_t i) { return v.rate_a[i].share_impacts_above; });
    std::vector<Series> energy = per_variant(
        results, [](const VariantResult& v, std::size_t i) { return v.rate_a[i].share_energy_above; });
    for (Series& s : shares) s.label += " impacts";
    for (Series& s : energy) {
      s.label += " energy";
      s.dashed = true;
      shares.push_back(std::move(s));
    }
    h += svg_chart({"Share above threshold (dashed: of the energy)", "class size x (mm)", "share", true, false}, shares);
    std::vector<Series> error = per_variant(results, [](const VariantResult& v, std::size_t i) {
      return v.rate_a_no_threshold[i].rate_per_s / v.rate_a[i].rate_per_s;
    });
    std::vector<Series> onset = per_variant(results, [](const VariantResult& v, std::size_t i) {
      return v.rate_a_onset_no_threshold[i].rate_per_s / v.rate_a_onset[i].rate_per_s;
    });
    for (Series& s : error) s.label += " work";
    for (Series& s : onset) {
      s.label += " onset";
      s.dashed = true;
      error.push_back(std::move(s));
    }
    h += svg_chart({"No-threshold error k(no thr.) / k(thr.)", "class size x (mm)", "ratio", true, false}, error);
  }
  h += "</div>";

  h += "<h2>Impact-energy spectra (contact work, all partners)</h2><div class='charts'>";
  for (std::size_t k = 0; k < results.size(); ++k) {
    const VariantResult& v = results[k];
    std::vector<Series> curves;
    for (std::size_t i = 0; i < v.work_histogram.size(); ++i) {
      Series s{fmt::format("class {} ({:.3g} mm)", i + 1, v.rate_a[i].representative_m * 1e3), color(i), {}, {}};
      const double exposure = static_cast<double>(v.rate_a[i].particles) * v.window_s;
      for (std::size_t b = 0; b < v.work_histogram[i].size(); ++b) {
        const double lo = v.bin_edges_J_per_kg[b], hi = v.bin_edges_J_per_kg[b + 1];
        s.x.push_back(std::sqrt(lo * hi));
        // Impacts per particle, second and decade of energy: comparable across bins and classes.
        s.y.push_back(exposure > 0 ? v.work_histogram[i][b] / exposure / std::log10(hi / lo) : 0.0);
      }
      curves.push_back(std::move(s));
    }
    h += svg_chart({"Spectra, " + variant_label(v), "contact work E (J/kg)", "impacts per particle, s, decade"},
                   curves);
  }
  h += "</div>";

  if (results.size() > 1) {
    h += "<h2>Across variants</h2><div class='charts'>";
    Series p{"drum power", color(0), {}, {}};
    Series e{"specific energy", color(1), {}, {}};
    for (const VariantResult& v : results) {
      p.x.push_back(v.index);
      p.y.push_back(v.power_W);
      e.x.push_back(v.index);
      e.y.push_back(v.specific_energy_kWh_per_t_per_min());
    }
    h += svg_chart({"Drum power", "variant", "P (W)", false, false}, {p});
    h += svg_chart({"Specific energy input", "variant", "kWh/t per min of grinding", false, false}, {e});
    // The class quantities across variants, a curve per class, when every variant has the same
    // classes (a sweep of the mill, not of the feed): readable also when the feed is one class.
    bool same_classes = true;
    for (const VariantResult& v : results) same_classes = same_classes && v.rate_a.size() == results[0].rate_a.size();
    if (same_classes) {
      auto across = [&](auto value) {
        std::vector<Series> out;
        for (std::size_t i = 0; i < results[0].rate_a.size(); ++i) {
          Series c{fmt::format("class {} ({:.3g} mm)", i + 1, results[0].rate_a[i].representative_m * 1e3), color(i), {}, {}};
          for (const VariantResult& v : results) {
            c.x.push_back(v.index);
            c.y.push_back(value(v, i));
          }
          out.push_back(std::move(c));
        }
        return out;
      };
      h += svg_chart({"k_A across variants", "variant", "k_A (1/s)", false, true},
                     across([](const VariantResult& v, std::size_t i) { return v.rate_a[i].rate_per_s; }));
      h += svg_chart({"Collision frequency across variants", "variant", "nu_i (1/s)", false, true},
                     across([](const VariantResult& v, std::size_t i) { return v.rate_a[i].collision_freq_per_s; }));
      h += svg_chart({"k^E across variants", "variant", "k^E (t/kWh)", false, true},
                     across([](const VariantResult& v, std::size_t i) {
                       return v.energy_specific_rate_t_per_kWh(v.rate_a[i].rate_per_s);
                     }));
    }
    h += "</div>";
  }

  if (!summary.evolution.empty()) {
    h += "<h2>PSD evolution (DEM &rarr; k_i &rarr; PBM &rarr; DEM ...)</h2><div class='charts'>";
    const std::size_t classes = summary.evolution[0].mass_fraction.size();
    std::vector<Series> k_t, w_t;
    for (std::size_t i = 0; i + 1 < classes; ++i) {
      Series s{fmt::format("class {} ({:.3g} mm)", i + 1, results[0].rate_a[i].representative_m * 1e3), color(i), {}, {}};
      Series w = s;
      for (const EvolutionStep& st : summary.evolution) {
        s.x.push_back(st.time_min);
        s.y.push_back(st.rate_A_per_s[i]);
        w.x.push_back(st.time_min);
        w.y.push_back(st.mass_fraction[i]);
      }
      k_t.push_back(std::move(s));
      w_t.push_back(std::move(w));
    }
    Series pan{"pan (fines)", color(classes - 1), {}, {}};
    for (const EvolutionStep& st : summary.evolution) {
      pan.x.push_back(st.time_min);
      pan.y.push_back(st.mass_fraction.back());
    }
    w_t.push_back(pan);
    h += svg_chart({"k_i(t): is k time-invariant?", "grinding time (min)", "k_A (1/s)", false, true}, k_t);
    h += svg_chart({"Mass fraction per class", "grinding time (min)", "mass fraction", false, false}, w_t);
    h += "</div><table><tr><th>step</th><th>time min</th>";
    for (std::size_t i = 0; i + 1 < classes; ++i) h += fmt::format("<th>k_{} 1/s</th>", i + 1);
    h += "</tr>";
    for (const EvolutionStep& st : summary.evolution) {
      h += fmt::format("<tr><td>{}</td><td>{}</td>", st.step, num(st.time_min));
      for (std::size_t i = 0; i + 1 < classes; ++i) h += "<td>" + num(st.rate_A_per_s[i]) + "</td>";
      h += "</tr>";
    }
    h += "</table>";
  }

  h += "<h2>Per class</h2><table><tr><th>variant</th><th>class</th><th>x mm</th><th>N</th><th>nu 1/s</th>"
       "<th>share above</th><th>energy share above</th><th>k_A 1/s</th><th>k_B 1/s</th><th>k_A no thr. 1/s</th>"
       "<th>k no thr./k (work)</th><th>k no thr./k (onset)</th><th>k^E t/kWh</th></tr>";
  for (const VariantResult& v : results)
    for (std::size_t i = 0; i < v.rate_a.size(); ++i) {
      const ClassRate& a = v.rate_a[i];
      h += fmt::format(
          "<tr><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>"
          "<td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
          v.index, i + 1, num(a.representative_m * 1e3), a.particles, num(a.collision_freq_per_s),
          num(a.share_impacts_above), num(a.share_energy_above), num(a.rate_per_s), num(v.rate_b[i].rate_per_s),
          num(v.rate_a_no_threshold[i].rate_per_s), num(v.rate_a_no_threshold[i].rate_per_s / a.rate_per_s),
          num(v.rate_a_onset_no_threshold[i].rate_per_s / v.rate_a_onset[i].rate_per_s),
          num(v.energy_specific_rate_t_per_kWh(a.rate_per_s)));
    }
  h += "</table></body></html>\n";
  return h;
}

}  // namespace millpbm::study
