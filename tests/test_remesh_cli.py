"""The ``spherical remesh`` subcommand, registered through an entry point."""

import json

import numpy as np
import pytest

from spherical.cli import main
from spherical.io import read_mesh
from spherical.parameterize import bundled_mesh
from spherical.validate import validate_mesh


def test_remesh_is_registered_by_entry_point(capsys):
    with pytest.raises(SystemExit):
        main(["--help"])
    assert "remesh" in capsys.readouterr().out


def test_remesh_grid_report_and_picture(tmp_path):
    out, rep, pic = tmp_path / "r.ply", tmp_path / "r.json", tmp_path / "r.png"
    assert main(["remesh", str(bundled_mesh()), "--grid", "icosphere:3", "-o",
                 str(out), "--report", str(rep), "--picture", str(pic), "-q"]) == 0
    V, F = read_mesh(out)
    assert len(V) == 642 and len(F) == 1280
    validate_mesh(V, F)
    report = json.loads(rep.read_text())
    assert report["genus"] == 0 and report["closed"] and report["normal_flips"] == 0
    assert report["hausdorff"] < 0.02
    assert pic.stat().st_size > 10_000


def test_remesh_uv_and_delaunay(tmp_path):
    out = tmp_path / "uv.obj"
    assert main(["remesh", str(bundled_mesh()), "--grid", "uv:10x20", "-o",
                 str(out), "-q"]) == 0
    V, F = read_mesh(out)
    assert len(V) == 9 * 20 + 2
    out = tmp_path / "d.npz"
    assert main(["remesh", str(bundled_mesh()), "--delaunay", "800",
                 "--sampling", "area", "-o", str(out), "-q"]) == 0
    with np.load(out) as d:
        assert d["V"].shape == d["S"].shape == (800, 3)
        validate_mesh(d["V"], d["F"])


@pytest.mark.parametrize("args, word", [
    (["--grid", "hex:3"], "icosphere:K"),
    ([], "exactly one of"),
    (["--grid", "icosphere:2", "--delaunay", "100"], "exactly one of"),
])
def test_remesh_bad_options_exit_2(tmp_path, capsys, args, word):
    out = tmp_path / "r.ply"
    assert main(["remesh", str(bundled_mesh()), *args, "-o", str(out), "-q"]) == 2
    assert word in capsys.readouterr().err
    assert not out.exists()


def test_remesh_invalid_mesh_exit_2(tmp_path, corpus, capsys):
    out = tmp_path / "r.ply"
    assert main(["remesh", str(corpus("bad/torus_genus1.obj")), "--grid",
                 "icosphere:2", "-o", str(out), "-q"]) == 2
    assert "genus" in capsys.readouterr().err
    assert not out.exists()
