"""Tests of spherical.tutte: the stereographic single-triangle map."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.maps.repair import COLLAPSE_TOL
from spherical.maps.tutte import choose_face, tutte_map
from spherical.mesh.boundary import boundary_loop, map_to_circle, map_to_polygon
from spherical.mesh.disc import tutte_disc
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import validate_mesh
from spherical.sphere.metrics import collapsed_faces, face_orientation, flipped_faces


def _dumbbell():
    import manifold3d as m3d

    ball = m3d.Manifold.sphere
    M = (
        ball(1, 48).translate((-2, 0, 0))
        + ball(1, 48).translate((2, 0, 0))
        + m3d.Manifold.cylinder(4, 0.4, 0.4, 32).rotate((0, 90, 0)).translate((-2, 0, 0))
    )
    mesh = M.to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


def _independent_flips(S, F, orientation=1):
    """Flip count with the textbook determinant, written out separately."""
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    return int(np.sum(det * orientation <= 0))


def _areas(V, F):
    return 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def _centre(S, V, F):
    a = _areas(V, F)
    m = np.zeros(len(V))
    for c in range(3):
        m += np.bincount(F[:, c], weights=a / 3, minlength=len(V))
    return np.linalg.norm(m @ S) / m.sum()


def _assert_bijective(r, V, F, orientation=1):
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0)
    assert r.flipped == 0 and r.collapsed == 0 and r.ok
    det, h, _ = face_orientation(r.S, F)
    assert np.all(det * orientation > 0)
    assert np.all(h > COLLAPSE_TOL)
    # the toolkit's own metrics agree
    assert len(flipped_faces(r.S, F, orientation=orientation)) == r.flipped
    assert len(collapsed_faces(r.S, F)) == r.collapsed
    # no two vertices on the same point
    assert len(np.unique(r.S, axis=0)) == len(V)


def test_icosphere_is_bijective_and_centred():
    ico = trimesh.creation.icosphere(3)
    V, F = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    r = tutte_map(V, F)
    _assert_bijective(r, V, F)
    assert r.flipped == _independent_flips(r.S, F)
    assert _centre(r.S, V, F) < 1e-8
    assert r.details.mobius is not None and r.details.mobius.center_norm < 1e-8


@pytest.mark.parametrize("name", [
    "good/decimated-knight.off", "good/bumpy.off", "good/spot.obj",
    "good/decimated-max.obj",
])
def test_corpus_meshes_map_bijectively(corpus, name):
    V, F = read_mesh(corpus(name))
    r = tutte_map(V, F)
    _assert_bijective(r, V, F)
    assert r.details.weights == "mean_value"
    assert r.flipped == _independent_flips(r.S, F)
    assert _centre(r.S, V, F) < 1e-8


@pytest.mark.parametrize("weights", ["uniform", "mean_value", "cotangent"])
def test_knight_every_weighting(corpus, weights):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    r = tutte_map(V, F, weights=weights)
    _assert_bijective(r, V, F)


def test_dumbbell_is_bijective():
    V, F = _dumbbell()
    check = validate_mesh(V, F)
    assert check.orientation == 1
    r = tutte_map(check, weights="uniform")
    _assert_bijective(r, V, F)
    r = tutte_map(check, weights="mean_value")
    _assert_bijective(r, V, F)
    # the removed face lies in one of the two balls, not on the thin bar
    c = V[F[r.details.face]].mean(axis=0)
    assert abs(c[0]) > 1.0


def test_inward_wound_copy_maps_for_its_own_winding(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    Fin = F[:, ::-1].copy()
    r = tutte_map(V, Fin)
    assert validate_mesh(V, Fin).orientation == -1
    _assert_bijective(r, V, Fin, orientation=-1)
    assert _independent_flips(r.S, Fin, orientation=-1) == 0
    assert any("inward" in w for w in r.warnings)
    # the same map up to a reflection as the outward one: both embed
    r2 = tutte_map(V, F)
    _assert_bijective(r2, V, F)


def test_planar_disc_map_is_positively_oriented(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    Fd = np.delete(F, 100, axis=0)
    loop = boundary_loop(Fd)
    UV = tutte_disc(V, Fd, loop, map_to_polygon(V, loop, loop))
    a, b, c = UV[Fd[:, 0]], UV[Fd[:, 1]], UV[Fd[:, 2]]
    cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    assert np.all(cross > 0)
    # the boundary stays where it was put
    assert np.allclose(UV[loop], map_to_polygon(V, loop, loop))


def test_disc_map_on_a_circle_with_each_weighting():
    ico = trimesh.creation.icosphere(3)
    V, F = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    Fd = F[V[F].mean(axis=1)[:, 2] < 0.4]
    loop = boundary_loop(Fd)
    used = np.unique(Fd)
    for w in ("uniform", "mean_value"):
        UV = tutte_disc(V, Fd, loop, map_to_circle(V, loop), weights=w)
        a, b, c = UV[Fd[:, 0]], UV[Fd[:, 1]], UV[Fd[:, 2]]
        cross = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
        assert np.all(cross > 0)
        assert np.all(np.linalg.norm(UV[used], axis=1) <= 1 + 1e-12)
        # each free vertex is the weighted mean of its neighbours
        from spherical.mesh.weights import (
            laplacian,
            mean_value_weights,
            uniform_weights,
        )

        W = uniform_weights(Fd, len(V)) if w == "uniform" else mean_value_weights(V, Fd)
        free = np.setdiff1d(used, loop)
        assert np.abs((laplacian(W) @ UV)[free]).max() < 1e-12


def test_explicit_face_is_removed(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    r = tutte_map(V, F, face=10, fallback=False)
    assert r.details.face == 10
    assert r.flipped == _independent_flips(r.S, F)


def test_no_normalisation_keeps_the_pole_at_the_removed_face(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    r = tutte_map(V, F, normalize=False, repair=False, fallback=False)
    assert r.details.mobius is None
    # the removed face surrounds the north pole
    assert np.all(r.S[F[r.details.face], 2] > 0.9)


def test_choose_face_candidates_are_distinct_and_regular(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    cand = choose_face(V, F, k=3)
    assert len(cand) == 3 and len(set(cand.tolist())) == 3
    assert int(cand[0]) == choose_face(V, F)
    q = _areas(V, F)
    assert np.all(q[cand] >= np.median(q))


def test_report_counts_flips_when_the_map_folds(corpus):
    # removing face 0 of the knight (on a protrusion) without repair or
    # fallback leaves flipped faces: the result must say so, and repairing
    # must remove them
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    r = tutte_map(V, F, face=0, repair=False, fallback=False)
    det, h, _ = face_orientation(r.S, F)
    assert r.flipped > 0 and not r.ok
    assert r.flipped == int(np.sum(det <= 0)) == len(r.details.flipped_faces)
    assert np.array_equal(r.details.flipped_faces, np.flatnonzero(det <= 0))
    assert any("not bijective" in w for w in r.warnings)
    r2 = tutte_map(V, F, face=0)
    assert r2.flipped < r.flipped


def test_errors():
    ico = trimesh.creation.icosphere(1)
    V, F = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    with pytest.raises(errors.MeshError, match="unknown weights"):
        tutte_map(V, F, weights="harmonic")
    with pytest.raises(errors.MeshError, match="out of range"):
        tutte_map(V, F, face=len(F))
    with pytest.raises(errors.MeshError, match="integer face index"):
        tutte_map(V, F, face=True)
    with pytest.raises(errors.OpenBoundaryError, match="not closed"):
        tutte_map(V, F[1:])
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        tutte_map(V, F + 1)
    with pytest.raises(errors.ArrayShapeError, match=r"\(3, 2\)"):
        tutte_disc(V, F[1:], F[0], np.zeros((3, 3)))
    with pytest.raises(errors.FaceIndexError, match="distinct"):
        tutte_disc(V, F[1:], [0, 0, 1], np.zeros((3, 2)))
    with pytest.raises(errors.MeshError, match="unknown weights"):
        tutte_disc(V, F[1:], F[0], np.zeros((3, 2)), weights="x")


def _two_fingers():
    """A ball with two long thin fingers: float64 Tutte maps collapse on it."""
    import manifold3d as m3

    arm = m3.Manifold.cylinder(6.0, 0.1, 0.1, 12).translate([0.0, 0.0, 0.5])
    shape = m3.Manifold.sphere(1.0, 32) + arm + arm.rotate([180.0, 0.0, 0.0])
    mesh = shape.refine_to_length(0.12).to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


def test_collapsing_shape_is_still_mapped_bijectively():
    from spherical.maps.hemispheres import hemispheres_map

    V, F = _two_fingers()
    raw = tutte_map(V, F, fallback=False)
    # the premise: the convex-combination map collapses faces of the fingers
    assert raw.method == "tutte" and raw.collapsed > 0
    assert raw.collapsed == len(collapsed_faces(raw.S, F))
    for r in (tutte_map(V, F), hemispheres_map(V, F)):
        assert r.ok
        assert len(flipped_faces(r.S, F)) == 0 and len(collapsed_faces(r.S, F)) == 0
    h_raw = hemispheres_map(V, F, fallback=False)
    assert h_raw.method == "hemispheres" and not h_raw.ok
    h = hemispheres_map(V, F)
    assert h.method == "progressive"
    assert any("fell back to the coarse-to-fine progressive map" in w
               for w in h.warnings)


def test_tutte_falls_back_to_the_progressive_map(monkeypatch):
    import spherical.maps.tutte as tutte_mod
    from spherical import parameterize

    V, F = _two_fingers()
    real = tutte_mod._attempt

    def collapsing(V_, F_, *a, **k):
        r = real(V_, F_, *a, **k)
        # as if float64 had collapsed a face: two of its corners coincide
        r.S = r.S.copy()
        r.S[F_[0, 1]] = r.S[F_[0, 0]]
        r.collapsed = max(r.collapsed, 1)
        return r

    monkeypatch.setattr(tutte_mod, "_attempt", collapsing)
    r = tutte_map(V, F)
    assert r.method == "progressive" and r.ok
    assert len(flipped_faces(r.S, F)) == 0 and len(collapsed_faces(r.S, F)) == 0
    assert any("fell back to the coarse-to-fine progressive map" in w
               for w in r.warnings)
    # the report names the map returned and the method asked for
    res = parameterize((V, F), method="tutte")
    assert res.report["method"] == "progressive"
    assert res.report["requested_method"] == "tutte"
    assert res.report()["flipped"] == 0 and res.report()["collapsed"] == 0
    # without fallback the map comes back as it is
    assert tutte_map(V, F, fallback=False).method == "tutte"


@pytest.mark.parametrize("name, refined", [
    ("good/spot.obj", False),  # bijective without refinement: no refine solve
    ("good/decimated-knight.off", True),  # one flipped face first: refined
])
def test_lazy_refinement_refines_only_a_map_that_needs_it(corpus, name, refined):
    import importlib

    tm = importlib.import_module("spherical.maps.tutte")
    check = validate_mesh(*read_mesh(corpus(name)))
    opts = dict(weights="clamped_cotangent", reweight=0, fallback=False)
    lazy = tm.tutte_map(check, refine=1, lazy_refine=True, **opts)
    # the same computation as the eager map with the refinement that ran
    eager = tm.tutte_map(check, refine=1 if refined else 0, **opts)
    np.testing.assert_array_equal(lazy.S, eager.S)
    assert lazy.flipped == 0 and lazy.collapsed == 0
    assert len(flipped_faces(lazy.S, check.F_outward)) == 0
    if refined:  # and the map without refinement is not bijective here
        raw = tm.tutte_map(check, refine=0, repair=False, **opts)
        assert raw.flipped + raw.collapsed > 0
