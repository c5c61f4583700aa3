#include "app/api/fit.h"

#include <ctime>
#include <fstream>
#include <iterator>
#include <string_view>

#include "app/api/input_checks.h"
#include "app/api/option_error.h"
#include "estimation/fit_models.h"
#include "src/common/html.h"
#include "src/common/input_error.h"
#include "src/common/model_table.h"
#include "src/common/output_set.h"
#include "src/common/sha256.h"
#include "src/common/units.h"
#include "src/particle/material_parameters.h"
#include "src/pbm/kinetics_table.h"
#include "src/pbm/dem_selection.h"
#include "src/rates/rate_forms.h"
#include "src/rates/vogel_peukert_rates.h"

namespace millpbm::api {

std::string utc_now_iso8601() { return millpbm::utc_now_iso8601(); }

namespace {

estimation::PsdReadOptions psd_read_options(bool normalize, const std::string& delimiter, const std::string& quantity,
                                            bool feed_from_first_time) {
  estimation::PsdReadOptions read_options;
  read_options.normalize = normalize;
  read_options.quantity = quantity;
  read_options.feed_from_first_time = feed_from_first_time;
  if (!delimiter.empty()) read_options.delimiter = delimiter == "tab" ? '\t' : delimiter[0];
  return read_options;
}

// The data file read once: its bytes give both the hash fit.h5 records and, for a text layout, the
// data (an HDF5 file is opened again by the HDF5 library, which reads from a path).
estimation::MeasuredPsd read_psd_and_hash(const FitRequest& a, std::string& sha256) {
  std::ifstream in(a.data_file, std::ios::binary);
  if (!in) throw InputError(a.data_file + ": cannot open the file");
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  sha256 = sha256_hex(bytes);
  const estimation::PsdReadOptions options =
      psd_read_options(a.normalize, a.delimiter, a.quantity, a.feed_from_first_time);
  static constexpr std::string_view kHdf5Signature("\x89HDF\r\n\x1a\n", 8);
  if (std::string_view(bytes).starts_with(kHdf5Signature)) return estimation::read_psd_file(a.data_file, options);
  return estimation::parse_psd_text(bytes, a.data_file, options);
}

}  // namespace

estimation::MeasuredPsd read_psd(const std::string& path, bool normalize, const std::string& delimiter,
                                 const std::string& quantity, bool feed_from_first_time) {
  require_file(path, "a PSD data");
  return estimation::read_psd_file(path, psd_read_options(normalize, delimiter, quantity, feed_from_first_time));
}

FitOutcome fit(const FitRequest& a) {
  // Everything is read and checked, and the fit done, before any output is written.
  if (!a.data) require_file(a.data_file, "a PSD data");
  if (!a.spectra.empty()) require_file(a.spectra, "a spectra.h5");
  if (!a.material.empty()) require_file(a.material, "a material TOML");
  FitOutcome out;
  out.data = a.data ? *a.data : read_psd_and_hash(a, out.data_sha256);
  const estimation::MeasuredPsd& data = out.data;
  estimation::FitOptions& o = out.options;
  o.model = a.model;
  o.fixed = a.fix;
  o.start = a.start;
  o.bounds = a.bound;
  o.freed = a.free;
  o.refine = a.refine;
  if (!estimation::StringToJacobianType(a.jacobian, &o.jacobian))
    throw OptionError("{jacobian} " + a.jacobian + ": expected sensitivities or numeric");
  if (!estimation::StringToForwardSolverType(a.solver, &o.forward_solver))
    throw OptionError("{solver} " + a.solver + ": expected auto or cvode");
  if (!estimation::StringToLossType(a.loss, &o.loss))
    throw OptionError("{loss} " + a.loss + ": expected none, huber, cauchy or soft_l1");
  o.kinetics = find_kinetics_model(a.kinetics);
  if (o.kinetics == nullptr) throw OptionError("{kinetics} " + a.kinetics + ": expected " + kinetics_model_list());
  if (a.compare_kinetics && o.kinetics != &first_order_kinetics())
    throw OptionError("{compare_kinetics} fits every kinetics; leave out {kinetics} " + a.kinetics);
  o.loss_scale = a.loss_scale;
  o.relative_error = a.relative_error;
  o.absolute_error = a.absolute_error;
  o.latin_hypercube_starts = a.starts;
  o.seed = a.seed;
  o.integration.relative_tolerance = a.rtol;
  o.integration.absolute_tolerance = a.atol;
  o.integration.sensitivity_error_control = a.sensitivity_error_control;
  o.function_tolerance = a.ftol;
  o.parameter_tolerance = a.xtol;
  o.gradient_tolerance = a.gtol;
  o.max_iterations = a.max_iterations;
  o.profile_intervals = !a.no_profile_intervals;
  o.robust_covariance = a.robust_covariance;
  o.kinetics_reference_m = units::um_to_m(a.kinetics_reference_um);
  // The model's descriptor (estimation/fit_models.h); an unknown name is refused by the fit itself.
  const estimation::FitModel* fit_model = estimation::find_fit_model(a.model);
  const bool rates_from_spectra = fit_model != nullptr && fit_model->needs_spectrum;
  if (rates_from_spectra && a.spectra.empty())
    throw OptionError("{model} " + a.model + " needs {spectra} spectra.h5 (the DEM side of the rates)");
  if (!a.material.empty() && a.spectra.empty()) throw OptionError("{material} needs {spectra}");
  const ImpactEnergyModel* energy_model = find_impact_energy(a.spectrum_energy);
  if (energy_model == nullptr)
    throw OptionError("{spectrum_energy} " + a.spectrum_energy + ": expected " +
                      as_sentence(names_of(impact_energy_models())));
  const OutsideSpectrumModel* outside_model = find_by_name(outside_spectrum_models(), a.spectra_outside);
  if (outside_model == nullptr)
    throw OptionError("{spectra_outside} " + a.spectra_outside + ": expected " +
                      as_sentence(names_of(outside_spectrum_models())));
  const ImpactEnergy energy = energy_model->energy;
  const SizeGrid model_grid = SizeGrid::from_upper_edges(estimation::model_grid_edges(data, a.refine));
  const OutsideSpectrum outside = outside_model->outside;
  std::optional<estimation::SpectraFile> spectra;  // read once: the fit and the DEM comparison share it
  if (!a.spectra.empty()) {
    spectra = estimation::load_spectra(a.spectra);
    if (rates_from_spectra) o.spectrum = estimation::impact_spectrum(*spectra, model_grid, energy, outside);
    const std::string note = estimation::borrowed_spectrum_note(
        model_grid, estimation::classes_outside_spectra(*spectra, model_grid), outside);
    if (!note.empty()) o.input_warnings.push_back(a.spectra + ": " + note);
  }
  if (!a.spectra.empty() && !rates_from_spectra && a.material.empty())
    throw OptionError("comparing a " + a.model +
                      " fit with DEM rates needs {material} MATERIAL.toml "
                      "(f_mat_kg_per_J_m, x_w_min_J_m_per_kg)");
  VogelPeukertMaterial material;
  if (!a.material.empty()) material = load_vogel_peukert_material(a.material);
  o.on_start_done = a.on_start_done;
  // Doubts about the data are told now, before a fit that may fail because of them, and kept
  // for the summary and the report.
  if (a.on_warning)
    for (const std::string& w : data.warnings) a.on_warning(w);
  o.input_warnings.insert(o.input_warnings.end(), data.warnings.begin(), data.warnings.end());
  // compare_kinetics: every candidate is fitted; the outputs are those of the reported candidate
  // (first order unless rejected, else the lowest AIC without kinetics flags), with kinetics.csv and the
  // comparison in the report beside them.
  o.cancel = a.cancel;
  if (a.compare_kinetics) {
    estimation::KineticsComparisonOptions comparison;
    comparison.on_candidate_done = a.on_candidate_done;
    comparison.cancel = a.cancel;
    out.comparison = estimation::compare_kinetics(data, o, comparison);
    o = out.comparison->reported_options;
  }
  out.result = out.comparison ? out.comparison->reported_candidate().result : estimation::fit(data, o);
  if (spectra) {
    if (rates_from_spectra && a.material.empty()) {
      // The fitted constants, by their declared names (src/particle/material_parameters.h).
      const std::vector<ParameterSpec>& constants = vogel_peukert_parameters();
      for (const auto& p : out.result.parameters) {
        if (p.name == constants[0].name) material.f_mat_kg_per_J_m = p.value;
        if (p.name == constants[1].name) material.x_w_min_J_m_per_kg = p.value;
      }
    }
    out.dem = estimation::dem_rates(*spectra, model_grid, material.f_mat_kg_per_J_m, material.x_w_min_J_m_per_kg,
                                    energy, outside);
    // The sequence form (each particle's own impacts) where the run has it (issue 22).
    estimation::use_sequence_form(*out.dem, *spectra, model_grid, energy);
  }
  // The callbacks may refer to the caller's state: the options kept in the outcome have none.
  o.on_start_done = nullptr;
  o.cancel = nullptr;
  return out;
}

void write_fit(const FitOutcome& r, const std::string& out_dir, const estimation::FitProvenance& provenance,
               bool force) {
  OutputSet outputs(out_dir, "fit", force);
  estimation::FitProvenance with_data = provenance;
  if (with_data.data_sha256.empty()) with_data.data_sha256 = r.data_sha256;
  estimation::write_fit(outputs.staging(), r.data, r.options, r.result, r.dem ? &*r.dem : nullptr,
                        r.comparison ? &*r.comparison : nullptr, with_data);
  outputs.commit();
}

std::vector<std::string> fit_output_files(const FitOutcome& r) {
  std::vector<std::string> files{"params.csv", "k_fit.csv", "psd_fit.csv", "psd_fit_stats.csv"};
  if (r.comparison) files.emplace_back("kinetics.csv");
  files.emplace_back("fit.h5");
  files.emplace_back("report.html");
  return files;
}

}  // namespace millpbm::api
