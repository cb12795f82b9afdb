"""Tests of spherical.weights: uniform, cotangent and mean-value weights."""

from __future__ import annotations

import igl
import numpy as np
import pytest
import scipy.sparse as sp
import trimesh

from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import unique_edges
from spherical.mesh.weights import (
    clamped_cotangent_weights,
    cotangent_weights,
    laplacian,
    mean_value_weights,
    uniform_weights,
)


def _planar_disc(seed=0, n=60):
    """A random Delaunay triangulation of points in the unit square (z = 0)."""
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(seed)
    P = np.concatenate([rng.random((n, 2)), [[0, 0], [1, 0], [1, 1], [0, 1]]])
    tri = Delaunay(P)
    F = tri.simplices.astype(np.int64)
    a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    cr = (b - a)[:, 0] * (c - a)[:, 1] - (b - a)[:, 1] * (c - a)[:, 0]
    F[cr < 0] = F[cr < 0][:, ::-1]
    V = np.concatenate([P, np.zeros((len(P), 1))], axis=1)
    return V, F, tri.convex_hull


def _interior(F, n):
    E, count, _ = unique_edges(F, n_vertices=n)
    bnd = np.unique(E[count == 1])
    return np.setdiff1d(np.arange(n), bnd)


@pytest.fixture(scope="module")
def spot(request):
    from conftest import corpus_path

    return read_mesh(corpus_path("good/spot.obj"))


def _edge_pattern(F, n):
    E, _, _ = unique_edges(F, n_vertices=n)
    A = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    return ((A + A.T) > 0).astype(int).toarray()


def test_uniform_weights_are_the_adjacency():
    ico = trimesh.creation.icosphere(2)
    F = np.asarray(ico.faces)
    n = len(ico.vertices)
    W = uniform_weights(F, n)
    assert W.shape == (n, n)
    assert np.array_equal(W.toarray(), _edge_pattern(F, n))
    assert np.all(W.diagonal() == 0)
    assert W.nnz == 2 * len(ico.edges_unique)


def test_cotangent_matches_libigl(spot):
    V, F = spot
    W = cotangent_weights(V, F)
    L = laplacian(W)
    C = igl.cotmatrix(V, F)
    assert abs(L + C).max() < 1e-10 * abs(C).max()
    assert abs(W - W.T).max() == 0
    assert np.all(W.diagonal() == 0)


def test_cotangent_reproduces_linear_functions():
    V, F, _ = _planar_disc()
    L = laplacian(cotangent_weights(V, F))
    inner = _interior(F, len(V))
    assert np.abs((L @ V[:, :2])[inner]).max() < 1e-12


def test_cotangent_can_be_negative():
    # an obtuse triangle pair: the weight across the long edge is negative
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0.5, 0.05, 0], [0.5, -0.05, 0]])
    F = np.array([[0, 1, 2], [1, 0, 3]])
    W = cotangent_weights(V, F)
    assert W[0, 1] < 0


def test_mean_value_positive_with_the_edge_pattern(spot):
    V, F = spot
    W = mean_value_weights(V, F)
    E, _, _ = unique_edges(F)
    assert W.nnz == 2 * len(E)
    assert np.all(W.data > 0)
    assert np.all(W.diagonal() == 0)
    # an entry for each edge, both ways, and nothing else
    assert np.all(np.asarray(W[E[:, 0], E[:, 1]]).ravel() > 0)
    assert np.all(np.asarray(W[E[:, 1], E[:, 0]]).ravel() > 0)
    assert abs(W - W.T).max() > 1e-3  # mean-value weights are not symmetric


def test_mean_value_positive_on_skinny_corpus_mesh(corpus):
    V, F = read_mesh(corpus("good/decimated-max.obj"))  # min angle 0.12 deg
    W = mean_value_weights(V, F)
    assert np.all(W.data > 0) and np.all(np.isfinite(W.data))


def test_mean_value_reproduces_linear_functions():
    # mean-value coordinates have linear precision in the plane
    V, F, _ = _planar_disc(seed=3)
    L = laplacian(mean_value_weights(V, F))
    inner = _interior(F, len(V))
    assert np.abs((L @ V[:, :2])[inner]).max() < 1e-12


def test_mean_value_formula_on_one_fan():
    # centre vertex with four neighbours at distance 1 and 2 alternately
    V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 2, 0], [-1, 0, 0], [0, -2, 0]])
    F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])
    W = mean_value_weights(V, F)
    for j in range(1, 5):
        d = np.linalg.norm(V[j])
        # both angles at the centre are 90 degrees: tan(45) = 1 each
        assert np.isclose(W[0, j], 2.0 / d)


def test_laplacian_rows_sum_to_zero(spot):
    V, F = spot
    for W in (uniform_weights(F, len(V)), mean_value_weights(V, F)):
        L = laplacian(W)
        assert np.abs(np.asarray(L.sum(axis=1))).max() < 1e-9
        assert np.allclose(L.diagonal(), np.asarray(W.sum(axis=1)).ravel())


def test_laplacian_ignores_a_diagonal():
    W = sp.csr_matrix(np.array([[5.0, 1, 2], [1, 0, 3], [2, 3, 7]]))
    L = laplacian(W).toarray()
    assert np.allclose(L, [[3, -1, -2], [-1, 4, -3], [-2, -3, 5]])


def test_errors():
    V = np.array([[0.0, 0, 0], [1, 0, 0], [2, 0, 0]])
    F = np.array([[0, 1, 2]])
    with pytest.raises(errors.DegenerateFaceError, match="zero area"):
        cotangent_weights(V, F)
    with pytest.raises(errors.DegenerateFaceError, match="degenerate"):
        mean_value_weights(V, F)
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        uniform_weights(np.array([[0, 1, 3]]), 3)
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        mean_value_weights(V, np.array([[0, 1, 5]]))
    with pytest.raises(errors.ArrayShapeError, match="integer"):
        uniform_weights(np.zeros((2, 3)), 3)
    with pytest.raises(errors.EmptyMeshError, match="no faces"):
        uniform_weights(np.zeros((0, 3), dtype=int), 3)
    with pytest.raises(errors.ArrayShapeError, match=r"\(n, 3\)"):
        cotangent_weights(np.zeros(3), F)
    with pytest.raises(errors.NonFiniteError, match="NaN"):
        mean_value_weights(np.full((3, 3), np.nan), F)
    with pytest.raises(errors.ArrayShapeError, match="square"):
        laplacian(np.eye(3))


def test_clamped_cotangent_weights_are_positive_symmetric_and_cotangent_elsewhere(corpus):
    from spherical.mesh.weights import clamped_cotangent_weights

    V, F = read_mesh(corpus("good/decimated-knight.off"))
    C = cotangent_weights(V, F).tocsr()
    W = clamped_cotangent_weights(V, F, floor=0.05).tocsr()
    assert (C.data < 0).any()  # the premise: this mesh has negative weights
    assert W.nnz == C.nnz and (W.data > 0).all()
    assert abs(W - W.T).max() == 0
    floor = 0.05 * np.median(C.data[C.data > 0])
    big = C.data >= floor
    assert np.array_equal(W.data[big], C.data[big])
    assert np.allclose(W.data[~big], floor)
    with pytest.raises(errors.MeshError, match="floor must be a positive number"):
        clamped_cotangent_weights(V, F, floor=0)


def test_clamped_weights_keep_edges_whose_cotangents_cancel():
    # on a box every diagonal has two right angles opposite it: its cotangent
    # weight is exactly 0, and the clamped weights must still raise it to the
    # floor (a Tutte map needs a positive weight on every edge)
    box = trimesh.creation.box()
    V, F = np.asarray(box.vertices), np.asarray(box.faces)
    W = clamped_cotangent_weights(V, F)
    U = uniform_weights(F, len(V))
    assert W.nnz == U.nnz
    assert np.array_equal(W.indptr, U.indptr) and np.array_equal(W.indices, U.indices)
    assert (W.data > 0).all()
    assert abs(W - W.T).max() == 0
    C = cotangent_weights(V, F)
    assert C.nnz < U.nnz  # the plain cotangent weights drop the zero ones
