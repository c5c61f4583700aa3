"""The worked example of docs/python.md, run as written, from a folder whose datasets/ is the repository's."""
import os
import re

import pytest


def test_worked_example_runs(root, tmp_path, monkeypatch):
    pytest.importorskip("pandas")
    pytest.importorskip("matplotlib")
    text = (root / "docs" / "python.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "no python block in docs/python.md"
    os.symlink(root / "datasets", tmp_path / "datasets")
    monkeypatch.chdir(tmp_path)
    namespace = {}
    exec(compile(blocks[-1], "docs/python.md", "exec"), namespace)
    out = tmp_path / "results" / "python"
    assert (out / "measured_vs_fitted.png").stat().st_size > 1000
    for name in ("fit", "soft", "hard"):
        assert (out / name / "params.csv").exists()
    assert (out / "fit" / "kinetics.csv").exists()
    table = namespace["table"]
    assert list(table.index) == ["soft", "hard"] and table["converged"].all()
    assert (table["x50_um_at_end"] > 0).all()
