"""Landmark alignment: rotation, Möbius, warp."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherical import errors
from spherical.maps.parameterize import parameterize
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh
from spherical.pairs.align import (
    MobiusMap,
    align_maps,
    align_mobius,
    align_rotation,
    align_warp,
    landmark_residuals,
)
from spherical.sphere.metrics import flipped_faces
from spherical.sphere.mobius import (
    inverse_stereographic,
    mobius_transform,
    stereographic,
)


def _unit(X):
    return X / np.linalg.norm(X, axis=1)[:, None]


@pytest.fixture(scope="module")
def ico():
    return icosphere(3)


@pytest.fixture(scope="module")
def spot_map():
    from conftest import corpus_path

    return parameterize(read_mesh(corpus_path("good/spot.obj")))


# --- rotation -------------------------------------------------------------------


def test_rotation_recovers_a_rotation(ico):
    S, _ = ico
    Q = Rotation.from_rotvec([0.4, -1.2, 2.0]).as_matrix()
    perm = np.random.default_rng(0).permutation(len(S))
    SB = (S @ Q.T)[perm]
    inv = np.argsort(perm)
    la = np.array([3, 50, 100, 400])
    R, res = align_rotation(S, SB, la, inv[la])
    assert np.allclose(R, Q, atol=1e-12)
    assert abs(np.linalg.det(R) - 1) < 1e-12
    assert res.shape == (4,) and res.max() < 1e-12


def test_rotation_weights_and_residuals(ico):
    S, _ = ico
    rng = np.random.default_rng(1)
    la = rng.choice(len(S), 6, replace=False)
    T = _unit(S[la] + 0.2 * rng.normal(size=(6, 3)))
    SB = np.vstack([S, T])
    lb = len(S) + np.arange(6)
    R, res = align_rotation(S, SB, la, lb)
    ang = np.arccos(np.clip(np.einsum("ij,ij->i", S[la] @ R.T, T), -1, 1))
    assert np.allclose(res, ang, atol=1e-7)
    # a heavy weight on one pair pulls that residual down
    w = np.ones(6)
    w[0] = 1000.0
    _, res_w = align_rotation(S, SB, la, lb, weights=w)
    assert res_w[0] < res[0]
    assert np.allclose(landmark_residuals(S @ R.T, SB, la, lb), res)


@pytest.mark.parametrize(
    "la, lb, cls, match",
    [
        ([0, 1, 2], [0, 1], errors.ArrayShapeError, "differ in length"),
        ([0], [0], errors.MeshError, "at least 2"),
        ([0, 10**6], [0, 1], errors.FaceIndexError, "outside"),
        ([0, 0], [0, 1], errors.MeshError, "listed twice"),
        ([[0, 1]], [[0, 1]], errors.ArrayShapeError, "1-d array"),
    ],
)
def test_rotation_bad_landmarks(ico, la, lb, cls, match):
    S, _ = ico
    with pytest.raises(cls, match=match):
        align_rotation(S, S, la, lb)


def test_rotation_bad_points_and_weights(ico):
    S, _ = ico
    with pytest.raises(errors.ArrayShapeError, match=r"\(n, 3\)"):
        align_rotation(S[:, :2], S, [0, 1], [0, 1])
    bad = S.copy()
    bad[5] = np.nan
    with pytest.raises(errors.NonFiniteError, match="non-finite"):
        align_rotation(bad, S, [0, 1], [0, 1])
    with pytest.raises(errors.MeshError, match="weights"):
        align_rotation(S, S, [0, 1, 2], [0, 1, 2], weights=[1, -1, 1])
    with pytest.raises(errors.MeshError, match="positive weight"):
        align_rotation(S, S, [0, 1, 2], [0, 1, 2], weights=[1, 0, 0])


# --- Möbius ---------------------------------------------------------------------


def test_mobius_three_points_exact(ico):
    S, F = ico
    T = mobius_transform(S, [0.5, -0.3, 0.4]) @ Rotation.random(
        random_state=2).as_matrix().T
    rng = np.random.default_rng(3)
    for _ in range(5):
        la = rng.choice(len(S), 3, replace=False)
        mob, res = align_mobius(S, T, la, la)
        assert res.max() < 1e-9
        # 3 pairs fix a Möbius map: it is the one T came from
        assert np.abs(mob.apply(S) - T).max() < 1e-8


def test_mobius_through_the_poles():
    # landmarks on and next to both projection poles
    S = np.array([[0, 0, 1.0], [0, 0, -1.0], [1, 0, 0], [0, 1e-9, 1.0]])
    S = _unit(S)
    T = _unit(np.array([[1.0, 0, 0], [0, 0, 1.0], [0, 0, -1.0], [0.3, 0.4, 0.5]]))
    mob, res = align_mobius(S, T, [0, 1, 2], [0, 1, 2])
    assert res.max() < 1e-9
    mob, res = align_mobius(S, T, [3, 1, 2], [3, 1, 2])
    assert res.max() < 1e-9


def test_mobius_least_squares_recovers_exact_map(ico):
    S, _ = ico
    T = mobius_transform(S, [-0.2, 0.6, 0.1]) @ Rotation.random(
        random_state=4).as_matrix().T
    la = np.random.default_rng(5).choice(len(S), 9, replace=False)
    mob, res = align_mobius(S, T, la, la)
    assert res.max() < 1e-8
    assert np.abs(mob.apply(S) - T).max() < 1e-7


def test_mobius_least_squares_beats_rotation(ico):
    S, _ = ico
    rng = np.random.default_rng(6)
    la = rng.choice(len(S), 8, replace=False)
    T = _unit(mobius_transform(S, [0.3, 0.3, 0.0])[la] + 0.02 * rng.normal(size=(8, 3)))
    SB = np.vstack([S, T])
    lb = len(S) + np.arange(8)
    _, res_m = align_mobius(S, SB, la, lb)
    _, res_r = align_rotation(S, SB, la, lb)
    assert np.sum(res_m**2) < np.sum(res_r**2)


def test_mobius_map_agrees_with_stereographic(ico):
    S, _ = ico
    la = np.array([0, 7, 33, 90])
    T = mobius_transform(S, [0.1, 0.2, -0.3])
    mob, _ = align_mobius(S, T, la, la)
    (a, b), (c, d) = mob.matrix
    assert abs(a * d - b * c - 1) < 1e-12
    X = S[S[:, 2] < 0.9]  # away from the north pole, where z is finite
    z = stereographic(X)
    w = z[:, 0] + 1j * z[:, 1]
    w = (a * w + b) / (c * w + d)
    ref = inverse_stereographic(np.stack([w.real, w.imag], axis=1))
    assert np.abs(mob.apply(X) - ref).max() < 1e-9
    # inverse and composition
    assert np.abs(mob.inverse().apply(mob.apply(S)) - S).max() < 1e-10
    R = Rotation.from_rotvec([0.1, 0.7, -0.2]).as_matrix()
    rot = MobiusMap.from_rotation(R)
    assert np.abs(rot.apply(S) - S @ R.T).max() < 1e-12
    assert np.abs((rot @ mob).apply(S) - rot.apply(mob.apply(S))).max() < 1e-10


def test_mobius_errors(ico):
    S, _ = ico
    with pytest.raises(errors.MeshError, match="at least 3"):
        align_mobius(S, S, [0, 1], [0, 1])
    SB = np.vstack([S, S[:1]])
    with pytest.raises(errors.MeshError, match="same point"):
        align_mobius(S, SB, [0, 1, 2], [0, len(S), 2])


# --- warp -----------------------------------------------------------------------


def test_warp_many_landmarks_stays_bijective(spot_map):
    m = spot_map
    rng = np.random.default_rng(7)
    la = rng.choice(len(m.S), 12, replace=False)
    # targets: the landmarks displaced by about 0.15 rad in random directions
    from spherical.pairs.align import _exp

    T = _exp(m.S[la], 0.15 * rng.normal(size=(12, 3)))
    SB = np.vstack([m.S, T])
    lb = len(m.S) + np.arange(12)
    w = align_warp(m.S, m.F, SB, la, lb)
    assert w.residuals.shape == (12,)
    assert w.flips == 0
    assert len(flipped_faces(w.S, m.F)) == 0
    assert np.allclose(np.linalg.norm(w.S, axis=1), 1.0)
    assert w.residuals.mean() < 0.5 * w.initial_residuals.mean()
    assert w.residuals.max() <= w.initial_residuals.max()
    assert np.allclose(landmark_residuals(w.S, SB, la, lb), w.residuals)


def test_warp_reaches_targets_on_a_fine_sphere(ico):
    S, F = ico
    la = np.arange(0, 640, 40)  # 16 landmarks
    rng = np.random.default_rng(8)
    from spherical.pairs.align import _exp

    T = _exp(S[la], 0.05 * rng.normal(size=(len(la), 3)))
    SB = np.vstack([S, T])
    lb = len(S) + np.arange(len(la))
    w = align_warp(S, F, SB, la, lb)
    assert w.flips == 0 and len(flipped_faces(w.S, F)) == 0
    assert w.residuals.max() < 1e-9


def test_warp_inward_winding(ico):
    S, F = ico
    la = np.arange(0, 640, 64)
    T = Rotation.from_rotvec([0, 0, 0.05]).apply(S[la])
    SB = np.vstack([S, T])
    lb = len(S) + np.arange(len(la))
    w = align_warp(S, F[:, ::-1], SB, la, lb, orientation=-1)
    assert w.flips == 0
    assert len(flipped_faces(w.S, F[:, ::-1], orientation=-1)) == 0
    assert w.residuals.max() < 1e-9


def test_warp_errors(ico):
    S, F = ico
    with pytest.raises(errors.MeshError, match="init must be"):
        align_warp(S, F, S, [0, 1, 2], [0, 1, 2], init="affine")
    with pytest.raises(errors.MeshError, match="bijective start"):
        align_warp(S, F[:, ::-1], S, [0, 1, 2], [0, 1, 2])
    with pytest.raises(errors.MeshError, match="sigma"):
        align_warp(S, F, S, [0, 1, 2], [0, 1, 2], sigma=-1.0)


# --- by name --------------------------------------------------------------------


@pytest.mark.parametrize("method", ["none", "rotation", "mobius", "warp"])
def test_align_by_name(ico, method):
    S, F = ico
    Q = Rotation.from_rotvec([0.3, 0.2, 0.1]).as_matrix()
    SB = S @ Q.T
    la = np.array([0, 20, 70, 300, 500])
    al = align_maps(S, F, SB, la, la, method=method)
    assert al.method == method and al.flips == 0
    assert al.report["landmarks"] == 5
    if method == "none":
        assert np.allclose(al.S, S, atol=1e-15)
        assert al.residuals.max() > 0.1
    else:
        assert al.residuals.max() < 1e-9
        assert np.abs(al.S - SB).max() < 1e-8


def test_align_errors(ico):
    S, F = ico
    with pytest.raises(errors.MeshError, match="unknown alignment"):
        align_maps(S, F, S, [0, 1], [0, 1], method="affine")
    with pytest.raises(errors.MeshError, match="needs landmark pairs"):
        align_maps(S, F, S, method="rotation")
    with pytest.raises(errors.MeshError, match="both meshes"):
        align_maps(S, F, S, [0, 1], None)


def test_warp_init_auto_falls_back_when_mobius_flips():
    # a coarse icosphere and a strongly expanding Möbius map: the exact
    # Möbius fit flips chordal triangles, so "auto" starts from the rotation
    S, F = icosphere(1)
    T = mobius_transform(S, [0.1, 0.2, 0.9])
    assert len(flipped_faces(T, F)) > 0
    la = np.arange(0, 42, 4)
    w = align_warp(S, F, T, la, la, init="auto")
    assert w.init == "rotation" and w.flips == 0
    assert len(flipped_faces(w.S, F)) == 0
    assert w.residuals.max() < w.initial_residuals.max()
    with pytest.raises(errors.MeshError, match="flipped faces after the mobius"):
        align_warp(S, F, T, la, la, init="mobius")
    with pytest.raises(errors.MeshError, match="at least 3"):
        align_warp(S, F, T, la[:2], la[:2], init="mobius")
    # a mild Möbius map flips nothing: "auto" uses it and matches exactly
    T = mobius_transform(S, [0.0, 0.0, 0.3])
    w = align_warp(S, F, T, la, la, init="auto")
    assert w.init == "mobius" and w.residuals.max() < 1e-9 and w.flips == 0
