"""Tests of spherical.mobius: stereographic projection and Möbius centring."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.sphere.metrics import face_orientation
from spherical.sphere.mobius import (
    inverse_stereographic,
    mobius_center,
    mobius_normalize,
    mobius_transform,
    stereographic,
)


@pytest.fixture(scope="module")
def ico():
    m = trimesh.creation.icosphere(3)
    return np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)


def _random_unit(k, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(k, 3))
    return X / np.linalg.norm(X, axis=1)[:, None]


def test_stereographic_round_trip():
    S = _random_unit(500)
    z = stereographic(S)
    assert np.allclose(inverse_stereographic(z), S, atol=1e-12)
    # the southern hemisphere is exactly the unit disc
    south = S[:, 2] < 0
    assert np.all(np.linalg.norm(z[south], axis=1) < 1)
    assert np.all(np.linalg.norm(z[~south], axis=1) >= 1)


def test_stereographic_near_the_north_pole_keeps_precision():
    eps = 1e-9
    S = np.array([[eps, 0.0, np.sqrt(1 - eps**2)]])
    z = stereographic(S)
    # exact value: 1 / tan(theta / 2) with sin(theta) = eps -> about 2 / eps
    assert np.isclose(z[0, 0], 2.0 / eps, rtol=1e-9)
    assert np.allclose(inverse_stereographic(z), S, atol=1e-15)


def test_poles_and_infinity():
    z = stereographic(np.array([[0.0, 0, 1], [0, 0, -1]]))
    assert np.all(np.isinf(z[0])) and np.allclose(z[1], 0)
    S = inverse_stereographic(np.array([[np.inf, 0.0], [0.0, 0.0], [1e200, 0.0]]))
    assert np.allclose(S, [[0, 0, 1], [0, 0, -1], [0, 0, 1]])


def test_inverse_stereographic_is_unit_and_conformal():
    rng = np.random.default_rng(1)
    z = rng.normal(size=(200, 2)) * 3
    S = inverse_stereographic(z)
    assert np.allclose(np.linalg.norm(S, axis=1), 1)
    # conformal: a small square maps to a square (equal stretch both ways)
    h = 1e-6
    p = np.array([[0.7, -0.4]])
    d1 = inverse_stereographic(p + [h, 0]) - inverse_stereographic(p)
    d2 = inverse_stereographic(p + [0, h]) - inverse_stereographic(p)
    assert np.isclose(np.linalg.norm(d1), np.linalg.norm(d2), rtol=1e-5)
    assert abs(d1 @ d2.T) < 1e-6 * np.linalg.norm(d1) ** 2


def test_mobius_transform_unit_inverse_and_identity():
    S = _random_unit(300, seed=2)
    a = np.array([0.3, -0.5, 0.2])
    T = mobius_transform(S, a)
    assert np.allclose(np.linalg.norm(T, axis=1), 1)
    assert np.allclose(mobius_transform(T, -a), S, atol=1e-12)
    assert np.allclose(mobius_transform(S, [0, 0, 0]), S)
    # points gather on the far side: the mean moves against a
    assert (T.mean(axis=0) @ a) < (S.mean(axis=0) @ a)


def test_mobius_transform_keeps_orientation(ico):
    V, F = ico
    T = mobius_transform(V, [0.5, 0.2, -0.3])
    det, h, _ = face_orientation(T, F)
    assert np.all(det > 0)


def test_normalize_centres_a_translated_sphere(ico):
    V, F = ico
    S = mobius_transform(V, [0.0, 0.6, 0.5])
    c0 = np.linalg.norm(S.mean(axis=0))
    assert c0 > 0.3
    T = mobius_normalize(S, F, weights=np.ones(len(S)))
    # the building block with the same (vertex) masses does the same steps
    T2, info = mobius_center(S, np.full(len(S), 1.0 / len(S)))
    np.testing.assert_allclose(T, T2, atol=1e-14)
    assert np.linalg.norm(T.mean(axis=0)) < 1e-10
    assert info.iterations < 15
    assert np.isclose(info.initial_center_norm, c0)
    det, _, _ = face_orientation(T, F)
    assert np.all(det > 0)
    # the centred map is the sphere itself up to a rotation: its face areas
    # are those of the icosphere, so the orientation determinants match
    d_ref, _, _ = face_orientation(V, F)
    assert np.allclose(np.sort(det), np.sort(d_ref), rtol=1e-6)


def test_normalize_with_face_masses(ico):
    V, F = ico
    rng = np.random.default_rng(3)
    w = rng.random(len(F)) + 0.1
    S = mobius_transform(V, [0.4, 0.0, 0.0])
    T = mobius_normalize(S, F, weights=w)
    m = np.zeros(len(V))
    for c in range(3):
        m += np.bincount(F[:, c], weights=w / 3, minlength=len(V))
    assert np.linalg.norm(m @ T) / m.sum() < 1e-8


def test_normalize_keeps_a_corpus_map_flip_free(corpus):
    from spherical.maps.tutte import tutte_map
    from spherical.mesh.io import read_mesh

    V, F = read_mesh(corpus("good/decimated-knight.off"))
    r = tutte_map(V, F, normalize=False)
    assert r.ok
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    S = mobius_transform(r.S, [0.2, -0.3, 0.1])
    T = mobius_normalize(S, F, weights=area)
    m = np.zeros(len(V))
    for c in range(3):
        m += np.bincount(F[:, c], weights=area / 3, minlength=len(V))
    assert np.linalg.norm(m @ T) / m.sum() < 1e-8
    det, h, _ = face_orientation(T, F)
    assert np.all(det > 0)


def test_errors(ico):
    V, F = ico
    with pytest.raises(errors.MeshError, match="unit vectors"):
        stereographic(2 * V)
    with pytest.raises(errors.ArrayShapeError, match=r"\(n, 3\)"):
        stereographic(V[:, :2])
    with pytest.raises(errors.NonFiniteError, match="non-finite"):
        mobius_transform(np.array([[np.nan, 0, 0]]), [0, 0, 0])
    with pytest.raises(errors.ArrayShapeError, match=r"\(n, 2\)"):
        inverse_stereographic(V)
    with pytest.raises(errors.NonFiniteError, match="NaN"):
        inverse_stereographic(np.array([[np.nan, 0.0]]))
    with pytest.raises(errors.MeshError, match="inside the unit ball"):
        mobius_transform(V, [1.0, 0, 0])
    with pytest.raises(errors.ArrayShapeError, match="3-vector"):
        mobius_transform(V, [0.1, 0])
    with pytest.raises(errors.ArrayShapeError, match="one entry per face"):
        mobius_normalize(V, F, weights=np.ones(7))
    with pytest.raises(errors.MeshError, match="non-negative"):
        mobius_normalize(V, F, weights=-np.ones(len(F)))
    with pytest.raises(errors.MeshError, match="sum to zero"):
        mobius_normalize(V, F, weights=np.zeros(len(F)))
    with pytest.raises(errors.FaceIndexError, match="index"):
        mobius_normalize(V, F + len(V))
    with pytest.raises(errors.ArrayShapeError, match="integer"):
        mobius_normalize(V, F.astype(float))


def test_mass_on_one_point_cannot_be_centred(ico):
    V, F = ico
    w = np.zeros(len(V))
    w[0] = 1.0
    with pytest.raises(errors.MethodError, match="centre of mass"):
        mobius_normalize(V, F, weights=w)
