"""Flip-safe area refinement of bijective spherical maps (spherical.refine_area)."""

import numpy as np
import pytest

from spherical import errors
from spherical.icosphere import icosphere
from spherical.io import read_mesh
from spherical.kernel import kernel_map
from spherical.metrics import distortion_summary, flipped_faces
from spherical.mobius import mobius_transform
from spherical.refine_area import RefineResult, _refine_area_checked, refine_area
from spherical.tutte import tutte_map
from spherical.validate import validate_mesh


def _summary(V, F, S, orientation=1):
    return distortion_summary(V, F, S, orientation=orientation)


def _check_result(r, V, F, orientation=1):
    """Invariants of every refinement result, checked independently."""
    assert isinstance(r, RefineResult)
    np.testing.assert_allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    s = _summary(V, F, r.S, orientation)
    assert r.flips == 0
    assert s["flipped"] == 0 and s["collapsed"] == 0
    assert len(flipped_faces(r.S, F, orientation=orientation)) == 0
    assert s["mean_abs_log_area_ratio"] == pytest.approx(
        r.mean_abs_log_area_ratio_after, rel=1e-9)
    return s


def test_bumpy_kernel_map_halves_area_distortion(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    S0 = kernel_map(V, F)
    before = _summary(V, F, S0)["mean_abs_log_area_ratio"]
    r = refine_area(V, F, S0)
    assert r.mean_abs_log_area_ratio_before == pytest.approx(before, rel=1e-9)
    _check_result(r, V, F)
    assert r.mean_abs_log_area_ratio_after < 0.5 * before
    assert r.iterations >= 1
    # the energy never goes up
    assert np.all(np.diff(r.history["energy"]) < 0)


@pytest.mark.parametrize("name, at_most", [("good/spot.obj", 0.5),
                                           ("good/decimated-knight.off", 0.75)])
def test_non_star_shaped_meshes_from_a_tutte_map(corpus, name, at_most):
    V, F = read_mesh(corpus(name))
    c = validate_mesh(V, F)
    S0 = tutte_map(V, F)
    s0 = _summary(c.V, c.F, S0, c.orientation)
    assert s0["flipped"] == 0  # a bijective start
    r = _refine_area_checked(c, S0, iters=12)
    _check_result(r, c.V, c.F, c.orientation)
    assert r.mean_abs_log_area_ratio_after < at_most * s0["mean_abs_log_area_ratio"]


@pytest.mark.parametrize("a", [0.3, 0.7])
def test_zero_flips_in_zero_flips_out_on_crowded_maps(a):
    V, F = icosphere(3)
    S0 = mobius_transform(V, [0.2, -0.1, a])  # bijective, area crowded at a pole
    r = refine_area(V, F, S0, iters=10)
    _check_result(r, V, F)
    assert r.mean_abs_log_area_ratio_after < 0.2 * r.mean_abs_log_area_ratio_before


def test_inward_wound_mesh():
    V, F = icosphere(2)
    Fi = F[:, ::-1].copy()
    Vd = V * [1.8, 1.0, 0.6]
    S0 = V / np.linalg.norm(V, axis=1)[:, None]
    r = refine_area(Vd, Fi, S0, iters=10)
    _check_result(r, Vd, Fi, orientation=-1)
    assert r.mean_abs_log_area_ratio_after < 0.5 * r.mean_abs_log_area_ratio_before


def test_zero_iterations_returns_the_start():
    V, F = icosphere(2)
    S0 = mobius_transform(V, [0.0, 0.0, 0.5])
    r = refine_area(V, F, S0, iters=0)
    assert r.iterations == 0
    np.testing.assert_allclose(r.S, S0, atol=1e-15)
    assert r.mean_abs_log_area_ratio_after == pytest.approx(
        r.mean_abs_log_area_ratio_before)


def test_inputs_are_not_modified():
    V, F = icosphere(2)
    S0 = mobius_transform(V, [0.0, 0.4, 0.0])
    copies = V.copy(), F.copy(), S0.copy()
    refine_area(V, F, S0, iters=3)
    for a, b in zip((V, F, S0), copies):
        assert np.array_equal(a, b)


def test_report_entries():
    V, F = icosphere(2)
    r = refine_area(V * [1.5, 1, 1], F, V, iters=3)
    rep = r.report()
    assert rep["refine"] == "area" and rep["refine_iterations"] == r.iterations
    assert rep["refine_mean_abs_log_area_ratio_after"] <= rep[
        "refine_mean_abs_log_area_ratio_before"]


def test_flipped_start_is_rejected():
    V, F = icosphere(2)
    S = V.copy()
    S[[0, 5]] = S[[5, 0]]  # swap two vertices: folds their stars
    n_flipped = len(flipped_faces(S, F))
    assert n_flipped > 0
    with pytest.raises(errors.MeshError,
                       match=f"not bijective: {n_flipped} faces are flipped"):
        refine_area(V, F, S)


@pytest.mark.parametrize(
    "make, exc, match",
    [
        (lambda S: S[:-1], errors.ArrayShapeError, r"S must have shape \(162, 3\)"),
        (lambda S: S[:, :2], errors.ArrayShapeError, "S must have shape"),
        (lambda S: np.where(np.arange(len(S))[:, None] == 3, np.nan, S),
         errors.NonFiniteError, "non-finite rows, first at vertex 3"),
        (lambda S: 2.0 * S, errors.MeshError, "must hold unit vectors"),
        (lambda S: [["a", "b", "c"]] * len(S), errors.ArrayShapeError,
         "could not convert"),
    ],
)
def test_bad_maps(make, exc, match):
    V, F = icosphere(2)
    with pytest.raises(exc, match=match):
        refine_area(V, F, make(V.copy()))


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"iters": -1}, "iters must be a non-negative integer"),
        ({"iters": 2.0}, "iters must be a non-negative integer"),
        ({"tol": -1.0}, "tol must be a non-negative number"),
        ({"tol": float("nan")}, "tol must be a non-negative number"),
        ({"target": -0.1}, "target must be a non-negative number"),
        ({"reuse": 0}, "reuse must be a positive integer"),
        ({"damping": 0.0}, "damping must be a positive number"),
    ],
)
def test_bad_options(kw, match):
    V, F = icosphere(1)
    with pytest.raises(errors.MeshError, match=match):
        refine_area(V, F, V, **kw)


def test_invalid_mesh_is_rejected():
    V, F = icosphere(1)
    with pytest.raises(errors.MeshError, match="boundary"):
        refine_area(V, F[1:], V)
