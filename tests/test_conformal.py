"""Tests of the nearly conformal sphere map (spherical.conformal)."""

from __future__ import annotations

import numpy as np
import pytest

import spherical.maps.conformal as conformal_mod
from spherical.maps.conformal import conformal_map
from spherical.maps.result import SphericalMap
from spherical.maps.tutte import tutte_map
from spherical.mesh.errors import MeshError
from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import collapsed_faces, distortion_summary, flipped_faces


def _dumbbell():
    """Two balls joined by a thin capsule: not star-shaped, about 4k faces."""
    import manifold3d as m3d

    ball = m3d.Manifold.sphere(1.0, 40)
    bar = m3d.Manifold.cylinder(3.0, 0.3, 0.3, 24).rotate([0, 90, 0]).translate(
        [-1.5, 0, 0])
    man = ball.translate([-2.0, 0, 0]) + ball.translate([2.0, 0, 0]) + bar
    mesh = man.to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


def _mesh(corpus, name):
    if name == "dumbbell":
        return _dumbbell()
    return read_mesh(corpus(name))


MESHES = ["good/decimated-knight.off", "good/spot.obj", "good/bumpy.off", "dumbbell"]


def _conf_mean(V, F, S):
    return distortion_summary(V, F, S)["conformal"]["mean"]


@pytest.mark.parametrize("name", MESHES)
def test_bijective_unit_and_more_conformal_than_mean_value(corpus, name):
    V, F = _mesh(corpus, name)
    V0, F0 = V.copy(), F.copy()
    r = conformal_map(V, F)
    assert isinstance(r, SphericalMap)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)  # inputs untouched
    S = r.S
    assert S.shape == V.shape and S.dtype == np.float64
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    # independent counts agree with the result's and are zero
    assert len(flipped_faces(S, F)) == r.flipped == 0
    assert len(collapsed_faces(S, F)) == r.collapsed == 0
    s = distortion_summary(V, F, S)
    assert s["degree"] == pytest.approx(1.0, abs=1e-9)
    if r.method == "conformal":
        assert _conf_mean(V, F, S) <= _conf_mean(V, F, tutte_map(V, F).S) + 1e-12
    # centred: the 3D-area-weighted centre of the map is at the origin
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]],
                                         V[F[:, 2]] - V[F[:, 0]]), axis=1)
    mass = np.zeros(len(V))
    for k in range(3):
        mass += np.bincount(F[:, k], weights=area / 3, minlength=len(V))
    assert np.linalg.norm(mass @ S) / mass.sum() < 1e-8


def test_refined_map_is_used_and_nearly_conformal_on_spot(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    r = conformal_map(V, F)
    assert r.method == "conformal" and r.requested_method == "conformal"
    assert r.details.cap_angle is not None  # the second step improved the map
    first = conformal_map(V, F, cap_angles=[])
    assert _conf_mean(V, F, r.S) < _conf_mean(V, F, first.S)
    assert _conf_mean(V, F, r.S) < 1.02


def test_icosphere_maps_to_itself_nearly_conformally():
    import trimesh

    ico = trimesh.creation.icosphere(3)
    r = conformal_map(ico.vertices, ico.faces)
    assert r.ok and r.method == "conformal"
    assert _conf_mean(ico.vertices, ico.faces, r.S) < 1.005


def test_inward_wound_input(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    Fi = F[:, ::-1].copy()
    r = conformal_map(V, Fi)
    assert r.ok
    # the same map as for outward faces; faces are inward on the sphere too
    assert np.allclose(r.S, conformal_map(V, F).S, atol=1e-10)
    assert len(flipped_faces(r.S, Fi, orientation=-1)) == 0
    assert len(flipped_faces(r.S, Fi)) == len(Fi)


def test_explicit_face_and_no_normalisation(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    r = conformal_map(V, F, face=7, normalize=False)
    assert r.details.face == 7 and r.details.mobius is None
    assert r.ok


def _reflect(S, F):
    """A map with every face flipped: the mirror image of a good one."""
    return S * np.array([1.0, 1.0, -1.0])


def test_falls_back_to_tutte_when_refined_map_flips(corpus, monkeypatch):
    V, F = read_mesh(corpus("good/spot.obj"))
    real = conformal_mod._harmonic

    def bad(V_, F_, *a, **k):
        S, *rest = real(V_, F_, *a, **k)
        return (_reflect(S, F_), *rest)

    monkeypatch.setattr(conformal_mod, "_harmonic", bad)
    r = conformal_map(V, F)
    assert r.method == "tutte" and r.requested_method == "conformal"
    assert r.attempts[0].method == "conformal" and r.attempts[0].flipped > 0
    assert r.ok
    assert len(flipped_faces(r.S, F)) == 0 and len(collapsed_faces(r.S, F)) == 0
    assert any("fell back to the convex-weight Tutte map" in w for w in r.warnings)
    # without fallback the bad map comes back with honest counts
    r2 = conformal_map(V, F, fallback=False)
    assert r2.method == "conformal" and not r2.ok
    assert r2.flipped == len(flipped_faces(r2.S, F)) > 0
    assert any("not bijective" in w for w in r2.warnings)


def test_falls_back_to_progressive_when_tutte_fails_too(corpus, monkeypatch):
    import spherical.maps.tutte as tutte_mod

    V, F = read_mesh(corpus("good/decimated-knight.off"))
    real_h = conformal_mod._harmonic
    real_a = tutte_mod._attempt

    def bad_h(V_, F_, *a, **k):
        S, *rest = real_h(V_, F_, *a, **k)
        return (_reflect(S, F_), *rest)

    def bad_attempt(V_, F_, *a, **k):
        r = real_a(V_, F_, *a, **k)
        r.S = _reflect(r.S, F_)
        r.flipped = len(flipped_faces(r.S, F_))
        return r

    monkeypatch.setattr(conformal_mod, "_harmonic", bad_h)
    monkeypatch.setattr(tutte_mod, "_attempt", bad_attempt)
    r = conformal_map(V, F)
    assert r.method == "progressive" and r.ok
    assert len(flipped_faces(r.S, F)) == 0 and len(collapsed_faces(r.S, F)) == 0
    assert any("progressive" in w for w in r.warnings)


def test_returns_the_map_result_whatever_the_options(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    for r in (conformal_map(V, F), conformal_map(V, F, fallback=False)):
        assert isinstance(r, SphericalMap)
        assert isinstance(r.S, np.ndarray) and r.S.shape == V.shape
        assert np.asarray(r) is r.S  # the result converts to its array


@pytest.mark.parametrize("face, match", [
    (10**6, "out of range"), (-1, "out of range"), (1.5, "integer face index"),
    (True, "integer face index"),
])
def test_bad_face(corpus, face, match):
    V, F = read_mesh(corpus("good/bumpy.off"))
    with pytest.raises(MeshError, match=match):
        conformal_map(V, F, face=face)


@pytest.mark.parametrize("passes", [0, 3, True, 1.5])
def test_bad_passes(corpus, passes):
    V, F = read_mesh(corpus("good/bumpy.off"))
    with pytest.raises(MeshError, match="passes must be 1 or 2"):
        conformal_map(V, F, passes=passes)


def test_second_pass_does_not_worsen(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    one = conformal_map(V, F, passes=1)
    two = conformal_map(V, F, passes=2)
    assert not one.details.south_pass
    assert one.ok and two.ok
    assert _conf_mean(V, F, two.S) <= _conf_mean(V, F, one.S) + 1e-4


@pytest.mark.parametrize("angles", [[0.0], [180.0], [-5.0], [np.nan], ["x"]])
def test_bad_cap_angles(corpus, angles):
    V, F = read_mesh(corpus("good/bumpy.off"))
    with pytest.raises(MeshError, match="cap_angles"):
        conformal_map(V, F, cap_angles=angles)


def test_invalid_mesh_is_rejected():
    import trimesh

    ico = trimesh.creation.icosphere(1)
    with pytest.raises(MeshError, match="boundary|closed"):
        conformal_map(ico.vertices, ico.faces[:-1])
