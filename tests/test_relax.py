"""Centroid projection + Laplacian relaxation (spherical.relax)."""

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from spherical import errors
from spherical.maps.relax import relax_map
from spherical.maps.result import SphericalMap
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import validate_mesh
from spherical.sphere.metrics import distortion_summary, flipped_faces
from spherical.sphere.mobius import mobius_transform


def _rotation_fit(S, V):
    """Largest distance between S and the best rotation of V."""
    R, _ = Rotation.align_vectors(S, V)
    return float(np.max(np.linalg.norm(R.apply(V) - S, axis=1)))


@pytest.mark.parametrize("weights", ["cotangent", "mean_value"])
def test_icosphere_stays_an_icosphere_up_to_rotation(weights):
    V, F = icosphere(2)
    rot = Rotation.from_euler("xyz", [0.3, -1.1, 2.0])
    Vr = rot.apply(V) * 2.5 + [1.0, -2.0, 0.5]  # moved, scaled, rotated
    r = relax_map(Vr, F, weights=weights, schedule="jacobi")
    assert r.flips == 0 and r.details.converged
    np.testing.assert_allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    assert _rotation_fit(r.S, V) < 2e-3


def test_icosahedron_is_a_fixed_point_of_uniform_relaxation():
    V, F = icosphere(1)
    r = relax_map(V, F, weights="uniform", schedule="jacobi")
    assert r.flips == 0 and r.details.converged
    assert _rotation_fit(r.S, V) < 1e-10


def test_uniform_relaxation_of_an_icosphere_moves_only_a_little():
    V, F = icosphere(3)
    r = relax_map(V, F, schedule="jacobi")
    assert r.flips == 0
    assert _rotation_fit(r.S, V) < 0.05


def test_perturbed_star_shaped_mesh_reaches_zero_flips():
    V, F = icosphere(3)
    rng = np.random.default_rng(7)
    # radial bumps: star-shaped, but the centroid projection of a
    # tangentially jittered mesh starts with folded faces
    Vp = V * (1.0 + 0.25 * rng.random((len(V), 1)))
    Vp = Vp + 0.02 * rng.normal(size=V.shape)
    c = validate_mesh(Vp, F)
    S0 = V + 0.04 * rng.normal(size=V.shape)  # a folded start on the sphere
    S0 /= np.linalg.norm(S0, axis=1)[:, None]
    assert len(flipped_faces(S0, F)) > 0
    r = relax_map(c, S0=S0, max_sweeps=2000, schedule="jacobi")
    assert r.details.flips_first > 0
    assert r.flips == 0
    assert r.details.first_zero_sweep is not None and r.details.first_zero_sweep <= r.details.sweeps


def test_bumpy_corpus_mesh_converges(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    r = relax_map(V, F, max_sweeps=400, schedule="jacobi")
    assert r.flips == 0
    assert r.details.flips_first >= r.flips


@pytest.mark.parametrize("a", [0.5, 0.9])
def test_recentring_prevents_collapse(a):
    V, F = icosphere(2)
    c = validate_mesh(V, F)
    S0 = mobius_transform(V, [0.0, 0.0, a])  # mass crowded near one pole
    with_rc = relax_map(c, S0=S0, max_sweeps=1500, recenter_every=1,
                             schedule="jacobi")
    without = relax_map(c, S0=S0, max_sweeps=1500, recenter_every=0,
                             schedule="jacobi")
    spread = lambda S: float(np.max(np.linalg.norm(S - S.mean(axis=0), axis=1)))
    # re-centred: a proper map, centred and bijective
    assert with_rc.flips == 0
    assert spread(with_rc.S) > 0.99
    assert np.linalg.norm(with_rc.S.mean(axis=0)) < 1e-6
    # without re-centring the same iteration drifts into a point
    assert spread(without.S) < 1e-3
    assert without.flips > 0


def test_reported_flips_equal_an_independent_count(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    c = validate_mesh(V, F)
    r = relax_map(c, max_sweeps=30, check_every=7, schedule="jacobi")
    # independent count from the metrics module (a different formula path)
    s = distortion_summary(c.V, c.F, r.S, orientation=c.orientation)
    assert r.flips == s["flipped"] == len(flipped_faces(r.S, c.F,
                                                          orientation=c.orientation))
    assert r.flips > 0  # the knight is not star-shaped: 30 sweeps leave folds
    # the history's first entry is the centroid projection
    assert r.details.history["flips"][0] == r.details.flips_first
    assert r.details.history["sweep"][-1] == r.details.sweeps == 30
    assert not r.details.converged
    assert isinstance(r, SphericalMap) and r.S.shape == c.V.shape


def test_inward_wound_mesh_counts_flips_with_its_orientation():
    V, F = icosphere(2)
    r = relax_map(V * [1.3, 1.0, 0.8], F[:, ::-1])
    assert r.flips == 0 and r.details.converged
    assert len(flipped_faces(r.S, F[:, ::-1], orientation=-1)) == 0


def test_report_entries():
    V, F = icosphere(1)
    rep = relax_map(V, F).report()
    assert rep["flipped"] == 0 and rep["details"]["first_zero_sweep"] == 0
    assert rep["details"]["schedule"] == "implicit"  # the default
    assert set(rep["details"]) >= {"sweeps", "flips_first", "converged"}


def test_input_does_not_change():
    V, F = icosphere(2)
    V0, F0 = V.copy(), F.copy()
    relax_map(V, F, max_sweeps=10)
    assert np.array_equal(V, V0) and np.array_equal(F, F0)


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"weights": "harmonic"}, "unknown weights 'harmonic'"),
        ({"max_sweeps": -1}, "max_sweeps must be a non-negative integer"),
        ({"max_sweeps": 2.5}, "max_sweeps must be a non-negative integer"),
        ({"tol": 0.0}, "tol must be a positive number"),
        ({"recenter_every": -2}, "recenter_every must be >= 0"),
    ],
)
def test_bad_options(kw, match):
    V, F = icosphere(1)
    with pytest.raises(errors.MeshError, match=match):
        relax_map(V, F, **kw)


def test_bad_start_map():
    V, F = icosphere(1)
    c = validate_mesh(V, F)
    with pytest.raises(errors.ArrayShapeError, match="S0 must be a finite"):
        relax_map(c, S0=V[:-1])


def test_invalid_mesh_is_rejected():
    V, F = icosphere(1)
    with pytest.raises(errors.MeshError, match="boundary"):
        relax_map(V, F[1:])


# --- schedules: implicit (backward Euler, factor once) and multires ---------


@pytest.mark.parametrize("weights, fit", [("uniform", 0.05), ("cotangent", 2e-3),
                                          ("mean_value", 2e-3)])
def test_implicit_schedule_keeps_an_icosphere_up_to_rotation(weights, fit):
    V, F = icosphere(2)
    rot = Rotation.from_euler("xyz", [0.3, -1.1, 2.0])
    Vr = rot.apply(V) * 2.5 + [1.0, -2.0, 0.5]
    r = relax_map(Vr, F, weights=weights, schedule="implicit")
    assert r.flips == 0 and r.details.converged and r.details.schedule == "implicit"
    np.testing.assert_allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    # uniform weights have a fixed point near, not at, the icosphere (as for
    # the Jacobi sweeps)
    assert _rotation_fit(r.S, V) < fit
    # factor once, solve many: it converges in a few steps, not hundreds
    assert r.details.sweeps < 60


def test_implicit_schedule_unfolds_a_perturbed_star_shaped_mesh():
    V, F = icosphere(3)
    rng = np.random.default_rng(7)
    Vp = V * (1.0 + 0.25 * rng.random((len(V), 1))) + 0.02 * rng.normal(size=V.shape)
    c = validate_mesh(Vp, F)
    S0 = V + 0.04 * rng.normal(size=V.shape)
    S0 /= np.linalg.norm(S0, axis=1)[:, None]
    assert len(flipped_faces(S0, F)) > 0
    r = relax_map(c, S0=S0, schedule="implicit", max_sweeps=200)
    assert r.details.flips_first > 0 and r.flips == 0 and r.details.converged
    assert r.flips == len(flipped_faces(r.S, c.F, orientation=c.orientation))


def test_implicit_recentring_prevents_collapse():
    V, F = icosphere(2)
    c = validate_mesh(V * [1.4, 1.0, 0.8], F)
    rng = np.random.default_rng(5)
    S0 = mobius_transform(V, [0.0, 0.0, 0.5]) + 0.05 * rng.normal(size=V.shape)
    S0 /= np.linalg.norm(S0, axis=1)[:, None]  # crowded and folded
    assert len(flipped_faces(S0, F)) > 0
    spread = lambda S: float(np.max(np.linalg.norm(S - S.mean(axis=0), axis=1)))
    kw = dict(S0=S0, schedule="implicit", max_sweeps=30, check_every=1)
    with_rc = relax_map(c, **kw)
    without = relax_map(c, recenter_every=0, **kw)
    assert with_rc.flips == 0 and spread(with_rc.S) > 0.99
    assert with_rc.details.history["center"][-1] < 0.05
    # a heat step keeps the mean and damps the rest: without re-centring the
    # map shrinks into a point (its vertex centre of mass reaches the
    # sphere) and never unfolds
    assert without.details.history["center"][-1] > 0.999
    assert min(without.details.history["flips"][1:]) > 0


def test_multires_schedule_on_a_star_shaped_mesh():
    V, F = icosphere(3)
    rng = np.random.default_rng(3)
    Vp = V * (1.0 + 0.2 * rng.random((len(V), 1)))
    r = relax_map(Vp, F, schedule="multires", max_sweeps=50)
    # the coarse-to-fine start is not a mirror image and not collapsed
    assert r.details.flips_first == 0 and r.flips == 0 and r.details.first_zero_sweep == 0
    assert r.details.coarse_sweeps > 0 and r.details.schedule == "multires"
    assert np.max(np.linalg.norm(r.S - r.S.mean(axis=0), axis=1)) > 0.99
    assert r.report()["details"]["coarse_sweeps"] == r.details.coarse_sweeps


def test_multires_start_of_an_inward_wound_mesh_is_not_a_mirror():
    V, F = icosphere(3)
    r = relax_map(V * [1.3, 1.0, 0.8], F[:, ::-1], schedule="multires",
                  max_sweeps=50)
    assert r.details.flips_first == 0 and r.flips == 0


@pytest.mark.parametrize("schedule", ["jacobi", "implicit", "multires"])
def test_schedules_report_an_independent_flip_count(corpus, schedule):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    c = validate_mesh(V, F)
    r = relax_map(c, max_sweeps=20, check_every=7, schedule=schedule)
    s = distortion_summary(c.V, c.F, r.S, orientation=c.orientation)
    assert r.flips == s["flipped"] > 0
    assert r.details.history["flips"][0] == r.details.flips_first
    assert r.details.sweeps == 20 and not r.details.converged
    assert r.report()["details"]["schedule"] == schedule
    if schedule == "implicit":
        # it returns its map with the fewest flips, and says which one
        assert r.flips <= min(r.details.history["flips"])
        assert 0 <= r.details.returned_sweep <= r.details.sweeps


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"schedule": "gauss_seidel"}, "unknown schedule 'gauss_seidel'"),
        ({"schedule": "implicit", "tau": 0.0}, "tau must be a positive number"),
        ({"schedule": "implicit", "tau": float("inf")}, "tau must be a positive"),
        ({"schedule": "multires", "level_sweeps": -1},
         "level_sweeps must be a non-negative integer"),
        ({"schedule": "multires", "level_sweeps": 1.5},
         "level_sweeps must be a non-negative integer"),
    ],
)
def test_bad_schedule_options(kw, match):
    V, F = icosphere(1)
    with pytest.raises(errors.MeshError, match=match):
        relax_map(V, F, **kw)


def test_multires_refuses_a_start_map():
    V, F = icosphere(1)
    c = validate_mesh(V, F)
    with pytest.raises(errors.MeshError, match="builds its own start map"):
        relax_map(c, S0=V, schedule="multires")
