#!/usr/bin/env python3
"""The source folders only include downwards:
src/common <- src/spectra <- src/particle <- src/rates <- src/pbm <- dem <- estimation <- app/study <- app/api <- app/cli
(and app/python, the other face over app/api).

Reads every #include "..." of the library folders, builds the folder graph and fails on an edge
that points up (or sideways), which would also be a cycle. The same order holds between the
top-level folders (src <- dem <- estimation <- app): no file includes from a top-level folder
above its own, so no two top-level folders include each other. Run by ctest as `layering`."""
import pathlib
import re
import sys

LAYERS = ["src/common", "src/spectra", "src/particle", "src/rates", "src/pbm", "dem", "estimation", "app/study",
          "app/api", "app/cli", "app/python"]
TOP_LEVEL = ["src", "dem", "estimation", "app"]
# Folders below a layer that belong to it (the PETSc plugin and the kinetics models are part of the PBM layer).
PARTS = {"src/pbm/petsc": "src/pbm", "src/pbm/kinetics_models": "src/pbm", "src/pbm/selection_models": "src/pbm",
         "src/pbm/breakage_models": "src/pbm"}
# The layers' top-level folders come in TOP_LEVEL's order, so the two checks below agree.
assert [TOP_LEVEL.index(layer.split("/")[0]) for layer in LAYERS] == sorted(
    TOP_LEVEL.index(layer.split("/")[0]) for layer in LAYERS)


def layer_of(path: str):
    for part, layer in PARTS.items():
        if path.startswith(part + "/"):
            return layer
    best = None
    for layer in LAYERS:
        if path.startswith(layer + "/") and (best is None or len(layer) > len(best)):
            best = layer
    return best


def main(root: pathlib.Path) -> int:
    include = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
    edges, bad = set(), []
    for layer in LAYERS + list(PARTS):
        for f in sorted((root / layer).glob("*")):
            if f.suffix not in (".h", ".cpp", ".cc", ".hpp") or not f.is_file():
                continue
            rel = f.relative_to(root).as_posix()
            here = layer_of(rel)
            for number, line in enumerate(f.read_text(encoding="utf-8").splitlines(), 1):
                m = include.match(line)
                if not m:
                    continue
                there = layer_of(m.group(1))
                if there is None or there == here:
                    continue
                edges.add((here, there))
                if LAYERS.index(there) > LAYERS.index(here):
                    bad.append(f"{rel}:{number}: {here} includes {m.group(1)} of the higher layer {there}")
                top_here, top_there = here.split("/")[0], there.split("/")[0]
                if TOP_LEVEL.index(top_there) > TOP_LEVEL.index(top_here):
                    bad.append(f"{rel}:{number}: top-level folder {top_here}/ includes {m.group(1)} of {top_there}/ above it")
    for b in bad:
        print(b)
    print(f"layering: {len(edges)} folder edges, {len(bad)} pointing up")
    for here, there in sorted(edges, key=lambda e: (LAYERS.index(e[0]), LAYERS.index(e[1]))):
        print(f"  {here} -> {there}")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main(pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")))
