"""Tests of spherical.metrics: analytic maps, flips, collapse, solid angles, errors."""

from __future__ import annotations

import json

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import (
    Distortion,
    collapsed_faces,
    distortion,
    distortion_summary,
    face_jacobians,
    flipped_faces,
    singular_values,
    solid_angles,
)

FIELDS = [
    "area3d", "area_sphere", "s1", "s2", "det", "conformal", "log_area_ratio",
    "area_symmetric", "isometric", "stretch_l2", "stretch_linf", "flipped",
    "collapsed", "degenerate",
]


# --------------------------------------------------------------------------
# meshes built here
# --------------------------------------------------------------------------


def _icosphere(subdivisions=2):
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    V = np.asarray(m.vertices, dtype=np.float64)
    F = np.asarray(m.faces, dtype=np.int64)
    V = V / np.linalg.norm(V, axis=1)[:, None]
    # the tests rely on outward winding: check it, independently of the module
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()
    return V, F


def _random_rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _plane_pair(A, shift=(0.0, 0.0)):
    """A 3D triangle in z = 0 and its image by the 2x2 matrix A in z = 1.

    The target plane z = 1 has outward normal +z, like the source, so the
    Jacobian in the module's frames is A up to rotations of the two planes.
    """
    T = np.array([[0.0, 0.0], [2.0, 0.0], [0.5, 1.0]]) + np.asarray(shift)
    V = np.c_[T, np.zeros(3)]
    S = np.c_[T @ np.asarray(A, dtype=float).T, np.ones(3)]
    return V, S


def _two_faces():
    """Face 0: diag(3, 0.5), 3D area 1; face 1: 0.5 * identity, 3D area 4."""
    T = np.array([[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]])
    V = np.vstack([np.c_[T, np.zeros(3)], np.c_[2 * T + 5, np.zeros(3)]])
    S = np.vstack([
        np.c_[T * [3.0, 0.5], np.ones(3)],
        np.c_[T + [-3.0, 2.0], np.ones(3)],
    ])
    F = np.array([[0, 1, 2], [3, 4, 5]])
    return V, F, S


def _bumpy(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    C = V - V.mean(axis=0)
    S = C / np.linalg.norm(C, axis=1)[:, None]
    return V, F, S


def _plain(x):
    """True when x holds only plain Python ints, floats, None and dicts."""
    if isinstance(x, dict):
        return all(isinstance(k, str) and _plain(v) for k, v in x.items())
    return x is None or type(x) in (int, float)


# --------------------------------------------------------------------------
# identity-like and scaled maps
# --------------------------------------------------------------------------


def test_identity_map_of_icosphere():
    V, F = _icosphere(2)
    d = distortion(V, F, V)
    assert isinstance(d, Distortion)
    for name in FIELDS:
        assert getattr(d, name).shape == (len(F),)
    np.testing.assert_allclose(d.conformal, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.log_area_ratio, 0.0, atol=1e-12)
    np.testing.assert_allclose(d.det, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.s1, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.s2, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.isometric, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.stretch_l2, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.area_symmetric, 1.0, atol=1e-12)
    assert d.scale == pytest.approx(1.0, abs=1e-14)
    assert not d.flipped.any() and not d.collapsed.any()
    assert len(flipped_faces(V, F)) == 0
    s = distortion_summary(V, F, V)
    assert s["flipped"] == 0 and s["collapsed"] == 0 and s["degenerate"] == 0
    # the spherical triangles of the vertices tile the sphere exactly
    assert s["degree"] == pytest.approx(1.0, abs=1e-12)
    assert abs(s["overlap"]) < 1e-12
    assert s["stretch_l2"] == pytest.approx(1.0, abs=1e-12)
    assert s["max_area_ratio"] == pytest.approx(1.0, abs=1e-12)


def test_uniform_scaling_is_isometric_after_normalisation():
    V, F = _icosphere(2)
    sv = singular_values(3.0 * V, F, V)
    np.testing.assert_allclose(sv, 1.0 / 3.0, rtol=1e-12)
    J = face_jacobians(3.0 * V, F, V)
    assert J.shape == (len(F), 2, 2) and J.dtype == np.float64
    np.testing.assert_allclose(J, np.broadcast_to(np.eye(2) / 3, J.shape), atol=1e-12)
    d = distortion(3.0 * V, F, V)
    assert d.scale == pytest.approx(1.0 / 3.0, rel=1e-12)
    np.testing.assert_allclose(d.isometric, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.det, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.stretch_linf, 1.0, atol=1e-12)
    np.testing.assert_allclose(d.area3d, 9.0 * d.area_sphere, rtol=1e-12)
    s = distortion_summary(3.0 * V, F, V)
    for key in ("conformal", "isometric", "area_symmetric"):
        assert s[key]["max"] == pytest.approx(1.0, abs=1e-12)
    assert s["abs_log_area_ratio"]["max"] == pytest.approx(0.0, abs=1e-12)


def test_rigid_motions_and_scale_change_nothing():
    V, F = _icosphere(1)
    rng = np.random.default_rng(3)
    V3 = V * (1.0 + 0.2 * rng.random((len(V), 1))) + 0.05 * rng.standard_normal(V.shape)
    R1, R2 = _random_rotation(1), _random_rotation(2)
    a = distortion(V3, F, V)
    b = distortion(7.0 * V3 @ R1.T + [1.0, -2.0, 3.0], F, V @ R2.T)
    for name in FIELDS[2:]:
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-9,
                                   atol=1e-12, err_msg=name)


# --------------------------------------------------------------------------
# hand-computed linear maps
# --------------------------------------------------------------------------


def test_jacobian_of_an_axis_aligned_stretch_is_exact():
    V = np.array([[0.0, 0, 0], [2, 0, 0], [0, 1, 0]])
    S = np.array([[0.0, 0, 1], [6, 0, 1], [0, 0.5, 1]])
    J = face_jacobians(V, [[0, 1, 2]], S)
    np.testing.assert_allclose(J[0], np.diag([3.0, 0.5]), atol=1e-15)
    # the same after rotating each triangle in space
    R1, R2 = _random_rotation(5), _random_rotation(6)
    J = face_jacobians(V @ R1.T, [[0, 1, 2]], S @ R2.T)
    np.testing.assert_allclose(J[0], np.diag([3.0, 0.5]), atol=1e-12)


@pytest.mark.parametrize("A", [
    [[2.0, 1.0], [0.5, 1.5]],
    [[0.3, -1.2], [0.7, 0.4]],
    [[1.0, 4.0], [0.0, 0.25]],
])
def test_single_triangle_anisotropic_map(A):
    A = np.asarray(A)
    V, S = _plane_pair(A, shift=(-0.4, 0.3))
    F = np.array([[0, 1, 2]])
    sig = np.linalg.svd(A, compute_uv=False)
    np.testing.assert_allclose(singular_values(V, F, S)[0], sig, rtol=1e-12)
    assert np.linalg.det(face_jacobians(V, F, S)[0]) == pytest.approx(np.linalg.det(A))
    d = distortion(V, F, S)
    s1, s2 = sig
    r = s1 / s2
    # one face: area normalisation makes the normalised J equiareal
    assert d.det[0] == pytest.approx(1.0)
    assert d.conformal[0] == pytest.approx(0.5 * (r + 1 / r))
    assert d.log_area_ratio[0] == pytest.approx(0.0, abs=1e-12)
    assert d.isometric[0] == pytest.approx(np.sqrt(r))
    assert d.stretch_linf[0] == pytest.approx(np.sqrt(r))
    assert d.stretch_l2[0] == pytest.approx(np.sqrt(0.5 * (r + 1 / r)))
    assert d.scale == pytest.approx(np.sqrt(s1 * s2))


def test_reflected_triangle_is_flipped_with_negative_det():
    A = np.diag([2.0, -0.5])
    V, S = _plane_pair(A)
    F = np.array([[0, 1, 2]])
    assert flipped_faces(S, F).tolist() == [0]
    assert np.linalg.det(face_jacobians(V, F, S)[0]) == pytest.approx(-1.0)
    d = distortion(V, F, S)
    assert d.flipped[0] and d.det[0] == pytest.approx(-1.0)
    # |.| is used: a reflection is conformal and area-preserving
    assert d.conformal[0] == pytest.approx(0.5 * (4 + 1 / 4))
    assert d.area_symmetric[0] == pytest.approx(1.0)


def test_two_faces_hand_computed_area_and_stretch():
    V, F, S = _two_faces()
    d = distortion(V, F, S)
    # 3D areas 1 and 4, chordal areas 1.5 and 1: scale^2 = 2.5 / 5
    np.testing.assert_allclose(d.area3d, [1.0, 4.0])
    np.testing.assert_allclose(d.area_sphere, [1.5, 1.0])
    assert d.scale == pytest.approx(np.sqrt(0.5))
    r2 = np.sqrt(2.0)
    np.testing.assert_allclose(d.s1, [3 * r2, 0.5 * r2])
    np.testing.assert_allclose(d.s2, [0.5 * r2, 0.5 * r2])
    np.testing.assert_allclose(d.det, [3.0, 0.5])
    np.testing.assert_allclose(d.log_area_ratio, np.log([3.0, 0.5]))
    np.testing.assert_allclose(d.area_symmetric, [0.5 * (3 + 1 / 3), 0.5 * (0.5 + 2)])
    np.testing.assert_allclose(d.conformal, [0.5 * (6 + 1 / 6), 1.0])
    np.testing.assert_allclose(d.isometric, [3 * r2, r2])
    G = np.array([r2, r2])
    g = np.array([1 / (3 * r2), r2])
    np.testing.assert_allclose(d.stretch_l2, np.sqrt((G**2 + g**2) / 2))
    np.testing.assert_allclose(d.stretch_linf, G)

    s = distortion_summary(V, F, S)
    assert s["conformal"]["mean"] == pytest.approx((1 * 0.5 * (6 + 1 / 6) + 4 * 1) / 5)
    assert s["conformal"]["max"] == pytest.approx(0.5 * (6 + 1 / 6))
    assert s["abs_log_area_ratio"]["mean"] == pytest.approx(
        (np.log(3) + 4 * np.log(2)) / 5)
    assert s["mean_abs_log_area_ratio"] == s["abs_log_area_ratio"]["mean"]
    assert s["max_area_ratio"] == pytest.approx(3.0)
    assert s["isometric"]["max"] == pytest.approx(3 * r2)
    l2 = np.sqrt((1.5 * (G[0]**2 + g[0]**2) / 2 + 1.0 * (G[1]**2 + g[1]**2) / 2) / 2.5)
    assert s["stretch_l2"] == pytest.approx(l2)
    assert s["stretch_linf"] == pytest.approx(r2)
    lo, hi = sorted(d.conformal)
    assert s["conformal"]["p99"] == pytest.approx(lo + 0.99 * (hi - lo))


def test_closed_form_svd_matches_numpy(corpus):
    V, F, S = _bumpy(corpus)
    rng = np.random.default_rng(0)
    V = V + 0.02 * rng.standard_normal(V.shape)
    J = face_jacobians(V, F, S)
    ref = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(singular_values(V, F, S), ref, rtol=1e-10, atol=1e-13)
    d = distortion(V, F, S)
    np.testing.assert_allclose(d.det * d.scale**2, np.linalg.det(J), rtol=1e-10)
    np.testing.assert_allclose(np.abs(d.det), d.s1 * d.s2, rtol=1e-10)


# --------------------------------------------------------------------------
# orientation and flips
# --------------------------------------------------------------------------


def test_reversed_winding_with_orientation_minus_one(corpus):
    V, F, S = _bumpy(corpus)
    rng = np.random.default_rng(1)
    S = S + 0.03 * rng.standard_normal(S.shape)
    S /= np.linalg.norm(S, axis=1)[:, None]
    Fr = F[:, ::-1]
    a = distortion(V, F, S)
    b = distortion(V, Fr, S, orientation=-1)
    assert a.flipped.any()  # the noise flips some faces, so signs are exercised
    for name in FIELDS:
        np.testing.assert_allclose(getattr(b, name), getattr(a, name), rtol=1e-9,
                                   atol=1e-12, err_msg=name)
    np.testing.assert_array_equal(
        flipped_faces(S, Fr, orientation=-1), flipped_faces(S, F))
    np.testing.assert_allclose(singular_values(V, Fr, S, orientation=-1),
                               singular_values(V, F, S), rtol=1e-10)
    np.testing.assert_allclose(np.linalg.det(face_jacobians(V, Fr, S, orientation=-1)),
                               np.linalg.det(face_jacobians(V, F, S)), rtol=1e-9)
    sa, sb = distortion_summary(V, F, S), distortion_summary(V, Fr, S, orientation=-1)
    assert sa["flipped"] == sb["flipped"] == len(flipped_faces(S, F))
    assert sb["degree"] == pytest.approx(1.0)
    assert sb["overlap"] == pytest.approx(sa["overlap"])
    assert sb["conformal"]["mean"] == pytest.approx(sa["conformal"]["mean"])
    assert sb["stretch_l2"] == pytest.approx(sa["stretch_l2"])
    # reversed winding read as outward: exactly the other faces flip, degree -1
    np.testing.assert_array_equal(
        flipped_faces(S, Fr), np.setdiff1d(np.arange(len(F)), flipped_faces(S, F)))
    assert distortion_summary(V, Fr, S)["degree"] == pytest.approx(-1.0)


def test_vertex_moved_across_its_ring_flips_the_constructed_faces():
    V, F = _icosphere(2)
    v = 7
    ring_faces = np.flatnonzero((F == v).any(axis=1))
    w = int(np.setdiff1d(F[ring_faces[0]], [v])[0])
    S = V.copy()
    # move v past its neighbour w along the great circle v -> w: the two faces
    # on the edge (v, w) must flip (v crosses the plane through 0, w and x)
    p = S[w] + 0.6 * (S[w] - S[v])
    S[v] = p / np.linalg.norm(p)
    on_edge = np.flatnonzero((F == v).any(axis=1) & (F == w).any(axis=1))
    assert len(on_edge) == 2
    got = flipped_faces(S, F)
    dets = np.linalg.det(S[F])  # independent count: det of [a; b; c] per face
    np.testing.assert_array_equal(got, np.flatnonzero(dets <= 0))
    assert set(on_edge) <= set(got)
    assert set(got) <= set(ring_faces)
    d = distortion(V, F, S)
    np.testing.assert_array_equal(np.flatnonzero(d.flipped), got)
    assert (d.det[got] < 0).all() and (d.det[~d.flipped] > 0).all()
    s = distortion_summary(V, F, S)
    assert s["flipped"] == len(got)
    omega = solid_angles(S, F)
    # still degree 1, and the overlap is twice the flipped solid angle
    assert s["degree"] == pytest.approx(1.0, abs=1e-12)
    assert s["overlap"] == pytest.approx(2 * np.abs(omega[got]).sum() / (4 * np.pi))
    assert s["overlap"] > 0


# --------------------------------------------------------------------------
# collapse and degenerate faces
# --------------------------------------------------------------------------


def test_collapsed_faces_are_counted_and_kept_out_of_the_means():
    V, F = _icosphere(2)
    a, b = (int(i) for i in F[0, :2])
    S = V.copy()
    S[b] = S[a]  # the two faces on edge (a, b) collapse to a segment
    expect = np.flatnonzero((F == a).any(axis=1) & (F == b).any(axis=1))
    got = collapsed_faces(S, F)
    assert got.dtype == np.int64
    np.testing.assert_array_equal(got, expect)
    assert set(got) <= set(flipped_faces(S, F))  # det = 0 counts as flipped
    d = distortion(V, F, S)
    np.testing.assert_array_equal(np.flatnonzero(d.collapsed), expect)
    assert np.isinf(d.conformal[expect]).all()
    assert (d.log_area_ratio[expect] == -np.inf).all()
    s = distortion_summary(V, F, S)
    assert s["collapsed"] == 2
    json.dumps(s, allow_nan=False)  # no NaN or inf leaks into the summary
    assert np.isfinite(s["conformal"]["max"]) and np.isfinite(s["stretch_linf"])
    ok = ~d.collapsed
    w = d.area3d[ok]
    assert s["isometric"]["mean"] == pytest.approx(np.dot(w, d.isometric[ok]) / w.sum())


def test_collapsed_tolerance_matches_the_area_threshold():
    V, F = _icosphere(2)
    area = trimesh.Trimesh(V, F, process=False).area_faces
    assert len(collapsed_faces(V, F)) == 0
    assert len(collapsed_faces(V, F, tol=0)) == 0
    # chordal areas of this icosphere lie in 0.91 .. 1.17 times 4 pi / m
    for tol in (0.9, 1.0, 1.1, 1.2):
        expect = np.flatnonzero(area <= tol * 4 * np.pi / len(F))
        np.testing.assert_array_equal(collapsed_faces(V, F, tol=tol), expect)
    assert 0 < len(collapsed_faces(V, F, tol=1.0)) < len(F)
    assert len(collapsed_faces(V, F, tol=1.2)) == len(F)


def test_nonfinite_sphere_point_collapses_its_faces_but_breaks_distortion():
    V, F = _icosphere(1)
    S = V.copy()
    S[3] = np.nan
    ring = np.flatnonzero((F == 3).any(axis=1))
    np.testing.assert_array_equal(collapsed_faces(S, F), ring)
    np.testing.assert_array_equal(flipped_faces(S, F), ring)
    with pytest.raises(errors.NonFiniteError, match="1 rows of S .* at vertices 3"):
        distortion(V, F, S)
    with pytest.raises(errors.NonFiniteError, match="non-finite sphere points"):
        distortion_summary(V, F, S)
    with pytest.raises(errors.NonFiniteError, match="non-finite sphere points"):
        face_jacobians(V, F, S)
    with pytest.raises(errors.NonFiniteError, match="non-finite sphere points"):
        solid_angles(S, F)


def test_degenerate_3d_face_is_excluded():
    V, F, S = _two_faces()
    V[5] = 0.5 * (V[3] + V[4])  # face 1 becomes a segment in 3D
    d = distortion(V, F, S)
    assert d.degenerate.tolist() == [False, True]
    assert np.isinf(d.conformal[1]) and np.isfinite(d.conformal[0])
    s = distortion_summary(V, F, S)
    assert s["degenerate"] == 1 and s["collapsed"] == 0
    assert s["conformal"]["mean"] == pytest.approx(d.conformal[0])
    json.dumps(s, allow_nan=False)


def test_everything_collapsed_gives_none_statistics():
    V, F = _icosphere(1)
    S = np.tile([0.0, 0.0, 1.0], (len(V), 1))
    s = distortion_summary(V, F, S)
    assert s["collapsed"] == len(F) == s["flipped"]
    assert s["conformal"]["mean"] is None and s["stretch_l2"] is None
    json.dumps(s, allow_nan=False)


# --------------------------------------------------------------------------
# solid angles, degree, overlap
# --------------------------------------------------------------------------


def test_solid_angle_of_an_octant():
    omega = solid_angles(np.eye(3), [[0, 1, 2], [0, 2, 1]])
    np.testing.assert_allclose(omega, [np.pi / 2, -np.pi / 2], rtol=1e-15)


def test_solid_angles_of_a_closed_sphere_mesh_sum_to_4pi():
    V, F = _icosphere(3)
    omega = solid_angles(V, F)
    assert omega.shape == (len(F),) and omega.dtype == np.float64
    assert (omega > 0).all()
    assert omega.sum() == pytest.approx(4 * np.pi, rel=1e-13)
    assert solid_angles(V, F[:, ::-1]).sum() == pytest.approx(-4 * np.pi, rel=1e-13)
    # scaling the points does not change the cone
    np.testing.assert_allclose(solid_angles(5 * V, F), omega, rtol=1e-12)


def test_bumpy_projected_from_its_centroid(corpus):
    V, F, S = _bumpy(corpus)
    assert len(flipped_faces(S, F)) == 0
    assert len(collapsed_faces(S, F)) == 0
    assert solid_angles(S, F).sum() == pytest.approx(4 * np.pi, rel=1e-12)
    s = distortion_summary(V, F, S)
    assert s["flipped"] == 0 and s["collapsed"] == 0
    assert s["degree"] == pytest.approx(1.0, abs=1e-12)
    assert abs(s["overlap"]) < 1e-12
    # lower bounds of every measure, attained only by isometries
    for key in ("conformal", "area_symmetric", "isometric"):
        assert 1.0 <= s[key]["mean"] <= s[key]["p99"] <= s[key]["max"]
    assert s["stretch_l2"] > 1.0 and s["stretch_linf"] >= s["stretch_l2"]
    assert s["conformal"]["max"] > 1.01  # a rounded cube is not a sphere
    assert s["max_area_ratio"] == pytest.approx(np.exp(s["abs_log_area_ratio"]["max"]))
    assert _plain(s)
    json.dumps(s, allow_nan=False)
    d = distortion(V, F, S)
    assert (d.det > 0).all()
    assert np.log(d.area_sphere / d.area3d).std() == pytest.approx(
        d.log_area_ratio.std())


def test_inputs_are_not_modified():
    V, F = _icosphere(1)
    S = V * 1.0
    Vc, Fc, Sc = V.copy(), F.copy(), S.copy()
    distortion_summary(2 * V, F, S)
    flipped_faces(S, F)
    collapsed_faces(S, F)
    np.testing.assert_array_equal(V, Vc)
    np.testing.assert_array_equal(F, Fc)
    np.testing.assert_array_equal(S, Sc)


def test_lists_and_int32_faces_are_accepted():
    V, F = _icosphere(1)
    a = distortion_summary(V.tolist(), F.astype(np.int32), V.tolist())
    b = distortion_summary(V, F, V)
    assert a == b


# --------------------------------------------------------------------------
# errors
# --------------------------------------------------------------------------


def test_error_sphere_points_wrong_shape():
    V, F = _icosphere(1)
    with pytest.raises(errors.ArrayShapeError, match=r"S must have shape \(n, 3\)"):
        distortion(V, F, V[:, :2])
    with pytest.raises(errors.ArrayShapeError, match=r"S must have shape \(n, 3\)"):
        flipped_faces(V[:, :2], F)


def test_error_sphere_points_count():
    V, F = _icosphere(1)
    with pytest.raises(errors.ArrayShapeError, match=f"V has {len(V)} vertices, S has"):
        face_jacobians(V, F, V[:-1])
    with pytest.raises(errors.ArrayShapeError, match="one point per vertex"):
        singular_values(V, F, np.vstack([V, V[:1]]))


def test_error_sphere_points_dtype_and_ragged():
    V, F = _icosphere(1)
    with pytest.raises(errors.ArrayShapeError, match="S must hold real numbers"):
        distortion(V, F, V.astype(complex))
    with pytest.raises(errors.ArrayShapeError, match="could not convert"):
        collapsed_faces([[0.0, 0, 1], [1.0, 0]], F)


def test_error_face_index_out_of_range():
    V, F = _icosphere(1)
    bad = F.copy()
    bad[4, 1] = len(V)
    with pytest.raises(errors.FaceIndexError, match="face index out of range"):
        flipped_faces(V, bad)
    with pytest.raises(errors.FaceIndexError, match="face index out of range"):
        distortion_summary(V, bad, V)


def test_error_bad_mesh_arrays():
    V, F = _icosphere(1)
    with pytest.raises(errors.ArrayShapeError, match=r"V must have shape \(n, 3\)"):
        distortion(V[:, :2], F, V)
    with pytest.raises(errors.EmptyMeshError, match="mesh is empty"):
        solid_angles(V, np.zeros((0, 3), dtype=np.int64))
    with pytest.raises(errors.NonFiniteError, match="non-finite coordinates"):
        Vn = V.copy()
        Vn[0, 0] = np.inf
        distortion(Vn, F, V)


@pytest.mark.parametrize("orientation", [0, 2, -2, True, 0.5, "out", None])
def test_error_orientation(orientation):
    V, F = _icosphere(1)
    if orientation is None:  # the metrics' default: +1 for arrays
        d = distortion(V, F, V, orientation=orientation)
        assert not d.flipped.any()
    else:
        with pytest.raises(errors.MeshError, match=r"orientation must be \+1 .* or -1"):
            distortion(V, F, V, orientation=orientation)
    with pytest.raises(errors.MeshError, match="orientation must be"):
        flipped_faces(V, F, orientation=orientation)


@pytest.mark.parametrize("tol", [-1e-3, np.nan, np.inf, "small"])
def test_error_tol(tol):
    V, F = _icosphere(1)
    with pytest.raises(errors.MeshError, match="tol must be a non-negative number"):
        collapsed_faces(V, F, tol=tol)
    with pytest.raises(errors.MeshError, match="tol must be a non-negative number"):
        distortion_summary(V, F, V, tol=tol)
