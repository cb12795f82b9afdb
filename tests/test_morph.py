"""Morph frames along a correspondence, PLY frames and the GIF, the command."""

import json

import numpy as np
import pytest

from spherical import errors
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh, write_mesh
from spherical.mesh.validate import mesh_info
from spherical.pairs.correspond import correspond
from spherical.pairs.morph import common_triangulation, morph_frames, normalized_frames
from spherical.sphere.pull_back import pull_back


@pytest.fixture(scope="module")
def pair():
    V, F = icosphere(3)
    # B: an ellipsoid with the icosphere as its map; A: a bumpy sphere
    VA = V * (1.0 + 0.1 * np.sin(4 * V[:, :1]))
    VB = V * np.array([2.0, 1.0, 0.5])
    c = correspond((VA, F, V), (VB, F, V), align="none")
    return (VA, F), (VB, F), c


def test_source_connectivity_ends_and_midpoint(pair):
    A, B, c = pair
    m = morph_frames(A, B, c, 5)
    assert m.frames.shape == (5, len(A[0]), 3) and np.array_equal(m.F, A[1])
    assert np.allclose(m.frames[0], A[0])
    assert np.allclose(m.frames[-1], c.points)
    assert np.allclose(m.frames[-1], B[0])  # same sphere map: exact
    assert np.allclose(m.frames[2], 0.5 * (A[0] + B[0]))
    assert np.allclose(m.t, [0, 0.25, 0.5, 0.75, 1])
    # every path is a straight line at constant speed
    steps = np.diff(m.frames, axis=0)
    assert np.allclose(steps, steps[:1])


def test_common_connectivity_ends_on_both_surfaces(corpus):
    from spherical.maps.parameterize import parameterize

    A = parameterize(read_mesh(corpus("good/bumpy.off")))
    V, F = icosphere(2)
    B = (V * np.array([1.5, 1.0, 1.0]), F)
    c = correspond(A, (B[0], B[1], V), align="none")
    m = morph_frames(A, B, c, 4, connectivity="common", level=3)
    Q, G, ia, ib = common_triangulation(c.S_a, V, 3)
    assert m.connectivity == "common" and np.array_equal(m.F, G)
    # a closed genus-0 triangulation through every vertex of both maps
    info = mesh_info(Q, G)
    assert info["genus"] == 0 and info["unreferenced_vertices"] == 0
    assert np.allclose(Q[ia], c.S_a) and np.allclose(Q[ib], V)
    assert len(Q) <= len(c.S_a) + len(V) + len(icosphere(3)[0])
    # the ends are exact at the vertices of their meshes, on the surface elsewhere
    assert np.array_equal(m.frames[0][ia], A.V)
    assert np.array_equal(m.frames[-1][ib], B[0])
    assert np.allclose(m.frames[0], pull_back(A.V, A.F, c.S_a, Q).points)
    assert np.allclose(m.frames[-1], pull_back(B[0], B[1], V, Q).points)
    X = m.frames[-1] / np.array([1.5, 1.0, 1.0])
    r = np.linalg.norm(X, axis=1)
    assert r.max() <= 1.0 + 1e-9 and r.min() > 0.95


def test_common_connectivity_keeps_a_protrusion_an_icosphere_misses():
    """A ball with a long thin leg: the conformal map shrinks the leg to a
    speck of the sphere, which an icosphere alone misses; the common
    triangulation holds the leg's vertices, so the first frame has the leg."""
    from spherical.maps.parameterize import parameterize
    from spherical.mesh.shapes import octopus

    V, F = octopus(legs=1, length=3.0, r=0.1, edge=0.2)
    A = parameterize(V, F, method="conformal")
    c = correspond(A, A, align="none")
    m = morph_frames(A, A, c, 2, connectivity="common", level=3)
    reach = np.linalg.norm(V - V.mean(axis=0), axis=1).max()
    assert np.linalg.norm(m.frames[0] - V.mean(axis=0), axis=1).max() == pytest.approx(reach)
    alone = pull_back(A.V, A.F, A.S, icosphere(3)[0]).points
    assert np.linalg.norm(alone - V.mean(axis=0), axis=1).max() < 0.9 * reach


def test_common_level_is_checked(pair):
    A, B, c = pair
    for bad in (-2, 1.5, True):
        with pytest.raises(errors.MeshError, match="level must be an integer"):
            morph_frames(A, B, c, 3, connectivity="common", level=bad)


def test_gif_frames_are_normalised_in_size():
    X = np.random.default_rng(0).normal(size=(2, 50, 3))
    X[1] = 100 * X[0] + 7
    N = normalized_frames(X)
    assert np.allclose(N[0], N[1])
    assert np.allclose(np.sqrt((N[0] ** 2).sum(axis=1).mean()), 1.0)
    assert np.allclose(N.mean(axis=1), 0.0)


def test_save_ply_and_gif(pair, tmp_path):
    A, B, c = pair
    m = morph_frames(A, B, c, 3)
    paths = m.save_ply(tmp_path / "frames")
    assert [p.name for p in paths] == ["frame_000.ply", "frame_001.ply",
                                       "frame_002.ply"]
    V1, F1 = read_mesh(paths[1])
    assert np.allclose(V1, m.frames[1]) and np.array_equal(F1, m.F)
    gif = m.save_gif(tmp_path / "m.gif", window_size=(160, 160),
                     scalars=np.abs(A[0]))
    from PIL import Image

    with Image.open(gif) as im:
        assert im.format == "GIF" and im.n_frames == 4  # 3 forward, 1 back
        assert im.size == (160, 160)
    with pytest.raises(errors.MeshError, match=".gif"):
        m.save_gif(tmp_path / "m.png")


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"n_frames": 1}, "n_frames"),
        ({"n_frames": 2.5}, "n_frames"),
        ({"n_frames": 3, "connectivity": "mixed"}, "connectivity"),
    ],
)
def test_morph_errors(pair, kwargs, match):
    A, B, c = pair
    with pytest.raises(errors.MeshError, match=match):
        morph_frames(A, B, c, **kwargs)


def test_morph_mismatched_meshes(pair):
    A, B, c = pair
    V, F = icosphere(2)
    with pytest.raises(errors.ArrayShapeError, match="do not match"):
        morph_frames((V, F), B, c, 3)
    with pytest.raises(errors.ArrayShapeError, match="SphericalMap"):
        morph_frames("a.ply", B, c, 3)


def test_cli_morph(tmp_path, monkeypatch, capsys):
    from test_correspond import _run

    V, F = icosphere(3)
    write_mesh(tmp_path / "a.ply", V * (1 + 0.05 * V[:, :1]), F)
    write_mesh(tmp_path / "b.ply", V * np.array([1.5, 1.0, 0.8]), F)
    (tmp_path / "l.txt").write_text("0\n5\n11\n40\n")
    out = tmp_path / "morph"
    rc = _run(["morph", str(tmp_path / "a.ply"), str(tmp_path / "b.ply"),
               "--landmarks", str(tmp_path / "l.txt"), str(tmp_path / "l.txt"),
               "--frames", "3", "-o", str(out), "--gif", str(tmp_path / "m.gif")],
              monkeypatch)
    assert rc == 0, capsys.readouterr().err
    assert sorted(p.name for p in out.glob("*.ply")) == [
        "frame_000.ply", "frame_001.ply", "frame_002.ply"]
    rep = json.loads((out / "morph.json").read_text())
    assert rep["frames"] == 3 and len(rep["residuals"]) == 4
    assert (tmp_path / "m.gif").stat().st_size > 1000
    err = capsys.readouterr().err
    assert f"wrote: {out / 'morph.json'}" in err and f"wrote: {tmp_path / 'm.gif'}" in err
    assert rep["input_a"] == str(tmp_path / "a.ply")  # as given
    # argparse rejects it: status 2, one line
    assert _run(["morph", str(tmp_path / "a.ply"), str(tmp_path / "b.ply"),
                 "--frames", "1", "-o", str(out)], monkeypatch) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "at least 2 frames" in err[0]
    rc = _run(["morph", str(tmp_path / "a.ply"), str(tmp_path / "b.ply"),
               "-o", str(out), "--gif", str(tmp_path / "m.mp4")], monkeypatch)
    assert rc == 2 and "must end in .gif" in capsys.readouterr().err
