#include "app/study/evolution.h"

#include <fmt/format.h>

#include <cmath>
#include <memory>
#include <numeric>
#include <sstream>

#include "dem/mill_config.h"
#include "src/common/csv_number.h"
#include "src/common/input_error.h"
#include "src/common/toml_reader.h"
#include "src/pbm/batch_grinding.h"
#include "src/pbm/selection.h"
#include "src/pbm/solver.h"
#include "app/study/toml_writer.h"

namespace millpbm::study {

EvolutionPlan read_evolution(const StudyDefinition& study) {
  const std::string& file = study.source_path;
  TableReader top(&*study.evolution, "evolution", file);
  EvolutionPlan plan;
  plan.times_min = top.numbers("times_min");
  if (plan.times_min.size() < 2) top.fail("times_min", "expected at least two times (the feed at 0 and one more)");
  if (plan.times_min[0] != 0.0) top.fail("times_min", "expected the first time to be 0 (the feed)");
  for (std::size_t i = 1; i < plan.times_min.size(); ++i)
    if (!(plan.times_min[i] > plan.times_min[i - 1]))
      top.fail("times_min", fmt::format("expected strictly increasing times, found {} after {}",
                                        TableReader::format(plan.times_min[i]),
                                        TableReader::format(plan.times_min[i - 1])));
  TableReader b = top.table("breakage");
  if (!b.present()) top.fail_missing("breakage", "expected the Austin breakage function, e.g. { phi = 0.5, gamma = 1.0, beta = 4.0 }");
  plan.breakage.phi = b.number("phi");
  if (plan.breakage.phi < 0.0 || plan.breakage.phi > 1.0)
    b.fail("phi", "expected 0 <= phi <= 1, found " + TableReader::format(plan.breakage.phi));
  plan.breakage.gamma = b.positive("gamma");
  plan.breakage.beta = b.positive("beta");
  plan.breakage.delta = b.number_or("delta", 0.0);
  b.finish();
  top.finish();

  if (study.variants.size() != 1)
    top.fail("times_min", fmt::format("[evolution] runs one mill, but [vary] gives {} variants (write one study "
                                      "per mill, e.g. one at low and one at high powder filling U)",
                                      study.variants.size()));
  const StudyVariant& variant = study.variants[0];
  const toml::table mill = parse_toml(variant.mill_toml, file);
  const toml::table* feed = mill["feed"].as_table();
  auto refuse = [&](const std::string& what) {
    throw InputError(fmt::format("{}: [evolution]: {}", file, what));
  };
  if (!feed || !feed->contains("diameter_m"))
    refuse("the mill's feed must be monosized classes (feed.diameter_m), whose mass fractions each step changes");
  if (feed->contains("count"))
    refuse("the mill's feed gives feed.count; give feed.mass_kg or feed.powder_filling_U instead, so that every "
           "step grinds the same mass (a count fixes the number of particles, not the mass)");
  const dem::MillConfig config = dem::parse_mill_config(variant.mill_toml, file);
  for (const dem::SizeClass& c : config.feed) {
    if (!(c.mass_fraction > 0.0))
      refuse("every feed class needs a mass fraction > 0 (a class without particles has no DEM rate)");
    plan.feed_fraction.push_back(c.mass_fraction);
  }
  return plan;
}

SizeGrid evolution_grid(const dem::Spectra& spectra) {
  std::vector<double> upper;
  for (const dem::ClassSpectrum& c : spectra.classes) upper.push_back(c.upper_m);
  upper.push_back(spectra.classes.back().lower_m);  // the pan: everything below the finest class
  return SizeGrid::from_upper_edges(upper);
}

std::vector<double> forecast_psd(const SizeGrid& grid, const AustinBreakageParams& breakage,
                                 const std::vector<double>& mass_fraction, const std::vector<double>& rate_per_s,
                                 double dt_s) {
  auto selection = std::shared_ptr<const SelectionFunction>(make_table_selection(grid, rate_per_s));
  const BatchGrindingModel model(grid, selection, BreakageDistribution::austin(grid, breakage));
  const std::vector<double> times{0.0, dt_s};
  const Trajectory t = make_reid_solver()->solve(model, mass_fraction, times, SolverOptions{});
  return t.mass_fraction.back();
}

std::string step_mill_toml(const StudyVariant& variant, int step, double time_min,
                           const std::vector<double>& mass_fraction) {
  toml::table mill = parse_toml(variant.mill_toml, "variant_1/mill.toml");
  const std::size_t classes = mass_fraction.size() - 1;  // the pan is last
  std::vector<double> w(mass_fraction.begin(), mass_fraction.begin() + static_cast<std::ptrdiff_t>(classes));
  w.back() += mass_fraction.back();
  // The mill reader wants fractions summing to 1 within 1e-6; the PBM conserves mass to rounding,
  // and this makes the written numbers sum to 1 whatever their rounding.
  const double total = std::accumulate(w.begin(), w.end(), 0.0);
  toml::array fractions;
  for (double v : w) fractions.push_back(v / total);
  mill["feed"].as_table()->insert_or_assign("mass_fraction", fractions);
  std::ostringstream os;
  os << "# millpbm study, evolution step " << step << " at " << fmt::format("{}", time_min)
     << " min: the variant's mill with the feed PSD the PBM forecast for this time\n"
     << "# (the pan's mass carried in the finest class; app/study/evolution.h).\n"
     << toml_document_text(mill);
  return os.str();
}

std::filesystem::path step_folder(const std::filesystem::path& out_dir, int step) {
  const std::filesystem::path variant = variant_folder(out_dir, 1);
  return step == 0 ? variant : variant / ("step_" + std::to_string(step));
}

std::string evolution_csv(const std::vector<EvolutionStep>& steps) {
  std::string out = "step,time_min,class,mass_fraction,rate_A_per_s\n";
  for (const EvolutionStep& s : steps)
    for (std::size_t i = 0; i < s.mass_fraction.size(); ++i)
      out += fmt::format("{},{},{},{},{}\n", s.step, csv_number(s.time_min), i + 1, csv_number(s.mass_fraction[i]),
                         csv_number(s.rate_A_per_s[i]));
  return out;
}

}  // namespace millpbm::study
