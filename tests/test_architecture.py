"""The house rules, checked on the source: the import graph of the three
packages (no cycle, no private name across modules, dependencies one way,
each floor of ``spherical`` importing only the floors below it) and one
result type, with one set of report keys, for every spherical map."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np
import pytest

import spherical
from spherical.maps.registry import METHODS, method_names
from spherical.maps.result import REPORT_KEYS, SphericalMap

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("spherical", "cutting", "remesh")
# floors of spherical, lowest first; each may import only those before it
FLOORS = ("mesh", "sphere", "maps", "pairs", "cli")


def _module_name(path):
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    is_package = parts[-1] == "__init__"
    if is_package:
        parts = parts[:-1]
    return ".".join(parts), is_package


def _imports():
    """``{module: [(imported module, [names]), ...]}`` of every module of the
    three packages, with relative imports resolved, function-level imports
    included."""
    graph = {}
    for pkg in PACKAGES:
        for path in sorted((ROOT / pkg).rglob("*.py")):
            mod, is_package = _module_name(path)
            base_pkg = mod if is_package else mod.rpartition(".")[0]
            out = []
            for node in ast.walk(ast.parse(path.read_text(), str(path))):
                if isinstance(node, ast.Import):
                    out += [(a.name, []) for a in node.names]
                elif isinstance(node, ast.ImportFrom):
                    target = node.module or ""
                    if node.level:
                        parts = base_pkg.split(".")
                        parts = parts[: len(parts) - (node.level - 1)]
                        target = ".".join(parts + ([target] if target else []))
                    out.append((target, [a.name for a in node.names]))
            graph[mod] = out
    return graph


GRAPH = _imports()


def _resolve(target, names):
    """The modules an import statement loads: ``from pkg import sub`` names a
    submodule when ``pkg.sub`` is a module of the tree."""
    mods = [target]
    mods += [f"{target}.{n}" for n in names if f"{target}.{n}" in GRAPH]
    return [m for m in mods if m in GRAPH]


def _edges():
    return {mod: {m for target, names in imps for m in _resolve(target, names)}
            for mod, imps in GRAPH.items()}


def test_the_graph_was_read():
    assert len(GRAPH) > 60
    assert "spherical.maps.tutte" in GRAPH and "remesh.grid_remesh" in GRAPH


def test_no_import_cycle():
    edges = _edges()
    # package __init__ modules re-export names lazily; an edge from a module
    # to its own package's __init__ is the import machinery, not a dependency,
    # and a script's ``if __name__ == "__main__"`` may import itself by name
    for mod in edges:
        edges[mod] = {m for m in edges[mod] if not mod.startswith(m + ".") and m != mod}
    state, stack = {}, []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for n in sorted(edges[m]):
            if state.get(n) == 1:
                cycle = stack[stack.index(n):] + [n]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if n not in state:
                visit(n)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)


def test_no_private_name_is_imported_from_another_module():
    bad = []
    for mod, imps in GRAPH.items():
        for target, names in imps:
            if target.split(".")[0] not in PACKAGES:
                continue
            if any(p.startswith("_") for p in target.split(".")):
                bad.append(f"{mod} imports the private module {target}")
            bad += [f"{mod} imports {target}.{n}" for n in names
                    if n.startswith("_") and n != "__future__"]
    assert not bad, "\n".join(bad)


def test_dependencies_point_one_way():
    rank = {"spherical": 0, "cutting": 1, "remesh": 2}
    bad = [f"{mod} imports {target}"
           for mod, imps in GRAPH.items() for target, _ in imps
           if target.split(".")[0] in rank
           and rank[target.split(".")[0]] > rank[mod.split(".")[0]]]
    assert not bad, "\n".join(bad)


def _floor(mod):
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 and parts[0] == "spherical" and parts[1] in FLOORS \
        else None


def test_each_floor_imports_only_the_floors_below_it():
    bad = []
    for mod, imps in GRAPH.items():
        f = _floor(mod)
        if f is None:
            continue
        for target, names in imps:
            for m in _resolve(target, names):
                g = _floor(m)
                if g is not None and FLOORS.index(g) > FLOORS.index(f):
                    bad.append(f"{mod} (floor {f}) imports {m} (floor {g})")
    assert not bad, "\n".join(bad)


def test_cutting_and_remesh_import_only_the_public_names_of_spherical():
    bad = []
    for mod, imps in GRAPH.items():
        if mod.split(".")[0] == "spherical":
            continue
        for target, names in imps:
            if target.split(".")[0] != "spherical":
                continue
            if any(p.startswith("_") for p in target.split(".")) or any(
                    n.startswith("_") for n in names):
                bad.append(f"{mod} imports {target} {names}")
    assert not bad, "\n".join(bad)


# --- one result for every map -------------------------------------------------


def _mesh():
    V, F = spherical.icosphere(2)
    return V * np.array([1.3, 1.0, 0.8]), F


@pytest.mark.parametrize("method", method_names())
def test_every_method_gives_one_result_type_with_the_same_report_keys(method):
    V, F = _mesh()
    r = spherical.parameterize(V, F, method=method)
    assert type(r) is SphericalMap
    assert r.requested_method == method
    rep = r.report()
    assert tuple(rep) == REPORT_KEYS
    assert rep["flipped"] == r.flipped and rep["collapsed"] == r.collapsed
    assert isinstance(r.orientation, int) and r.orientation == 1
    assert r.attempts and r.attempts[-1].outcome == "kept"


MAP_FUNCTIONS = {
    "kernel_map": lambda V, F: spherical.kernel_map(V, F),
    "balanced_map": lambda V, F: spherical.balanced_map(V, F),
    "tutte_map": lambda V, F: spherical.tutte_map(V, F),
    "tutte_map(fallback=False)": lambda V, F: spherical.tutte_map(V, F, fallback=False),
    "hemispheres_map": lambda V, F: spherical.hemispheres_map(V, F),
    "conformal_map": lambda V, F: spherical.conformal_map(V, F),
    "progressive_map": lambda V, F: spherical.progressive_map(V, F),
    "relax_map": lambda V, F: spherical.relax_map(V, F),
    "refine_area": lambda V, F: spherical.refine_area(
        V, F, V / np.linalg.norm(V, axis=1)[:, None]),
    "refine_isometric": lambda V, F: spherical.refine_isometric(
        V, F, V / np.linalg.norm(V, axis=1)[:, None]),
}


@pytest.mark.parametrize("name", sorted(MAP_FUNCTIONS))
def test_every_map_function_returns_that_type(name):
    V, F = _mesh()
    r = MAP_FUNCTIONS[name](V, F)
    assert type(r) is SphericalMap
    assert tuple(r.report()) == REPORT_KEYS
    assert r.flipped == len(spherical.flipped_faces(r.S, F)) == 0
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0)


def test_the_registry_names_every_map_function():
    for m in METHODS.values():
        fn = m.load()
        assert callable(fn) and fn.__doc__
