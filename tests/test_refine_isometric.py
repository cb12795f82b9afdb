"""Flip-safe refinement towards an isometry (spherical.refine_isometric)."""

import importlib
import json

import numpy as np
import pytest
import scipy.sparse as sp
from conftest import independent_flips

from spherical import errors
from spherical.cli import main
from spherical.maps.dirichlet import SymmetricDirichlet
from spherical.maps.parameterize import parameterize
from spherical.maps.tutte import tutte_map
from spherical.mesh.io import read_map, read_mesh
from spherical.mesh.validate import validate_mesh
from spherical.sphere.metrics import distortion_summary, flipped_faces, singular_values

ri = importlib.import_module("spherical.maps.refine_isometric")


def symmetric_dirichlet(V, F, S):
    """The energy from the metrics' singular values of the chordal map, the
    surface scaled to the sphere's area (chordal areas, not det[a, b, c]:
    close to the refinement's own value on a fine map, not equal)."""
    s1, s2 = singular_values(V, F, S).T
    area = 0.5 * np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]),
                                axis=1)
    k = area.sum() / (4.0 * np.pi)  # sigma of the scaled surface: sigma * sqrt(k)
    s1, s2 = s1 * np.sqrt(k), s2 * np.sqrt(k)
    e = s1**2 + s2**2 + s1**-2 + s2**-2
    return float(np.sum(area * e) / (4.0 * area.sum()))


def _tutte(corpus, name):
    V, F = read_mesh(corpus(name))
    return V, F, tutte_map(V, F).S


def test_spot_tutte_map_gets_bounded_area_distortion_and_stays_bijective(corpus):
    V, F, S0 = _tutte(corpus, "good/spot.obj")
    V_in, F_in, S_in = V.copy(), F.copy(), S0.copy()
    r = ri.refine_isometric(V, F, S0)
    # the caller's arrays are untouched
    assert np.array_equal(V, V_in) and np.array_equal(F, F_in) and np.array_equal(S0, S_in)
    np.testing.assert_allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    assert r.flips == 0 and independent_flips(r.S, F) == 0
    before = distortion_summary(V, F, S0)
    after = distortion_summary(V, F, r.S)
    assert after["flipped"] == 0 and after["collapsed"] == 0
    # the Tutte map crushes areas (ratio 2e4 on spot): the refined one does not
    assert before["max_area_ratio"] > 1e3 and after["max_area_ratio"] < 20
    assert after["mean_abs_log_area_ratio"] < 0.3 * before["mean_abs_log_area_ratio"]
    # ... and keeps the angles nearly right
    assert after["conformal"]["mean"] < 1.5
    # the energy is what the metrics' singular values say, and went down at every step
    assert r.details.energy_after == pytest.approx(symmetric_dirichlet(V, F, r.S), rel=0.02)
    assert r.details.energy_before == pytest.approx(symmetric_dirichlet(V, F, S0), rel=0.05)
    h = np.array(r.details.history["energy"])
    assert len(h) == r.details.iterations + 1 and np.all(np.diff(h) < 0)
    assert r.details.stopped in ("tolerance", "iterations") and not r.details.area_first


def test_gradient_matches_finite_differences(corpus):
    # bumpy's Tutte map: area ratios up to 10, so central differences are accurate
    V, F, S = _tutte(corpus, "good/bumpy.off")
    check = validate_mesh(V, F)
    en = SymmetricDirichlet(check.V, check.F_outward)
    E, _, G = en(S, grad=True)
    rng = np.random.default_rng(1)
    for _ in range(3):
        D = rng.normal(size=S.shape)
        D -= np.einsum("ij,ij->i", D, S)[:, None] * S  # tangent, like the steps
        h = 1e-6 / np.abs(D).max()
        # the energy is defined on any positions: differentiate it unnormalised
        Ep, _ = en(S + h * D)
        Em, _ = en(S - h * D)
        fd = (Ep - Em) / (2 * h)
        assert fd == pytest.approx(float(np.sum(G * D)), rel=1e-6)


def test_face_hessians_match_finite_differences_of_the_gradient(corpus):
    V, F, S = _tutte(corpus, "good/bumpy.off")
    check = validate_mesh(V, F)
    Fo = check.F_outward
    en = SymmetricDirichlet(check.V, Fo)
    H, gf = ri._face_hessians(en, S)
    # the face gradients sum to the energy's gradient
    _, _, G = en(S, grad=True)
    G2 = np.zeros_like(S)
    for k in range(3):
        np.add.at(G2, Fo[:, k], gf[:, 3 * k:3 * k + 3])
    np.testing.assert_allclose(G2, G, rtol=1e-10, atol=1e-12 * np.abs(G).max())
    # the assembled Hessian against central differences of the gradient
    idx = (3 * Fo[:, :, None] + np.arange(3)).reshape(len(Fo), 9)
    rows = np.repeat(idx, 9, axis=1).ravel()
    cols = np.tile(idx, (1, 9)).ravel()
    Hg = sp.csr_matrix((H.ravel(), (rows, cols)), shape=(S.size, S.size))
    rng = np.random.default_rng(2)
    for _ in range(2):
        v = rng.normal(size=S.shape)
        h = 1e-6 / np.abs(v).max()
        fd = (en(S + h * v, grad=True)[2] - en(S - h * v, grad=True)[2]) / (2 * h)
        np.testing.assert_allclose((Hg @ v.ravel()).reshape(S.shape), fd,
                                   rtol=0, atol=1e-5 * np.abs(fd).max())


def test_short_proxy_steps_switch_to_newton_steps(corpus, monkeypatch):
    # with the switch forced on from the first step, the refinement takes
    # projected Newton steps only: bijective, monotone, and as good as the
    # proxy steps (it converges to the same minimum)
    V, F, S = _tutte(corpus, "good/spot.obj")
    slim = ri.refine_isometric(V, F, S)
    monkeypatch.setattr(ri, "_NEWTON_STEP", 2.0)
    monkeypatch.setattr(ri, "_NEWTON_GAIN", 2.0)
    monkeypatch.setattr(ri, "_PROBE", 0)
    r = ri.refine_isometric(V, F, S)
    assert any(r.details.history["newton"]) and not r.details.history["newton"][1]
    assert all(r.details.history["newton"][2:])
    assert r.flips == 0 and independent_flips(r.S, F) == 0
    assert distortion_summary(V, F, r.S)["collapsed"] == 0
    assert np.all(np.diff(r.details.history["energy"]) < 0)
    assert r.details.energy_after == pytest.approx(slim.details.energy_after, rel=0.01)
    assert r.report()["details"]["newton_steps"] == sum(r.details.history["newton"])


def test_knight_inward_winding_and_a_flipped_start(corpus):
    V, F, S = _tutte(corpus, "good/decimated-knight.off")
    Fi = F[:, ::-1].copy()  # the same mesh wound inward: the same map is bijective
    r = ri.refine_isometric(V, Fi, S)
    assert r.flips == 0 and independent_flips(r.S, Fi, orientation=-1) == 0
    s = distortion_summary(V, Fi, r.S, orientation=-1)
    assert s["collapsed"] == 0 and s["max_area_ratio"] < 100
    # a start with flipped faces is refused, naming them
    bad = S.copy()
    bad[F[0]] = bad[F[0]][[1, 0, 2]]
    n_bad = len(flipped_faces(bad, F))
    assert n_bad > 0
    with pytest.raises(errors.MeshError, match="isometric refinement needs a bijective"):
        ri.refine_isometric(V, F, bad)
    with pytest.raises(errors.MeshError, match="iters"):
        ri.refine_isometric(V, F, S, iters=-1)
    with pytest.raises(errors.MeshError, match="tol"):
        ri.refine_isometric(V, F, S, tol=float("nan"))
    r0 = ri.refine_isometric(V, F, S, iters=0)
    assert r0.details.iterations == 0 and np.allclose(r0.S, S, rtol=0, atol=1e-14)


def test_a_start_with_collapsed_faces_is_refused_and_uncollapsing_first_works():
    # the clamped cotangent Tutte map of a thin-legged octopus: no flipped
    # face, but faces below float64's resolution, which no step could keep
    from test_progressive import _octopus

    from spherical.maps.refine_area import refine_area

    V, F = _octopus(edge=0.2)
    S0 = tutte_map(V, F, weights="clamped_cotangent", reweight=0, fallback=False).S
    s0 = distortion_summary(V, F, S0)
    assert s0["flipped"] == 0 and s0["collapsed"] > 0
    with pytest.raises(errors.MeshError, match="collapsed faces .*uncollapse=True"):
        ri.refine_isometric(V, F, S0)
    r1 = refine_area(V, F, S0, iters=60, target=0.0, tol=0.0, uncollapse=True)
    assert r1.details.stopped == "uncollapsed"
    r = ri.refine_isometric(V, F, r1.S, iters=3)
    s = distortion_summary(V, F, r.S)
    assert r.flips == 0 and s["flipped"] == 0 and s["collapsed"] == 0
    assert r.details.energy_after < r.details.energy_before


def test_short_steps_refine_the_areas_first(corpus, monkeypatch):
    # every step counts as short: the area refinement runs first, then the
    # isometric steps from its map, and the result is still bijective
    V, F, S = _tutte(corpus, "good/decimated-knight.off")
    monkeypatch.setattr(ri, "_SHORT_STEP", 2.0)
    r = ri.refine_isometric(V, F, S, iters=20)
    assert r.details.area_first and r.flips == 0 and independent_flips(r.S, F) == 0
    assert r.details.energy_after < r.details.energy_before
    assert r.report()["details"]["area_first"] is True


def test_parameterize_and_command_line_refine_isometric(tmp_path, corpus):
    mesh = corpus("good/bumpy.off")
    V, F = read_mesh(mesh)
    base = parameterize((V, F), method="tutte")
    ref = parameterize((V, F), method="tutte", refine="isometric")
    rep = ref.report()
    assert rep["refine"]["method"] == "isometric"
    assert rep["refine"]["energy_after"] < rep["refine"]["energy_before"]
    assert rep["flipped"] == independent_flips(ref.S, F) == 0
    assert (rep["distortion"]["mean_abs_log_area_ratio"]
            < 0.5 * base.report()["distortion"]["mean_abs_log_area_ratio"])
    out, rep = tmp_path / "b.npz", tmp_path / "r.json"
    assert main(["map", str(mesh), "--method", "tutte", "--refine", "isometric",
                 "-o", str(out), "--report", str(rep), "-q"]) == 0
    _, F2, S2 = read_map(out)
    report = json.loads(rep.read_text())
    assert report["refine"]["method"] == "isometric" and report["flipped"] == 0
    assert independent_flips(S2, F2) == 0
