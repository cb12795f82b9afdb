"""Tests of spherical.icosphere: counts, topology, orientation, geometry, errors."""

from __future__ import annotations

import doctest
import importlib

import numpy as np
import pytest
from scipy.spatial import cKDTree

icosphere_module = importlib.import_module("spherical.mesh.icosphere")
from spherical.mesh.icosphere import BASES, MAX_SUBDIVISIONS, icosphere
from spherical.mesh.validate import mesh_info, validate_mesh

# faces of each base solid, and its vertex and edge counts
BASE_COUNTS = {"tetrahedron": (4, 6, 4), "octahedron": (6, 12, 8),
               "icosahedron": (12, 30, 20)}
LEVELS = [0, 1, 2, 3]


def expected_counts(base, k):
    n0, e0, f0 = BASE_COUNTS[base]
    n = n0 + e0 * (4**k - 1) // 3
    # the same count from Euler's formula
    assert n == 2 + (f0 // 2) * 4**k
    return n, e0 * 4**k, f0 * 4**k


def triple_products(V, F):
    """det[a, b, c] of every face, written out by coordinates."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return (
        a[:, 0] * (b[:, 1] * c[:, 2] - b[:, 2] * c[:, 1])
        - a[:, 1] * (b[:, 0] * c[:, 2] - b[:, 2] * c[:, 0])
        + a[:, 2] * (b[:, 0] * c[:, 1] - b[:, 1] * c[:, 0])
    )


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("k", LEVELS)
def test_closed_manifold_genus0_outward(base, k):
    V, F = icosphere(k, base=base)
    assert V.dtype == np.float64 and F.dtype == np.int64
    assert V.ndim == 2 and V.shape[1] == 3 and F.ndim == 2 and F.shape[1] == 3
    check = validate_mesh(V, F)
    assert check.orientation == 1
    assert check.warnings == []
    n, e, m = expected_counts(base, k)
    assert (len(V), check.n_edges, len(F)) == (n, e, m)
    info = mesh_info(V, F)
    assert info["closed"] and info["manifold"] and info["components"] == 1
    assert info["genus"] == 0 and info["euler"] == 2
    assert info["orientation"] == "outward"


@pytest.mark.parametrize("base", BASES)
@pytest.mark.parametrize("k", LEVELS + [4])
def test_geometry(base, k):
    V, F = icosphere(k, base=base)
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), 1.0, rtol=0, atol=1e-12)
    # every face outward: det[a, b, c] > 0 (the centre is inside every face cone)
    det = triple_products(V, F)
    assert det.min() > 0
    # no degenerate face
    area = 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1
    )
    assert area.min() > 0
    # no two vertices at the same place: nearest distinct vertex is far away
    d, _ = cKDTree(V).query(V, k=2)
    assert d[:, 1].min() > 1e-3
    # no index is used twice in a face, every vertex is used
    assert np.all(F[:, 0] != F[:, 1]) and np.all(F[:, 1] != F[:, 2])
    assert np.all(F[:, 2] != F[:, 0])
    assert np.array_equal(np.unique(F), np.arange(len(V)))


@pytest.mark.parametrize("k", [0, 1, 2, 3, 4, 5])
@pytest.mark.parametrize("base", BASES)
def test_count_formulas(base, k):
    V, F = icosphere(k, base=base)
    n0, e0, f0 = BASE_COUNTS[base]
    assert len(F) == f0 * 4**k
    assert len(V) == 2 + (f0 // 2) * 4**k
    assert len(V) == n0 + e0 * (4**k - 1) // 3


@pytest.mark.parametrize("k", [0, 1, 2, 3, 4])
def test_counts_and_positions_match_trimesh(k):
    trimesh = pytest.importorskip("trimesh")
    T = trimesh.creation.icosphere(subdivisions=k)
    V, F = icosphere(k)
    assert len(V) == len(T.vertices)
    assert len(F) == len(T.faces)
    # the same points (in another order): a bijective nearest-neighbour match
    d, idx = cKDTree(np.asarray(T.vertices)).query(V)
    assert d.max() < 1e-12
    assert len(np.unique(idx)) == len(V)


def test_subdivision_nests_previous_level():
    # the vertices of level k are the first vertices of level k + 1
    for base in BASES:
        V1, F1 = icosphere(2, base=base)
        V2, F2 = icosphere(3, base=base)
        np.testing.assert_array_equal(V2[: len(V1)], V1)
        # each child of face f (rows f + t m) contains the parent's corner t
        m = len(F1)
        for t in range(3):
            assert np.array_equal(F2[t * m:(t + 1) * m, t], F1[:, t])


def test_edge_lengths_are_uniform():
    # the per-level renormalisation keeps the edges of an icosphere within a
    # factor 1.3 of each other (1.19 at level 4)
    V, F = icosphere(4)
    L = np.linalg.norm(V[F] - V[np.roll(F, 1, axis=1)], axis=2)
    assert L.max() / L.min() < 1.3


def test_default_is_icosahedron_level_3():
    V, F = icosphere()
    assert (len(V), len(F)) == (642, 1280)
    V2, F2 = icosphere(3, base="icosahedron")
    np.testing.assert_array_equal(V, V2)
    np.testing.assert_array_equal(F, F2)


def test_numpy_integer_accepted():
    V, F = icosphere(np.int64(1), base="tetrahedron")
    assert (len(V), len(F)) == (10, 16)


def test_outputs_are_fresh_arrays():
    V, F = icosphere(0)
    F[0] = (0, 0, 0)
    V[0] = 0.0
    V2, F2 = icosphere(0)
    assert not np.array_equal(F2[0], (0, 0, 0))
    assert np.isclose(np.linalg.norm(V2[0]), 1.0)


@pytest.mark.parametrize(
    "bad, match",
    [
        (-1, r"non-negative integer, found -1"),
        (2.5, r"non-negative integer, found 2.5 of type float"),
        (3.0, r"non-negative integer, found 3.0 of type float"),
        ("3", r"non-negative integer, found '3' of type str"),
        (None, r"non-negative integer, found None"),
        (True, r"found the boolean True"),
        (MAX_SUBDIVISIONS + 1, r"subdivisions=11 is too many.*at most 10"),
    ],
)
def test_bad_subdivisions(bad, match):
    with pytest.raises(ValueError, match=match):
        icosphere(bad)


@pytest.mark.parametrize("bad", ["cube", "Icosahedron", "", None, 3])
def test_bad_base(bad):
    with pytest.raises(ValueError, match=r"unknown base .*choose one of "
                       r"'tetrahedron', 'octahedron', 'icosahedron'"):
        icosphere(1, base=bad)


def test_base_is_keyword_only():
    with pytest.raises(TypeError):
        icosphere(1, "octahedron")


def test_doctests():
    result = doctest.testmod(icosphere_module, optionflags=doctest.ELLIPSIS)
    assert result.attempted > 0
    assert result.failed == 0
