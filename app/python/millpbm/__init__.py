"""millpbm from Python: the same library API as the `millpbm` command line (app/api/), numpy in and out.

    import millpbm
    data = millpbm.read_psd("datasets/psd/austin_30_synthetic.csv")
    fit = millpbm.fit(data, model="austin", relative_error=0.01)
    fit.parameters["a_per_min"].value, fit.converged, fit.covariance
    pred = millpbm.predict("datasets/cases/austin_20.toml")
    pred.mass_fraction[-1], pred.x50_um

Keyword arguments are the CLI's options with `-` written `_` (`--relative-error 0.01` is
`relative_error=0.01`, `--fix delta=0` is `fix={"delta": 0}`, `--compare-kinetics` is
`compare_kinetics=True`). Bad input raises millpbm.InputError (a ValueError) with the CLI's
message; a fit that does not converge returns with `converged == False` and a warning. The solves
and fits release the GIL: fits in a thread pool run in parallel. Every result has `.write(dir)`,
which writes exactly the CLI's output set, and `.to_pandas()` where pandas is installed.
docs/python.md has a worked example.
"""
from __future__ import annotations

import os
import warnings as _warnings

import _millpbm
from millpbm._child import StudyResult, dem, study
from millpbm._files import Case, Material, Mill, Study, Table

__all__ = ["InputError", "PsdData", "Spectra", "PredictResult", "FitResult", "RatesResult", "Parameter",
           "read_psd", "read_spectra", "predict", "fit", "rates", "dem", "study", "StudyResult", "choices",
           "Case", "Mill", "Material", "Study", "Table", "__version__"]
__version__ = "0.1.0"

InputError = _millpbm.InputError
Spectra = _millpbm.Spectra
PredictResult = _millpbm.PredictResult
FitResult = _millpbm.FitResult
RatesResult = _millpbm.RatesResult
Parameter = _millpbm.Parameter
_PsdData = _millpbm.PsdData


def _path(p) -> str:
    return os.fspath(p)


def _pandas():
    try:
        import pandas
    except ImportError as e:  # optional dependency
        raise ImportError("to_pandas() needs pandas (Debian: apt-get install python3-pandas)") from e
    return pandas


# ---------------------------------------------------------------- measured PSDs

def PsdData(sizes_um, times_min, retained, sd=None, quantity="retained_fraction", normalize=False):
    """Measured PSDs from arrays, checked with the same rules and messages as a CSV file.

    sizes_um: the upper edge of each class, µm, coarsest first (the last class is the pan, down to 0).
    times_min: grinding times, min, strictly increasing, the first 0.
    retained: [time, class], in `quantity` (retained_fraction by default; retained_percent,
    retained_g, passing_fraction, passing_percent as the CLI's --quantity).
    sd: [time, class] standard deviations in the same unit, or None.
    normalize: rescale distributions whose sums are off by more than 2 % (--normalize).
    """
    return _millpbm._psd_from_arrays(sizes_um, times_min, retained, sd, quantity, normalize)


def choices():
    """The names each option takes, from the library's descriptor tables (the same names and lines
    as the CLI's --help): a dict from the option (model, kinetics, selection, breakage, solver,
    linear_solver, form, energy, spectra_outside, engine, scheduler) to [(name, summary), ...], the
    default first."""
    return {option: list(entries) for option, entries in _millpbm._choices().items()}


def read_psd(path, normalize=False, delimiter=None, quantity=None):
    """Read measured PSDs as `millpbm fit` does: the CSV class table (upper_um,lower_um,t_<t>_min...),
    the sieve table (aperture_um,...), with every dialect the CLI reads (estimation/README.md).

    delimiter: ',', ';' or 'tab' (default: detected); quantity: what a table without a
    '# quantity:' line holds; normalize: as --normalize. Returns a PsdData with numpy arrays
    (.sizes_um, .times_min, .retained [time, class], .sd or None, .warnings)."""
    return _millpbm._read_psd(_path(path), normalize, delimiter or "", quantity or "")


def _psd_to_pandas(self):
    pd = _pandas()
    return pd.DataFrame(self.retained.T, index=pd.Index(self.sizes_um, name="upper_um"),
                        columns=pd.Index(self.times_min, name="t_min"))


_PsdData.to_pandas = _psd_to_pandas


def read_spectra(path):
    """Read DEM impact spectra (spectra.h5 of `millpbm dem` or `millpbm impacts`): .classes (each
    with representative_m, particles, impacts by partner), .window_s, .has_contact_work, .power_W."""
    return _millpbm._read_spectra(_path(path))


# ---------------------------------------------------------------- predict

def _case_text_or_path(case):
    """A Case object, TOML text, or a path."""
    if hasattr(case, "to_toml"):
        return getattr(case, "source", "<case>"), case.to_toml()
    if isinstance(case, os.PathLike):
        return _path(case), None
    text = str(case)
    if "\n" in text or ("=" in text and not os.path.exists(text)):
        return None, text
    return text, None


def predict(case, solver=None, linear_solver="structured", rtol=1e-8, atol=1e-12, params=None,
            normalize_feed=False):
    """Forward prediction of a batch grinding case over time, as `millpbm predict CASE`.

    case: a case TOML path, its TOML text, or a millpbm.Case (any object with .to_toml()).
    solver: cvode (default), reid, ... as --solver; linear_solver: structured or klu;
    rtol, atol: the integrator's tolerances; params: a params.csv of a fit whose values replace
    the case's (--params); normalize_feed: as --normalize-feed.
    Returns a PredictResult: .upper_um, .times_min, .mass_fraction [time, class], .x10_um,
    .x50_um, .x80_um (per time), .solver, .steps; .write(dir) writes psd.csv, psd_stats.csv,
    psd.h5 (and psd_sieve.csv) exactly as the CLI; .to_pandas()."""
    o = _millpbm._PredictOptions()
    path, text = _case_text_or_path(case)
    o.case_file = path if path is not None and not path.startswith("<") else "<case>"  # named in messages
    if text is not None:
        o.case_text = text
    if params is not None:
        o.params_file = _path(params)
    if solver is not None:
        o.solver = solver
    o.linear_solver, o.rtol, o.atol, o.normalize_feed = linear_solver, rtol, atol, normalize_feed
    result = _millpbm._predict(o)
    for w in result.warnings:
        _warnings.warn(f"{o.case_file}: [breakage] {w}", stacklevel=2)
    return result


def _predict_to_pandas(self):
    pd = _pandas()
    return pd.DataFrame(self.mass_fraction.T, index=pd.Index(self.upper_um, name="upper_um"),
                        columns=pd.Index(self.times_min, name="t_min"))


PredictResult.to_pandas = _predict_to_pandas


# ---------------------------------------------------------------- fit

_FIT_OPTIONS = [name for name in dir(_millpbm._FitRequest) if not name.startswith("_") and name not in ("data",
                                                                                                            "data_file")]


def fit(data, *, command_line=None, **options):
    """Fit the PBM to measured size distributions over grinding time (Ceres), as `millpbm fit DATA`.

    data: a PsdData (read_psd, PsdData) or a path to a PSD file.
    Keyword arguments are the CLI's options, `-` written `_`, with the same defaults:
      model ("austin", "power-law", "free-k", "vogel-peukert", "free-b"), kinetics ("first-order",
      "cushioning", "power", "distributed-strength", "two-population"), compare_kinetics (bool: fit
      every kinetics, keep the lowest AIC, kinetics table and verdict), relative_error,
      absolute_error (error model without sd columns), starts (Latin-hypercube starts), seed,
      fix={"delta": 0}, start={"a_per_min": 1}, bound={"alpha": (0.5, 2)}, free=["delta"],
      refine, jacobian ("sensitivities", "numeric"), solver ("auto", "cvode"), loss ("none",
      "huber", "cauchy", "soft_l1"), loss_scale, rtol, atol, ftol, xtol, gtol, max_iterations,
      sensitivity_error_control, no_profile_intervals, robust_covariance, kinetics_reference_um, spectra (a
      spectra.h5 path), material (a material TOML path), spectrum_energy ("work", "onset"),
      spectra_outside ("nearest", "zero", "error"), normalize, delimiter, quantity (for a path).
    Returns a FitResult: .parameters[name] (.value, .unit, .std_error, .ci95_low, .ci95_high,
    .profile_low, .profile_high, .flags, .lower_bound, .upper_bound: the columns of params.csv),
    .converged, .covariance
    (ndarray over .free_parameters), .measured, .predicted, .residual, .weighted_residual
    [time, sieve class], .rate_per_min (.rate_ci95_low_per_min, ... : k_fit.csv), .kinetics_table/.verdict (compare_kinetics), .summary
    (the CLI's text); .write(dir) writes the CLI's output set; .to_pandas().
    A fit that does not converge returns with .converged False and a RuntimeWarning."""
    r = _millpbm._FitRequest()
    if isinstance(data, _PsdData):
        r.data = data
        r.data_file = data.source
    else:
        r.data_file = _path(data)
    for name, value in options.items():
        if name not in _FIT_OPTIONS:
            raise TypeError(f"fit() got an unexpected keyword argument '{name}' (options: {', '.join(_FIT_OPTIONS)})")
        if name in ("spectra", "material"):
            value = _path(value)
        elif name in ("fix", "start"):
            value = {k: float(v) for k, v in value.items()}
        elif name == "bound":
            value = {k: (float(v[0]), float(v[1])) for k, v in value.items()}
        elif name == "free" and isinstance(value, str):
            value = [value]
        setattr(r, name, value)
    result = _millpbm._fit(r)
    result._command_line = command_line or "millpbm.fit(" + repr(r.data_file) + "".join(
        f", {k}={v!r}" for k, v in options.items()) + ")"
    if not result.converged:
        _warnings.warn(f"the optimiser did not converge ({result.termination}); the parameters are where it stopped",
                       RuntimeWarning, stacklevel=2)
    return result


def _fit_parameters(self):
    return {p.name: p for p in self.parameter_list}


def _fit_write(self, dir):
    """Write the output set of `millpbm fit --out DIR`: params.csv, k_fit.csv, psd_fit.csv,
    psd_fit_stats.csv, kinetics.csv (compare_kinetics), fit.h5 and report.html; the provenance names
    the Python call."""
    self._write(_path(dir), getattr(self, "_command_line", "millpbm.fit"), "millpbm " + __version__)


def _fit_to_pandas(self):
    """The parameters as params.csv has them, one row per parameter."""
    pd = _pandas()
    rows = [{"name": p.name, "value": p.value, "std_error": p.std_error, "ci95_low": p.ci95_low,
             "ci95_high": p.ci95_high, "profile_low": p.profile_low, "profile_high": p.profile_high,
             "unit": p.unit, "flags": p.flags, "lower_bound": p.lower_bound, "upper_bound": p.upper_bound,
             "fixed": p.fixed} for p in self.parameter_list]
    return pd.DataFrame(rows).set_index("name")


def _kinetics_to_pandas(self):
    """The kinetics comparison (kinetics.csv) as a DataFrame, or None without compare_kinetics."""
    if self.kinetics_csv is None:
        return None
    import io
    return _pandas().read_csv(io.StringIO(self.kinetics_csv), comment="#")


FitResult.parameters = property(_fit_parameters, doc="The parameters by name (fixed ones included).")
FitResult.write = _fit_write
FitResult.to_pandas = _fit_to_pandas
FitResult.kinetics_to_pandas = _kinetics_to_pandas
FitResult.__repr__ = lambda self: (f"<millpbm.FitResult {self.model}, {self.kinetics}, "
                                   f"{'converged' if self.converged else 'NOT converged'}, cost {self.cost:.6g}>")


# ---------------------------------------------------------------- rates

def rates(spectra, material, form="A", energy="work", no_threshold=False, times=None, points=20,
          window_start_s=None, strength_nodes=64, chunk=65536):
    """Vogel–Peukert breakage rates k_i from DEM spectra, as `millpbm rates SPECTRA MATERIAL`.

    spectra: a spectra.h5 path. material: a material TOML path, or a dict with
    f_mat_kg_per_J_m and x_w_min_J_m_per_kg (forms A and B).
    form: A (damage accumulates, default), B (memory-less) or sequence (each particle's own
    recorded impacts); energy: work (default) or onset; no_threshold: x W_min = 0.
    Form sequence: times (s of recording), points, window_start_s, strength_nodes, chunk.
    Returns a RatesResult: .upper_um, .representative_um, .collision_freq_per_s, .rate_per_s, ...
    (the columns of dem_rates.csv), or .sequence_times_s, .sequence_survival for form sequence;
    .write(dir) writes the CLI's files; .to_pandas()."""
    r = _millpbm._RatesRequest()
    r.spectra_file = _path(spectra)
    if isinstance(material, dict):
        r.material_file = "<material>"
        r._set_material(float(material["f_mat_kg_per_J_m"]), float(material["x_w_min_J_m_per_kg"]))
    else:
        r.material_file = _path(material)
    r.form, r.energy, r.no_threshold, r.points, r.strength_nodes, r.chunk = (form, energy, no_threshold, points,
                                                                              strength_nodes, chunk)
    if times is not None:
        r.times_s = [float(t) for t in times]
    if window_start_s is not None:
        r.window_start_s = float(window_start_s)
    return _millpbm._rates(r)


def _rates_to_pandas(self):
    pd = _pandas()
    if self.sequence_times_s is not None:
        return pd.DataFrame(self.sequence_survival.T, index=pd.Index(self.sequence_times_s, name="t_s"))
    return pd.DataFrame({"upper_um": self.upper_um, "lower_um": self.lower_um,
                         "representative_um": self.representative_um,
                         "collision_freq_per_s": self.collision_freq_per_s,
                         "above_threshold_freq_per_s": self.above_threshold_freq_per_s,
                         "rate_per_s": self.rate_per_s, "share_impacts_above": self.share_impacts_above,
                         "share_energy_above": self.share_energy_above})


RatesResult.to_pandas = _rates_to_pandas
