"""Tests of spherical.uv_sphere: counts, topology, orientation, geometry, errors."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest
from scipy.spatial import cKDTree

uv_sphere_module = importlib.import_module("spherical.mesh.uv_sphere")
from spherical.mesh.uv_sphere import uv_sphere
from spherical.mesh.validate import mesh_info, validate_mesh

SIZES = [(2, 3), (2, 7), (3, 3), (3, 4), (4, 6), (5, 11), (16, 32), (9, 40)]


def triple_products(V, F):
    """det[a, b, c] of every face, written out by coordinates."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return (
        a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
        - a[:, 1] * (b[:, 0] * c[:, 2] - b[:, 2] * c[:, 0])
        + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    )


@pytest.mark.parametrize("rows, cols", SIZES)
def test_closed_manifold_genus0_outward(rows, cols):
    V, F = uv_sphere(rows, cols)
    assert V.dtype == np.float64 and F.dtype == np.int64
    assert V.shape == ((rows - 1) * cols + 2, 3)
    assert F.shape == (2 * cols * (rows - 1), 3)
    check = validate_mesh(V, F)
    assert check.orientation == 1
    assert check.warnings == []
    assert check.n_edges == 3 * cols * (rows - 1)
    info = mesh_info(V, F)
    assert info["closed"] and info["manifold"] and info["components"] == 1
    assert info["genus"] == 0 and info["euler"] == 2
    assert info["degenerate_faces"] == 0 and info["zero_area_faces"] == 0


@pytest.mark.parametrize("rows, cols", SIZES)
def test_geometry(rows, cols):
    V, F = uv_sphere(rows, cols)
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), 1.0, rtol=0, atol=1e-12)
    assert triple_products(V, F).min() > 0
    area = 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1
    )
    assert area.min() > 0
    # no duplicate positions: the nearest other vertex is far away
    d, _ = cKDTree(V).query(V, k=2)
    assert d[:, 1].min() > 1e-3
    # no index repeated within a face, every vertex used
    assert np.all(np.sort(F, axis=1)[:, :2] != np.sort(F, axis=1)[:, 1:])
    assert np.array_equal(np.unique(F), np.arange(len(V)))


@pytest.mark.parametrize("rows, cols", [(2, 3), (4, 6), (7, 9)])
def test_layout_poles_and_rings(rows, cols):
    V, F = uv_sphere(rows, cols)
    # exactly one vertex at each pole: first and last
    np.testing.assert_array_equal(V[0], [0.0, 0.0, 1.0])
    np.testing.assert_array_equal(V[-1], [0.0, 0.0, -1.0])
    assert np.sum(np.isclose(np.abs(V[:, 2]), 1.0)) == 2
    # rings: equal polar-angle spacing, cols vertices each, equal longitude steps
    ring_z = V[1:-1, 2].reshape(rows - 1, cols)
    theta = np.arccos(ring_z)
    np.testing.assert_allclose(theta, np.pi * np.arange(1, rows)[:, None] / rows
                               * np.ones(cols), atol=1e-12)
    lon = np.arctan2(V[1:-1, 1], V[1:-1, 0]).reshape(rows - 1, cols)
    step = np.mod(np.diff(lon, axis=1), 2 * np.pi)
    np.testing.assert_allclose(step, 2 * np.pi / cols, atol=1e-12)
    # the poles have valence cols: pole caps are fans
    assert np.sum(np.any(F == 0, axis=1)) == cols
    assert np.sum(np.any(F == len(V) - 1, axis=1)) == cols


def test_symmetric_about_equator():
    # reflecting z -> -z maps the vertex set onto itself
    V, _ = uv_sphere(6, 8)
    W = V * [1.0, 1.0, -1.0]
    key = lambda X: np.round(X, 9)[np.lexsort(np.round(X, 9).T)]  # noqa: E731
    np.testing.assert_allclose(key(V), key(W), atol=1e-9)


def test_area_converges_to_sphere():
    # the inscribed polyhedron's area approaches 4 pi from below
    def total_area(rows, cols):
        V, F = uv_sphere(rows, cols)
        return 0.5 * np.linalg.norm(
            np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1
        ).sum()

    a1, a2 = total_area(8, 16), total_area(32, 64)
    assert a1 < a2 < 4 * np.pi
    # second order: a grid 4 times finer has an error about 16 times smaller
    assert 4 * np.pi - a2 < (4 * np.pi - a1) / 12
    assert 4 * np.pi - a2 < 0.03


def test_defaults():
    V, F = uv_sphere()
    assert (len(V), len(F)) == (15 * 32 + 2, 2 * 32 * 15)
    V2, F2 = uv_sphere(rows=16, cols=32)
    np.testing.assert_array_equal(V, V2)
    np.testing.assert_array_equal(F, F2)


def test_numpy_integers_accepted():
    V, F = uv_sphere(np.int32(3), np.int64(5))
    assert (len(V), len(F)) == (12, 20)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"rows": 1}, r"rows must be an integer >= 2 .*found 1"),
        ({"rows": 0}, r"rows must be an integer >= 2 .*found 0"),
        ({"cols": 2}, r"cols must be an integer >= 3 .*found 2"),
        ({"cols": -4}, r"cols must be an integer >= 3 .*found -4"),
        ({"rows": 4.0}, r"rows must be an integer .*found 4.0 of type float"),
        ({"cols": "8"}, r"cols must be an integer .*found '8' of type str"),
        ({"rows": None}, r"rows must be an integer .*found None"),
        ({"cols": True}, r"cols must be an integer .*found the boolean True"),
    ],
)
def test_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        uv_sphere(**kwargs)


def test_doctests():
    result = doctest.testmod(uv_sphere_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
