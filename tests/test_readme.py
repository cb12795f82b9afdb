"""The README's Python section runs as written (on the bundled mesh): the
public names it shows keep working."""

from __future__ import annotations

import re
from pathlib import Path

import spherical

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_python_section_runs(tmp_path, monkeypatch):
    text = README.read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no Python section"
    code = blocks[0]
    mesh = str(spherical.bundled_mesh())
    for name in ("mesh.obj", "a.obj", "b.obj"):
        code = code.replace(f'"{name}"', repr(mesh))
    monkeypatch.chdir(tmp_path)
    scope = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["result"].flipped == 0
    assert (tmp_path / "mesh_sphere.npz").exists() and (tmp_path / "mesh_uv.obj").exists()
    assert scope["corr"].points.shape == scope["result"].V.shape


def test_the_earlier_readme_forms_still_work():
    # the forms of the README before the map functions returned one result
    # type: a report read as a dict with the old count key, and the result
    # of a map function used as the array S
    import numpy as np
    import pytest

    result = spherical.parameterize(spherical.bundled_mesh())
    with pytest.warns(DeprecationWarning, match="flipped"):
        assert result.report["flips"] == 0
    assert result.report["distortion"]["conformal"]["mean"] >= 1.0
    V, F = spherical.icosphere(4)
    S = spherical.kernel_map(V, F)
    summary = spherical.distortion_summary(V, F, S)
    assert summary["flipped"] == 0
    assert np.allclose(np.linalg.norm(np.asarray(S), axis=1), 1.0)


def test_the_measured_section_follows_the_benchmark_files():
    # the README's summary of docs/benchmarks/ is written by a script, never
    # by hand: it must be what the script writes from the files as they are
    import importlib.util

    root = Path(__file__).resolve().parent.parent
    spec = importlib.util.spec_from_file_location(
        "readme_summary", root / "benchmarks" / "readme_summary.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    text = (root / "README.md").read_text()
    assert mod.updated(text) == text, "run python benchmarks/readme_summary.py"
    # one line per result file
    assert len(mod.summary_lines()) == len(list((root / "docs" / "benchmarks").glob("*.md")))
