"""Tests of spherical.hemispheres: the two-hemisphere map."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.maps.hemispheres import hemispheres_map, split_hemispheres
from spherical.maps.repair import COLLAPSE_TOL
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import boundary_edges, face_components, unique_edges
from spherical.mesh.validate import validate_mesh
from spherical.sphere.metrics import collapsed_faces, face_orientation, flipped_faces


def _is_disc(F, n):
    k, _ = face_components(F)
    E, _, _ = unique_edges(F, n_vertices=n)
    B = boundary_edges(F, n_vertices=n)
    simple = np.all(np.bincount(B[:, 0], minlength=n) <= 1)
    return k == 1 and len(np.unique(F)) - len(E) + len(F) == 1 and simple


def _areas(V, F):
    return 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)


def _check(r, V, F, orientation=1):
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0)
    det, h, _ = face_orientation(r.S, F)
    assert r.flipped == int(np.sum(det * orientation <= 0)) == 0
    assert np.all(h > COLLAPSE_TOL)
    assert r.collapsed == len(collapsed_faces(r.S, F)) == 0
    assert r.flipped == len(flipped_faces(r.S, F, orientation=orientation))
    assert r.ok
    a, b, c = r.S[F[:, 0]], r.S[F[:, 1]], r.S[F[:, 2]]
    naive = np.einsum("ij,ij->i", a, np.cross(b, c)) * orientation
    assert np.all(naive > 0)


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/bumpy.off",
                                  "good/spot.obj"])
def test_split_gives_two_discs_of_about_half_the_area(corpus, name):
    V, F = read_mesh(corpus(name))
    side = split_hemispheres(V, F)
    n = len(V)
    assert _is_disc(F[side], n) and _is_disc(F[~side], n)
    a = _areas(V, F)
    assert 0.3 < a[side].sum() / a.sum() < 0.7
    # no face lies with all three vertices on the loop
    on = np.zeros(n, dtype=bool)
    on[boundary_edges(F[side], n_vertices=n).ravel()] = True
    assert not np.any(on[F].all(axis=1))


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/bumpy.off",
                                  "good/spot.obj", "good/decimated-max.obj"])
def test_corpus_meshes_map_bijectively(corpus, name):
    V, F = read_mesh(corpus(name))
    r = hemispheres_map(V, F)
    _check(r, V, F)
    # centred on the 3D area
    m = np.zeros(len(V))
    a = _areas(V, F)
    for c in range(3):
        m += np.bincount(F[:, c], weights=a / 3, minlength=len(V))
    assert np.linalg.norm(m @ r.S) / m.sum() < 1e-8


def test_before_normalisation_each_side_fills_its_hemisphere(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    r = hemispheres_map(V, F, normalize=False, repair=False)
    _check(r, V, F)
    inA = np.unique(F[r.details.side])
    inB = np.unique(F[~r.details.side])
    only_a = np.setdiff1d(inA, r.details.loop)
    only_b = np.setdiff1d(inB, r.details.loop)
    assert np.all(r.S[only_a, 2] < 0) and np.all(r.S[only_b, 2] > 0)
    assert np.allclose(r.S[r.details.loop, 2], 0.0)
    # the loop at its chord-length positions on the equator
    seg = np.linalg.norm(V[np.roll(r.details.loop, -1)] - V[r.details.loop], axis=1)
    t = np.concatenate([[0], np.cumsum(seg)[:-1]]) / seg.sum() * 2 * np.pi
    assert np.allclose(r.S[r.details.loop, 0], np.cos(t))
    assert np.allclose(np.abs(r.S[r.details.loop, 1]), np.abs(np.sin(t)))


def test_icosphere_and_uniform_weights():
    ico = trimesh.creation.icosphere(3)
    V, F = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    r = hemispheres_map(V, F, weights="uniform")
    _check(r, V, F)
    assert r.details.weights == "uniform"


def test_dumbbell_is_bijective():
    import manifold3d as m3d

    ball = m3d.Manifold.sphere
    M = (ball(1, 48).translate((-2, 0, 0)) + ball(1, 48).translate((2, 0, 0))
         + m3d.Manifold.cylinder(4, 0.4, 0.4, 32).rotate((0, 90, 0)).translate((-2, 0, 0)))
    mesh = M.to_mesh()
    V = np.asarray(mesh.vert_properties[:, :3], dtype=np.float64)
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
    r = hemispheres_map(V, F)
    _check(r, V, F)
    # the cut goes round the bar, between the two balls
    assert np.all(np.abs(V[r.details.loop, 0]) < 2.0)


def test_inward_wound_copy(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    Fin = F[:, ::-1].copy()
    check = validate_mesh(V, Fin)
    assert check.orientation == -1
    r = hemispheres_map(check)
    _check(r, V, Fin, orientation=-1)
    assert any("inward" in w for w in r.warnings)


def test_errors():
    ico = trimesh.creation.icosphere(1)
    V, F = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    with pytest.raises(errors.MeshError, match="unknown weights"):
        hemispheres_map(V, F, weights="harmonic")
    with pytest.raises(errors.OpenBoundaryError, match="not closed"):
        hemispheres_map(V, F[2:])


def test_no_usable_cut_raises():
    # a tetrahedron has no edge loop leaving two discs without a face whose
    # three vertices are all on the loop
    V = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    with pytest.raises(errors.MethodError, match="splitting the surface"):
        hemispheres_map(V, F, fallback=False)
    # with the fallback the progressive map takes over, and says why
    r = hemispheres_map(V, F)
    assert r.method == "progressive" and r.requested_method == "hemispheres"
    assert r.bijective and len(flipped_faces(r.S, F)) == 0
    assert r.attempts[0].outcome == "failed"
    assert any("splitting the surface" in w for w in r.warnings)


def test_resolve_grows_collapsed_faces_instead_of_falling_back():
    from test_progressive import _octopus


    V, F = _octopus(legs=6, length=5.0, r=0.06, edge=0.2)
    raw = hemispheres_map(V, F, fallback=False)
    assert raw.flipped == 0 and raw.collapsed > 1000  # the case is real
    r = hemispheres_map(V, F, fallback=False, resolve=True)
    assert r.method == "hemispheres" and r.ok and r.details.resolved > 0
    assert len(flipped_faces(r.S, F)) == len(collapsed_faces(r.S, F)) == 0
    assert any("resolved" in w and "collapsed faces" in w for w in r.warnings)
    # the cut is the same: only the vertices moved
    assert np.array_equal(r.details.side, raw.details.side)


def test_the_named_method_retries_as_auto_does():
    # a ball with long thin legs: the first weights collapse faces, the
    # other weights give a bijective map; named or within auto, the method
    # retries before it gives way to the progressive map
    from test_progressive import _octopus

    import spherical

    V, F = _octopus(edge=0.1)
    r = spherical.parameterize(V, F, method="hemispheres")
    assert r.method == "hemispheres" and r.bijective
