"""Correspondence by overlay of aligned spherical maps, and its command."""

import json

import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from spherical import errors
from spherical.cli import build_parser, main
from spherical.cli.correspond import register as register_correspond
from spherical.cli.morph import register as register_morph
from spherical.maps.parameterize import parameterize
from spherical.maps.result import finish
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh, write_mesh
from spherical.mesh.validate import validate_mesh
from spherical.pairs.correspond import correspond, read_landmarks
from spherical.sphere.metrics import flipped_faces
from spherical.sphere.pull_back import pull_back


def _diag(V):
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def _extremes(V):
    """Vertices extreme along +x, -x, +y, -y, +z, -z (distinct)."""
    idx = np.r_[np.argmax(V, axis=0), np.argmin(V, axis=0)]
    return idx[np.sort(np.unique(idx, return_index=True)[1])]


def _rigid_copy(V, F, seed):
    rng = np.random.default_rng(seed)
    R = Rotation.random(random_state=seed).as_matrix()
    perm = rng.permutation(len(V))
    inv = np.argsort(perm)
    truth = V @ R.T + np.array([0.3, -2.0, 1.0])
    return truth[perm], inv[F], inv, truth, R


@pytest.fixture(scope="module")
def bumpy():
    from conftest import corpus_path

    return read_mesh(corpus_path("good/bumpy.off"))


def test_rigid_permuted_copy_kernel_maps(bumpy):
    # both meshes are mapped independently (the kernel map of each)
    V, F = bumpy
    VB, FB, inv, truth, _ = _rigid_copy(V, F, 11)
    la = np.array([np.argmax(V[:, 0]), np.argmin(V[:, 0]), np.argmax(V[:, 1]),
                   np.argmax(V[:, 2])])
    c = correspond((V, F), (VB, FB), landmarks=(la, inv[la]), align="rotation",
                   method="auto")
    assert c.report["method_a"] == c.report["method_b"] == "kernel"
    err = np.linalg.norm(c.points - truth, axis=1).mean() / _diag(V)
    assert err < 1e-3
    assert c.residuals.shape == (4,) and c.residuals.max() < 1e-6
    # the reverse direction lands each vertex of B on its original in A
    rev = np.linalg.norm(c.reverse_points - V[np.argsort(inv)], axis=1).mean()
    assert rev / _diag(V) < 1e-3
    assert c.report["bijective"] and c.report["flipped_a"] == 0
    assert c.face.shape == (len(V),) and c.bary.shape == (len(V), 3)
    assert np.all(c.bary >= 0) and np.allclose(c.bary.sum(axis=1), 1.0)


def test_rigid_permuted_copy_non_star_shaped(corpus):
    # knight: not star-shaped; B carries A's map moved by another rotation, so
    # the alignment has to find it
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    mA = parameterize((V, F))
    VB, FB, inv, truth, _ = _rigid_copy(V, F, 12)
    Q = Rotation.random(random_state=13).as_matrix()
    SB = np.empty_like(mA.S)
    SB[inv] = mA.S @ Q.T
    la = np.array([10, 100, 250, 400])
    for method in ("rotation", "mobius", "warp"):
        c = correspond(mA, (VB, FB, SB), landmarks=(la, inv[la]), align=method)
        err = np.linalg.norm(c.points - truth, axis=1).mean() / _diag(V)
        assert err < 1e-3, method
        assert c.report["flipped_a"] == 0


@pytest.mark.parametrize("method", ["rotation", "mobius", "warp"])
def test_retriangulated_surface(bumpy, method):
    # B: an icosphere (level 5, 10242 vertices) pulled back through A's map:
    # the same surface, an independent triangulation, mapped on its own
    V, F = bumpy
    mA = parameterize((V, F))
    Q, G = icosphere(5)
    VB = pull_back(V, F, mA.S, Q).points
    la = _extremes(V)
    lb = cKDTree(VB).query(V[la])[1]
    assert len(la) == 6
    c = correspond(mA, (VB, G), landmarks=(la, lb), align=method)
    err = np.linalg.norm(c.points - V, axis=1).mean() / _diag(V)
    assert err < 0.01
    assert c.report["flipped_a"] == 0 and c.report["flipped_b"] == 0
    assert len(flipped_faces(c.S_a, F)) == 0


def test_mobius_three_pairs_residual(bumpy):
    V, F = bumpy
    mA = parameterize((V, F))
    Q, G = icosphere(4)
    VB = pull_back(V, F, mA.S, Q).points
    la = _extremes(V)[:3]
    lb = cKDTree(VB).query(V[la])[1]
    c = correspond(mA, (VB, G), landmarks=(la, lb), align="mobius")
    assert c.residuals.max() < 1e-9


def test_warp_ten_pairs_reports_residuals_zero_flips(corpus):
    A = parameterize(read_mesh(corpus("good/decimated-knight.off")))
    B = parameterize(read_mesh(corpus("good/bumpy.off")))
    dirs, _ = icosphere(1)
    la = np.unique(np.argmax((A.V - A.V.mean(0)) @ dirs.T, axis=0))[:10]
    lb = np.unique(np.argmax((B.V - B.V.mean(0)) @ dirs.T, axis=0))[:10]
    assert len(la) == len(lb) == 10
    c = correspond(A, B, landmarks=(la, lb), align="warp")
    assert c.residuals.shape == (10,)
    assert c.report["alignment"]["residual_max"] == pytest.approx(c.residuals.max())
    assert c.report["flipped_a"] == 0
    assert len(flipped_faces(c.S_a, A.F)) == 0
    rot = correspond(A, B, landmarks=(la, lb), align="rotation")
    assert c.residuals.mean() < rot.residuals.mean()


def test_without_landmarks_align_none_overlays_as_is():
    V, F = icosphere(2)
    c = correspond((V, F, V), (2 * V, F, V), align="none")
    assert np.allclose(c.points, 2 * V)
    assert np.allclose(c.reverse_points, V)
    assert c.residuals.shape == (0,)
    assert c.alignment.method == "none"


def test_given_spherical_map_is_used_as_is():
    V, F = icosphere(2)
    m = finish(validate_mesh(3 * V, F), V, method="given")
    c = correspond(m, m, align="none")
    assert np.allclose(c.points, 3 * V)


def test_without_landmarks_a_rotated_renumbered_copy_corresponds(corpus):
    # no landmarks: Moebius centring and a rotation fitted to the principal
    # axes recover the rotation between the maps of a rotated copy, with a
    # warning that landmarks would do better and the alignment in the report
    V, F = read_mesh(corpus("good/spot.obj"))
    Vb, Fb, inv, truth, R = _rigid_copy(V, F, seed=7)
    with pytest.warns(UserWarning, match="landmark pairs give a better result"):
        c = correspond((V, F), (Vb, Fb))
    err = np.linalg.norm(c.points - Vb[inv], axis=1)
    assert err.max() < 1e-6 * _diag(V)  # exact: measured 2e-15
    al = c.report["alignment"]
    assert al["method"] == "principal" and al["mobius_centred"] is True
    assert np.allclose(np.asarray(al["rotation"]) @ np.asarray(al["rotation"]).T,
                       np.eye(3))
    assert "landmark" in c.report["warnings"][0]
    assert c.report["flipped_a"] == 0 and c.report["bijective"]
    # the overlay as it is gives no correspondence at all
    raw = correspond((V, F), (Vb, Fb), align="none")
    assert np.linalg.norm(raw.points - Vb[inv], axis=1).mean() > 0.1 * _diag(V)


def test_correspond_errors(bumpy):
    V, F = icosphere(2)
    with pytest.raises(TypeError, match=r"unknown keyword 'sigmaa'.*keywords are "
                       r"landmarks, align, method, refine and.*sigma"):
        correspond((V, F, V), (V, F, V), landmarks=([0, 1], [0, 1]), align="warp",
                   sigmaa=1)
    with pytest.raises(TypeError, match="unknown keyword 'foo'.*takes no options"):
        correspond((V, F, V), (V, F, V), foo=1)
    with pytest.raises(errors.MeshError, match="needs landmarks"):
        correspond((V, F, V), (V, F, V), align="mobius")
    with pytest.raises(errors.ArrayShapeError, match="pair"):
        correspond((V, F, V), (V, F, V), landmarks=[1, 2, 3])
    with pytest.raises(errors.MeshError, match="unknown alignment"):
        correspond((V, F, V), (V, F, V), landmarks=([0, 1], [0, 1]), align="affine")
    with pytest.raises(errors.ArrayShapeError, match="one row per vertex"):
        correspond((V, F, V[:-1]), (V, F, V))
    with pytest.raises(errors.FaceIndexError, match="outside"):
        correspond((V, F, V), (V, F, V), landmarks=([0, 1], [0, 10**5]))
    with pytest.raises(errors.OpenBoundaryError):
        correspond((V, F[1:]), (V, F, V))


def test_read_landmarks(tmp_path):
    p = tmp_path / "la.txt"
    p.write_text("# landmarks\n3\n\n17\n 42 \n")
    assert read_landmarks(p).tolist() == [3, 17, 42]
    p.write_text("3\nfoo\n")
    with pytest.raises(errors.MeshError, match="line 2"):
        read_landmarks(p)
    p.write_text("-1\n")
    with pytest.raises(errors.MeshError, match="negative"):
        read_landmarks(p)
    p.write_text("# nothing\n")
    with pytest.raises(errors.MeshError, match="no vertex"):
        read_landmarks(p)
    with pytest.raises(errors.MeshError, match="no such file"):
        read_landmarks(tmp_path / "missing.txt")


# --- the command ----------------------------------------------------------------


def _parser_with_commands():
    parser = build_parser()
    sub = next(a for a in parser._actions
               if a.__class__.__name__ == "_SubParsersAction")
    if "correspond" not in sub.choices:
        register_correspond(sub)
    if "morph" not in sub.choices:
        register_morph(sub)
    return parser


def _run(argv, monkeypatch):
    import spherical.cli as cli

    monkeypatch.setattr(cli, "build_parser", _parser_with_commands)
    return main(argv)


@pytest.fixture
def two_meshes(tmp_path, bumpy):
    V, F = bumpy
    VB, FB, inv, truth, _ = _rigid_copy(V, F, 21)
    a, b = tmp_path / "a.ply", tmp_path / "b.ply"
    write_mesh(a, V, F)
    write_mesh(b, VB, FB)
    la = np.array([np.argmax(V[:, 0]), np.argmin(V[:, 1]), np.argmax(V[:, 2]),
                   np.argmin(V[:, 2])])
    (tmp_path / "la.txt").write_text("\n".join(map(str, la)) + "\n")
    (tmp_path / "lb.txt").write_text("\n".join(map(str, inv[la])) + "\n")
    return tmp_path, truth, V


def test_cli_correspond(two_meshes, monkeypatch, capsys):
    d, truth, V = two_meshes
    out = d / "c.npz"
    rc = _run(["correspond", str(d / "a.ply"), str(d / "b.ply"), "--landmarks",
               str(d / "la.txt"), str(d / "lb.txt"), "--align", "mobius", "-o",
               str(out), "--report", str(d / "c.json")], monkeypatch)
    assert rc == 0
    z = np.load(out)
    for key in ("face", "bary", "points", "residuals", "reverse_face"):
        assert key in z
    assert np.linalg.norm(z["points"] - truth, axis=1).mean() / _diag(V) < 1e-3
    rep = json.loads((d / "c.json").read_text())
    assert len(rep["residuals"]) == 4 and rep["alignment"]["method"] == "mobius"
    assert "mobius" in capsys.readouterr().out


def test_cli_correspond_errors(two_meshes, monkeypatch, capsys):
    d, _, _ = two_meshes
    a, b = str(d / "a.ply"), str(d / "b.ply")
    rc = _run(["correspond", a, b, "-o", str(d / "c.txt")], monkeypatch)
    assert rc == 2 and "must end in .npz" in capsys.readouterr().err
    rc = _run(["correspond", a, str(d / "nope.ply"), "-o", str(d / "c.npz")],
              monkeypatch)
    assert rc == 2 and "no such file" in capsys.readouterr().err
    rc = _run(["correspond", a, b, "--align", "warp", "-o", str(d / "c.npz")],
              monkeypatch)
    assert rc == 2 and "needs --landmarks" in capsys.readouterr().err
    (d / "short.txt").write_text("1\n2\n")
    rc = _run(["correspond", a, b, "--landmarks", str(d / "la.txt"),
               str(d / "short.txt"), "-o", str(d / "c.npz")], monkeypatch)
    assert rc == 2 and "differ in length" in capsys.readouterr().err
    rc = _run(["correspond", a, b, "-o", str(d / "missing" / "c.npz")], monkeypatch)
    assert rc == 2 and "does not exist" in capsys.readouterr().err
    assert not (d / "c.npz").exists()


def test_cli_correspond_uses_saved_maps(two_meshes, monkeypatch, capsys):
    d, truth, V = two_meshes
    # maps saved by `spherical map -o X.npz` are used as they are
    for name in ("a", "b"):
        Vm, Fm = read_mesh(d / f"{name}.ply")
        parameterize((Vm, Fm)).save(d / f"{name}.npz")
    out = d / "c.npz"
    rc = _run(["correspond", str(d / "a.npz"), str(d / "b.npz"), "--landmarks",
               str(d / "la.txt"), str(d / "lb.txt"), "-o", str(out)], monkeypatch)
    assert rc == 0, capsys.readouterr().err
    z = np.load(out)
    assert np.linalg.norm(z["points"] - truth, axis=1).mean() / _diag(V) < 1e-3
    rc = _run(["morph", str(d / "a.npz"), str(d / "b.npz"), "--landmarks",
               str(d / "la.txt"), str(d / "lb.txt"), "--frames", "2", "-o",
               str(d / "frames")], monkeypatch)
    assert rc == 0
    last, _ = read_mesh(d / "frames" / "frame_001.ply")
    assert np.linalg.norm(last - truth, axis=1).mean() / _diag(V) < 1e-3


def test_conformal_maps_correspond_a_retriangulated_non_star_mesh(corpus):
    # spot is not star-shaped; its conformal maps on two triangulations differ
    # by a Moebius map only, which the landmarks take out
    import trimesh

    from spherical import correspond as correspond_fn
    from spherical.mesh.io import read_mesh

    V, F = read_mesh(corpus("good/spot.obj"))
    Vs, Fs = trimesh.remesh.subdivide(V, F)
    perm = np.random.default_rng(3).permutation(len(Vs))
    inv = np.argsort(perm)
    Vb, Fb = np.asarray(Vs)[perm], inv[np.asarray(Fs)]
    ext = [int(np.argmax(V[:, k] * s)) for k in range(3) for s in (1, -1)]
    lb = [int(inv[i]) for i in ext]  # subdivision keeps the old vertices first
    c = correspond_fn((V, F), (Vb, Fb), landmarks=(ext, lb), align="mobius",
                      method="conformal")
    diag = np.linalg.norm(V.max(axis=0) - V.min(axis=0))
    assert np.linalg.norm(c.points - V, axis=1).mean() < 0.01 * diag
    assert c.report["method_a"] == "conformal"


def test_default_maps_of_a_rotated_renumbered_copy_correspond_exactly(corpus):
    # the correspond job's map (balanced) depends on the geometry only: a
    # rotated copy with renumbered vertices gets the same map up to a
    # rotation, which four landmark pairs take out
    from scipy.spatial.transform import Rotation

    from spherical import correspond as correspond_fn
    from spherical.mesh.io import read_mesh

    V, F = read_mesh(corpus("good/spot.obj"))
    perm = np.random.default_rng(1).permutation(len(V))
    inv = np.argsort(perm)
    R = Rotation.from_euler("xyz", [0.4, -1.2, 2.3]).as_matrix()
    Vb, Fb = (V @ R.T)[perm], inv[F]
    la = np.array([0, 100, 1000, 2000])
    c = correspond_fn((V, F), (Vb, Fb), landmarks=(la, inv[la]))
    assert c.report["method_a"] == c.report["method_b"] == "balanced"
    err = np.linalg.norm(c.points - Vb[inv], axis=1)
    assert err.mean() < 1e-4 * _diag(V)


def test_cli_correspond_without_landmarks_warns_and_reports_the_alignment(
        two_meshes, monkeypatch, capsys):
    d, truth, V = two_meshes
    monkeypatch.chdir(d)
    # relative paths in, relative paths in the report, a default output name
    rc = _run(["correspond", "a.ply", "b.ply", "--report", "c.json"], monkeypatch)
    assert rc == 0
    err = capsys.readouterr().err
    assert "warning: no landmarks" in err and "--landmarks LA LB" in err
    assert "wrote: a_b_correspond.npz" in err and "wrote: c.json" in err
    z = np.load(d / "a_b_correspond.npz")
    assert np.linalg.norm(z["points"] - truth, axis=1).max() / _diag(V) < 1e-4
    rep = json.loads((d / "c.json").read_text())
    assert rep["alignment"]["method"] == "principal"
    assert rep["input_a"] == "a.ply" and rep["output"] == "a_b_correspond.npz"
    # the default output exists now: an error unless --force
    assert _run(["correspond", "a.ply", "b.ply", "-q"], monkeypatch) == 2
    assert "exists" in capsys.readouterr().err
    assert _run(["correspond", "a.ply", "b.ply", "-q", "--force"], monkeypatch) == 0
