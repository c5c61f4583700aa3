#include "src/study/study_runner.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <optional>
#include <stdexcept>

#include "dem/mill_config.h"
#include "dem/mill_run.h"
#include "dem/spectra.h"
#include "src/common/input_error.h"
#include "src/common/output_set.h"
#include "src/study/child_runs.h"
#include "src/study/study_report.h"

namespace millpbm::study {
namespace fs = std::filesystem;
namespace {

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_text_atomically(const fs::path& target, const std::string& text) {
  write_file_atomically(target, [&](const fs::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    out.close();
    if (!out) throw std::runtime_error(tmp.string() + ": cannot write");
  });
}

// Whether the run in `folder` is complete and was made from `mill_toml` (the header's rule).
bool run_done(const fs::path& folder, const std::string& mill_toml) {
  std::error_code ec;
  return fs::is_regular_file(folder / "spectra.h5", ec) && read_text(done_stamp_path(folder)) == done_stamp_text(mill_toml);
}

// An evolution step's folder gets the same treatment as a variant's (study_file.h, write_variants):
// an unchanged mill.toml leaves it alone; otherwise its contents and its side checkpoint go first,
// then the new mill.toml is written.
void prepare_run_folder(const fs::path& folder, const std::string& mill_toml) {
  if (read_text(folder / "mill.toml") == mill_toml) return;
  fs::create_directories(folder);
  std::vector<fs::path> stale;
  for (const auto& entry : fs::directory_iterator(folder))
    if (entry.path().filename() != "mill.toml") stale.push_back(entry.path());
  for (const fs::path& p : stale) fs::remove_all(p);
  fs::remove(dem::side_checkpoint_path(folder.string()));
  write_text_atomically(folder / "mill.toml", mill_toml);
}

// The child that runs `millpbm dem` in `folder`, continuing from the folder's side checkpoint when
// an earlier, interrupted run of the same mill.toml left one.
ChildRun dem_run(const std::string& label, const std::string& executable, const fs::path& folder,
                 const std::string& mill_toml) {
  ChildRun run;
  run.label = label;
  run.argv = {executable, "dem", (folder / "mill.toml").string(), "--out", folder.string()};
  const fs::path checkpoint = dem::side_checkpoint_path(folder.string());
  std::error_code ec;
  if (fs::is_regular_file(checkpoint, ec)) {
    run.argv.emplace_back("--restart");
    run.argv.push_back(checkpoint.string());
  }
  run.on_success = [folder, stamp = done_stamp_text(mill_toml)] {
    write_text_atomically(done_stamp_path(folder), stamp);
  };
  return run;
}

std::vector<double> with_pan(std::vector<double> per_class, double pan) {
  per_class.push_back(pan);
  return per_class;
}

std::vector<double> rates_of(const std::vector<ClassRate>& rates) {
  std::vector<double> k;
  for (const ClassRate& r : rates) k.push_back(r.rate_per_s);
  return k;
}

}  // namespace

fs::path done_stamp_path(const fs::path& run_folder) { return run_folder / ".millpbm-study.done"; }

std::string done_stamp_text(const std::string& mill_toml) {
  // FNV-1a: a stable, dependency-free fingerprint; it guards against a mill.toml edited or swapped
  // after its run, not against an adversary.
  std::uint64_t h = 1469598103934665603ULL;
  for (unsigned char c : mill_toml) {
    h ^= c;
    h *= 1099511628211ULL;
  }
  return fmt::format("mill.toml fnv1a64 {:016x}\n", h);
}

StudySummary run_study(const StudyDefinition& study, const StudyRunOptions& options) {
  auto say = [&](const std::string& line) {
    if (options.print)
      options.print(line);
    else
      std::fputs((line + "\n").c_str(), stdout), std::fflush(stdout);
  };
  if (options.executable.empty()) throw std::logic_error("run_study: no millpbm executable for the DEM runs");
  // Everything that can be refused, before anything is written.
  const VogelPeukertMaterial material = load_vogel_peukert_material(study.material_path.string());
  std::optional<EvolutionPlan> plan;
  if (study.evolution) plan = read_evolution(study);
  const fs::path& out = options.out_dir;
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec))
    throw InputError(fmt::format("--out {}: exists and is not a folder", out.string()));

  fs::create_directories(out);
  for (const VariantWrite& w : write_variants(study, out))
    if (!w.unchanged) fs::remove(dem::side_checkpoint_path(variant_folder(out, w.index).string()));

  StudySummary summary;
  const std::size_t n = study.variants.size();
  summary.variants = static_cast<int>(n);
  std::vector<ChildRun> runs;
  for (const StudyVariant& v : study.variants) {
    const std::string label = fmt::format("variant {} of {}", v.index, n);
    const fs::path folder = variant_folder(out, v.index);
    if (run_done(folder, v.mill_toml)) {
      ++summary.reused;
      say(label + ": done earlier with this mill.toml, not rerun");
    } else {
      runs.push_back(dem_run(label, options.executable, folder, v.mill_toml));
    }
  }
  say(fmt::format("millpbm study: {}: {} variant{}, {} to run ({} at a time), {} done earlier; outputs in {}",
                  study.source_path, n, n == 1 ? "" : "s", runs.size(), std::max(1, options.jobs), summary.reused,
                  out.string()));
  run_children(runs, options.jobs, say);
  summary.runs += static_cast<int>(runs.size());

  std::optional<dem::Spectra> first_spectra;
  for (const StudyVariant& v : study.variants) {
    const fs::path folder = variant_folder(out, v.index);
    dem::Spectra spectra = dem::read_spectra_h5((folder / "spectra.h5").string());
    const dem::MillConfig mill = dem::parse_mill_config(v.mill_toml, (folder / "mill.toml").string());
    summary.results.push_back(variant_result(v, spectra, material, feed_mass_kg(mill)));
    if (!first_spectra) first_spectra = std::move(spectra);
  }

  if (plan) {
    // The pseudo-coupled evolution (evolution.h): each step needs the one before, so one run at a time.
    const StudyVariant& variant = study.variants[0];
    const SizeGrid grid = evolution_grid(*first_spectra);
    const std::size_t steps = plan->times_min.size();
    if (summary.results[0].rate_a.size() + 1 != grid.size())
      throw std::logic_error("study: the DEM classes do not match the feed classes of the evolution");
    summary.evolution.push_back({0, 0.0, with_pan(plan->feed_fraction, 0.0), with_pan(rates_of(summary.results[0].rate_a), 0.0)});
    for (std::size_t s = 1; s < steps; ++s) {
      const EvolutionStep& prev = summary.evolution.back();
      const double dt_s = (plan->times_min[s] - plan->times_min[s - 1]) * 60.0;
      std::vector<double> k(prev.rate_A_per_s.begin(), prev.rate_A_per_s.end() - 1);
      EvolutionStep step;
      step.step = static_cast<int>(s);
      step.time_min = plan->times_min[s];
      step.mass_fraction = forecast_psd(grid, plan->breakage, prev.mass_fraction, k, dt_s);
      const std::string mill_toml = step_mill_toml(variant, step.step, step.time_min, step.mass_fraction);
      const fs::path folder = step_folder(out, step.step);
      prepare_run_folder(folder, mill_toml);
      const std::string label = fmt::format("evolution step {} of {} ({} min)", s, steps - 1, step.time_min);
      if (run_done(folder, mill_toml)) {
        ++summary.reused;
        say(label + ": done earlier with this mill.toml, not rerun");
      } else {
        run_children({dem_run(label, options.executable, folder, mill_toml)}, 1, say);
        ++summary.runs;
      }
      const dem::Spectra spectra = dem::read_spectra_h5((folder / "spectra.h5").string());
      RateOptions a;  // form A, contact work, with the threshold: the study's rate_A
      const std::vector<ClassRate> rates = vogel_peukert_rates(spectra, material, a);
      if (rates.size() + 1 != grid.size())
        throw std::logic_error("study: evolution step " + std::to_string(s) + " has other DEM classes than the feed");
      step.rate_A_per_s = with_pan(rates_of(rates), 0.0);
      summary.evolution.push_back(std::move(step));
    }
  }

  OutputSet outputs(out, "study");
  write_text_atomically(outputs.path("study.csv"), study_csv(summary.results));
  write_text_atomically(outputs.path("report.html"), study_report_html(study, summary));
  if (plan) write_text_atomically(outputs.path("evolution.csv"), evolution_csv(summary.evolution));
  outputs.commit();
  say(fmt::format("millpbm study: {} DEM run{} made, {} done earlier; wrote {}, {}{}", summary.runs,
                  summary.runs == 1 ? "" : "s", summary.reused, (out / "study.csv").string(),
                  (out / "report.html").string(), plan ? ", " + (out / "evolution.csv").string() : std::string()));
  return summary;
}

}  // namespace millpbm::study
