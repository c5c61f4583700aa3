#include "estimation/dem_spectra.h"

#include <fmt/format.h>

#include <cmath>
#include <limits>
#include <optional>

#include "dem/spectra.h"
#include "src/input_error.h"
#include "src/vogel_peukert_rates.h"

namespace millpbm::estimation {
namespace {

dem::Spectra load(const std::filesystem::path& path) {
  if (!std::filesystem::exists(path)) throw InputError(path.string() + ": cannot open the spectra file");
  try {
    return dem::read_spectra_h5(path.string());
  } catch (const InputError&) {
    throw;
  } catch (const std::exception& e) {
    throw InputError(path.string() + ": not a readable spectra file (" + e.what() + ")");
  }
}

std::optional<std::size_t> match(const dem::Spectra& s, double upper_m, double lower_m) {
  for (std::size_t c = 0; c < s.classes.size(); ++c)
    if (std::abs(s.classes[c].upper_m - upper_m) <= 1e-6 * upper_m &&
        std::abs(s.classes[c].lower_m - lower_m) <= 1e-6 * upper_m)
      return c;
  return std::nullopt;
}

}  // namespace

ImpactSpectrum read_impact_spectrum(const std::filesystem::path& path, const SizeGrid& grid, SpectrumEnergy energy) {
  const dem::Spectra s = load(path);
  ImpactSpectrum out;
  std::vector<std::string> missing;
  for (std::size_t i = 0; i + 1 < grid.size(); ++i) {
    const auto c = match(s, grid.upper_m(i), grid.lower_m(i));
    if (!c) {
      missing.push_back(fmt::format("{} ({:g}-{:g} um)", i + 1, grid.lower_m(i) * 1e6, grid.upper_m(i) * 1e6));
      continue;
    }
    const dem::ClassSpectrum& cs = s.classes[*c];
    const auto& e = energy == SpectrumEnergy::contact_work ? cs.contact_work_J_per_kg : cs.onset_J_per_kg;
    // ν_i counts the impacts whose energies are kept, so that ν_i ⟨·⟩ is the rates module's sum / (N T).
    const double exposure = static_cast<double>(cs.particles) * s.window_s;
    out.frequency_per_s.push_back(exposure > 0.0 ? static_cast<double>(e.size()) / exposure : 0.0);
    out.energies_J_per_kg.push_back(e);
    out.diameters_m.push_back(cs.diameter_m.size() == e.size() ? cs.diameter_m : std::vector<double>{});
  }
  if (!missing.empty())
    throw InputError(
        fmt::format("{}: the spectra have no impacts for model class(es) {}; the vogel-peukert model "
                    "needs every breaking class of the data's grid",
                    path.string(), fmt::join(missing, ", ")));
  return out;
}

DemRates dem_rates(const std::filesystem::path& path, const SizeGrid& grid, double f_mat, double xw,
                   SpectrumEnergy energy) {
  const dem::Spectra s = load(path);
  DemRates out;
  out.f_mat_kg_per_J_m = f_mat;
  out.x_w_min_J_m_per_kg = xw;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  VogelPeukertMaterial material{f_mat, xw};
  RateOptions with, without;
  with.energy = without.energy = energy == SpectrumEnergy::contact_work ? ImpactEnergy::kWork : ImpactEnergy::kOnset;
  without.threshold = false;
  const auto rates = vogel_peukert_rates(s, material, with);
  const auto rates0 = vogel_peukert_rates(s, material, without);
  for (std::size_t i = 0; i < grid.size(); ++i) {
    const auto c = i + 1 < grid.size() ? match(s, grid.upper_m(i), grid.lower_m(i)) : std::nullopt;
    out.rate_per_min.push_back(c ? 60.0 * rates[*c].rate_per_s : nan);
    out.rate_no_threshold_per_min.push_back(c ? 60.0 * rates0[*c].rate_per_s : nan);
  }
  return out;
}

}  // namespace millpbm::estimation
