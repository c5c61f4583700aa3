// `_millpbm`, the compiled half of the Python package `millpbm` (app/python/millpbm/__init__.py):
// the library API (app/api/) bound with pybind11. Requests are filled in Python from keyword
// arguments, the calls run with the GIL released (fits in a thread pool run in parallel), and the
// outcomes are the API's own structs, whose arrays come out as numpy copies. One translation unit.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "app/api/fit.h"
#include "app/api/option_error.h"
#include "app/api/predict.h"
#include "app/api/rates.h"
#include "app/study/study_runner.h"
#include "dem/mill_config.h"
#include "estimation/fit_models.h"
#include "estimation/report.h"
#include "src/common/html.h"
#include "src/common/input_error.h"
#include "src/common/units.h"
#include "src/pbm/component_tables.h"
#include "src/pbm/dem_selection.h"
#include "src/pbm/kinetics_table.h"
#include "src/pbm/solver.h"
#include "src/rates/rate_forms.h"
#include "src/spectra/dem_engines.h"
#include "src/pbm/size_statistics.h"
#include "src/spectra/spectra.h"

namespace py = pybind11;
using namespace millpbm;  // NOLINT(google-build-using-namespace): one file of bindings

namespace {

using Array = py::array_t<double>;

Array vector_array(const std::vector<double>& v, double scale = 1.0) {
  Array out(static_cast<py::ssize_t>(v.size()));
  auto w = out.mutable_unchecked<1>();
  for (std::size_t i = 0; i < v.size(); ++i) w(static_cast<py::ssize_t>(i)) = v[i] * scale;
  return out;
}

// Rows of equal length as a 2-D array [row, column].
Array matrix_array(const std::vector<std::vector<double>>& rows) {
  const std::size_t n = rows.size(), m = rows.empty() ? 0 : rows.front().size();
  Array out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(m)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < m; ++j) w(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = rows[i][j];
  return out;
}

Array square_array(const std::vector<double>& flat) {
  std::size_t n = 0;
  while (n * n < flat.size()) ++n;
  Array out({static_cast<py::ssize_t>(n), static_cast<py::ssize_t>(n)});
  auto w = out.mutable_unchecked<2>();
  for (std::size_t i = 0; i < n; ++i)
    for (std::size_t j = 0; j < n; ++j)
      w(static_cast<py::ssize_t>(i), static_cast<py::ssize_t>(j)) = flat[i * n + j];
  return out;
}

std::vector<double> to_vector(const py::handle& h) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a || a.ndim() != 1) throw InputError("expected a 1-D array of numbers");
  return {a.data(), a.data() + a.size()};
}

std::vector<std::vector<double>> to_matrix(const py::handle& h, const char* what) {
  const auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(h);
  if (!a || a.ndim() != 2) throw InputError(std::string(what) + ": expected a 2-D array [time, class]");
  std::vector<std::vector<double>> rows(static_cast<std::size_t>(a.shape(0)));
  for (py::ssize_t i = 0; i < a.shape(0); ++i) rows[static_cast<std::size_t>(i)].assign(a.data(i, 0), a.data(i, 0) + a.shape(1));
  return rows;
}

// A PsdData from arrays goes through the reader of the CSV class table, so that it is checked
// with the same rules and messages as a file (estimation/psd_data.h): the numbers are written
// with 17 digits, which read back exactly.
estimation::MeasuredPsd psd_from_arrays(const py::handle& sizes_um, const py::handle& times_min,
                                        const py::handle& retained, const py::handle& sd, const std::string& quantity,
                                        bool normalize) {
  const std::vector<double> upper = to_vector(sizes_um), times = to_vector(times_min);
  const auto m = to_matrix(retained, "retained");
  std::vector<std::vector<double>> s;
  if (!sd.is_none()) s = to_matrix(sd, "sd");
  if (m.size() != times.size())
    throw InputError(fmt::format("PsdData: retained has {} rows, times_min {} times", m.size(), times.size()));
  for (const auto& row : m)
    if (row.size() != upper.size())
      throw InputError(fmt::format("PsdData: retained has {} columns, sizes_um {} classes", row.size(), upper.size()));
  if (!s.empty() && (s.size() != m.size() || s.front().size() != upper.size()))
    throw InputError("PsdData: sd must have the shape of retained [time, class]");
  std::string text = "# quantity: " + quantity + "\nupper_um,lower_um";
  for (const double t : times) text += fmt::format(",t_{:.17g}_min", t);
  if (!s.empty())
    for (const double t : times) text += fmt::format(",sd_t_{:.17g}_min", t);
  text += "\n";
  for (std::size_t i = 0; i < upper.size(); ++i) {
    text += fmt::format("{:.17g},{:.17g}", upper[i], i + 1 < upper.size() ? upper[i + 1] : 0.0);
    for (const auto& row : m) text += fmt::format(",{:.17g}", row[i]);
    for (const auto& row : s) text += fmt::format(",{:.17g}", row[i]);
    text += "\n";
  }
  estimation::PsdReadOptions options;
  options.normalize = normalize;
  return estimation::parse_psd_text(text, "PsdData", options);
}

// Sizes at 10, 50 and 80 % passing per time, µm.
Array characteristic_sizes_um(std::span<const double> upper_edges_m, const std::vector<std::vector<double>>& mass,
                              std::size_t which) {
  Array out(static_cast<py::ssize_t>(mass.size()));
  auto w = out.mutable_unchecked<1>();
  for (std::size_t t = 0; t < mass.size(); ++t)
    w(static_cast<py::ssize_t>(t)) =
        units::m_to_um(size_at_passing_m(upper_edges_m, mass[t], kCharacteristicPassing[which]));
  return out;
}

}  // namespace

// (name, summary) of every descriptor of a table (src/common/model_table.h).
template <class Table>
py::list described(const Table& table) {
  py::list out;
  for (const auto& model : table) out.append(py::make_tuple(std::string(model.name), std::string(model.summary)));
  return out;
}

PYBIND11_MODULE(_millpbm, m) {
  m.doc() = "millpbm's library API (app/api/); use the package `millpbm`, which wraps it.";
  // InputError (and OptionError, derived from it) -> millpbm.InputError, a ValueError.
  py::register_exception<InputError>(m, "InputError", PyExc_ValueError);

  // ---- the names each option takes, from the descriptor tables (issue 17)
  m.def("_choices", [] {
    py::dict d;
    d["model"] = described(estimation::fit_models());
    d["kinetics"] = described(kinetics_models());
    d["selection"] = described(selection_models());
    d["breakage"] = described(breakage_models());
    d["solver"] = described(solver_models());
    d["linear_solver"] = described(linear_solver_models());
    d["form"] = described(rate_form_models());
    d["energy"] = described(impact_energy_models());
    d["spectra_outside"] = described(outside_spectrum_models());
    d["engine"] = described(dem::dem_engine_models());
    d["scheduler"] = described(study::scheduler_models());
    return d;
  });

  // ---- measured PSDs
  py::class_<estimation::MeasuredPsd>(m, "PsdData")
      .def_property_readonly("source", [](const estimation::MeasuredPsd& d) { return d.source.string(); })
      .def_readonly("quantity", &estimation::MeasuredPsd::quantity)
      .def_property_readonly("sizes_um",
                             [](const estimation::MeasuredPsd& d) { return vector_array(d.upper_edges_m, 1e6); })
      .def_property_readonly("times_min", [](const estimation::MeasuredPsd& d) { return vector_array(d.times_s, 1.0 / 60.0); })
      .def_property_readonly("retained", [](const estimation::MeasuredPsd& d) { return matrix_array(d.mass_fraction); })
      .def_property_readonly("sd", [](const estimation::MeasuredPsd& d) -> py::object {
        if (d.std_dev.empty()) return py::none();
        return matrix_array(d.std_dev);
      })
      .def_readonly("warnings", &estimation::MeasuredPsd::warnings)
      .def_readonly("comments", &estimation::MeasuredPsd::comments)
      .def("__repr__", [](const estimation::MeasuredPsd& d) {
        return fmt::format("<millpbm.PsdData {}: {} classes, {} times>", d.source.string(), d.classes(), d.times_s.size());
      });
  m.def("_read_psd", &api::read_psd, py::arg("path"), py::arg("normalize") = false, py::arg("delimiter") = "",
        py::arg("quantity") = "", py::arg("feed_from_first_time") = false);
  m.def("_psd_from_arrays", &psd_from_arrays);

  // ---- spectra
  py::class_<dem::ClassSpectrum>(m, "SpectraClass")
      .def_readonly("upper_m", &dem::ClassSpectrum::upper_m)
      .def_readonly("lower_m", &dem::ClassSpectrum::lower_m)
      .def_readonly("representative_m", &dem::ClassSpectrum::representative_m)
      .def_readonly("particles", &dem::ClassSpectrum::particles)
      .def_readonly("impacts", &dem::ClassSpectrum::impacts);
  py::class_<dem::Spectra, std::shared_ptr<dem::Spectra>>(m, "Spectra")
      .def_readonly("mill_file", &dem::Spectra::mill_file)
      .def_readonly("engine", &dem::Spectra::engine)
      .def_readonly("has_contact_work", &dem::Spectra::has_contact_work)
      .def_readonly("window_s", &dem::Spectra::window_s)
      .def_readonly("feed_particles", &dem::Spectra::feed_particles)
      .def_readonly("classes", &dem::Spectra::classes)
      .def_property_readonly("power_W", &dem::Spectra::power_W)
      .def("__repr__", [](const dem::Spectra& s) {
        return fmt::format("<millpbm.Spectra {} classes, window {:g} s, engine {}>", s.classes.size(), s.window_s, s.engine);
      });
  m.def("_read_spectra", [](const std::string& path) { return std::make_shared<dem::Spectra>(dem::read_spectra_h5(path)); },
        py::call_guard<py::gil_scoped_release>());

  // ---- predict
  py::class_<api::PredictOptions>(m, "_PredictOptions")
      .def(py::init<>())
      .def_readwrite("case_file", &api::PredictOptions::case_file)
      .def_readwrite("case_text", &api::PredictOptions::case_text)
      .def_readwrite("params_file", &api::PredictOptions::params_file)
      .def_readwrite("solver", &api::PredictOptions::solver)
      .def_readwrite("linear_solver", &api::PredictOptions::linear_solver)
      .def_readwrite("rtol", &api::PredictOptions::rtol)
      .def_readwrite("atol", &api::PredictOptions::atol)
      .def_readwrite("normalize_feed", &api::PredictOptions::normalize_feed);
  py::class_<api::PredictResult, std::shared_ptr<api::PredictResult>>(m, "PredictResult")
      .def_property_readonly("upper_um", [](const api::PredictResult& r) {
        const auto e = r.grinding_case.model->grid().upper_edges_m();
        return vector_array(std::vector<double>(e.begin(), e.end()), 1e6);
      })
      .def_property_readonly("times_min", [](const api::PredictResult& r) { return vector_array(r.trajectory.times_s, 1.0 / 60.0); })
      .def_property_readonly("mass_fraction", [](const api::PredictResult& r) { return matrix_array(r.trajectory.mass_fraction); })
      .def_property_readonly("x10_um", [](const api::PredictResult& r) {
        return characteristic_sizes_um(r.grinding_case.model->grid().upper_edges_m(), r.trajectory.mass_fraction, 0);
      })
      .def_property_readonly("x50_um", [](const api::PredictResult& r) {
        return characteristic_sizes_um(r.grinding_case.model->grid().upper_edges_m(), r.trajectory.mass_fraction, 1);
      })
      .def_property_readonly("x80_um", [](const api::PredictResult& r) {
        return characteristic_sizes_um(r.grinding_case.model->grid().upper_edges_m(), r.trajectory.mass_fraction, 2);
      })
      .def_property_readonly("solver", [](const api::PredictResult& r) { return r.trajectory.stats.solver; })
      .def_property_readonly("method", [](const api::PredictResult& r) { return r.trajectory.stats.method; })
      .def_property_readonly("steps", [](const api::PredictResult& r) { return r.trajectory.stats.steps; })
      .def_property_readonly("solve_seconds", [](const api::PredictResult& r) { return r.trajectory.stats.solve_seconds; })
      .def_property_readonly("warnings", [](const api::PredictResult& r) { return r.grinding_case.model->breakage().warnings(); })
      .def("write",
           [](const api::PredictResult& r, const std::filesystem::path& dir) {
             api::write_predict(r, dir.string(), false, {"", "millpbm Python module", utc_now_iso8601()});
           },
           py::arg("dir"), py::call_guard<py::gil_scoped_release>(),
           "Write the output set of `millpbm predict --out DIR`: psd.csv, psd_stats.csv, psd.h5 (psd_sieve.csv), "
           "psd_report.html.");
  m.def("_predict", [](const api::PredictOptions& o) { return std::make_shared<api::PredictResult>(api::predict(o)); },
        py::call_guard<py::gil_scoped_release>());
  // The best wall time of `repeats` calls of api::predict from C++, s: the baseline of the Python
  // call's overhead (bench/python/python_bench.py).
  m.def("_time_cxx_predict",
        [](const api::PredictOptions& o, int repeats) {
          double best = 1e300;
          for (int i = 0; i < repeats; ++i) {
            const auto t0 = std::chrono::steady_clock::now();
            const api::PredictResult r = api::predict(o);
            best = std::min(best, std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
          }
          return best;
        },
        py::call_guard<py::gil_scoped_release>());

  // ---- fit
  py::class_<api::FitRequest>(m, "_FitRequest")
      .def(py::init<>())
      .def_readwrite("data_file", &api::FitRequest::data_file)
      .def_readwrite("data", &api::FitRequest::data)
      .def_readwrite("model", &api::FitRequest::model)
      .def_readwrite("spectra", &api::FitRequest::spectra)
      .def_readwrite("material", &api::FitRequest::material)
      .def_readwrite("spectrum_energy", &api::FitRequest::spectrum_energy)
      .def_readwrite("jacobian", &api::FitRequest::jacobian)
      .def_readwrite("loss", &api::FitRequest::loss)
      .def_readwrite("solver", &api::FitRequest::solver)
      .def_readwrite("kinetics", &api::FitRequest::kinetics)
      .def_readwrite("spectra_outside", &api::FitRequest::spectra_outside)
      .def_readwrite("delimiter", &api::FitRequest::delimiter)
      .def_readwrite("quantity", &api::FitRequest::quantity)
      .def_readwrite("fix", &api::FitRequest::fix)
      .def_readwrite("start", &api::FitRequest::start)
      .def_readwrite("bound", &api::FitRequest::bound)
      .def_readwrite("free", &api::FitRequest::free)
      .def_readwrite("loss_scale", &api::FitRequest::loss_scale)
      .def_readwrite("relative_error", &api::FitRequest::relative_error)
      .def_readwrite("absolute_error", &api::FitRequest::absolute_error)
      .def_readwrite("kinetics_reference_um", &api::FitRequest::kinetics_reference_um)
      .def_readwrite("rtol", &api::FitRequest::rtol)
      .def_readwrite("atol", &api::FitRequest::atol)
      .def_readwrite("ftol", &api::FitRequest::ftol)
      .def_readwrite("xtol", &api::FitRequest::xtol)
      .def_readwrite("gtol", &api::FitRequest::gtol)
      .def_readwrite("max_iterations", &api::FitRequest::max_iterations)
      .def_readwrite("starts", &api::FitRequest::starts)
      .def_readwrite("refine", &api::FitRequest::refine)
      .def_readwrite("seed", &api::FitRequest::seed)
      .def_readwrite("normalize", &api::FitRequest::normalize)
      .def_readwrite("sensitivity_error_control", &api::FitRequest::sensitivity_error_control)
      .def_readwrite("compare_kinetics", &api::FitRequest::compare_kinetics)
      .def_readwrite("no_profile_intervals", &api::FitRequest::no_profile_intervals)
      .def_readwrite("robust_covariance", &api::FitRequest::robust_covariance)
      .def_readwrite("feed_from_first_time", &api::FitRequest::feed_from_first_time);
  py::class_<estimation::ParameterEstimate>(m, "Parameter")
      .def_readonly("name", &estimation::ParameterEstimate::name)
      .def_readonly("unit", &estimation::ParameterEstimate::unit)
      .def_readonly("value", &estimation::ParameterEstimate::value)
      .def_readonly("std_error", &estimation::ParameterEstimate::std_error)
      .def_readonly("ci95_low", &estimation::ParameterEstimate::ci95_low)
      .def_readonly("ci95_high", &estimation::ParameterEstimate::ci95_high)
      .def_readonly("profile_low", &estimation::ParameterEstimate::profile_low)
      .def_readonly("profile_high", &estimation::ParameterEstimate::profile_high)
      .def_readonly("flags", &estimation::ParameterEstimate::flags)
      .def_readonly("lower_bound", &estimation::ParameterEstimate::lower_bound)
      .def_readonly("upper_bound", &estimation::ParameterEstimate::upper_bound)
      .def_readonly("fixed", &estimation::ParameterEstimate::fixed)
      .def_readonly("identifiable", &estimation::ParameterEstimate::identifiable)
      .def("__repr__", [](const estimation::ParameterEstimate& p) {
        return fmt::format("<millpbm.Parameter {} = {:.6g} {} (se {:.3g}){}>", p.name, p.value, p.unit, p.std_error,
                           p.fixed ? " fixed" : "");
      });
  py::class_<estimation::KineticsCandidate>(m, "KineticsCandidate")
      .def_property_readonly("kinetics", [](const estimation::KineticsCandidate& c) { return std::string(estimation::KineticsFormToString(c.kinetics)); })
      .def_readonly("fitted", &estimation::KineticsCandidate::fitted)
      .def_readonly("failure", &estimation::KineticsCandidate::failure)
      .def_readonly("delta_aic", &estimation::KineticsCandidate::delta_aic)
      .def_readonly("flags", &estimation::KineticsCandidate::flags)
      .def_readonly("kinetics_flags", &estimation::KineticsCandidate::kinetics_flags)
      .def_readonly("base_on_bounds", &estimation::KineticsCandidate::base_on_bounds)
      .def_readonly("fits", &estimation::KineticsCandidate::fits)
      .def_readonly("seconds", &estimation::KineticsCandidate::seconds)
      .def_property_readonly("aic", [](const estimation::KineticsCandidate& c) { return c.result.aic; })
      .def_property_readonly("parameters", [](const estimation::KineticsCandidate& c) { return c.result.parameters; });
  using Outcome = api::FitOutcome;
  py::class_<Outcome, std::shared_ptr<Outcome>>(m, "FitResult", py::dynamic_attr())
      .def_property_readonly("model", [](const Outcome& o) { return o.result.model; })
      .def_property_readonly("kinetics", [](const Outcome& o) { return std::string(estimation::KineticsFormToString(o.options.kinetics)); })
      .def_property_readonly("parameter_list", [](const Outcome& o) { return o.result.parameters; })
      .def_property_readonly("free_parameters", [](const Outcome& o) {
        std::vector<std::string> names;
        for (const std::size_t i : o.result.free_index) names.push_back(o.result.parameters[i].name);
        return names;
      })
      .def_property_readonly("converged", [](const Outcome& o) { return o.result.converged; })
      .def_property_readonly("termination", [](const Outcome& o) { return o.result.termination; })
      .def_property_readonly("covariance", [](const Outcome& o) { return square_array(o.result.covariance); })
      .def_property_readonly("correlation", [](const Outcome& o) { return square_array(o.result.correlation); })
      .def_property_readonly("times_min", [](const Outcome& o) { return vector_array(o.result.times_s, 1.0 / 60.0); })
      .def_property_readonly("sizes_um", [](const Outcome& o) { return vector_array(o.result.sieve_upper_edges_m, 1e6); })
      .def_property_readonly("measured", [](const Outcome& o) { return matrix_array(o.result.measured); })
      .def_property_readonly("predicted", [](const Outcome& o) { return matrix_array(o.result.predicted); })
      .def_property_readonly("weighted_residual", [](const Outcome& o) { return matrix_array(o.result.weighted_residual); })
      .def_property_readonly("residual", [](const Outcome& o) {
        auto r = o.result.predicted;
        for (std::size_t t = 0; t < r.size(); ++t)
          for (std::size_t i = 0; i < r[t].size(); ++i) r[t][i] = o.result.measured[t][i] - r[t][i];
        return matrix_array(r);
      })
      .def_property_readonly("model_upper_um", [](const Outcome& o) { return vector_array(o.result.model_upper_edges_m, 1e6); })
      .def_property_readonly("rate_per_min", [](const Outcome& o) { return vector_array(o.result.rate_per_min); })
      .def_property_readonly("rate_ci95_low_per_min", [](const Outcome& o) { return vector_array(o.result.rate_ci95_low_per_min); })
      .def_property_readonly("rate_ci95_high_per_min", [](const Outcome& o) { return vector_array(o.result.rate_ci95_high_per_min); })
      .def_property_readonly("rate_profile_low_per_min",
                             [](const Outcome& o) { return vector_array(o.result.rate_profile_low_per_min); })
      .def_property_readonly("rate_profile_high_per_min",
                             [](const Outcome& o) { return vector_array(o.result.rate_profile_high_per_min); })
      .def_property_readonly("rate_flags", [](const Outcome& o) {
        std::vector<std::string> flags;
        for (std::size_t i = 0; i < o.result.rate_per_min.size(); ++i) flags.push_back(o.result.rate_flags(i));
        return flags;
      })
      .def_property_readonly("cost", [](const Outcome& o) { return o.result.cost; })
      .def_property_readonly("rmse", [](const Outcome& o) { return o.result.rmse; })
      .def_property_readonly("r_squared", [](const Outcome& o) { return o.result.r_squared; })
      .def_property_readonly("chi_square", [](const Outcome& o) { return o.result.chi_square; })
      .def_property_readonly("chi_square_p", [](const Outcome& o) { return o.result.chi_square_p; })
      .def_property_readonly("suggested_relative_error",
                             [](const Outcome& o) { return o.result.suggested_relative_error; })
      .def_property_readonly("error_model", [](const Outcome& o) { return o.result.error_model; })
      .def_property_readonly("aic", [](const Outcome& o) { return o.result.aic; })
      .def_property_readonly("bic", [](const Outcome& o) { return o.result.bic; })
      .def_property_readonly("iterations", [](const Outcome& o) { return o.result.iterations; })
      .def_property_readonly("seconds", [](const Outcome& o) { return o.result.seconds; })
      .def_property_readonly("solver_seconds", [](const Outcome& o) { return o.result.solver_seconds; })
      .def_property_readonly("warnings", [](const Outcome& o) { return o.result.warnings; })
      .def_property_readonly("non_identifiable", [](const Outcome& o) { return o.result.non_identifiable; })
      .def_property_readonly("kinetics_table", [](const Outcome& o) -> py::object {
        if (!o.comparison) return py::none();
        return py::cast(o.comparison->candidates);
      })
      .def_property_readonly("kinetics_csv", [](const Outcome& o) -> py::object {
        if (!o.comparison) return py::none();
        return py::str(estimation::kinetics_csv(*o.comparison));
      })
      .def_property_readonly("verdict", [](const Outcome& o) -> py::object {
        if (!o.comparison) return py::none();
        return py::str(o.comparison->verdict());
      })
      .def_property_readonly("first_order_rejected", [](const Outcome& o) -> py::object {
        if (!o.comparison) return py::none();
        return py::bool_(o.comparison->first_order_rejected);
      })
      .def_property_readonly("kinetics_reported", [](const Outcome& o) -> py::object {
        if (!o.comparison) return py::none();
        return py::str(estimation::KineticsFormToString(o.comparison->reported_candidate().kinetics));
      })
      .def_property_readonly("summary", [](const Outcome& o) {
        return (o.comparison ? estimation::comparison_summary_text(*o.comparison) : std::string()) +
               estimation::summary_text(o.result);
      })
      .def_property_readonly("data", [](const Outcome& o) { return o.data; })
      .def_property_readonly("output_files", &api::fit_output_files)
      .def("_write",
           [](const Outcome& o, const std::string& dir, const std::string& command_line, const std::string& version) {
             api::write_fit(o, dir, {command_line, version, api::utc_now_iso8601()});
           },
           py::call_guard<py::gil_scoped_release>());
  m.def("_fit", [](const api::FitRequest& r) { return std::make_shared<Outcome>(api::fit(r)); },
        py::call_guard<py::gil_scoped_release>());

  // ---- rates
  py::class_<api::RatesRequest>(m, "_RatesRequest")
      .def(py::init<>())
      .def_readwrite("spectra_file", &api::RatesRequest::spectra_file)
      .def_readwrite("material_file", &api::RatesRequest::material_file)
      .def_readwrite("form", &api::RatesRequest::form)
      .def_readwrite("energy", &api::RatesRequest::energy)
      .def_readwrite("no_threshold", &api::RatesRequest::no_threshold)
      .def_readwrite("times_s", &api::RatesRequest::times_s)
      .def_readwrite("points", &api::RatesRequest::points)
      .def_readwrite("window_start_s", &api::RatesRequest::window_start_s)
      .def_readwrite("strength_nodes", &api::RatesRequest::strength_nodes)
      .def_readwrite("chunk", &api::RatesRequest::chunk)
      .def("_set_material", [](api::RatesRequest& r, double f_mat, double x_w_min) {
        VogelPeukertMaterial mat;
        mat.f_mat_kg_per_J_m = f_mat;
        mat.x_w_min_J_m_per_kg = x_w_min;
        r.material = mat;
      });
  using Rates = api::RatesOutcome;
  auto rate_column = [](double ClassRate::*field, double scale) {
    return [field, scale](const Rates& r) {
      std::vector<double> v;
      for (const ClassRate& c : r.rates) v.push_back(c.*field * scale);
      return vector_array(v);
    };
  };
  py::class_<Rates, std::shared_ptr<Rates>>(m, "RatesResult")
      .def_readonly("form", &Rates::form)
      .def_readonly("energy", &Rates::energy)
      .def_property_readonly("upper_um", rate_column(&ClassRate::upper_m, 1e6))
      .def_property_readonly("lower_um", rate_column(&ClassRate::lower_m, 1e6))
      .def_property_readonly("representative_um", rate_column(&ClassRate::representative_m, 1e6))
      .def_property_readonly("collision_freq_per_s", rate_column(&ClassRate::collision_freq_per_s, 1.0))
      .def_property_readonly("above_threshold_freq_per_s", rate_column(&ClassRate::above_threshold_freq_per_s, 1.0))
      .def_property_readonly("rate_per_s", rate_column(&ClassRate::rate_per_s, 1.0))
      .def_property_readonly("share_impacts_above", rate_column(&ClassRate::share_impacts_above, 1.0))
      .def_property_readonly("share_energy_above", rate_column(&ClassRate::share_energy_above, 1.0))
      .def_property_readonly("f_mat_kg_per_J_m", [](const Rates& r) { return r.material.f_mat_kg_per_J_m; })
      .def_property_readonly("x_w_min_J_m_per_kg", [](const Rates& r) { return r.material.x_w_min_J_m_per_kg; })
      .def_property_readonly("sequence_times_s", [](const Rates& r) -> py::object {
        if (!r.sequence) return py::none();
        return vector_array(r.sequence->times_s);
      })
      .def_property_readonly("sequence_survival", [](const Rates& r) -> py::object {
        if (!r.sequence) return py::none();
        std::vector<std::vector<double>> rows;
        for (const auto& c : r.sequence->classes) rows.push_back(c.survival);
        return matrix_array(rows);
      })
      .def_property_readonly("sequence_k_fit_per_s", [](const Rates& r) -> py::object {
        if (!r.sequence) return py::none();
        std::vector<double> v;
        for (const auto& c : r.sequence->classes) v.push_back(c.k_fit_per_s);
        return vector_array(v);
      })
      .def("write", [](const Rates& r, const std::filesystem::path& dir) { api::write_rates(r, dir.string()); }, py::arg("dir"),
           py::call_guard<py::gil_scoped_release>(),
           "Write the output set of `millpbm rates --out DIR`: dem_rates.csv (or the sequence files).");
  m.def("_rates", [](const api::RatesRequest& r) { return std::make_shared<Rates>(api::rates(r)); },
        py::call_guard<py::gil_scoped_release>());
  m.def("_check_out_dir_usable", &api::check_out_dir_usable);
  // The readers' own checks of the input files (millpbm.Case.check(), Mill.check(), Material.check()).
  m.def("_check_case", [](const std::string& text, const std::string& name) { (void)parse_case(text, name); });
  m.def("_check_mill", [](const std::string& path) { (void)dem::load_mill_config(path); });
  m.def("_check_material", [](const std::string& path) { (void)load_vogel_peukert_material(path); });
}
