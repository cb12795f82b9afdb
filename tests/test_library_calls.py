"""The routines that call libigl instead of hand-written code give the
hand-written results, and check their arrays first (libigl would crash)."""

import numpy as np
import pytest

import spherical
from cutting import angle_defect
from remesh import triangle_angles
from spherical import errors
from spherical.mesh.geometry import double_areas, igl_arrays


@pytest.fixture
def mesh():
    V, F = spherical.icosphere(3)
    rng = np.random.default_rng(5)
    return V * (1 + 0.3 * rng.random((len(V), 1))), F


def test_double_areas_are_the_cross_products(mesh):
    V, F = mesh
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    ref = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    assert np.allclose(double_areas(V, F), ref, rtol=1e-14, atol=0)
    assert np.allclose(double_areas(V.astype(np.float32), F.astype(np.int32)), ref,
                       rtol=1e-6)
    assert double_areas(V, F[:0]).shape == (0,)


def test_angle_defect_and_triangle_angles_match_the_definitions(mesh):
    V, F = mesh
    ang = np.empty(F.shape)
    for c in range(3):
        p, q, r = V[F[:, c]], V[F[:, (c + 1) % 3]], V[F[:, (c + 2) % 3]]
        u, w = q - p, r - p
        ang[:, c] = np.arctan2(np.linalg.norm(np.cross(u, w), axis=1),
                               np.einsum("ij,ij->i", u, w))
    K = np.full(len(V), 2 * np.pi)
    np.subtract.at(K, F.ravel(), ang.ravel())
    assert np.allclose(angle_defect(V, F), K, atol=1e-12)
    assert angle_defect(V, F).sum() == pytest.approx(4 * np.pi)
    assert np.allclose(triangle_angles(V, F), np.degrees(ang), atol=1e-9)
    # a face with a zero-length edge is a sliver: its smallest angle is 0
    T = triangle_angles(np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]]), [[0, 0, 1]])
    assert np.isfinite(T).all() and T.min() == 0.0


def test_bad_indices_are_refused_before_libigl_sees_them(mesh):
    V, F = mesh
    bad = F.copy()
    bad[3, 1] = len(V)
    for fn in (double_areas, triangle_angles, igl_arrays):
        with pytest.raises(errors.FaceIndexError, match=r"0\.\.%d" % (len(V) - 1)):
            fn(V, bad)
    with pytest.raises(errors.ArrayShapeError, match=r"\(m, 3\)"):
        igl_arrays(V, F[:, :2])
