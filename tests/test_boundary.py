"""Tests of spherical.boundary: boundary loops and their placement."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.mesh.boundary import boundary_loop, map_to_circle, map_to_polygon
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import boundary_edges


def _cap_disc(subdiv=3, zmax=0.3):
    """An icosphere with its top cut off: an open disc (V, F)."""
    ico = trimesh.creation.icosphere(subdiv)
    V = np.asarray(ico.vertices)
    F = np.asarray(ico.faces, dtype=np.int64)
    keep = V[F].mean(axis=1)[:, 2] < zmax
    return V, F[keep]


def _follows_boundary(F, loop):
    B = boundary_edges(F)
    succ = dict(zip(B[:, 0].tolist(), B[:, 1].tolist()))
    return all(succ[int(a)] == int(b) for a, b in zip(loop, np.roll(loop, -1)))


def test_loop_of_sphere_minus_one_face_runs_against_the_face():
    ico = trimesh.creation.icosphere(2)
    F = np.asarray(ico.faces, dtype=np.int64)
    a, b, c = F[7]
    loop = boundary_loop(np.delete(F, 7, axis=0))
    assert len(loop) == 3
    # the remaining faces traverse the removed face's edges backwards
    k = int(np.flatnonzero(loop == a)[0])
    assert np.roll(loop, -k).tolist() == [a, c, b]


def test_loop_of_a_cap_disc_is_ordered_and_complete():
    V, F = _cap_disc()
    loop = boundary_loop(F)
    B = boundary_edges(F)
    assert len(loop) == len(B)
    assert len(np.unique(loop)) == len(loop)
    assert _follows_boundary(F, loop)
    assert loop.dtype == np.int64


def test_longest_loop_is_returned():
    ico = trimesh.creation.icosphere(3)
    V = np.asarray(ico.vertices)
    F = np.asarray(ico.faces, dtype=np.int64)
    z = V[F].mean(axis=1)[:, 2]
    # a small hole at the bottom and a big one at the top: an annulus
    F2 = F[(z < 0.5) & (z > -0.9)]
    loop = boundary_loop(F2)
    B = boundary_edges(F2)
    assert len(loop) < len(B)
    assert np.all(V[loop, 2] > 0)  # the top hole is the larger one
    assert _follows_boundary(F2, loop)


def test_corpus_knight_minus_a_face(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    loop = boundary_loop(F[1:])
    assert sorted(loop.tolist()) == sorted(F[0].tolist())


def test_input_not_modified():
    V, F = _cap_disc()
    F0 = F.copy()
    boundary_loop(F)
    assert np.array_equal(F, F0)


def test_closed_mesh_raises():
    ico = trimesh.creation.icosphere(1)
    with pytest.raises(errors.OpenBoundaryError, match="no boundary"):
        boundary_loop(ico.faces)


def test_bad_faces_raise():
    with pytest.raises(errors.ArrayShapeError, match="integers"):
        boundary_loop(np.zeros((3, 3)))
    with pytest.raises(errors.ArrayShapeError, match=r"shape \(m, 3\)"):
        boundary_loop(np.zeros((3, 4), dtype=int))
    with pytest.raises(errors.FaceIndexError, match="negative"):
        boundary_loop(np.array([[0, 1, -2]]))


def test_bowtie_boundary_raises():
    # two triangles touching at vertex 0 only
    F = np.array([[0, 1, 2], [0, 3, 4]])
    with pytest.raises(errors.NonManifoldVertexError, match="vertex 0"):
        boundary_loop(F)


def test_circle_chord_length():
    V, F = _cap_disc()
    loop = boundary_loop(F)
    UV = map_to_circle(V, loop)
    assert UV.shape == (len(loop), 2)
    assert np.allclose(np.linalg.norm(UV, axis=1), 1.0)
    assert np.allclose(UV[0], [1.0, 0.0])
    # angle steps proportional to chord lengths, counter-clockwise
    seg = np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1)
    ang = np.unwrap(np.arctan2(UV[:, 1], UV[:, 0]))
    steps = np.diff(np.append(ang, ang[0] + 2 * np.pi))
    assert np.all(steps > 0)
    assert np.allclose(steps, 2 * np.pi * seg / seg.sum())


def test_circle_errors():
    V = np.eye(3)
    with pytest.raises(errors.ArrayShapeError, match="at least 3"):
        map_to_circle(V, [0, 1])
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        map_to_circle(V, [0, 1, 5])
    with pytest.raises(errors.DegenerateFaceError, match="repeats"):
        map_to_circle(V, [0, 1, 1])
    with pytest.raises(errors.DegenerateFaceError, match="zero-length"):
        map_to_circle(np.zeros((3, 3)), [0, 1, 2])
    with pytest.raises(errors.ArrayShapeError, match="integer"):
        map_to_circle(V, [0.0, 1.0, 2.0])
    with pytest.raises(errors.ArrayShapeError, match=r"\(n, 3\)"):
        map_to_circle(np.zeros(3), [0, 1, 2])


def test_polygon_triangle_chord_length():
    V, F = _cap_disc()
    loop = boundary_loop(F)
    corners = loop[[0, len(loop) // 3, 2 * len(loop) // 3]]
    T = np.array([[0.0, 1.0], [-np.sqrt(3) / 2, -0.5], [np.sqrt(3) / 2, -0.5]])
    UV = map_to_polygon(V, loop, corners, polygon=T)
    pos = {int(v): k for k, v in enumerate(loop)}
    for c, p in zip(corners, T):
        assert np.allclose(UV[pos[int(c)]], p)
    # every vertex on its side, at the chord-length fraction
    idx = [pos[int(c)] for c in corners] + [len(loop)]
    seg = np.linalg.norm(V[np.roll(loop, -1)] - V[loop], axis=1)
    for s in range(3):
        i0, i1 = idx[s], idx[s + 1]
        t = np.concatenate([[0.0], np.cumsum(seg[i0:i1])])
        lam = t / t[-1]
        expect = (1 - lam[:-1, None]) * T[s] + lam[:-1, None] * T[(s + 1) % 3]
        assert np.allclose(UV[i0:i1], expect)


def test_polygon_default_is_regular_and_rotation_invariant():
    V, F = _cap_disc()
    loop = boundary_loop(F)
    corners = loop[[2, 10, 20, 30]]
    UV = map_to_polygon(V, loop, corners)
    pos = {int(v): k for k, v in enumerate(loop)}
    got = np.array([UV[pos[int(c)]] for c in corners])
    assert np.allclose(got, [[1, 0], [0, 1], [-1, 0], [0, -1]], atol=1e-12)
    # starting the loop elsewhere gives the same positions per vertex
    UV2 = map_to_polygon(V, np.roll(loop, 5), corners)
    assert np.allclose(np.roll(UV, 5, axis=0), UV2)
    # the boundary polygon stays convex and counter-clockwise
    e = np.roll(UV, -1, axis=0) - UV
    cross = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
    assert np.all(cross >= -1e-12)


def test_polygon_errors():
    V, F = _cap_disc()
    loop = boundary_loop(F)
    inner = np.setdiff1d(np.arange(len(V)), loop)[0]
    with pytest.raises(errors.MeshError, match="not on the boundary loop"):
        map_to_polygon(V, loop, [loop[0], loop[5], inner])
    with pytest.raises(errors.MeshError, match="not in the order"):
        map_to_polygon(V, loop, [loop[0], loop[10], loop[5]])
    with pytest.raises(errors.MeshError, match="repeat"):
        map_to_polygon(V, loop, [loop[0], loop[5], loop[5]])
    with pytest.raises(errors.MeshError, match="convex"):
        map_to_polygon(V, loop, loop[[0, 5, 10]], polygon=[[0, 0], [0, 1], [1, 0]])
    with pytest.raises(errors.ArrayShapeError, match=r"\(3, 2\)"):
        map_to_polygon(V, loop, loop[[0, 5, 10]], polygon=[[0, 0], [1, 0]])
    with pytest.raises(errors.ArrayShapeError, match="at least 3"):
        map_to_polygon(V, loop, loop[[0, 5]])
