"""millpbm.dem and millpbm.study: the `millpbm dem` and `millpbm study` commands run as child
processes (their runs take minutes to hours, on OpenMP threads, MPI ranks or Slurm), with their
progress forwarded line by line and Ctrl-C passed on to the child, which leaves its output
folder as it was (an interrupted study resumes at the next call)."""
from __future__ import annotations

import csv
import os
import pathlib
import signal
import subprocess

import _millpbm


def executable() -> str:
    """The millpbm executable beside the compiled module (build/millpbm for build/python/), or
    $MILLPBM_EXECUTABLE."""
    if os.environ.get("MILLPBM_EXECUTABLE"):
        return os.environ["MILLPBM_EXECUTABLE"]
    return str(pathlib.Path(_millpbm.__file__).resolve().parent.parent / "millpbm")


def _option_args(options: dict) -> list[str]:
    args = []
    for name, value in options.items():
        if value is None or value is False:
            continue
        flag = "--" + name.replace("_", "-")
        if value is True:
            args.append(flag)
        elif isinstance(value, (list, tuple)):
            for v in value:
                args += [flag, str(v)]
        else:
            args += [flag, os.fspath(value) if isinstance(value, os.PathLike) else str(value)]
    return args


def run(args: list, progress=None) -> str:
    """Runs `millpbm ARGS`, calling progress(line) with each line it prints (stdout and stderr
    together); returns what it printed. Exit 2 raises InputError with the CLI's message, any other
    failure RuntimeError; KeyboardInterrupt stops the child (SIGINT, then SIGKILL after 30 s)."""
    child = subprocess.Popen([executable(), *map(str, args)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             text=True, bufsize=1)
    lines = []
    try:
        for line in child.stdout:
            lines.append(line)
            if progress is not None:
                progress(line.rstrip("\n"))
        code = child.wait()
    except KeyboardInterrupt:
        child.send_signal(signal.SIGINT)
        try:
            child.wait(timeout=30)
        except subprocess.TimeoutExpired:
            child.kill()
            child.wait()
        raise
    finally:
        if child.stdout:
            child.stdout.close()
    text = "".join(lines)
    if code != 0:
        errors = [l[len("millpbm: error: "):] for l in lines if l.startswith("millpbm: error: ")]
        if code == 2:
            raise _millpbm.InputError(errors[-1].strip() if errors else text.strip())
        raise RuntimeError(f"millpbm {' '.join(map(str, args))}: exit code {code}\n{text.strip()}")
    return text


def dem(mill, out, engine=None, threads=None, ranks=None, mpi_launcher=None, restart=None, progress=None):
    """Run the DEM of a ball mill, as `millpbm dem MILL.toml --out OUT` (a child process), and
    return its spectra (millpbm.read_spectra(OUT/spectra.h5)).

    engine: builtin (default) or liggghts; threads: OpenMP threads; ranks, mpi_launcher: for
    liggghts; restart: a checkpoint to continue from. progress: called with each line the run
    prints (its progress lines, "t = ... s, ETA ..."). Ctrl-C stops the run and leaves OUT as
    it was; bad input raises InputError with the CLI's message."""
    args = ["dem", os.fspath(mill), "--out", os.fspath(out)] + _option_args(
        dict(engine=engine, threads=threads, ranks=ranks, mpi_launcher=mpi_launcher, restart=restart))
    run(args, progress)
    return _millpbm._read_spectra(str(pathlib.Path(out) / "spectra.h5"))


class StudyResult:
    """The outputs of a study: .out (the folder), .rows (study.csv as dicts of strings),
    .report (report.html), .to_pandas() (study.csv as a DataFrame)."""

    def __init__(self, out):
        self.out = pathlib.Path(out)
        self.report = self.out / "report.html"
        with open(self.out / "study.csv", newline="") as f:
            self.rows = list(csv.DictReader(line for line in f if not line.startswith("#")))

    def to_pandas(self):
        import pandas
        return pandas.read_csv(self.out / "study.csv", comment="#")

    def __repr__(self):
        return f"<millpbm.StudyResult {self.out}: {len(self.rows)} rows>"


def study(study_file, out, jobs=None, engine=None, ranks=None, progress=None, **options):
    """Run a family of DEM runs from a study file, as `millpbm study STUDY.toml --out OUT` (a child
    process), and return a StudyResult (study.csv, report.html).

    jobs: variants at a time; engine, ranks: passed to every variant; other keyword arguments are
    the command's other options, `-` written `_` (scheduler="slurm", partition=..., collect=True,
    ...). progress: called with each line printed ("variant k of n ..."). Ctrl-C stops the study;
    the next call resumes it."""
    args = ["study", os.fspath(study_file), "--out", os.fspath(out)] + _option_args(
        dict(jobs=jobs, engine=engine, ranks=ranks, **options))
    run(args, progress)
    return StudyResult(out)
