"""The ``spherical`` command: outputs, reports, exit statuses, no lost files."""

import importlib
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest
from conftest import independent_flips

import spherical
from spherical import errors
from spherical.cli import main
from spherical.mesh.io import read_map, read_mesh, write_mesh

param_mod = importlib.import_module("spherical.maps.parameterize")


def test_map_without_mesh_uses_bundled_mesh_and_never_overwrites(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["map"]) == 0
    assert "wrote: blob_sphere.ply" in capsys.readouterr().err
    out = tmp_path / "blob_sphere.ply"
    S, F = read_mesh(out)
    V, F0 = read_mesh(spherical.bundled_mesh())
    assert np.array_equal(F, F0) and S.shape == V.shape
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    assert independent_flips(S, F) == 0
    before = out.read_bytes()
    # a default name that exists is an error (no .1, .2 piling up) ...
    assert main(["map", "-q"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: the default output blob_sphere.ply exists")
    assert out.read_bytes() == before
    assert not (tmp_path / "blob_sphere.1.ply").exists()
    # ... unless --force
    out.write_bytes(b"x")
    assert main(["map", "-q", "--force"]) == 0
    assert read_mesh(out)[0].shape == S.shape


def test_map_kernel_report_and_npz(tmp_path, corpus):
    mesh = corpus("good/bumpy.off")
    out = tmp_path / "bumpy.npz"
    rep = tmp_path / "r.json"
    assert main(["map", str(mesh), "--method", "kernel", "-o", str(out),
                 "--report", str(rep), "-q"]) == 0
    V0, F0 = read_mesh(mesh)
    V, F, S = read_map(out)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    report = json.loads(rep.read_text())
    for key in ("method", "vertices", "faces", "seconds", "flipped",
                "distortion", "warnings"):
        assert key in report
    assert report["method"] == "kernel"
    assert report["vertices"] == len(V0) and report["faces"] == len(F0)
    assert report["flipped"] == independent_flips(S, F) == 0
    assert report["distortion"]["conformal"]["mean"] >= 1.0


def test_map_ply_same_vertex_order_as_input(tmp_path, corpus):
    mesh = corpus("good/bumpy.off")
    out = tmp_path / "o.ply"
    assert main(["map", str(mesh), "-o", str(out), "-q"]) == 0
    S, F = read_mesh(out)
    V0, F0 = read_mesh(mesh)
    assert np.array_equal(F, F0)
    # radial projection: every line V_i + t S_i passes through one centre c,
    # which holds only if S is in the same vertex order as the input
    P = np.eye(3)[None] - S[:, :, None] * S[:, None, :]
    A = P.sum(axis=0)
    c = np.linalg.solve(A, np.einsum("nij,nj->i", P, V0))
    resid = np.linalg.norm(np.einsum("nij,nj->ni", P, V0 - c), axis=1)
    assert resid.max() < 1e-9 * np.ptp(V0, axis=0).max()


def test_inward_star_shaped_mesh_maps_without_flips(tmp_path, corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    inward = tmp_path / "inward.ply"
    write_mesh(inward, V, F[:, ::-1])
    out = tmp_path / "o.ply"
    rep = tmp_path / "r.json"
    assert main(["map", str(inward), "--method", "kernel", "-o", str(out),
                 "--report", str(rep), "-q"]) == 0
    S, F2 = read_mesh(out)
    report = json.loads(rep.read_text())
    assert report["orientation"] == "inward"
    assert any("inward" in w for w in report["warnings"])
    assert report["flipped"] == 0 == independent_flips(S, F2, orientation=-1)


def test_not_star_shaped_exits_2_and_writes_nothing(tmp_path, corpus, capsys):
    out = tmp_path / "o.ply"
    code = main(["map", str(corpus("good/decimated-knight.off")), "--method",
                 "kernel", "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: ") and "not star-shaped" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists()


@pytest.mark.parametrize("name, word", [
    ("bad/stanford-bunny_open.obj", "not closed"),
    ("bad/torus_genus1.obj", "genus"),
    ("bad/fertility_genus4.off", "genus"),
    ("bad/cow_nonmanifold-vertex.obj", "non-manifold vertices"),
    ("bad/beast_duplicate-faces.obj", "duplicate faces"),
    ("bad/ogre_components.obj", "components"),
])
def test_bad_meshes_exit_2_naming_the_problem(tmp_path, corpus, capsys, name, word):
    out = tmp_path / "o.ply"
    code = main(["map", str(corpus(name)), "-o", str(out), "-q"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: ") and (word in err or word.rstrip("s") in err)
    assert not out.exists()


def test_unreadable_file_exits_2(tmp_path, capsys):
    bad = tmp_path / "x.ply"
    bad.write_text("garbage")
    assert main(["map", str(bad), "-o", str(tmp_path / "o.ply")]) == 2
    assert "cannot read" in capsys.readouterr().err
    assert main(["info", str(tmp_path / "missing.obj")]) == 2


def test_output_equal_to_input_is_refused(tmp_path, corpus, capsys):
    src = tmp_path / "bumpy.ply"
    V, F = read_mesh(corpus("good/bumpy.off"))
    write_mesh(src, V, F)
    before = src.read_bytes()
    assert main(["map", str(src), "-o", str(src), "-q"]) == 2
    assert "is the input" in capsys.readouterr().err
    assert src.read_bytes() == before


def test_info_reports_inward_winding(corpus, capsys):
    assert main(["info", str(corpus("good/horse.ply"))]) == 0
    out = capsys.readouterr().out
    assert "inward" in out and "genus:         0" in out


def test_info_json_bad_and_star(corpus, capsys):
    # an invalid mesh: the report, then exit status 2 and one error line
    assert main(["info", str(corpus("bad/torus_genus1.obj")), "--json"]) == 2
    captured = capsys.readouterr()
    info = json.loads(captured.out)
    assert info["genus"] == 1 and info["problems"][0]["error"] == "GenusError"
    assert info["star_shaped"] is None and info["valid"] is False
    assert captured.err.startswith("error: ") and "GenusError" in captured.err
    assert len(captured.err.splitlines()) == 1
    assert main(["info", str(corpus("good/bumpy.off")), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["star_shaped"] is True and info["star_margin"] > 0
    assert main(["info", str(corpus("good/decimated-knight.off")), "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["star_shaped"] is False and info["star_margin"] < 0


def test_sphere_command(tmp_path):
    out = tmp_path / "ico.ply"
    assert main(["sphere", "--kind", "icosphere", "--subdivisions", "2", "-o",
                 str(out)]) == 0
    V, F = read_mesh(out)
    assert len(V) == 162 and len(F) == 320
    out = tmp_path / "uv.obj"
    assert main(["sphere", "--kind", "uv", "--rows", "8", "--cols", "12",
                 "-o", str(out)]) == 0
    V, F = read_mesh(out)
    assert len(V) == 7 * 12 + 2 and len(F) == 2 * 12 * 7


def test_picture(tmp_path, corpus):
    pic = tmp_path / "p.png"
    assert main(["map", str(corpus("good/bumpy.off")), "-o",
                 str(tmp_path / "o.ply"), "--picture", str(pic), "-q"]) == 0
    assert pic.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert pic.stat().st_size > 10_000


def _flipping_method(check, **options):
    from spherical.maps.result import finish

    S = check.V - check.V.mean(axis=0)
    S = S / np.linalg.norm(S, axis=1)[:, None]
    S[0] = -S[0]  # a deliberate fold
    return finish(check, S, method="kernel")


def test_require_bijective_exit_3_and_warning(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("spherical.maps.kernel.kernel_map", _flipping_method)
    out = tmp_path / "o.ply"
    assert main(["map", "--method", "kernel", "-o", str(out), "-q",
                 "--require-bijective"]) == 3
    assert not out.exists()
    assert "not bijective" in capsys.readouterr().err
    rep = tmp_path / "r.json"
    assert main(["map", "--method", "kernel", "-o", str(out), "-q",
                 "--report", str(rep)]) == 0
    S, F = read_mesh(out)
    report = json.loads(rep.read_text())
    assert report["flipped"] == independent_flips(S, F) > 0
    assert "warning: the map is not bijective" in capsys.readouterr().err


def test_internal_failure_exit_1(tmp_path, monkeypatch, capsys):
    def broken(check, **options):
        raise errors.MethodError("solve step failed")

    monkeypatch.setattr("spherical.maps.kernel.kernel_map", broken)
    out = tmp_path / "o.ply"
    assert main(["map", "--method", "kernel", "-o", str(out), "-q"]) == 1
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "error: internal failure: MethodError: solve step failed"
    assert "please report it" in err[1] and len(err) == 2
    assert not out.exists()


def test_console_script_runs():
    exe = shutil.which("spherical")
    cmd = [exe] if exe else [sys.executable, "-m", "spherical.cli"]
    proc = subprocess.run(cmd + ["--help"], capture_output=True, text=True)
    assert proc.returncode == 0
    for name in ("info", "map", "sphere"):
        assert name in proc.stdout
