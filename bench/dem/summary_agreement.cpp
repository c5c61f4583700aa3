// Rates from the streamed summary against the raw energies on one spectra.h5 written with
// [spectra] raw_impacts = true (bench/RESULTS.md, issue 12): per class, energy measure and form, at
// the thresholds x W_min of a material file and at those that leave 50, 10, 1 and 0.1 % of the
// impacts' x E above, the relative difference and the reported bound; and the summary's memory.
//
//   millpbm_summary_agreement SPECTRA.h5 MATERIAL.toml
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <vector>

#include "src/spectra/spectra.h"
#include "src/rates/vogel_peukert_rates.h"

int main(int argc, char** argv) {
  using namespace millpbm;
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s SPECTRA.h5 MATERIAL.toml\n", argv[0]);
    return 2;
  }
  const dem::Spectra s = dem::read_spectra_h5(argv[1]);
  const VogelPeukertMaterial material = load_vogel_peukert_material(argv[2]);
  double worst = 0.0;
  fmt::print("class,energy,form,x_w_min_J_m_per_kg,share_above,rate_raw_per_s,rate_summary_per_s,relative_difference,"
             "relative_bound\n");
  for (std::size_t c = 0; c < s.classes.size(); ++c) {
    const auto& cs = s.classes[c];
    if (!cs.raw_energies) {
      std::fprintf(stderr, "%s: no raw energies (write it with [spectra] raw_impacts = true)\n", argv[1]);
      return 2;
    }
    for (const ImpactEnergy energy : {ImpactEnergy::kOnset, ImpactEnergy::kWork}) {
      const auto& e = energy == ImpactEnergy::kWork ? cs.contact_work_J_per_kg : cs.onset_J_per_kg;
      std::vector<double> xe;
      for (std::size_t k = 0; k < e.size(); ++k) xe.push_back(e[k] * cs.diameter_m[k]);
      std::sort(xe.begin(), xe.end());
      std::vector<double> thresholds{material.x_w_min_J_m_per_kg};
      for (const double share : {0.5, 0.1, 0.01, 0.001})
        if (!xe.empty()) thresholds.push_back(xe[static_cast<std::size_t>((1 - share) * static_cast<double>(xe.size()))]);
      for (const double xw : thresholds) {
        const auto above = static_cast<double>(xe.end() - std::upper_bound(xe.begin(), xe.end(), xw));
        for (const RateForm form : {RateForm::kA, RateForm::kB}) {
          const RateOptions o{form, energy, true};
          const VogelPeukertMaterial m{material.f_mat_kg_per_J_m, xw};
          const double raw = vogel_peukert_rates(s, m, o)[c].rate_per_s;
          const ClassRate sum = vogel_peukert_rates_from_summary(s, m, o)[c];
          const double rel = raw > 0 ? std::abs(sum.rate_per_s - raw) / raw : 0.0;
          worst = std::max(worst, rel);
          fmt::print("{},{},{},{:.6g},{:.4g},{:.9g},{:.9g},{:.3g},{:.3g}\n", c + 1,
                     energy == ImpactEnergy::kWork ? "work" : "onset", form == RateForm::kA ? "A" : "B", xw,
                     xe.empty() ? 0.0 : above / static_cast<double>(xe.size()), raw, sum.rate_per_s, rel,
                     raw > 0 ? sum.rate_error_bound_per_s / raw : 0.0);
        }
      }
    }
    std::size_t bytes = 0, bins = 0;
    for (const dem::EnergySummary* es : {&cs.onset_summary, &cs.work_summary})
      for (const dem::LogMoments* lm : {&es->by_x_energy, &es->by_energy}) {
        bytes += lm->count.size() * (sizeof(std::int64_t) + 4 * sizeof(double));
        bins += lm->count.size();
      }
    std::fprintf(stderr, "class %zu: %zu impacts, summary %zu bins in 4 binnings, %zu bytes (%.3g bytes per impact)\n",
                 c + 1, cs.onset_J_per_kg.size(), bins, bytes,
                 cs.onset_J_per_kg.empty() ? 0.0 : static_cast<double>(bytes) / static_cast<double>(cs.onset_J_per_kg.size()));
  }
  std::fprintf(stderr, "largest relative difference summary vs raw: %.3g\n", worst);
  return 0;
}
