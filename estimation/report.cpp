#include "estimation/report.h"

#include <fmt/format.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>

#include "src/common/csv_number.h"
#include "src/common/hdf5_file.h"
#include "src/common/html.h"
#include "src/common/input_error.h"
#include "src/common/svg_chart.h"
#include "src/common/units.h"
#include "src/pbm/params_file.h"
#include "src/pbm/size_statistics.h"

namespace millpbm::estimation {
namespace {

// A CSV number: the shortest text that reads back exactly (src/common/csv_number.h).
std::string num(double v) { return std::isfinite(v) ? csv_number(v) : "nan"; }
// A unit as a person reads it after a value: a dimensionless one as "–".
std::string unit_text(const std::string& unit) { return unit == "1" || unit.empty() ? "–" : unit == "um" ? "µm" : unit; }
std::string interval_end(double v, const char* open) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : open; }
// An interval end that may be open: empty then (a spreadsheet reads an empty cell as no value).
std::string empty_if_nan(double v) { return std::isfinite(v) ? csv_number(v) : ""; }
// A bound to six digits: bounds are read by people, not back into a fit, and μ's (10⁻³ and 10³
// times the top size) would otherwise print as 4.000000000000001.
std::string bound_text(double v) { return std::isfinite(v) ? fmt::format("{:.6g}", v) : ""; }
// A value that is read back (params.csv into `predict --params`): the shortest text that reads
// back as the same double, so that the prediction uses exactly the fitted parameters.
std::string exact(double v) { return std::isfinite(v) ? fmt::format("{}", v) : "nan"; }

void write_text(const std::filesystem::path& target, const std::string& text) {
  std::FILE* f = std::fopen(target.c_str(), "wb");
  if (!f) throw InputError(target.string() + ": cannot write");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) throw InputError(target.string() + ": write failed (disk full?)");
}

// Flags as a person reads them: "a; b" (the files keep "a;b", which whole-word matching splits).
std::string readable_flags(const std::string& flags) {
  std::string out;
  for (char c : flags) out += c == ';' ? std::string("; ") : std::string(1, c);
  return out;
}

}  // namespace

std::string psd_fit_csv(const FitResult& r) {
  std::string out =
      "time_min,class,upper_um,lower_um,measured,predicted,predicted_ci95_low,predicted_ci95_high,sd,"
      "weighted_residual\n";
  const std::size_t n = r.sieve_upper_edges_m.size();
  for (std::size_t t = 0; t < r.times_s.size(); ++t)
    for (std::size_t i = 0; i < n; ++i) {
      const double lower_m = i + 1 < n ? r.sieve_upper_edges_m[i + 1] : 0.0;
      out += fmt::format("{},{},{},{},{},{},{},{},{},{}\n", csv_number_min(r.times_s[t]), i + 1,
                         csv_number_um(r.sieve_upper_edges_m[i]), csv_number_um(lower_m), num(r.measured[t][i]),
                         num(r.predicted[t][i]), num(r.predicted_ci95_low[t][i]), num(r.predicted_ci95_high[t][i]),
                         num(r.std_dev[t][i]), num(r.weighted_residual[t][i]));
    }
  return out;
}


std::string rates_csv(const FitResult& r, const DemRates* dem) {
  std::string out = "class,upper_um,lower_um,k_fit_per_min,k_fit_ci95_low_per_min,k_fit_ci95_high_per_min";
  if (dem) out += ",k_dem_per_min,k_dem_no_threshold_per_min,ratio_fit_to_dem,ratio_fit_to_dem_no_threshold";
  out += ",k_fit_profile_low_per_min,k_fit_profile_high_per_min,k_fit_flags\n";
  const std::size_t n = r.rate_per_min.size();
  for (std::size_t i = 0; i + 1 < n; ++i) {
    out += fmt::format("{},{},{},{},{},{}", i + 1, csv_number_um(r.model_upper_edges_m[i]),
                       csv_number_um(r.model_upper_edges_m[i + 1]), num(r.rate_per_min[i]), num(r.rate_ci95_low_per_min[i]),
                       num(r.rate_ci95_high_per_min[i]));
    if (dem)
      out += fmt::format(",{},{},{},{}", num(dem->rate_per_min[i]), num(dem->rate_no_threshold_per_min[i]),
                         num(r.rate_per_min[i] / dem->rate_per_min[i]),
                         num(r.rate_per_min[i] / dem->rate_no_threshold_per_min[i]));
    const bool profiled = i < r.rate_profile_flags.size();
    out += fmt::format(",{},{},{}\n", profiled ? empty_if_nan(r.rate_profile_low_per_min[i]) : "",
                       profiled ? empty_if_nan(r.rate_profile_high_per_min[i]) : "", r.rate_flags(i));
  }
  return out;
}

std::string psd_stats_csv(const FitResult& r) {
  // x10, x50, x80 of what was measured and of what the fit predicts, on the sieve grid.
  std::string out = "time_min,x10_um,x50_um,x80_um,source\n";
  for (const auto& [source, table] : {std::pair{"measured", &r.measured}, std::pair{"fitted", &r.predicted}})
    for (std::size_t t = 0; t < r.times_s.size() && t < table->size(); ++t) {
      out += csv_number_min(r.times_s[t]);
      for (double p : kCharacteristicPassing)
        out += fmt::format(",{}", csv_number_um(size_at_passing_m(r.sieve_upper_edges_m, (*table)[t], p)));
      out += fmt::format(",{}\n", source);
    }
  return out;
}

std::string params_csv(const FitResult& r, const FitOptions& options, const MeasuredPsd& data,
                       const FitProvenance& provenance) {
  // Provenance in '#' lines above the exact header (issue 19); `predict --params` reads the status.
  auto one_line = [](std::string text) {
    std::replace(text.begin(), text.end(), '\n', ' ');
    std::replace(text.begin(), text.end(), '\r', ' ');
    return text;
  };
  std::string out = fmt::format("# {} {} ({})\n", kParamsStatusPrefix,
                                r.converged ? kParamsStatusConverged : kParamsStatusNotConverged, one_line(r.termination));
  if (!provenance.command_line.empty()) out += "# command: " + one_line(provenance.command_line) + "\n";
  out += "# data: " + one_line(data.source.string()) + "\n";
  if (!provenance.data_sha256.empty()) out += "# data_sha256: " + provenance.data_sha256 + "\n";
  if (!provenance.version.empty()) out += "# millpbm_version: " + one_line(provenance.version) + "\n";
  if (!provenance.date_utc.empty()) out += "# date_utc: " + provenance.date_utc + "\n";
  out += std::string(kParamsCsvHeader) + "\n";
  for (const auto& p : r.parameters)
    out += fmt::format("{},{},{},{},{},{},{},{},{},{},{}\n", p.name, exact(p.value), num(p.std_error), num(p.ci95_low),
                       num(p.ci95_high), p.unit, empty_if_nan(p.profile_low), empty_if_nan(p.profile_high), p.flags,
                       bound_text(p.lower_bound), bound_text(p.upper_bound));
  // Without these a case of other kinetics (or another reference size) would predict something
  // else than was fitted; as rows, not a column, so that a hand-written name,value file can carry them too.
  out += fmt::format("{},1,nan,nan,nan,1,,,setting,,\n", options.kinetics->params_row());
  if (options.kinetics->factor != nullptr) {  // κ(F): F counts the classes at or below the reference size
    const double reference_m =
        options.kinetics_reference_m > 0.0 ? options.kinetics_reference_m : data.upper_edges_m.back();
    // The size came from µm text (a sieve edge or --kinetics-reference-um) as text × 1e-6; back in µm
    // it is that text again (csv_number_um), which predict turns into the same metres.
    out += fmt::format("kinetics_reference_um,{},nan,nan,nan,um,,,setting,,\n", csv_number_um(reference_m));
  }
  return out;
}

std::string summary_text(const FitResult& r) {
  std::string s = fmt::format("millpbm fit: model {}, {} observations, {} free parameters, Jacobian from {}\n", r.model,
                              r.observations, r.free_index.size(), r.jacobian);
  s += fmt::format("  cost {:.6g} (½ Σ weighted residual²), {} iterations, {}: {}\n", r.cost, r.iterations,
                   r.converged ? "converged" : "NOT converged", r.termination);
  s += fmt::format("  RMSE {:.3g} (mass fraction), R² {:.6f}, AIC {:.2f}, BIC {:.2f}, {} start(s), {:.4g} s\n", r.rmse,
                   r.r_squared, r.aic, r.bic, r.starts.size(), r.seconds);
  if (r.start_fit_seconds > 0.0)
    s += fmt::format("  time: {:.4g} s for the fit(s) that give the start ({}), {:.4g} s in ceres::Solve, {:.4g} s "
                     "for the rest (set-up, covariance, identifiability, predictions)\n",
                     r.start_fit_seconds, r.start_fit, r.solver_seconds,
                     r.seconds - r.solver_seconds - r.start_fit_seconds);
  else
    s += fmt::format("  time: {:.4g} s in ceres::Solve, {:.4g} s for the rest (set-up, covariance, identifiability, "
                     "predictions)\n",
                     r.solver_seconds, r.seconds - r.solver_seconds);
  s += fmt::format("  forward solves: {} in closed form (exact), {} integrated by CVODES\n", r.forward_solves_closed_form,
                   r.forward_solves_integrated);
  s += "  error model: " + r.error_model + "\n";
  if (r.profile_evaluations > 0)
    s += fmt::format("  profile intervals: {} model evaluations, {:.3g} s\n", r.profile_evaluations, r.profile_seconds);
  if (r.starts.size() > 1) {
    double worst = 0.0;
    for (const auto& st : r.starts)
      if (st.usable) worst = std::max(worst, st.final_cost);
    s += fmt::format("  starts: {} of {} reached the best cost (within 1e-6 relative); the worst usable ended at {:.6g}\n",
                     r.starts_at_best, r.starts.size(), worst);
  }
  // Without profiles (--no-profile-intervals, a robust loss) an empty end means "not computed", not "open".
  const bool profiled = r.profile_evaluations > 0;
  for (const auto& p : r.parameters) {
    if (p.fixed)
      s += fmt::format("  {:<22} {:>14.6g} {:<6} (fixed)\n", p.name, p.value, unit_text(p.unit));
    else
      s += fmt::format("  {:<22} {:>14.6g} {:<6} {}Wald {}{}\n", p.name, p.value, unit_text(p.unit),
                       profiled ? fmt::format("profile 95 % [{}, {}]  ", interval_end(p.profile_low, "open"),
                                              interval_end(p.profile_high, "open"))
                                : std::string(),
                       p.identifiable ? fmt::format("± {:.3g} [{:.6g}, {:.6g}]", p.std_error, p.ci95_low, p.ci95_high)
                                      : std::string("not identifiable"),
                       p.flags.empty() ? "" : "  (" + readable_flags(p.flags) + ")");
  }
  for (const auto& w : r.non_identifiable) s += "  warning: " + w + "\n";
  for (const auto& w : r.warnings) s += "  warning: " + w + "\n";
  return s;
}

std::string comparison_summary_text(const KineticsComparison& c) {
  std::string s = "millpbm fit --compare-kinetics: the same model with every kinetics candidate (kinetics.csv)\n";
  s += fmt::format("  {:<22} {:>4} {:>14} {:>12} {:>12} {:>10} {:>10}\n", "kinetics", "free", "cost", "AIC", "BIC",
                   "R²", "ΔAIC");
  for (const KineticsCandidate& k : c.candidates) {
    if (!k.fitted) {
      s += fmt::format("  {:<22} not fitted: {}\n", KineticsFormToString(k.kinetics), k.failure);
      continue;
    }
    s += fmt::format("  {:<22} {:>4} {:>14.6g} {:>12.2f} {:>12.2f} {:>10.6f} {:>10.2f}  ({} starts, {:.3g} s){}\n",
                     KineticsFormToString(k.kinetics), k.result.free_index.size(), k.result.cost, k.result.aic,
                     k.result.bic, k.result.r_squared, k.delta_aic, k.fits, k.seconds,
                     k.flags.empty() ? "" : "  flags: " + k.flags);
  }
  s += "  " + c.verdict() + "\n";
  s += fmt::format("  the outputs below are {}'s ({})\n", KineticsFormToString(c.reported_candidate().kinetics),
                   c.reported_because);
  return s;
}

namespace {

// --compare-kinetics: the table of kinetics.csv, the verdict, and the top size's disappearance,
// whose curvature is what tells the candidates apart (straight: first order).
std::string comparison_section(const KineticsComparison& c) {
  std::string h = "<h2>Kinetics: is grinding first order?</h2>";
  h += fmt::format(
      "<p>The same model was fitted with each kinetics, from several starts each, every candidate that "
      "contains first order also from first order's optimum; the outputs in this folder are those of "
      "<b>{}</b> ({}). AIC = N ln(2·cost/N) + 2P. A flag says why a candidate may not describe the "
      "data (a kinetic parameter on its bound, structured residuals, the top size missed: "
      "estimation/README.md, Comparing kinetics).</p>",
      KineticsFormToString(c.reported_candidate().kinetics), html_escape(c.reported_because));
  h += "<table><tr><th>kinetics</th><th>free parameters</th><th>cost</th><th>AIC</th><th>BIC</th><th>R²</th>"
       "<th>ΔAIC</th><th>starts</th><th>flags</th></tr>";
  for (const KineticsCandidate& k : c.candidates) {
    if (!k.fitted) {
      h += fmt::format("<tr><td style='text-align:left'>{}</td><td colspan='8' class='warn'>not fitted: {}</td></tr>",
                       KineticsFormToString(k.kinetics), html_escape(k.failure));
      continue;
    }
    h += fmt::format(
        "<tr><td style='text-align:left'>{}</td><td>{}</td><td>{:.6g}</td><td>{:.2f}</td><td>{:.2f}</td>"
        "<td>{:.6f}</td><td>{:.2f}</td><td>{}</td><td class='flag'>{}</td></tr>",
        KineticsFormToString(k.kinetics), k.result.free_index.size(), k.result.cost, k.result.aic, k.result.bic,
        k.result.r_squared, k.delta_aic, k.fits, html_escape(k.flags));
  }
  h += "</table>";
  // Measured: black markers; each candidate a line of its own colour and dash (first order solid).
  chart::Chart top{"ln m_1(t)/m_1(0), top sieve class", {"time (min)", false, true}, {"ln m_1(t)/m_1(0)"}, {}};
  chart::Series measured = chart::markers("measured", 0);
  measured.color = "#000000";
  for (std::size_t t = 0; t < c.measured_times_s.size(); ++t) {
    measured.x.push_back(units::s_to_minutes(c.measured_times_s[t]));
    measured.y.push_back(c.measured_top_size_log_ratio[t]);
  }
  for (std::size_t q = 0; q < c.candidates.size(); ++q) {
    const KineticsCandidate& k = c.candidates[q];
    if (!k.fitted) continue;
    chart::Series curve = chart::line(KineticsFormToString(k.kinetics), q);
    curve.line = q == 0 ? chart::Line::solid : q % 2 ? chart::Line::dashed : chart::Line::dotted;
    for (std::size_t t = 0; t < k.curve_times_s.size(); ++t) {
      curve.x.push_back(units::s_to_minutes(k.curve_times_s[t]));
      curve.y.push_back(k.top_size_log_ratio[t]);
    }
    top.series.push_back(std::move(curve));
  }
  top.series.push_back(std::move(measured));
  h += "<p>The top size's disappearance: first order is a straight line of slope −k_1; a line that bends "
       "towards zero means the top size slows down as grinding proceeds (fines cushioning it, or the weak "
       "particles going first).</p>";
  h += "<div class='charts'>" + chart::svg(top) + "</div>";
  return h;
}

// A size in µm for a table: four significant digits, "–" in the pan or where a value is missing.
std::string size_cell(double size_m) {
  return std::isfinite(size_m) ? fmt::format("{:.4g}", units::m_to_um(size_m)) : std::string("–");
}

// x10, x50, x80 of every time, measured beside fitted (psd_fit_stats.csv's numbers, in µm), and x80
// against time: measured as markers, fitted as a line, on a log size axis.
std::string characteristic_sizes(const FitResult& r) {
  std::string h =
      "<h2>Characteristic sizes x10, x50, x80</h2><p>The sizes 10 %, 50 % and 80 % of the mass passes "
      "(log-linear between sieve edges; – where it falls in the pan), measured and fitted, in µm; "
      "psd_fit_stats.csv has the same numbers.</p><table><tr><th rowspan='2'>time (min)</th>";
  for (double p : kCharacteristicPassing) h += fmt::format("<th colspan='2'>x{:g} (µm)</th>", 100.0 * p);
  h += "</tr><tr>";
  for (std::size_t q = 0; q < std::size(kCharacteristicPassing); ++q) h += "<th>measured</th><th>fitted</th>";
  h += "</tr>";
  for (std::size_t t = 0; t < r.times_s.size() && t < r.measured.size() && t < r.predicted.size(); ++t) {
    h += fmt::format("<tr><td>{:g}</td>", units::s_to_minutes(r.times_s[t]));
    for (double p : kCharacteristicPassing)
      h += "<td>" + size_cell(size_at_passing_m(r.sieve_upper_edges_m, r.measured[t], p)) + "</td><td>" +
           size_cell(size_at_passing_m(r.sieve_upper_edges_m, r.predicted[t], p)) + "</td>";
    h += "</tr>";
  }
  h += "</table>";
  chart::Chart x80{"x80 (P80) against grinding time", {"time (min)", false, true}, {"x80 (µm)", true}, {}};
  chart::Series measured = chart::markers("x80 measured", 0), fitted = chart::line("x80 fitted", 1);
  for (std::size_t t = 0; t < r.times_s.size(); ++t) {
    const double minutes = units::s_to_minutes(r.times_s[t]);
    measured.x.push_back(minutes);
    measured.y.push_back(units::m_to_um(size_at_passing_m(r.sieve_upper_edges_m, r.measured[t], 0.80)));
    fitted.x.push_back(minutes);
    fitted.y.push_back(units::m_to_um(size_at_passing_m(r.sieve_upper_edges_m, r.predicted[t], 0.80)));
  }
  x80.series = {fitted, measured};
  return h + "<div class='charts'>" + chart::svg(x80) + "</div>";
}

// The DEM's k_i, in words: how they were made and from which constants. One paragraph per DEM
// comparison the fit carries (the place to add another rate form's).
std::string dem_section(const DemRates& dem) {
  return fmt::format(
      "<p>DEM-predicted rates: the Vogel–Peukert rates of the DEM's impact-energy spectra in the form where "
      "damage accumulates over impacts (k<sub>i</sub> = f<sub>Mat</sub> x<sub>i</sub> ν<sub>i</sub> "
      "⟨(E − W<sub>m,min</sub>)<sup>+</sup>⟩), with f<sub>Mat</sub> = {:.4g} kg/(J m) and x W<sub>m,min</sub> = "
      "{:.4g} J m/kg; the ratios of fitted to DEM k<sub>i</sub> are in k_fit.csv.</p>",
      dem.f_mat_kg_per_J_m, dem.x_w_min_J_m_per_kg) +
         (dem.sequence
              ? "<p>The DEM k<sub>i</sub> drawn as filled squares is the sequence form instead: the first-order k "
                "fitted to S<sub>seq</sub>(t), the mean over the particles of a class of their survival through "
                "their own recorded impacts (no Poisson assumption), from " +
                    html_escape(dem.sequence_source) + "; the no-threshold series is the form above.</p>"
              : std::string());
}

}  // namespace

std::string rate_meaning(KineticsForm kinetics) { return kinetics->rate_meaning; }

std::string report_html(const MeasuredPsd& data, const FitOptions& options, const FitResult& r, const DemRates* dem,
                        const KineticsComparison* comparison, const FitProvenance& provenance) {
  const std::string kinetics = KineticsFormToString(options.kinetics);
  std::string h = fmt::format(
      "<!DOCTYPE html><html><head><meta charset='utf-8'><meta name='viewport' content='width=device-width'>"
      "<title>millpbm fit: {} selection, {} kinetics</title><style>{}"
      "pre{{white-space:pre-wrap;overflow-wrap:anywhere}}"
      ".verdict{{font-size:18px;font-weight:bold}}.verdict-note{{font-size:16px;margin-top:-6px}}.flag{{color:#b00;text-align:left;white-space:normal}}"
      "{}"
      "</style></head><body>",
      html_escape(r.model), html_escape(kinetics), kReportPageCss, chart::chart_css());
  h += fmt::format("<h1>millpbm fit: {} selection, {} kinetics</h1>", html_escape(r.model), html_escape(kinetics));
  // The answer first: what was found, how well it fits, how far it can be trusted, and who made it.
  h += "<div class='answer'>";
  if (comparison) {
    h += "<p class='verdict'>" + html_escape(comparison->verdict_on_the_fits()) + "</p>";
    // Each note a sentence of its own under the verdict ("Yet the top size alone ...").
    for (std::string note : comparison->verdict_notes()) {
      note[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(note[0])));
      h += "<p class='verdict-note'>" + html_escape(note) + ".</p>";
    }
  }
  h += "<table>";
  auto row = [&h](const std::string& key, const std::string& value) {
    h += "<tr><th>" + key + "</th><td>" + value + "</td></tr>";
  };
  row("kinetics", "<b>" + html_escape(kinetics) + "</b>" +
                      (comparison ? " (" + html_escape(comparison->reported_because) + "; the candidates are below)" : std::string()));
  row("goodness of fit",
      fmt::format("R² {:.6f}, RMSE {:.3g} (mass fraction), AIC {:.2f}, BIC {:.2f}", r.r_squared, r.rmse, r.aic, r.bic) +
          // The χ² numbers are in the error model's row; here only whether the residuals exceed it.
          (r.residuals_exceed_error()
               ? "; <span class='warn'>the residuals exceed the stated error (χ², error model below)</span>"
               : std::string()));
  row("error model", html_escape(r.error_model));
  row("convergence",
      r.converged ? fmt::format("converged ({} iterations, {} start(s))", r.iterations, r.starts.size())
                  : "<span class='warn'>NOT converged: " + html_escape(r.termination) + "</span>");
  row("data", fmt::format("<code>{}</code> ({}, {} classes, {} times)", html_escape(data.source.string()),
                          html_escape(data.quantity), data.classes(), data.times_s.size()));
  if (!provenance.command_line.empty()) row("command", "<code>" + html_escape(provenance.command_line) + "</code>");
  if (!provenance.version.empty() || !provenance.date_utc.empty())
    row("made by", html_escape(provenance.version) + (provenance.date_utc.empty() ? "" : ", " + provenance.date_utc));
  h += "</table></div>";

  h += "<h2>Parameters</h2><p>95 % intervals: the profile likelihood's (every other parameter re-optimised "
       "along each one; it stays inside the bounds, and a side where the profile does not rise far enough "
       "inside them is open) beside the Wald interval of the covariance (estimation/README.md, Intervals).</p>"
       "<table><tr><th>name</th><th>value</th><th>unit</th><th>profile 95 % low</th><th>profile 95 % high</th>"
       "<th>Wald 95 % low</th><th>Wald 95 % high</th><th>std. error</th><th>bounds</th><th>flags</th></tr>";
  auto cell = [](double v, const char* missing) {
    return std::isfinite(v) ? fmt::format("{:.6g}", v) : std::string(missing);
  };
  const bool any_profile = r.profile_evaluations > 0;  // else an empty end is "not computed" (–), not "open"
  if (!any_profile) h += "<p>The profile intervals were not computed for this fit (–).</p>";
  for (const auto& p : r.parameters)
    h += fmt::format(
        "<tr><td style='text-align:left'>{}</td><td>{:.6g}</td><td style='text-align:left'>{}</td><td>{}</td><td>{}</td>"
        "<td>{}</td><td>{}</td><td>{}</td><td>{}</td><td class='flag'>{}</td></tr>",
        p.name, p.value, html_escape(unit_text(p.unit)), p.fixed ? "" : cell(p.profile_low, any_profile ? "open" : "–"),
        p.fixed ? "" : cell(p.profile_high, any_profile ? "open" : "–"), cell(p.ci95_low, ""), cell(p.ci95_high, ""),
        p.fixed ? "" : cell(p.std_error, "–"),
        p.fixed ? "" : fmt::format("[{}, {}]", cell(p.lower_bound, "–"), cell(p.upper_bound, "–")), html_escape(p.flags));
  h += "</table>";
  // k_i with numbers: the rates are what a process engineer compares with other mills and the DEM.
  {
    const std::string meaning = rate_meaning(options.kinetics);
    h += "<h2>Breakage rates k<sub>i</sub></h2>";
    if (!meaning.empty()) h += "<p>Under " + html_escape(kinetics) + " kinetics k<sub>i</sub> is the <b>" +
                               html_escape(meaning) + "</b>.</p>";
    h += "<table><tr><th>class</th><th>upper (µm)</th><th>lower (µm)</th><th>k<sub>i</sub> (1/min)</th>"
         "<th>profile 95 % low</th><th>profile 95 % high</th><th>Wald 95 % low</th><th>Wald 95 % high</th>";
    if (dem) h += "<th>k DEM (1/min, form " + html_escape(dem->form) + ")</th>";
    h += "<th>flags</th></tr>";
    for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
      const bool profiled = i < r.rate_profile_flags.size();
      h += fmt::format("<tr><td>{}</td><td>{:.5g}</td><td>{:.5g}</td><td>{:.5g}</td><td>{}</td><td>{}</td><td>{}</td>"
                       "<td>{}</td>",
                       i + 1, units::m_to_um(r.model_upper_edges_m[i]), units::m_to_um(r.model_upper_edges_m[i + 1]),
                       r.rate_per_min[i], profiled ? cell(r.rate_profile_low_per_min[i], "open") : "",
                       profiled ? cell(r.rate_profile_high_per_min[i], "open") : "", cell(r.rate_ci95_low_per_min[i], ""),
                       cell(r.rate_ci95_high_per_min[i], ""));
      if (dem)
        h += fmt::format("<td>{:.5g}{}</td>", dem->rate_per_min[i],
                         i < dem->extrapolated.size() && dem->extrapolated[i] ? " (extrapolated)" : "");
      h += fmt::format("<td class='flag'>{}</td></tr>", html_escape(r.rate_flags(i)));
    }
    h += "</table>";
  }
  // Warnings after the answer, each once.
  {
    std::vector<std::string> warnings;
    for (const auto* list : {&r.non_identifiable, &r.warnings})
      for (const std::string& w : *list)
        if (std::find(warnings.begin(), warnings.end(), w) == warnings.end()) warnings.push_back(w);
    if (!warnings.empty()) {
      h += "<h2>Warnings</h2><ul>";
      for (const std::string& w : warnings) h += "<li class='warn'>" + html_escape(w) + "</li>";
      h += "</ul>";
    }
  }
  h += characteristic_sizes(r);
  if (comparison) h += comparison_section(*comparison);
  h += fmt::format(
      "<h2>Solver</h2><p>Cost {:.6g}, {} iterations, {}. Jacobian from {}; forward solves: {} in closed form (exact), "
      "{} by CVODES; profile intervals: {} model evaluations. Residual variance {:.4g} on {} degrees of freedom.</p>",
      r.cost, r.iterations, html_escape(r.termination), html_escape(r.jacobian), r.forward_solves_closed_form,
      r.forward_solves_integrated, r.profile_evaluations, r.residual_variance, r.degrees_of_freedom);
  // Correlations of the fitted parameters.
  const std::size_t nf = r.free_index.size();
  if (nf <= 20) {
    h += "<h3>Correlation matrix</h3><table><tr><th></th>";
    for (std::size_t a : r.free_index) h += "<th>" + r.parameters[a].name + "</th>";
    h += "</tr>";
    for (std::size_t a = 0; a < nf; ++a) {
      h += "<tr><th>" + r.parameters[r.free_index[a]].name + "</th>";
      for (std::size_t b = 0; b < nf; ++b) h += fmt::format("<td>{:.3f}</td>", r.correlation[a * nf + b]);
      h += "</tr>";
    }
    h += "</table>";
  }
  h += "<p>Singular values of the scaled Jacobian: ";
  for (double s : r.singular_values) h += fmt::format("{:.3g} ", s);
  h += "</p><h2>Measured (markers) and fitted (lines) size distributions</h2><div class='charts'>";
  // A colour and a marker shape per time: the measured points as markers, the fitted curve as a
  // line of the same colour; a note in the legend says which is which.
  chart::Chart psd{"Cumulative mass fraction passing", {"size (µm)", true}, {"passing fraction", false, true}, {}};
  for (std::size_t t = 0; t < r.times_s.size(); ++t) {
    chart::Series meas = chart::markers(fmt::format("{:g} min", units::s_to_minutes(r.times_s[t])), t);
    chart::Series fit = chart::line("", t);
    double pm = 0.0, pf = 0.0;
    // Cumulative passing at each upper edge, summed from the pan up.
    std::vector<double> cm(data.classes()), cf(data.classes());
    for (std::size_t i = data.classes(); i-- > 0;) {
      pm += std::isnan(r.measured[t][i]) ? 0.0 : r.measured[t][i];
      pf += r.predicted[t][i];
      cm[i] = pm;
      cf[i] = pf;
    }
    for (std::size_t i = 0; i < data.classes(); ++i) {
      meas.x.push_back(units::m_to_um(r.sieve_upper_edges_m[i]));
      meas.y.push_back(cm[i]);
      fit.x.push_back(units::m_to_um(r.sieve_upper_edges_m[i]));
      fit.y.push_back(cf[i]);
    }
    psd.series.push_back(std::move(fit));
    psd.series.push_back(std::move(meas));
  }
  psd.series.push_back({"markers: measured, lines: fitted", {}, {}, chart::Line::none, chart::Marker::none, false, ""});
  h += chart::svg(psd);
  // Weighted residuals: markers per time, in the same colours and shapes.
  chart::Chart res{"(measured − model) / sd per sieve class", {"class size (µm)", true}, {"weighted residual"}, {}};
  for (std::size_t t = 1; t < r.times_s.size(); ++t) {
    chart::Series s = chart::markers(fmt::format("{:g} min", units::s_to_minutes(r.times_s[t])), t);
    for (std::size_t i = 0; i < data.classes(); ++i) {
      const double up = r.sieve_upper_edges_m[i], lo = i + 1 < data.classes() ? r.sieve_upper_edges_m[i + 1] : up / 2.0;
      s.x.push_back(units::m_to_um(std::sqrt(up * lo)));
      s.y.push_back(r.weighted_residual[t][i]);
    }
    res.series.push_back(std::move(s));
  }
  h += chart::svg(res) + "</div>";
  {
    // How tight the model is where it was measured; the per-point intervals are in psd_fit.csv.
    std::vector<double> half;
    for (std::size_t t = 0; t < r.predicted_ci95_low.size(); ++t)
      for (std::size_t i = 0; i < r.predicted_ci95_low[t].size(); ++i)
        if (std::isfinite(r.predicted_ci95_low[t][i]))
          half.push_back(0.5 * (r.predicted_ci95_high[t][i] - r.predicted_ci95_low[t][i]));
    if (!half.empty()) {
      std::sort(half.begin(), half.end());
      h += fmt::format("<p>The fitted model's 95 % interval at the measured points has a half-width of {:.3g} "
                       "(median) and {:.3g} (largest) in mass fraction; psd_fit.csv gives it point by point.</p>",
                       half[half.size() / 2], half.back());
    }
  }
  h += "<h2>Fitted breakage rates</h2>";
  // Fitted: a line through circles, its 95 % interval dashed in the same colour; the DEM's: squares
  // (threshold) and triangles (no threshold) of their own colours, open where extrapolated.
  chart::Series k = chart::line_and_markers("k fitted", 0), klo = chart::line("fitted, 95 % interval", 0),
                khi = chart::line("", 0);
  klo.line = khi.line = chart::Line::dashed;
  for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
    const double x = units::m_to_um(std::sqrt(r.model_upper_edges_m[i] * r.model_upper_edges_m[i + 1]));
    k.x.push_back(x);
    k.y.push_back(r.rate_per_min[i]);
    klo.x.push_back(x);
    klo.y.push_back(r.rate_ci95_low_per_min[i]);
    khi.x.push_back(x);
    khi.y.push_back(r.rate_ci95_high_per_min[i]);
  }
  chart::Chart rates{dem ? "Fitted and DEM-predicted k_i (log axes)"
                         : "Fitted k_i (log axes); give --spectra for the DEM-predicted ones",
                     {"class size (µm)", true}, {"k (1/min)", true}, {klo, khi, k}};
  if (dem) {
    // Classes inside a DEM feed class: filled markers; outside (the nearest class's spectrum at the
    // class's own size, an extrapolation): open markers, labelled so (issue 19).
    auto dem_series = [](const char* label, std::size_t palette, chart::Marker marker, bool open) {
      return chart::Series{label, {}, {}, chart::Line::none, marker, open, chart::palette_color(palette)};
    };
    chart::Series d = dem_series(dem->sequence ? "DEM, sequence form" : "DEM (threshold)", 1, chart::Marker::square, false),
                  d0 = dem_series("DEM, no threshold", 2, chart::Marker::triangle, false),
                  dx = dem_series("DEM, extrapolated", 1, chart::Marker::square, true),
                  d0x = dem_series("DEM, no threshold, extrapolated", 2, chart::Marker::triangle, true);
    for (std::size_t i = 0; i + 1 < r.rate_per_min.size(); ++i) {
      const double x = units::m_to_um(std::sqrt(r.model_upper_edges_m[i] * r.model_upper_edges_m[i + 1]));
      const bool extrapolated = i < dem->extrapolated.size() && dem->extrapolated[i];
      (extrapolated ? dx : d).x.push_back(x);
      (extrapolated ? dx : d).y.push_back(dem->rate_per_min[i]);
      (extrapolated ? d0x : d0).x.push_back(x);
      (extrapolated ? d0x : d0).y.push_back(dem->rate_no_threshold_per_min[i]);
    }
    for (chart::Series* s : {&d, &d0, &dx, &d0x})
      if (!s->x.empty()) rates.series.push_back(std::move(*s));
    h += dem_section(*dem);
  }
  h += "<div class='charts'>" + chart::svg(rates);
  if (r.breakage_cumulative_of_class_1.size() > 2) {
    // B_i1 against the size relative to the parent's lower edge (docs/science.md §4's reference).
    chart::Series b = chart::line_and_markers("B_i1 fitted", 2);
    b.marker = chart::Marker::diamond;
    const double parent_lower = r.model_upper_edges_m[1];
    for (std::size_t i = 1; i + 1 < r.breakage_cumulative_of_class_1.size(); ++i) {
      b.x.push_back(r.model_upper_edges_m[i] / parent_lower);
      b.y.push_back(r.breakage_cumulative_of_class_1[i]);
    }
    h += "</div><h2>Fitted breakage function</h2><p>Cumulative B_i1: the mass fraction of broken class-1 material "
         "finer than the upper edge of class i, against that edge over class 1's lower edge (log axes; the "
         "parameter table above gives the intervals of the parameters that shape it).</p><div class='charts'>";
    h += chart::svg({"Cumulative breakage function of class 1", {"x_i / x_2", true}, {"B_i1", true}, {b}});
  }
  h += "</div>";
  if (r.starts.size() > 1) {
    // Where each start ended: several starts at the same best cost make a local minimum unlikely.
    h += fmt::format("<h2>Starts</h2><p>{} of {} starts reached the best cost (within 1e-6 relative). The first is the "
                     "data-informed start, the others Latin-hypercube points over the bounds.</p><table><tr><th>#</th>"
                     "<th>final cost</th><th>iterations</th><th>status</th>",
                     r.starts_at_best, r.starts.size());
    for (std::size_t p : r.free_index) h += "<th>" + html_escape(r.parameters[p].name) + " (end)</th>";
    h += "</tr>";
    for (std::size_t q = 0; q < r.starts.size(); ++q) {
      const auto& st = r.starts[q];
      h += fmt::format("<tr><td>{}</td><td>{:.6g}</td><td>{}</td><td>{}</td>", q + 1, st.final_cost, st.iterations,
                       st.converged ? "converged" : (st.usable ? "not converged" : "failed"));
      for (double v : st.end) h += fmt::format("<td>{:.6g}</td>", v);
      h += "</tr>";
    }
    h += "</table>";
  }
  // Provenance in the data's own words; synthetic data are said to be synthetic up front.
  bool synthetic = false;
  for (const auto& c : data.comments) {
    std::string lower = c;
    std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char ch) { return std::tolower(ch); });
    synthetic = synthetic || lower.find("synthetic") != std::string::npos;
  }
  h += "<h2>Data provenance</h2>";
  if (synthetic) h += "<p class='warn'><b>These data are synthetic, not a measurement</b> (the data file says so).</p>";
  if (data.comments.empty()) {
    h += "<p>The data file says nothing about where the data come from (for a text file: '#' lines naming the "
         "instrument, the paper and table, or the command that made them).</p>";
  } else {
    h += "<p>The data file's comment lines:</p><pre>";
    for (const auto& c : data.comments) h += html_escape(c) + "\n";
    h += "</pre>";
  }
  h += "</body></html>\n";
  return h;
}

void write_fit(const std::filesystem::path& out_dir, const MeasuredPsd& data, const FitOptions& options,
               const FitResult& r, const DemRates* dem, const KineticsComparison* comparison,
               const FitProvenance& provenance) {
  try {
    write_text(out_dir / "params.csv", params_csv(r, options, data, provenance));
    write_text(out_dir / "k_fit.csv", rates_csv(r, dem));
    write_text(out_dir / "psd_fit.csv", psd_fit_csv(r));
    write_text(out_dir / "psd_fit_stats.csv", psd_stats_csv(r));
    write_text(out_dir / "report.html", report_html(data, options, r, dem, comparison, provenance));
    if (comparison) write_text(out_dir / "kinetics.csv", kinetics_csv(*comparison));
    {
      Hdf5File h5(out_dir / "fit.h5");
      h5.attribute("/", "format", "millpbm fit 1");
      h5.attribute("/", "data_file", data.source.string());
      h5.attribute("/", "model", r.model);
      h5.attribute("/", "kinetics", KineticsFormToString(options.kinetics));
      h5.attribute("/", "error_model", r.error_model);
      if (!provenance.command_line.empty()) h5.attribute("/", "command_line", provenance.command_line);
      if (!provenance.version.empty()) h5.attribute("/", "millpbm_version", provenance.version);
      if (!provenance.data_sha256.empty()) h5.attribute("/", "data_sha256", provenance.data_sha256);
      if (!provenance.date_utc.empty()) h5.attribute("/", "date_utc", provenance.date_utc);
      h5.create_group("/data");
      if (!data.comments.empty()) h5.write_strings("/data/file_comments", data.comments);
      const std::size_t nt = r.times_s.size(), n = data.classes();
      auto flat = [&](const std::vector<std::vector<double>>& m) {
        std::vector<double> f;
        for (const auto& row : m) f.insert(f.end(), row.begin(), row.end());
        return f;
      };
      h5.write("/data/times_s", r.times_s, "s");
      h5.write("/data/upper_edges_m", r.sieve_upper_edges_m, "m");
      h5.write("/data/mass_fraction", flat(r.measured), "1", nt, n);
      h5.write("/data/std_dev", flat(r.std_dev), "1", nt, n);
      h5.create_group("/model");
      h5.write("/model/mass_fraction", flat(r.predicted), "1", nt, n);
      h5.write("/model/weighted_residual", flat(r.weighted_residual), "1", nt, n);
      h5.write("/model/mass_fraction_ci95_low", flat(r.predicted_ci95_low), "1", nt, n);
      h5.write("/model/mass_fraction_ci95_high", flat(r.predicted_ci95_high), "1", nt, n);
      h5.write("/model/upper_edges_m", r.model_upper_edges_m, "m");
      // HDF5 keeps SI (docs/science.md, "Units in files"): the rates in 1/s.
      auto per_s = [](const std::vector<double>& per_min) {
        std::vector<double> v(per_min.size());
        for (std::size_t i = 0; i < v.size(); ++i) v[i] = units::per_minute_to_per_s(per_min[i]);
        return v;
      };
      h5.write("/model/rate_per_s", per_s(r.rate_per_min), "1/s");
      h5.write("/model/rate_ci95_low_per_s", per_s(r.rate_ci95_low_per_min), "1/s");
      h5.write("/model/rate_ci95_high_per_s", per_s(r.rate_ci95_high_per_min), "1/s");
      if (r.rate_profile_low_per_min.size() == r.rate_per_min.size()) {
        h5.write("/model/rate_profile_low_per_s", per_s(r.rate_profile_low_per_min), "1/s");
        h5.write("/model/rate_profile_high_per_s", per_s(r.rate_profile_high_per_min), "1/s");
      }
      if (dem) {
        h5.write("/model/dem_rate_per_s", per_s(dem->rate_per_min), "1/s");
        h5.write("/model/dem_rate_no_threshold_per_s", per_s(dem->rate_no_threshold_per_min), "1/s");
      }
      h5.create_group("/parameters");
      std::vector<std::string> names;
      std::vector<double> value, se, lo, hi, plo, phi, lower, upper;
      std::vector<std::string> flags, row_units;
      for (const auto& p : r.parameters) {
        names.push_back(p.name);
        row_units.push_back(p.unit);
        value.push_back(p.value);
        se.push_back(p.std_error);
        lo.push_back(p.ci95_low);
        hi.push_back(p.ci95_high);
        plo.push_back(p.profile_low);
        phi.push_back(p.profile_high);
        lower.push_back(p.lower_bound);
        upper.push_back(p.upper_bound);
        flags.push_back(p.flags.empty() ? "-" : p.flags);
      }
      h5.write_strings("/parameters/name", names);
      // The parameters in params.csv's units, one per row (/parameters/unit), as `predict --params` reads them.
      h5.write_strings("/parameters/unit", row_units);
      const std::string per_row = "per row: /parameters/unit";
      h5.write("/parameters/value", value, per_row);
      h5.write("/parameters/std_error", se, per_row);
      h5.write("/parameters/ci95_low", lo, per_row);
      h5.write("/parameters/ci95_high", hi, per_row);
      h5.write("/parameters/profile_low", plo, per_row);
      h5.write("/parameters/profile_high", phi, per_row);
      h5.write("/parameters/lower_bound", lower, per_row);
      h5.write("/parameters/upper_bound", upper, per_row);
      h5.write_strings("/parameters/flags", flags);
      h5.attribute("/parameters", "error_model", r.error_model);
      std::vector<std::string> free_names;
      for (std::size_t a : r.free_index) free_names.push_back(r.parameters[a].name);
      const std::size_t nf = free_names.size();
      h5.write_strings("/parameters/free", free_names);
      h5.write("/parameters/covariance", r.covariance, "row unit x column unit (/parameters/unit of the free)", nf, nf);
      h5.write("/parameters/correlation", r.correlation, "1", nf, nf);
      h5.write("/parameters/singular_values", r.singular_values, "1");
      if (!r.non_identifiable.empty()) h5.write_strings("/parameters/non_identifiable", r.non_identifiable);
      if (comparison) {
        // kinetics.csv's table and the verdict, for a reader of fit.h5 alone (one row per candidate).
        const std::string g = "/kinetics_comparison";
        constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
        h5.create_group(g);
        std::vector<std::string> kinetics, candidate_flags;
        std::vector<double> free, cost, aic, bic, r2, delta;
        for (const KineticsCandidate& c : comparison->candidates) {
          kinetics.push_back(KineticsFormToString(c.kinetics));
          candidate_flags.push_back(!c.fitted ? "not fitted" : c.flags.empty() ? "-" : c.flags);
          free.push_back(c.fitted ? static_cast<double>(c.result.free_index.size()) : kNaN);
          cost.push_back(c.fitted ? c.result.cost : kNaN);
          aic.push_back(c.fitted ? c.result.aic : kNaN);
          bic.push_back(c.fitted ? c.result.bic : kNaN);
          r2.push_back(c.fitted ? c.result.r_squared : kNaN);
          delta.push_back(c.fitted ? c.delta_aic : kNaN);
        }
        h5.write_strings(g + "/kinetics", kinetics);
        h5.write(g + "/free_parameters", free, "1");
        h5.write(g + "/cost", cost, "1");
        h5.write(g + "/aic", aic, "1");
        h5.write(g + "/bic", bic, "1");
        h5.write(g + "/r2", r2, "1");
        h5.write(g + "/delta_aic", delta, "1");
        h5.write_strings(g + "/flags", candidate_flags);
        h5.attribute(g, "verdict", comparison->verdict());
        h5.attribute(g, "first_order_rejected", comparison->first_order_rejected ? 1.0 : 0.0);
        h5.attribute(g, "reported", KineticsFormToString(comparison->reported_candidate().kinetics));
        h5.attribute(g, "reported_because", comparison->reported_because);
        h5.attribute(g, "top_size_curvature_per_min2", comparison->top_size_curvature);
        h5.attribute(g, "top_size_curvature_t", comparison->top_size_curvature_t);
        h5.attribute(g, "top_size_curvature_dof", static_cast<double>(comparison->top_size_curvature_dof));
        h5.attribute(g, "top_size_curvature_p", comparison->top_size_curvature_p);
      }
      h5.create_group("/solver");
      h5.attribute("/solver", "jacobian", r.jacobian);
      h5.attribute("/solver", "forward_solves_closed_form", static_cast<double>(r.forward_solves_closed_form));
      h5.attribute("/solver", "forward_solves_integrated", static_cast<double>(r.forward_solves_integrated));
      h5.attribute("/solver", "termination", r.termination);
      h5.attribute("/solver", "converged", r.converged ? 1.0 : 0.0);
      h5.attribute("/solver", "iterations", static_cast<double>(r.iterations));
      h5.attribute("/solver", "cost", r.cost);
      h5.attribute("/solver", "rmse", r.rmse);
      h5.attribute("/solver", "r_squared", r.r_squared);
      // NaN without an error model (estimation/README.md "Error model").
      h5.attribute("/solver", "chi_square", r.chi_square);
      h5.attribute("/solver", "chi_square_dof", static_cast<double>(r.degrees_of_freedom));
      h5.attribute("/solver", "chi_square_p", r.chi_square_p);
      h5.attribute("/solver", "covariance", options.robust_covariance ? "sandwich (HC3)" : "s2 (J^T J)^-1");
      h5.attribute("/solver", "aic", r.aic);
      h5.attribute("/solver", "bic", r.bic);
      h5.attribute("/solver", "starts", static_cast<double>(r.starts.size()));
      {
        // One row per start, in the order they ran (the first is the data-informed start).
        const std::size_t ns = r.starts.size();
        std::vector<double> from, to, cost, iterations, usable, seconds;
        for (const auto& st : r.starts) {
          from.insert(from.end(), st.start.begin(), st.start.end());
          to.insert(to.end(), st.end.begin(), st.end.end());
          cost.push_back(st.final_cost);
          iterations.push_back(st.iterations);
          usable.push_back(st.usable ? 1.0 : 0.0);
          seconds.push_back(st.seconds);
        }
        h5.create_group("/solver/starts");
        h5.write("/solver/starts/start", from, "per column: /parameters/unit of the free", ns, r.free_index.size());
        h5.write("/solver/starts/end", to, "per column: /parameters/unit of the free", ns, r.free_index.size());
        h5.write("/solver/starts/final_cost", cost, "1");
        h5.write("/solver/starts/iterations", iterations, "1");
        h5.write("/solver/starts/usable", usable, "1");
        h5.write("/solver/starts/seconds", seconds, "s");
      }
      h5.attribute("/solver", "seconds", r.seconds);
      h5.attribute("/solver", "relative_tolerance", options.integration.relative_tolerance);
      h5.attribute("/solver", "absolute_tolerance", options.integration.absolute_tolerance);
      if (!r.warnings.empty()) h5.write_strings("/solver/warnings", r.warnings);
    }
  } catch (const std::runtime_error& e) {
    if (dynamic_cast<const InputError*>(&e)) throw;
    throw InputError(out_dir.string() + ": " + e.what());
  }
}

}  // namespace millpbm::estimation
