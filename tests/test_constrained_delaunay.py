"""Constrained Delaunay triangulation of a polygon with points inside it
(remesh.constrained_delaunay): the polygon edges are edges of the result, the
triangles are counter-clockwise and cover the polygon once, every other edge
is locally Delaunay, and every error path."""

import numpy as np
import pytest
from scipy.spatial import Delaunay

from remesh.constrained_delaunay import along_polygon, constrained_delaunay
from spherical import errors
from spherical.mesh.topology import directed_edges


def _area2(P, T):
    X = P[T]
    return ((X[:, 1, 0] - X[:, 0, 0]) * (X[:, 2, 1] - X[:, 0, 1])
            - (X[:, 1, 1] - X[:, 0, 1]) * (X[:, 2, 0] - X[:, 0, 0]))


def _polygon_area(poly):
    return 0.5 * np.sum(poly[:, 0] * np.roll(poly[:, 1], -1)
                        - np.roll(poly[:, 0], -1) * poly[:, 1])


def _inside_polygon(poly, Q):
    """Even-odd ray casting, every point against every edge."""
    a, b = poly, np.roll(poly, -1, axis=0)
    y = Q[:, 1:2]
    up = (a[:, 1] <= y) != (b[:, 1] <= y)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = a[:, 0] + (y - a[:, 1]) * (b[:, 0] - a[:, 0]) / (b[:, 1] - a[:, 1])
    return ((up & (Q[:, :1] < x)).sum(axis=1) % 2) == 1


def _assert_cdt(P, nb, T, area):
    """The properties the docstring promises."""
    assert T.dtype == np.int64 and T.shape[1] == 3
    a = _area2(P, T)
    assert (a > 0).all()  # counter-clockwise, none degenerate
    assert np.isclose(0.5 * a.sum(), area, rtol=1e-12, atol=1e-12)
    assert set(np.unique(T).tolist()) == set(range(len(P)))  # every point used
    H = directed_edges(T)
    fwd, rev = along_polygon(H[:, 0], H[:, 1], nb)
    # every polygon edge once, in its own direction (the inside on its left)
    assert fwd.sum() == nb and rev.sum() == 0
    assert len(np.unique(H[fwd, 0])) == nb
    # every other half-edge has its twin: the triangles meet edge to edge,
    # and with the area above they cover the polygon exactly once
    n = len(P)
    key = H[:, 0] * n + H[:, 1]
    assert len(np.unique(key)) == len(key)
    inner = ~fwd
    assert np.isin(H[inner, 1] * n + H[inner, 0], key).all()
    # empty circle, locally: the two angles opposite an unconstrained edge
    # add up to at most pi
    m = len(T)
    face, corner = np.tile(np.arange(m), 3), np.repeat(np.arange(3), m)
    opp = T[face, (corner + 2) % 3]
    order = np.argsort(key)
    e = np.flatnonzero(inner & (H[:, 0] < H[:, 1]))
    twin = order[np.searchsorted(key[order], H[e, 1] * n + H[e, 0])]
    i, j, k, l = H[e, 0], H[e, 1], opp[e], opp[twin]

    def angle(k):
        u, w = P[i] - P[k], P[j] - P[k]
        c = np.einsum("ij,ij->i", u, w)
        s = np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0])
        return np.arctan2(s, c)

    assert (angle(k) + angle(l) <= np.pi + 1e-9).all()


def _comb(teeth=5, seed=1):
    """A comb: long polygon edges with points just inside them, which the
    plain Delaunay triangulation connects across the polygon."""
    top = np.column_stack([np.repeat(np.arange(2 * teeth) * 0.1, 2),
                           np.tile([0.2, 1.0, 1.0, 0.2], teeth)])
    poly = np.vstack([[[0.0, 0.0], [1.0, 0.0]], top[::-1]])  # counter-clockwise
    rng = np.random.default_rng(seed)
    k = rng.integers(0, teeth, 200)
    inner = np.vstack([
        # hugging the teeth's left sides, 0.002 inside
        np.column_stack([0.2 * k + 0.002, 0.2 + 0.8 * rng.random(200)]),
        np.column_stack([0.01 + 0.88 * rng.random(100),
                         0.01 + 0.18 * rng.random(100)]),
    ])
    return poly, inner


def test_the_comb_keeps_its_edges():
    poly, inner = _comb()
    area = _polygon_area(poly)
    assert np.isclose(area, 0.2 - 0.01 + 5 * 0.1 * 0.8)
    P = np.vstack([poly, inner])
    T, recovered = constrained_delaunay(P, len(poly))
    assert recovered > 0  # the test does exercise the segment insertion
    _assert_cdt(P, len(poly), T, area)


def test_inputs_are_not_modified():
    poly, inner = _comb()
    P = np.vstack([poly, inner])
    copy = P.copy()
    constrained_delaunay(P, len(poly))
    assert np.array_equal(P, copy)


@pytest.mark.parametrize("seed", range(8))
def test_random_star_polygons(seed):
    rng = np.random.default_rng(seed)
    k = int(rng.integers(5, 40))
    t = np.sort(rng.uniform(0, 2 * np.pi, k))
    r = rng.uniform(0.3, 1.0, k)
    poly = np.column_stack([r * np.cos(t), r * np.sin(t)])
    Q = rng.uniform(-1, 1, (400, 2))
    Q = Q[_inside_polygon(poly, Q)]
    # keep the points off the polygon edges (as a chart's band does)
    a, b = poly, np.roll(poly, -1, axis=0)
    d = b - a
    s = np.clip(np.einsum("qkj,kj->qk", Q[:, None] - a, d) / (d * d).sum(1), 0, 1)
    dist = np.linalg.norm(Q[:, None] - (a + s[..., None] * d), axis=2).min(axis=1)
    Q = Q[dist > 1e-3]
    P = np.vstack([poly, Q])
    T, _ = constrained_delaunay(P, k)
    _assert_cdt(P, k, T, _polygon_area(poly))


def test_a_convex_polygon_gives_the_delaunay_triangulation():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 2 * np.pi, 24, endpoint=False)
    poly = np.column_stack([np.cos(t), np.sin(t)])
    rad, ang = np.sqrt(rng.uniform(0, 0.8, 150)), rng.uniform(0, 2 * np.pi, 150)
    P = np.vstack([poly, np.column_stack([rad * np.cos(ang), rad * np.sin(ang)])])
    T, recovered = constrained_delaunay(P, len(poly))
    assert recovered == 0  # the edges of a convex hull are Delaunay edges
    ref = Delaunay(P).simplices
    assert {frozenset(x) for x in T.tolist()} == {frozenset(x) for x in ref.tolist()}
    _assert_cdt(P, len(poly), T, _polygon_area(poly))


def test_along_polygon():
    u = np.array([0, 1, 2, 3, 0, 5])
    v = np.array([1, 0, 3, 0, 2, 6])
    fwd, rev = along_polygon(u, v, 4)
    assert fwd.tolist() == [True, False, True, True, False, False]
    assert rev.tolist() == [False, True, False, False, False, False]


def test_errors():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    centre = np.array([[0.5, 0.5]])
    with pytest.raises(errors.MeshError, match="must be counter-clockwise"):
        constrained_delaunay(np.vstack([square[::-1], centre]), 4)
    with pytest.raises(errors.ArrayShapeError, match=r"P must have shape \(n, 2\)"):
        constrained_delaunay(np.zeros((5, 3)), 4)
    with pytest.raises(errors.ArrayShapeError, match="could not convert"):
        constrained_delaunay([[0.0, 1.0], [2.0]], 2)
    for nb in (2, 6, 4.0, True):
        with pytest.raises(errors.ArrayShapeError, match=r"n_boundary must be .* 3\.\.5"):
            constrained_delaunay(np.vstack([square, centre]), nb)
    bad = np.vstack([square, centre, [[np.nan, 0.2]]])
    with pytest.raises(errors.NonFiniteError, match="first at rows 5") as info:
        constrained_delaunay(bad, 4)
    assert info.value.indices.tolist() == [5]
    with pytest.raises(errors.MeshError, match="2 points lie outside the polygon, "
                       "first at rows 5, 6"):
        constrained_delaunay(np.vstack([square, centre, [[2.0, 0.5], [0.5, -1]]]), 4)
    with pytest.raises(errors.MethodError, match="coincident points"):
        constrained_delaunay(np.vstack([square, centre, centre]), 4)
    with pytest.raises(errors.MethodError, match="lies on the polygon edge 0-1"):
        constrained_delaunay(np.vstack([square, centre, [[0.5, 0.0]]]), 4)
    # a figure of eight (more area in one loop): the polygon crosses itself
    eight = np.array([[0.0, 0.0], [2.0, 2.0], [2.0, 0.0], [0.0, 2.0], [-1, 1.5],
                      [-1, 0.5]])
    with pytest.raises(errors.MethodError, match="constrained_delaunay"):
        constrained_delaunay(np.vstack([eight, [[-0.5, 1.0]]]), 6)
