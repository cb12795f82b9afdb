"""Tests of spherical.locate: point location on a spherical triangulation."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest
import trimesh
from scipy.spatial import ConvexHull
from scipy.spatial.transform import Rotation

from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.sphere.locate import SphereLocator, locate

# the module itself (``spherical.locate`` may also name the function once the
# package re-exports it)
locate_module = importlib.import_module("spherical.sphere.locate")


# ----------------------------------------------------------------- meshes
def icosphere(subdivisions):
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    return (np.array(mesh.vertices, dtype=np.float64),
            np.array(mesh.faces, dtype=np.int64))


def dets(S, F):
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c))


def perturbed_sphere(subdivisions=3, jitter=0.1, seed=7):
    """Icosphere, randomly rotated, vertices jittered along the sphere."""
    S, F = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    S = S @ Rotation.random(random_state=seed).as_matrix().T
    edge = np.linalg.norm(S[F[:, 0]] - S[F[:, 1]], axis=1).mean()
    S = S + jitter * edge * rng.normal(size=S.shape)
    S /= np.linalg.norm(S, axis=1)[:, None]
    return S, F


def hull_sphere(n, seed=3):
    """Convex hull (spherical Delaunay) of n random points, wound outward."""
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n, 3))
    S /= np.linalg.norm(S, axis=1)[:, None]
    F = ConvexHull(S).simplices.astype(np.int64)
    inward = dets(S, F) < 0
    F[inward] = F[inward][:, ::-1]
    return S, F


def random_directions(q, seed=0):
    Q = np.random.default_rng(seed).normal(size=(q, 3))
    return Q / np.linalg.norm(Q, axis=1)[:, None]


def reconstruct(S, F, face, bary):
    P = np.einsum("qi,qij->qj", bary, S[F[face]])
    return P / np.linalg.norm(P, axis=1)[:, None]


def brute_force(S, F, Q, tol=1e-12):
    """Every face whose chordal triangle the ray t q (t > 0) crosses.

    Solves q = x0 a + x1 b + x2 c for every (query, face) pair through the
    inverse of the matrix with columns a, b, c: the ray crosses the face iff
    x0 + x1 + x2 > 0 and the barycentrics x / sum(x) are >= -tol.
    """
    Tinv = np.linalg.inv(S[F].transpose(0, 2, 1))  # (m, 3, 3)
    x = np.ascontiguousarray(
        (Tinv.reshape(-1, 3) @ Q.T).reshape(len(F), 3, len(Q)).transpose(2, 0, 1)
    )  # (q, m, 3)
    s = x.sum(axis=2)
    with np.errstate(divide="ignore", invalid="ignore"):
        b = x / s[..., None]
    return (s > 0) & (b >= -tol).all(axis=2), b


def check_result(S, F, Q, face, bary, *, atol=1e-12):
    assert face.dtype == np.int64 and face.shape == (len(Q),)
    assert bary.dtype == np.float64 and bary.shape == (len(Q), 3)
    assert face.min() >= 0 and face.max() < len(F)
    assert bary.min() >= 0.0  # clamped
    np.testing.assert_allclose(bary.sum(axis=1), 1.0, atol=1e-14)
    Qn = Q / np.linalg.norm(Q, axis=1)[:, None]
    np.testing.assert_allclose(reconstruct(S, F, face, bary), Qn, rtol=0, atol=atol)


# ------------------------------------------------------------ properties
@pytest.mark.parametrize("subdivisions", [0, 2, 4])
def test_random_queries_on_icospheres(subdivisions):
    S, F = icosphere(subdivisions)
    Q = random_directions(20000, seed=subdivisions)
    face, bary, inside = SphereLocator(S, F).locate(Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()


def test_random_queries_on_perturbed_sphere():
    S, F = perturbed_sphere()
    assert (dets(S, F) > 0).all()  # still a bijective map
    locator = SphereLocator(S, F)
    assert locator.n_flipped == 0 and locator.n_degenerate == 0
    Q = random_directions(20000, seed=1)
    face, bary, inside = locator.locate(Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()


def test_random_queries_on_delaunay_sphere():
    # irregular triangles of very different sizes and shapes
    S, F = hull_sphere(3000)
    Q = random_directions(20000, seed=2)
    face, bary, inside = locate(S, F, Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()


def test_agrees_with_brute_force():
    S, F = perturbed_sphere(subdivisions=1, jitter=0.15, seed=11)
    Q = random_directions(3000, seed=5)
    face, bary = locate(S, F, Q, resolution=3)
    contains, B = brute_force(S, F, Q)
    # generic queries lie in exactly one face
    assert (contains.sum(axis=1) == 1).all()
    expected = contains.argmax(axis=1)
    np.testing.assert_array_equal(face, expected)
    np.testing.assert_allclose(bary, B[np.arange(len(Q)), expected], atol=1e-12)


def test_vertices_as_queries():
    S, F = perturbed_sphere(subdivisions=2)
    face, bary = SphereLocator(S, F).locate(S)
    corner = F[face] == np.arange(len(S))[:, None]
    assert (corner.sum(axis=1) == 1).all()  # a face incident to the vertex
    np.testing.assert_allclose(bary[corner], 1.0, atol=1e-12)
    # ties go to the lowest-index incident face
    lowest = np.full(len(S), len(F))
    np.minimum.at(lowest, F.ravel(), np.repeat(np.arange(len(F)), 3))
    np.testing.assert_array_equal(face, lowest)


def test_edge_midpoints_as_queries():
    S, F = perturbed_sphere(subdivisions=2, seed=5)
    # each undirected edge with its two faces
    H = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    Hf = np.tile(np.arange(len(F)), 3)
    key = np.sort(H, axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    pairs = order.reshape(-1, 2)
    E = key[pairs[:, 0]]
    assert (key[pairs[:, 1]] == E).all()
    faces2 = np.sort(Hf[pairs], axis=1)
    M = S[E[:, 0]] + S[E[:, 1]]
    face, bary = locate(S, F, M)
    assert ((face == faces2[:, 0]) | (face == faces2[:, 1])).all()
    np.testing.assert_array_equal(face, faces2[:, 0])  # lowest index on ties
    for k in range(2):
        at = F[face] == E[:, k][:, None]
        np.testing.assert_allclose(bary[at], 0.5, atol=1e-12)
    opposite = (F[face] != E[:, 0][:, None]) & (F[face] != E[:, 1][:, None])
    np.testing.assert_allclose(bary[opposite], 0.0, atol=1e-12)


def test_octahedron_queries_on_cube_seams():
    # octahedron edges lie on the coordinate planes, cube-map seams cross
    # its faces: queries on the planes and at the cube corners
    S = np.array([[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
                 dtype=float)
    F = ConvexHull(S).simplices.astype(np.int64)
    F[dets(S, F) < 0] = F[dets(S, F) < 0][:, ::-1]
    rng = np.random.default_rng(4)
    Q = rng.normal(size=(3000, 3))
    Q[:1000, 0] = 0.0
    Q[1000:2000, 1] = 0.0
    Q[2000:2100] = np.sign(Q[2000:2100])  # cube corners (+-1, +-1, +-1)
    Q[2100:2200] = np.sign(Q[2100:2200]) * [1.0, 1.0, 0.0]  # cube edge midpoints
    for R in (1, 2, 5):
        face, bary, inside = locate(S, F, Q, resolution=R, return_inside=True)
        check_result(S, F, Q, face, bary)
        assert inside.all()
        contains, _ = brute_force(S, F, Q / np.linalg.norm(Q, axis=1)[:, None])
        np.testing.assert_array_equal(face, contains.argmax(axis=1))


def test_tetrahedron_large_faces():
    # each face covers a quarter of the sphere and several cube faces
    S = np.array([[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]], dtype=float)
    S /= np.sqrt(3.0)
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]], dtype=np.int64)
    assert (dets(S, F) > 0).all()
    Q = random_directions(5000, seed=9)
    face, bary = locate(S, F, Q, resolution=4)
    check_result(S, F, Q, face, bary)
    contains, _ = brute_force(S, F, Q)
    np.testing.assert_array_equal(face, contains.argmax(axis=1))


def test_result_does_not_depend_on_resolution():
    S, F = perturbed_sphere(subdivisions=2, seed=2)
    Q = np.concatenate([random_directions(2000, seed=3), S, S[F[:, 0]] + S[F[:, 1]]])
    face0, bary0 = locate(S, F, Q)
    for R in (1, 3, 17, 64):
        face, bary = locate(S, F, Q, resolution=R)
        np.testing.assert_array_equal(face, face0)
        np.testing.assert_allclose(bary, bary0, atol=1e-15)


def test_high_valence_vertex():
    # a UV sphere: the pole vertices have 16 faces, more than a cell may
    # hold, at every refinement level
    mesh = trimesh.creation.uv_sphere(count=[16, 16])
    S = np.array(mesh.vertices) / np.linalg.norm(mesh.vertices, axis=1)[:, None]
    F = np.array(mesh.faces, dtype=np.int64)
    assert (dets(S, F) > 0).all()
    pole = np.argmax(S[:, 2])
    rng = np.random.default_rng(16)
    near = S[pole] + 1e-3 * rng.normal(size=(1000, 3))
    Q = np.concatenate([random_directions(1000, seed=17), near, S])
    Qn = Q / np.linalg.norm(Q, axis=1)[:, None]
    face, bary, inside = locate(S, F, Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()
    contains, _ = brute_force(S, F, Qn)
    np.testing.assert_array_equal(face, contains.argmax(axis=1))
    assert (F[face[-len(S):]] == np.arange(len(S))[:, None]).any(axis=1).all()


def test_crowded_map():
    # a Moebius-like warp crowds most faces into a small cap (as maps from
    # Tutte embeddings do); the crowded cells are split, answers unchanged
    S, F = icosphere(3)
    S = S @ Rotation.from_euler("x", 0.3).as_matrix().T
    w = (S[:, 0] + 1j * S[:, 1]) / (1 + S[:, 2]) * 30.0
    r2 = np.abs(w) ** 2
    S = np.stack([2 * w.real, 2 * w.imag, 1 - r2], axis=1) / (1 + r2)[:, None]
    assert (dets(S, F) > 0).all()
    locator = SphereLocator(S, F)
    assert locator.n_nodes > locator.n_cells  # cells were split
    # queries spread like the faces (as in correspondence)
    rng = np.random.default_rng(18)
    fi = rng.integers(0, len(F), 4000)
    Q = np.einsum("qi,qij->qj", rng.dirichlet([1, 1, 1], len(fi)), S[F[fi]])
    Q = np.concatenate([Q, random_directions(1000, seed=19)])
    Qn = Q / np.linalg.norm(Q, axis=1)[:, None]
    face, bary, inside = locator.locate(Q, return_inside=True)
    check_result(S, F, Q, face, bary, atol=1e-11)
    assert inside.all()
    contains, _ = brute_force(S, F, Qn)
    np.testing.assert_array_equal(face, contains.argmax(axis=1))
    np.testing.assert_array_equal(face[: len(fi)], fi)


@pytest.mark.parametrize("setting", [
    {"_PAIR_CHUNK": 5}, {"_ROUNDS": 1}, {"_ROUNDS": 50}, {"_SPLIT": 1, "_LEVELS": 3},
    {"_SPLIT": 10**9}, {"_LEVELS": 1},
])
def test_internal_limits_do_not_change_answers(monkeypatch, setting):
    # memory chunks, rounds before the ragged pass, cell splitting: speed
    # knobs only
    S, F = perturbed_sphere(subdivisions=2, seed=21)
    Q = np.concatenate([random_directions(1500, seed=22), S, S[F[:, 1]] + S[F[:, 2]]])
    face0, bary0 = locate(S, F, Q, resolution=2)
    for name, value in setting.items():
        monkeypatch.setattr(locate_module, name, value)
    face, bary = locate(S, F, Q, resolution=2)
    np.testing.assert_array_equal(face, face0)
    np.testing.assert_allclose(bary, bary0, atol=1e-15)


def test_inward_orientation():
    S, F = perturbed_sphere(subdivisions=2, seed=3)
    Q = random_directions(5000, seed=4)
    face, bary = locate(S, F, Q)
    face_in, bary_in = locate(S, F[:, ::-1], Q, orientation=-1)
    np.testing.assert_array_equal(face_in, face)
    np.testing.assert_allclose(bary_in, bary[:, ::-1], atol=1e-15)
    locator = SphereLocator(S, F[:, ::-1], orientation=-1)
    assert locator.n_flipped == 0
    face_v, bary_v = locator.locate(S)
    corner = F[:, ::-1][face_v] == np.arange(len(S))[:, None]
    np.testing.assert_allclose(bary_v[corner], 1.0, atol=1e-12)


def test_queries_need_not_be_unit_and_inputs_stay_untouched():
    S, F = icosphere(2)
    Q = random_directions(1000, seed=6)
    S2 = 3.0 * S  # directions only: vertices are normalised internally
    Q2 = Q * np.random.default_rng(0).uniform(1e-3, 1e3, size=(len(Q), 1))
    S2_copy, F_copy, Q2_copy = S2.copy(), F.copy(), Q2.copy()
    face, bary = locate(S, F, Q)
    face2, bary2 = locate(S2, F, Q2)
    np.testing.assert_array_equal(face2, face)
    np.testing.assert_allclose(bary2, bary, atol=1e-14)
    np.testing.assert_array_equal(S2, S2_copy)
    np.testing.assert_array_equal(F, F_copy)
    np.testing.assert_array_equal(Q2, Q2_copy)
    # integer and list queries
    face3, _ = locate(S, F, [[0, 0, 2], [1, 0, 0]])
    face4, _ = locate(S, F, np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(face3, face4)


def test_locator_reuse_matches_one_off():
    S, F = hull_sphere(500, seed=8)
    locator = SphereLocator(S, F)
    Q = random_directions(2000, seed=7)
    for part in (Q[:700], Q[700:]):
        f1, b1 = locator.locate(part)
        f2, b2 = locate(S, F, part)
        np.testing.assert_array_equal(f1, f2)
        np.testing.assert_array_equal(b1, b2)
    assert locator.n_faces == len(F)
    assert locator.n_cells == 6 * locator.resolution**2
    assert locator.n_nodes >= locator.n_cells
    assert locator.n_entries >= len(F)


def test_empty_query():
    S, F = icosphere(1)
    face, bary, inside = locate(S, F, np.zeros((0, 3)), return_inside=True)
    assert face.shape == (0,) and bary.shape == (0, 3) and inside.shape == (0,)


def test_corpus_star_shaped_mesh(corpus):
    # bumpy is star-shaped about its centroid: the radial projection is a
    # bijective spherical map of a real mesh
    V, F = read_mesh(corpus("good/bumpy.off"))
    S = V - V.mean(axis=0)
    S /= np.linalg.norm(S, axis=1)[:, None]
    assert (dets(S, F) > 0).all()
    locator = SphereLocator(S, F)
    Q = random_directions(20000, seed=12)
    face, bary, inside = locator.locate(Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()
    face_v, bary_v = locator.locate(S)
    corner = F[face_v] == np.arange(len(S))[:, None]
    np.testing.assert_allclose(bary_v[corner], 1.0, atol=1e-12)


# ------------------------------------------------- maps that are not bijective
def test_folded_map_still_finds_crossed_faces():
    # pull one vertex across its neighbours: some faces flip and a region is
    # covered three times; every query still gets a face whose chordal
    # triangle its ray crosses
    S, F = icosphere(2)
    v = 0
    ring = np.unique(F[(F == v).any(axis=1)])
    S = S.copy()
    S[v] = S[v] + 2.5 * (S[ring[ring != v][0]] - S[v])
    S /= np.linalg.norm(S, axis=1)[:, None]
    locator = SphereLocator(S, F)
    assert locator.n_flipped > 0
    Q = np.concatenate([random_directions(5000, seed=13), S])
    face, bary, inside = locator.locate(Q, return_inside=True)
    check_result(S, F, Q, face, bary)
    assert inside.all()
    contains, _ = brute_force(S, F, Q / np.linalg.norm(Q, axis=1)[:, None])
    # the lowest-index unflipped face containing the query, else a flipped one
    rank = np.arange(len(F)) + len(F) * (dets(S, F) <= 0)
    expected = np.where(contains, rank, 2 * len(F)).argmin(axis=1)
    np.testing.assert_array_equal(face, expected)
    flip = dets(S, F) <= 0
    both = contains[:, flip].any(axis=1) & contains[:, ~flip].any(axis=1)
    assert both.any()  # the fold covers these queries with both kinds
    assert not flip[face[both]].any()


def test_map_with_uncovered_region_falls_back():
    # faces that leave a cap of the sphere uncovered (an icosphere with its
    # southern faces removed): every query still gets a face and valid
    # barycentric coordinates, and ``inside`` says which were contained
    S, F = icosphere(2)
    F = F[S[F].mean(axis=1)[:, 2] > -0.3]
    locator = SphereLocator(S, F)
    Q = random_directions(3000, seed=14)
    face, bary, inside = locator.locate(Q, return_inside=True)
    assert face.min() >= 0 and face.max() < len(F)
    assert bary.min() >= 0.0
    np.testing.assert_allclose(bary.sum(axis=1), 1.0, atol=1e-14)
    south = Q[:, 2] < -0.5
    assert south.any() and not inside[south].any()
    contains, _ = brute_force(S, F, Q)
    np.testing.assert_array_equal(inside, contains.any(axis=1))
    # where a face contains the query, it is the lowest-index one
    hit = contains.any(axis=1)
    np.testing.assert_array_equal(face[hit], contains[hit].argmax(axis=1))


def test_degenerate_face_is_skipped():
    S, F = icosphere(1)
    # a face through the centre (two antipodal vertices and a third) is
    # spherically degenerate; add it and check it is never returned
    S2 = np.concatenate([S, [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]])
    n = len(S)
    F2 = np.concatenate([[[n, n + 1, 0]], F])
    locator = SphereLocator(S2, F2)
    assert locator.n_degenerate == 1
    face, _ = locator.locate(random_directions(2000, seed=15))
    assert (face > 0).all()


# ---------------------------------------------------------------- errors
def test_error_query_shape():
    S, F = icosphere(1)
    locator = SphereLocator(S, F)
    with pytest.raises(errors.ArrayShapeError,
                       match=r"shape \(q, 3\), found \(3,\).*Q\[None"):
        locator.locate(np.array([0.0, 0.0, 1.0]))
    with pytest.raises(errors.ArrayShapeError, match=r"shape \(q, 3\), found \(4, 2\)"):
        locator.locate(np.zeros((4, 2)))
    with pytest.raises(errors.ArrayShapeError, match="real numbers, found dtype"):
        locator.locate(np.array([["a", "b", "c"]]))
    with pytest.raises(errors.ArrayShapeError, match="could not convert"):
        locator.locate([[1.0, 2.0, 3.0], [1.0]])


def test_error_query_nonfinite_and_zero():
    S, F = icosphere(1)
    Q = random_directions(10)
    Q[3, 1] = np.nan
    Q[7, 0] = np.inf
    with pytest.raises(errors.NonFiniteError,
                       match="2 query points.*first at rows 3, 7"):
        locate(S, F, Q)
    Q = random_directions(10)
    Q[4] = 0.0
    with pytest.raises(errors.ArrayShapeError,
                       match="1 query points are the zero vector.*rows 4"):
        locate(S, F, Q)


def test_error_mesh_arrays():
    S, F = icosphere(1)
    Q = random_directions(5)
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        locate(S, np.concatenate([F, [[0, 1, len(S)]]]), Q)
    bad = S.copy()
    bad[2, 0] = np.nan
    with pytest.raises(errors.NonFiniteError, match="non-finite"):
        locate(bad, F, Q)
    with pytest.raises(errors.ArrayShapeError, match=r"F must have shape \(m, 3\)"):
        locate(S, F[:, :2], Q)
    with pytest.raises(errors.ArrayShapeError, match="F must hold integers"):
        locate(S, F.astype(float), Q)
    zero = S.copy()
    zero[5] = 0.0
    with pytest.raises(errors.DegenerateFaceError,
                       match="zero vector, first at vertices 5"):
        locate(zero, F, Q)


def test_error_orientation():
    S, F = icosphere(1)
    Q = random_directions(5)
    with pytest.raises(errors.OrientationError, match="pass orientation=-1"):
        locate(S, F[:, ::-1], Q)
    with pytest.raises(errors.OrientationError, match="pass orientation=1"):
        locate(S, F, Q, orientation=-1)
    with pytest.raises(errors.OrientationError, match="must be 1 .* or -1"):
        SphereLocator(S, F, orientation=0)
    with pytest.raises(errors.OrientationError, match="must be 1 .* or -1"):
        SphereLocator(S, F, orientation=True)


def test_error_options():
    S, F = icosphere(1)
    with pytest.raises(errors.MeshError, match=r"tol must be a number in \[0, 1e-06\]"):
        SphereLocator(S, F, tol=-1.0)
    with pytest.raises(errors.MeshError, match="tol must be"):
        SphereLocator(S, F, tol=0.1)
    with pytest.raises(errors.MeshError,
                       match="resolution must be an integer in 1..4096"):
        SphereLocator(S, F, resolution=0)
    with pytest.raises(errors.MeshError, match="resolution must be"):
        SphereLocator(S, F, resolution=2.5)
    with pytest.raises(errors.OrientationError, match="must be 1 .* or -1"):
        SphereLocator(S, F, orientation=np.array([1, 1]))


def test_docstring_examples():
    result = doctest.testmod(locate_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted >= 2 and result.failed == 0
