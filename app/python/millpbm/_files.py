"""millpbm.Case, Mill, Material, Study: the input files as attribute trees (as CADET-Python mirrors
its input file): `Case.from_toml(path_or_text)`, `case.selection.a_per_min = 0.9`, `case.to_toml()`.
A tree holds the file's tables and keys as they are; the rules are the readers' own: `check()` runs
the C++ reader on to_toml() and raises InputError with the CLI's message, and predict(case) reads
case.to_toml() through the same reader."""
from __future__ import annotations

import json
import math
import os
import pathlib
import re
import tempfile
import tomllib

import _millpbm

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


class Table:
    """A TOML table with attribute access (`t.key`, `t.key = v`) and item access (`t["balls.count"]`
    for keys that are not identifiers)."""

    def __init__(self, values=None):
        object.__setattr__(self, "_values", {})
        for k, v in (values or {}).items():
            self[k] = v

    @staticmethod
    def _wrap(v):
        if isinstance(v, dict):
            return Table(v)
        if isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            return [Table(x) for x in v]
        return v

    def __getattr__(self, name):
        try:
            return self._values[name]
        except KeyError:
            raise AttributeError(f"no key '{name}' (keys: {', '.join(self._values)})") from None

    def __setattr__(self, name, value):
        self[name] = value

    def __getitem__(self, key):
        return self._values[key]

    def __setitem__(self, key, value):
        self._values[key] = self._wrap(value)

    def __delattr__(self, name):
        del self._values[name]

    def __contains__(self, key):
        return key in self._values

    def __iter__(self):
        return iter(self._values)

    def __dir__(self):
        return list(self._values)

    def keys(self):
        return self._values.keys()

    def to_dict(self):
        def plain(v):
            if isinstance(v, Table):
                return v.to_dict()
            if isinstance(v, list):
                return [plain(x) for x in v]
            return v
        return {k: plain(v) for k, v in self._values.items()}

    def __repr__(self):
        return f"Table({self.to_dict()!r})"


def _key(k):
    return k if _BARE.match(k) else json.dumps(k)


def _value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if hasattr(v, "tolist"):  # numpy arrays and scalars
        return _value(v.tolist())
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    if isinstance(v, Table):
        return "{" + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v._values.items()) + "}"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def _write(table: Table, prefix: str, out: list):
    scalars = [(k, v) for k, v in table._values.items()
               if not isinstance(v, Table) and not (isinstance(v, list) and v and all(isinstance(x, Table) for x in v))]
    for k, v in scalars:
        out.append(f"{_key(k)} = {_value(v)}")
    for k, v in table._values.items():
        name = (prefix + "." if prefix else "") + _key(k)
        if isinstance(v, Table):
            out.append(f"\n[{name}]")
            _write(v, name, out)
        elif isinstance(v, list) and v and all(isinstance(x, Table) for x in v):
            for x in v:
                out.append(f"\n[[{name}]]")
                _write(x, name, out)


class TomlFile(Table):
    """An input file as a tree of tables; subclasses name the kind of file."""

    kind = "TOML"

    @classmethod
    def from_toml(cls, path_or_text):
        """Read a file (a path) or TOML text."""
        text, source = path_or_text, "<text>"
        if isinstance(path_or_text, os.PathLike) or ("\n" not in str(path_or_text) and
                                                     os.path.exists(str(path_or_text))):
            source = os.fspath(path_or_text)
            text = pathlib.Path(source).read_text()
        try:
            values = tomllib.loads(str(text))
        except tomllib.TOMLDecodeError as e:
            raise _millpbm.InputError(f"{source}: {e}") from None
        f = cls(values)
        object.__setattr__(f, "_source", source)
        return f

    def to_toml(self) -> str:
        """The tree as TOML text (comments are not kept)."""
        out = []
        _write(self, "", out)
        return "\n".join(out).lstrip("\n") + "\n"

    def save(self, path):
        """Write to_toml() to `path`."""
        pathlib.Path(path).write_text(self.to_toml())

    def check(self):
        """Check the file with the reader's rules; raises InputError with the CLI's message."""

    @property
    def source(self):
        return self.__dict__.get("_source", "<text>")


class Case(TomlFile):
    """A batch grinding case (`millpbm predict CASE.toml`): [grid], [selection], [breakage], [feed],
    [output], ... (src/pbm/README.md). `millpbm.predict(case)` solves it."""

    kind = "case"

    def check(self):
        _millpbm._check_case(self.to_toml(), self.source if self.source != "<text>" else "<case>")


class Mill(TomlFile):
    """A mill file (`millpbm dem MILL.toml`): drum, materials, interactions, balls, feed, run (dem/README.md)."""

    kind = "mill"

    def check(self):
        with tempfile.TemporaryDirectory() as d:
            p = pathlib.Path(d) / "mill.toml"
            self.save(p)
            _millpbm._check_mill(str(p))


class Material(TomlFile):
    """A material file (`millpbm rates SPECTRA MATERIAL.toml`): f_mat_kg_per_J_m, x_w_min_J_m_per_kg, ..."""

    kind = "material"

    def check(self):
        with tempfile.TemporaryDirectory() as d:
            p = pathlib.Path(d) / "material.toml"
            self.save(p)
            _millpbm._check_material(str(p))


class Study(TomlFile):
    """A study file (`millpbm study STUDY.toml`): mill, material, [set], [vary] (app/study/README.md).
    Keys with dots are items: study.vary["balls.count"] = [30, 40]."""

    kind = "study"
