"""Tests of the coarse-to-fine bijective sphere map (spherical.progressive)."""

from __future__ import annotations

import manifold3d as m3d
import numpy as np
import pytest
import trimesh

from spherical.maps.hierarchy import build_hierarchy
from spherical.maps.progressive import _verify, progressive_map
from spherical.mesh.errors import MeshError, MethodError, OpenBoundaryError
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import validate_mesh


def _capsule(p, q, r, seg=12):
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = q - p
    length = np.linalg.norm(d)
    z = d / length
    ang_y = np.degrees(np.arccos(z[2]))
    ang_z = np.degrees(np.arctan2(z[1], z[0]))
    cyl = m3d.Manifold.cylinder(length, r, r, seg)
    cyl = cyl.rotate([0, ang_y, 0]).rotate([0, 0, ang_z]).translate(p)
    return cyl + m3d.Manifold.sphere(r, seg).translate(p) + m3d.Manifold.sphere(
        r, seg
    ).translate(q)


def _octopus(legs=6, length=3.0, r=0.12, edge=None):
    """A ball with long thin legs: a shape where Tutte maps crowd badly
    (``edge``: refined to edges at most this long)."""
    body = m3d.Manifold.sphere(0.8, 24)
    for i in range(legs):
        a = 2 * np.pi * i / legs
        p = np.array([0.5 * np.cos(a), 0.5 * np.sin(a), -0.2])
        q = p + length * np.array([np.cos(a), np.sin(a), -0.3 + 0.2 * i])
        body = body + _capsule(p, q, r)
    if edge is not None:
        body = body.refine_to_length(edge)
    mesh = body.to_mesh()
    return (
        np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
        np.asarray(mesh.tri_verts, dtype=np.int64),
    )


def _independent_check(S, F, orientation=1):
    """Flip and collapse counts computed here, not by the module."""
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c)) * orientation
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    rel = area / (4 * np.pi / len(F))
    return int((det <= 0).sum()), int((rel <= 1e-14).sum()), float(rel.min())


def _assert_bijective(S, V, F, orientation=1):
    assert S.shape == V.shape
    assert S.dtype == np.float64
    assert np.all(np.isfinite(S))
    np.testing.assert_allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    flipped, collapsed, min_rel = _independent_check(S, F, orientation)
    assert flipped == 0
    assert collapsed == 0
    assert min_rel > 1e-10
    # all sphere points distinct
    assert len(np.unique(np.round(S, 15), axis=0)) == len(S)


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/spot.obj"])
def test_corpus_meshes_map_bijectively(corpus, name):
    V, F = read_mesh(corpus(name))
    check = validate_mesh(V, F)
    r = progressive_map(check)
    S, info = r.S, r.details
    _assert_bijective(S, V, F, check.orientation)
    assert r.flipped == 0 and r.collapsed == 0
    assert abs(info.degree - 1.0) < 1e-9
    # area distortion is that of a useful map (a Tutte map of the knight is
    # far worse); normalised chordal vs 3D areas
    F_out = check.F_outward
    a3 = 0.5 * np.linalg.norm(np.cross(V[F_out[:, 1]] - V[F_out[:, 0]],
                                       V[F_out[:, 2]] - V[F_out[:, 0]]), axis=1)
    a2 = 0.5 * np.linalg.norm(np.cross(S[F_out[:, 1]] - S[F_out[:, 0]],
                                       S[F_out[:, 2]] - S[F_out[:, 0]]), axis=1)
    mlog = np.abs(np.log((a2 / a2.sum()) / (a3 / a3.sum()))).mean()
    assert mlog < 1.5


def test_long_thin_protrusions_map_bijectively():
    V, F = _octopus()
    assert validate_mesh(V, F).orientation == 1
    S = progressive_map(V, F).S
    _assert_bijective(S, V, F)


def test_inward_wound_input_keeps_its_winding(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    Fin = F[:, ::-1].copy()
    check = validate_mesh(V, Fin)
    assert check.orientation == -1
    S = progressive_map(V, Fin).S
    # flips are counted relative to the input's own (inward) winding
    _assert_bijective(S, V, Fin, orientation=-1)
    flipped_outward, _, _ = _independent_check(S, Fin, orientation=1)
    assert flipped_outward == len(Fin)


def test_icosphere_maps_flip_free_and_close_to_itself():
    ico = trimesh.creation.icosphere(3)
    V = np.asarray(ico.vertices, dtype=np.float64)
    F = np.asarray(ico.faces, dtype=np.int64)
    S = progressive_map(V, F).S
    _assert_bijective(S, V, F)


def test_input_arrays_are_not_modified():
    ico = trimesh.creation.icosphere(2)
    V = np.asarray(ico.vertices, dtype=np.float64) * [1.0, 2.0, 0.5]
    F = np.asarray(ico.faces, dtype=np.int64)
    V0, F0 = V.copy(), F.copy()
    progressive_map(V, F, smooth=1)
    np.testing.assert_array_equal(V, V0)
    np.testing.assert_array_equal(F, F0)


def test_smooth_zero_is_still_bijective():
    V, F = _octopus(legs=3)
    S = progressive_map(V, F, smooth=0).S
    _assert_bijective(S, V, F)


def test_tetrahedron_input():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    S = progressive_map(V, F).S
    _assert_bijective(S, V, F)


def test_hierarchy_levels_are_closed_manifolds_and_restore(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    H, Fc, alive = build_hierarchy(V, F, check=True)
    assert len(H.coarse_vertices) == 4
    assert alive.sum() == 4
    removed = np.concatenate([lev.removed for lev in H.levels])
    assert len(np.unique(removed)) == len(removed) == len(V) - 4
    for lev in H.levels:  # every level removes an independent set
        assert len(lev.dead) == 2 * len(lev.removed)
    for lev in reversed(H.levels):
        Fc[lev.slots, lev.corners] = lev.owner
        alive[lev.dead] = True
    np.testing.assert_array_equal(Fc, F)
    assert alive.all()


def test_progress_bar_runs(capsys):
    V, F = _octopus(legs=2)
    S = progressive_map(V, F, progress=True).S
    _assert_bijective(S, V, F)


def test_open_mesh_raises():
    ico = trimesh.creation.icosphere(1)
    F = np.asarray(ico.faces[1:], dtype=np.int64)
    with pytest.raises(OpenBoundaryError, match="not closed"):
        progressive_map(ico.vertices, F)


def test_bad_arrays_raise():
    with pytest.raises(MeshError, match="shape"):
        progressive_map(np.zeros((4, 2)), np.zeros((4, 3), dtype=np.int64))


@pytest.mark.parametrize("bad", [-1, 1.5, True, "3"])
def test_bad_smooth_raises(bad):
    ico = trimesh.creation.icosphere(1)
    with pytest.raises(ValueError, match="smooth must be a non-negative int"):
        progressive_map(ico.vertices, ico.faces, smooth=bad)


def test_verify_rejects_a_flipped_map():
    ico = trimesh.creation.icosphere(1)
    S = np.asarray(ico.vertices, dtype=np.float64)
    F = np.asarray(ico.faces, dtype=np.int64)
    assert _verify(S, F, "test")["flipped"] == 0
    S2 = S.copy()
    S2[0] = -S2[0]  # one vertex to the antipode: its faces flip
    with pytest.raises(MethodError, match="not bijective"):
        _verify(S2, F, "test")
    with pytest.raises(MethodError, match="flipped"):
        _verify(S, F[:, ::-1], "test")


def test_a_failed_setting_is_retried_and_reported(monkeypatch):
    import spherical.maps.progressive as prog

    real = prog._refine
    calls = []

    def flaky(*args, **kwargs):
        calls.append(1)
        if len(calls) == 1:
            raise MethodError("progressive map, insertion at level 3: simulated")
        return real(*args, **kwargs)

    monkeypatch.setattr(prog, "_refine", flaky)
    V, F = _octopus(legs=2)
    r = prog.progressive_map(validate_mesh(V, F))
    S, info = r.S, r.details
    _assert_bijective(S, V, F)
    assert info.attempt == 1
    assert info.failed_attempts == [
        "progressive map, insertion at level 3: simulated"
    ]


def test_all_settings_failing_raises_method_error(monkeypatch):
    import spherical.maps.progressive as prog

    def broken(*args, **kwargs):
        raise MethodError("progressive map, relaxation: simulated")

    monkeypatch.setattr(prog, "_refine", broken)
    ico = trimesh.creation.icosphere(1)
    with pytest.raises(MethodError, match="failed with all 3 relaxation settings"):
        prog.progressive_map(ico.vertices, ico.faces)


def test_chebyshev_fallback_recovers_a_vertex_outside_its_kernel():
    from spherical.maps.progressive import _chebyshev_place, _det

    ico = trimesh.creation.icosphere(2)
    X = np.asarray(ico.vertices, dtype=np.float64).copy()
    F = np.asarray(ico.faces, dtype=np.int64)
    v = 0
    star = F[(F == v).any(axis=1)]
    ring = np.unique(star[star != v])
    # push v across its ring: some faces of its star flip
    X[v] = X[v] + 3.0 * (X[ring[0]] - X[v])
    X[v] /= np.linalg.norm(X[v])
    assert (_det(X, star) <= 0).any()
    thr = 1e-12
    assert _chebyshev_place(X, v, star, thr)
    assert (_det(X, star) > thr).all()
    np.testing.assert_allclose(np.linalg.norm(X[v]), 1.0)


def test_thin_margins_try_every_setting_and_keep_the_best(monkeypatch):
    import spherical.maps.progressive as prog

    monkeypatch.setattr(prog, "_HEALTHY", 2.0)  # no triangle is that large
    V, F = _octopus(legs=2)
    r = prog.progressive_map(validate_mesh(V, F), smooth=1)
    S, info = r.S, r.details
    _assert_bijective(S, V, F)
    assert len(info.failed_attempts) == len(prog._ATTEMPTS)
    assert all("bijective, but" in msg for msg in info.failed_attempts)
    assert info.min_area == pytest.approx(_independent_check(S, F)[2])
