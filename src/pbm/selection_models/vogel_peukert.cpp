// k_i from DEM spectra and the Vogel–Peukert material constants (docs/science.md §6).
#include "src/particle/material_parameters.h"
#include "src/pbm/component_tables.h"

namespace millpbm {

const SelectionModel& vogel_peukert_selection_model() {
  static const SelectionModel model{"vogel-peukert", "k_i from DEM spectra, f_Mat and x·W_min (form A or B)",
                                    vogel_peukert_parameters(), CaseForm::kSpectra, nullptr};
  return model;
}

}  // namespace millpbm
