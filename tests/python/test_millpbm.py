"""The Python module millpbm against the CLI: the same numbers, bit for bit in the files, the same
messages, the GIL released in a thread pool. Run by ctest as python.millpbm (tests/python/CMakeLists.txt)."""
import concurrent.futures
import pathlib
import warnings

import numpy as np
import pandas as pd
import pytest

import millpbm

try:
    import h5py
except ImportError:  # the files' datasets are compared where h5py is installed
    h5py = None

AUSTIN = "datasets/psd/austin_30_synthetic.csv"
CASE = "datasets/cases/austin_20.toml"
SPECTRA = "tests/fuzz/corpus/spectra/two_classes.h5"
MATERIAL = "datasets/materials/lab_mill_illustrative.toml"


def same_files(a: pathlib.Path, b: pathlib.Path, names=None, skip_h5_attributes=()):
    """Byte for byte for text files (their provenance comment lines aside: the command line and date
    differ); dataset for dataset, bit for bit, for HDF5. Both folders hold the same files; `names`
    must be among them (default: every file the CLI wrote)."""
    listing = sorted(p.name for p in a.iterdir())
    assert listing == sorted(p.name for p in b.iterdir())
    for name in names or []:
        assert name in listing, name
    for name in listing:
        fa, fb = a / name, b / name
        assert fa.exists() and fb.exists(), name
        if name.endswith(".h5"):
            if h5py is None:
                continue
            with h5py.File(fa, "r") as ha, h5py.File(fb, "r") as hb:
                da, db = {}, {}
                ha.visititems(lambda k, v: da.__setitem__(k, v[()]) if isinstance(v, h5py.Dataset) else None)
                hb.visititems(lambda k, v: db.__setitem__(k, v[()]) if isinstance(v, h5py.Dataset) else None)
                assert sorted(da) == sorted(db), name
                for k in da:
                    if k in skip_h5_attributes or "seconds" in k:  # timings
                        continue
                    va, vb = np.asarray(da[k]), np.asarray(db[k])
                    if va.dtype.kind == "f":
                        assert va.tobytes() == vb.tobytes(), f"{name}/{k}"
                    else:
                        assert np.array_equal(va, vb), f"{name}/{k}"
        elif name.endswith(".html"):
            continue  # the report: its provenance (command line, date) differs
        else:
            la = [line for line in fa.read_text().splitlines() if not line.startswith("#")]
            lb = [line for line in fb.read_text().splitlines() if not line.startswith("#")]
            assert la == lb, name


# ---------------------------------------------------------------- predict

def test_predict_equals_cli(root, cli, tmp_path):
    cli("predict", root / CASE, "--out", tmp_path / "cli", "--quiet")
    r = millpbm.predict(root / CASE)
    r.write(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", ["psd_stats.csv", "psd.h5"])
    assert r.mass_fraction.shape == (4, 20)
    np.testing.assert_allclose(r.times_min, [0.0, 0.5, 2.0, 10.0])
    np.testing.assert_allclose(r.mass_fraction.sum(axis=1), 1.0, atol=1e-10)
    assert r.upper_um[0] == pytest.approx(4000.0)
    assert np.all(np.diff(r.x50_um) < 0)  # grinding makes the median finer
    assert np.all(r.x10_um <= r.x50_um) and np.all(r.x50_um <= r.x80_um)
    assert r.solver == "cvode"


def test_predict_from_text_and_solver(root):
    text = (root / CASE).read_text()
    a = millpbm.predict(text)
    b = millpbm.predict(root / CASE)
    assert a.mass_fraction.tobytes() == b.mass_fraction.tobytes()
    reid = millpbm.predict(text.replace("a_per_min = 0.8", "a_per_min = 0.9"), solver="reid")
    assert reid.solver == "reid"
    assert reid.mass_fraction[-1, 0] < b.mass_fraction[-1, 0]  # a faster top class
    np.testing.assert_allclose(reid.mass_fraction.sum(axis=1), 1.0, atol=1e-10)


def test_predict_errors(root, cli, tmp_path):
    with pytest.raises(millpbm.InputError) as e:
        millpbm.predict(root / CASE, linear_solver="klu", solver="reid")
    assert str(e.value) == "options: linear_solver klu needs solver cvode"
    p = cli("predict", root / CASE, "--out", tmp_path / "x", "--solver", "reid", "--linear-solver", "klu", check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == "millpbm: error: command line: --linear-solver klu needs --solver cvode"
    assert not (tmp_path / "x").exists()
    with pytest.raises(ValueError):  # InputError is a ValueError
        millpbm.predict((root / CASE).read_text().replace("a_per_min = 0.8", "a_per_min = -1"))
    bad = tmp_path / "bad.toml"
    bad.write_text((root / CASE).read_text().replace("a_per_min = 0.8", "a_per_min = -1"))
    p = cli("predict", bad, "--out", tmp_path / "y", check=False)
    with pytest.raises(millpbm.InputError) as e:
        millpbm.predict(bad)
    assert p.stderr.strip() == f"millpbm: error: {e.value}"


# ---------------------------------------------------------------- fit

FIT_FILES = ["params.csv", "psd_fit.csv", "psd_fit_stats.csv", "fit.h5"]


def test_fit_austin_equals_cli(root, cli, tmp_path):
    cli("fit", root / AUSTIN, "--relative-error", "0.01", "--out", tmp_path / "cli", "--quiet")
    f = millpbm.fit(root / AUSTIN, relative_error=0.01)
    f.write(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", FIT_FILES)
    assert (tmp_path / "py" / "report.html").exists()
    assert f.converged
    a = f.parameters["a_per_min"]
    assert a.unit == "1/min" and a.value == pytest.approx(0.8, rel=0.02)  # true value 0.8, 1 % noise
    assert a.ci95_low < a.value < a.ci95_high and a.profile_low < a.value < a.profile_high
    assert a.std_error > 0 and a.flags == ""
    # The bounds the fit searched within, as params.csv's lower_bound/upper_bound give them.
    assert a.lower_bound <= a.ci95_low and a.ci95_high <= a.upper_bound
    assert f.to_pandas().loc["a_per_min", "upper_bound"] == a.upper_bound
    # The lack-of-fit test against the stated 1 % (the noise the data were made with): no excess.
    assert f.chi_square == pytest.approx(np.sum(f.weighted_residual[1:] ** 2), rel=1e-9)
    assert 1e-3 < f.chi_square_p < 1 and "χ²" in f.error_model
    assert f.parameters["delta"].fixed
    n = len(f.free_parameters)
    assert f.covariance.shape == (n, n) and np.allclose(f.covariance, f.covariance.T)
    assert f.covariance[0, 0] == pytest.approx(a.std_error ** 2, rel=1e-6)
    assert f.measured.shape == f.predicted.shape == f.residual.shape == (8, 30)
    np.testing.assert_allclose(f.residual, f.measured - f.predicted)
    assert "converged" in f.summary and f.kinetics_table is None and f.verdict is None
    # The k_i with their intervals and flags are k_fit.csv's columns (the pan has no rate row).
    k = pd.read_csv(tmp_path / "py" / "k_fit.csv", comment="#", keep_default_na=False, na_values=["nan"])
    rows = len(k)
    for attr, column in (("rate_per_min", "k_fit_per_min"), ("rate_ci95_low_per_min", "k_fit_ci95_low_per_min"),
                         ("rate_ci95_high_per_min", "k_fit_ci95_high_per_min"),
                         ("rate_profile_low_per_min", "k_fit_profile_low_per_min"),
                         ("rate_profile_high_per_min", "k_fit_profile_high_per_min")):
        np.testing.assert_allclose(getattr(f, attr)[:rows], k[column].to_numpy(dtype=float), rtol=1e-12, err_msg=attr)
    assert list(f.rate_flags[:rows]) == list(k["k_fit_flags"])
    assert np.all(f.rate_ci95_low_per_min[:rows] < f.rate_per_min[:rows])


def test_fit_robust_covariance(root):
    # The shipped data are the model's own with the stated 1 % error: there the sandwich (HC3)
    # and s²(JᵀJ)⁻¹ estimate the same covariance, so the standard errors agree to the sandwich's
    # own scatter and HC3's conservatism at high leverage (Λ, which rests on the few classes near
    # the hump, comes out 1.6 times wider; the others within 0.95–1.12); the estimate does not move.
    a = millpbm.fit(root / AUSTIN, relative_error=0.01, no_profile_intervals=True)
    b = millpbm.fit(root / AUSTIN, relative_error=0.01, no_profile_intervals=True, robust_covariance=True)
    assert "sandwich" in b.error_model and "sandwich" not in a.error_model
    for name in a.free_parameters:
        pa, pb = a.parameters[name], b.parameters[name]
        assert pb.value == pa.value
        assert 0.5 < pb.std_error / pa.std_error < 2.0, name
    np.testing.assert_array_equal(a.rate_per_min, b.rate_per_min)


def test_fit_from_arrays_equals_file(root):
    d = millpbm.read_psd(root / AUSTIN)
    again = millpbm.PsdData(sizes_um=d.sizes_um, times_min=d.times_min, retained=d.retained)
    assert again.retained.tobytes() == d.retained.tobytes() and again.sd is None
    a = millpbm.fit(d, relative_error=0.01, no_profile_intervals=True)
    b = millpbm.fit(again, relative_error=0.01, no_profile_intervals=True)
    # The sizes go µm -> m -> µm -> m (a last-digit difference at most), the mass fractions exactly.
    np.testing.assert_allclose(again.sizes_um, d.sizes_um, rtol=1e-15)
    np.testing.assert_allclose([p.value for p in a.parameter_list], [p.value for p in b.parameter_list], rtol=1e-9)


def test_fit_other_model_and_kinetics_equal_cli(root, cli, tmp_path):
    cli("fit", root / AUSTIN, "--model", "power-law", "--kinetics", "cushioning", "--relative-error", "0.01",
        "--fix", "delta=0", "--no-profile-intervals", "--out", tmp_path / "cli", "--quiet", check=False)
    f = millpbm.fit(root / AUSTIN, model="power-law", kinetics="cushioning", relative_error=0.01,
                    fix={"delta": 0}, no_profile_intervals=True)
    f.write(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", FIT_FILES)
    assert f.model == "power-law" and f.kinetics == "cushioning"


def test_fit_compare_kinetics_equals_cli(root, cli, tmp_path):
    data = root / AUSTIN
    cli("fit", data, "--compare-kinetics", "--relative-error", "0.01", "--no-profile-intervals", "--out",
        tmp_path / "cli", "--quiet")
    f = millpbm.fit(data, compare_kinetics=True, relative_error=0.01, no_profile_intervals=True)
    f.write(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py", FIT_FILES + ["kinetics.csv"])
    assert not f.first_order_rejected  # the data are first order
    assert {c.kinetics for c in f.kinetics_table} >= {"first-order", "two-population"}
    assert f.verdict.startswith("first-order kinetics: consistent")
    assert (tmp_path / "cli" / "kinetics.csv").read_text() == f.kinetics_csv


def test_fit_errors(root, cli, tmp_path):
    with pytest.raises(millpbm.InputError) as e:
        millpbm.fit(root / AUSTIN, compare_kinetics=True, kinetics="power")
    assert str(e.value) == "options: compare_kinetics fits every kinetics; leave out kinetics power"
    p = cli("fit", root / AUSTIN, "--compare-kinetics", "--kinetics", "power", "--out", tmp_path / "x", check=False)
    assert p.returncode == 2
    assert p.stderr.strip() == ("millpbm: error: command line: --compare-kinetics fits every kinetics; "
                                "leave out --kinetics power")
    with pytest.raises(TypeError):
        millpbm.fit(root / AUSTIN, relative_errors=0.01)
    missing = tmp_path / "missing.csv"
    p = cli("fit", missing, "--out", tmp_path / "y", check=False)
    with pytest.raises(millpbm.InputError) as e:
        millpbm.read_psd(missing)
    assert p.stderr.strip() == f"millpbm: error: {e.value}"
    with pytest.raises(millpbm.InputError):
        millpbm.PsdData(sizes_um=[2000, 1000], times_min=[0, 1], retained=[[0.5, 0.2], [0.4, 0.6]])
    with pytest.raises(millpbm.InputError):
        millpbm.PsdData(sizes_um=[2000, 1000], times_min=[0], retained=[[0.5, 0.5], [0.5, 0.5]])


def test_fit_not_converged_warns(root):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        f = millpbm.fit(root / AUSTIN, relative_error=0.01, max_iterations=1, no_profile_intervals=True)
    assert not f.converged
    assert any(issubclass(w.category, RuntimeWarning) and "did not converge" in str(w.message) for w in caught)


def test_fits_in_a_thread_pool_equal_fits_in_sequence(root):
    data = millpbm.read_psd(root / AUSTIN)
    options = [dict(relative_error=0.01), dict(relative_error=0.02), dict(model="power-law", relative_error=0.01),
               dict(relative_error=0.01, fix={"beta": 4.5})]
    for o in options:
        o["no_profile_intervals"] = True
    sequence = [millpbm.fit(data, **o) for o in options]
    with concurrent.futures.ThreadPoolExecutor(2) as pool:
        pooled = list(pool.map(lambda o: millpbm.fit(data, **o), options))
    for s, p in zip(sequence, pooled):
        assert [x.value for x in s.parameter_list] == [x.value for x in p.parameter_list]
        assert s.covariance.tobytes() == p.covariance.tobytes()


# ---------------------------------------------------------------- rates and spectra

@pytest.mark.parametrize("form,energy", [("A", "work"), ("B", "onset")])
def test_rates_equal_cli(root, cli, tmp_path, form, energy):
    cli("rates", root / SPECTRA, root / MATERIAL, "--form", form, "--energy", energy, "--out", tmp_path / "cli",
        "--quiet")
    r = millpbm.rates(root / SPECTRA, root / MATERIAL, form=form, energy=energy)
    r.write(tmp_path / "py")
    same_files(tmp_path / "cli", tmp_path / "py")
    for f in (tmp_path / "cli").iterdir():  # the rates table, byte for byte
        assert f.read_bytes() == (tmp_path / "py" / f.name).read_bytes()
    assert r.rate_per_s.shape == (2,) and r.rate_per_s[0] > 0
    assert np.all(r.above_threshold_freq_per_s <= r.collision_freq_per_s)


def test_rates_material_dict_and_errors(root):
    s = millpbm.read_spectra(root / SPECTRA)
    assert len(s.classes) == 2 and s.window_s > 0
    assert s.classes[0].representative_m > s.classes[1].representative_m
    a = millpbm.rates(root / SPECTRA, root / MATERIAL)
    b = millpbm.rates(root / SPECTRA, {"f_mat_kg_per_J_m": a.f_mat_kg_per_J_m,
                                       "x_w_min_J_m_per_kg": a.x_w_min_J_m_per_kg})
    assert a.rate_per_s.tobytes() == b.rate_per_s.tobytes()
    with pytest.raises(millpbm.InputError) as e:
        millpbm.rates(root / SPECTRA, root / MATERIAL, form="sequence", no_threshold=True)
    assert str(e.value).startswith("no_threshold: not for form sequence")
    with pytest.raises(millpbm.InputError):
        millpbm.read_spectra(root / AUSTIN)


def test_choices_are_the_tables_the_calls_accept(root):
    c = millpbm.choices()
    names = {option: [name for name, _ in entries] for option, entries in c.items()}
    assert names["form"] == ["A", "B", "sequence"] and names["energy"] == ["work", "onset"]
    assert names["kinetics"][0] == "first-order" and "two-population" in names["kinetics"]
    assert names["model"][0] == "austin" and names["engine"][0] == "builtin" and names["scheduler"] == ["local", "slurm"]
    assert all(summary for entries in c.values() for _, summary in entries)
    for energy in names["energy"]:  # every name the table lists is one rates() takes
        assert millpbm.rates(root / SPECTRA, root / MATERIAL, energy=energy).rate_per_s.size == 2
    with pytest.raises(millpbm.InputError) as e:
        millpbm.rates(root / SPECTRA, root / MATERIAL, form="C")
    assert str(e.value) == "form C: expected A, B or sequence"


def test_to_pandas(root):
    pd = pytest.importorskip("pandas")
    f = millpbm.fit(root / AUSTIN, relative_error=0.01, no_profile_intervals=True)
    table = f.to_pandas()
    assert table.loc["a_per_min", "value"] == f.parameters["a_per_min"].value
    assert isinstance(millpbm.predict(root / CASE).to_pandas(), pd.DataFrame)
    assert millpbm.read_psd(root / AUSTIN).to_pandas().shape == (30, 8)
    assert len(millpbm.rates(root / SPECTRA, root / MATERIAL).to_pandas()) == 2


def test_docstrings():
    for f in (millpbm.predict, millpbm.fit, millpbm.rates, millpbm.read_psd, millpbm.read_spectra, millpbm.PsdData):
        assert f.__doc__ and len(f.__doc__) > 100
    assert "relative_error" in millpbm.fit.__doc__ and "compare_kinetics" in millpbm.fit.__doc__


# ---------------------------------------------------------------- dem and study (child processes)

def tiny_mill(root, path):
    """The tiny lab mill of tests/dem/dem_test_util.h: 40 balls, 60 particles, 0.03 s + 0.02 s."""
    text = (root / "datasets/mills/lab_mill.toml").read_text()
    for a, b in [("count = 625", "count = 40"),
                 ("diameter_m = [0.001]\nmass_fraction = [1.0]\ncount = 500",
                  "diameter_m = [0.0014, 0.001]\nmass_fraction = [0.5, 0.5]\ncount = 60"),
                 ("settle_s = 0.5", "settle_s = 0.03"), ("record_s = 1.0", "record_s = 0.02")]:
        assert a in text
        text = text.replace(a, b)
    path.write_text(text)
    return path


def test_dem_and_study_run_the_cli(root, cli, tmp_path):
    mill = tiny_mill(root, tmp_path / "tiny.toml")
    lines = []
    s = millpbm.dem(mill, tmp_path / "dem", threads=1, progress=lines.append)
    assert len(s.classes) == 2 and s.window_s > 0 and lines
    assert (tmp_path / "dem" / "spectra.h5").exists()
    with pytest.raises(millpbm.InputError) as e:
        millpbm.dem(mill, tmp_path / "bad", ranks=2)
    assert "--ranks" in str(e.value)  # the CLI's own message
    assert not (tmp_path / "bad").exists()
    study = tmp_path / "study.toml"
    study.write_text(f'mill = "{mill}"\nmaterial = "{root / MATERIAL}"\n[vary]\n"balls.count" = [30, 40]\n')
    r = millpbm.study(study, tmp_path / "study", jobs=1)
    assert {row["variant"] for row in r.rows} == {"1", "2"}
    assert r.report.exists()


# ---------------------------------------------------------------- the input files as objects

def test_case_attribute_tree_round_trips_and_predicts(root, tmp_path):
    case = millpbm.Case.from_toml(root / CASE)
    assert case.selection.a_per_min == 0.8 and case.grid.classes == 20
    same = millpbm.predict(case)
    assert same.mass_fraction.tobytes() == millpbm.predict(root / CASE).mass_fraction.tobytes()
    case.selection.a_per_min = 0.9
    faster = millpbm.predict(case)
    assert faster.mass_fraction[-1, 0] < same.mass_fraction[-1, 0]
    again = millpbm.Case.from_toml(case.to_toml())
    assert again.to_dict() == case.to_dict()
    case.check()
    case.selection.a_per_min = -1.0
    with pytest.raises(millpbm.InputError) as e:
        case.check()
    bad = tmp_path / "bad.toml"
    case.save(bad)
    with pytest.raises(millpbm.InputError) as from_file:
        millpbm.predict(bad)
    # The same rule and message as the CLI's reader, the file named as the case's source.
    assert str(e.value).startswith(str(root / CASE) + ":")
    assert str(e.value).split(":", 1)[1] == str(from_file.value).split(":", 1)[1]


def test_mill_material_study_trees(root, tmp_path):
    mill = millpbm.Mill.from_toml(root / "datasets/mills/lab_mill.toml")
    mill.check()
    assert mill.balls.count == 625
    mill.balls.count = 40
    assert millpbm.Mill.from_toml(mill.to_toml()).balls.count == 40
    material = millpbm.Material.from_toml(root / MATERIAL)
    material.check()
    study = millpbm.Study.from_toml(root / "datasets/studies/threshold.toml")
    study["vary"] = {"balls.count": [30, 40]}
    assert millpbm.Study.from_toml(study.to_toml()).vary["balls.count"] == [30, 40]
    with pytest.raises(millpbm.InputError):
        millpbm.Case.from_toml("[grid\nclasses = 3")
