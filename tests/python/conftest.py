"""Fixtures of the tests of the Python module millpbm (app/python): the millpbm executable, the
repository root and a helper that runs the CLI, from the environment ctest sets (tests/python/CMakeLists.txt)."""
import os
import pathlib
import subprocess

import pytest

ROOT = pathlib.Path(os.environ.get("MILLPBM_SOURCE_DIR", pathlib.Path(__file__).resolve().parents[2]))
EXE = os.environ.get("MILLPBM_EXECUTABLE", str(ROOT / "build" / "millpbm"))


@pytest.fixture
def root():
    return ROOT


@pytest.fixture
def cli():
    """Runs `millpbm ARGS...`; returns the CompletedProcess (text)."""
    def run(*args, check=True):
        p = subprocess.run([EXE, *map(str, args)], capture_output=True, text=True)
        if check and p.returncode != 0:
            raise AssertionError(f"millpbm {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p
    return run
