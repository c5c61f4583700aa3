#include "estimation/fit_models.h"

#include "src/common/model_table.h"

namespace millpbm::estimation {

const std::vector<FitModel>& fit_models() {
  static const std::vector<FitModel> table{
      {"austin", "Austin's k_i = a x^α / (1 + (x/μ)^Λ) and B (Φ, γ, β, δ)", "austin", "austin"},
      {"power-law", "k_i = a x^α (Austin without the hump) and Austin's B", "power-law", "austin"},
      {"free-k", "every k_i a parameter, Austin's B (started from a power-law fit)", "table", "austin", false, true},
      {"vogel-peukert", "k_i from DEM spectra and f_Mat, x·W_min (Vogel–Peukert form A), Austin's B", "vogel-peukert",
       "austin", true},
      {"free-b", "Austin's k_i and a nonparametric normalisable B (B_i1 each a parameter; geometric grid)", "austin",
       "free", false, false, true},
  };
  return table;
}

const FitModel* find_fit_model(std::string_view name) { return find_by_name(fit_models(), name); }
std::vector<std::string> fit_model_names() { return names_of(fit_models()); }
std::string fit_model_list() { return as_sentence(fit_model_names()); }

}  // namespace millpbm::estimation
