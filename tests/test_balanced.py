"""The balanced map: coarse to fine with the symmetric Dirichlet energy."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import independent_flips
from scipy.spatial.transform import Rotation

import spherical
from spherical.maps.balanced import (
    area_ratios,
    balanced_map,
    rest_triangles,
    settle_extremes,
)
from spherical.maps.dirichlet import LocalSweeps, SymmetricDirichlet
from spherical.maps.hierarchy import build_hierarchy, geometric_order
from spherical.mesh.shapes import creature
from spherical.sphere.mobius import mobius_transform


@pytest.fixture(scope="module")
def small_creature():
    # a ball with bent thin limbs, coarse enough for the suite (about 9k faces)
    return creature(1, edge=0.3)


@pytest.fixture(scope="module")
def creature_map(small_creature):
    return balanced_map(*small_creature)


def test_bijective_and_balanced_on_a_bent_limbed_creature(small_creature, creature_map):
    V, F = small_creature
    r = creature_map
    assert r.method == "balanced" and r.bijective
    assert independent_flips(r.S, F) == 0
    assert len(spherical.collapsed_faces(r.S, F)) == 0
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0)
    d = r.report()["distortion"]
    # the conformal map crushes the limbs (area ratios of 10^7 and more); the
    # balanced map bounds angles and areas together
    assert d["conformal"]["mean"] <= 5.0
    assert d["mean_abs_log_area_ratio"] <= 1.0
    assert d["max_area_ratio"] <= 500.0
    conformal = spherical.parameterize(V, F).report()["distortion"]
    assert conformal["max_area_ratio"] > 100 * d["max_area_ratio"]


def test_stops_by_tolerance_and_never_raises_the_energy(creature_map):
    det = creature_map.details
    assert det.stopped == "tolerance"
    assert det.final_sweeps < 400
    h = np.asarray(det.history)
    assert np.all(np.diff(h) <= 1e-12 * h[:-1])
    assert det.energy == pytest.approx(h[-1]) and det.energy < det.energy_start


def test_the_map_depends_on_the_geometry_only(small_creature):
    # a rotated copy with renumbered vertices gets the same map up to a
    # rotation of the sphere: every choice (the collapses, the order of the
    # sweeps) is made from the geometry.  Round-off (1e-15 at the coarse
    # levels) is amplified at the discrete choices of the fine levels (where
    # a vertex goes back: its ring's mean when that lies in its kernel) and
    # by the over-relaxed sweeps, which stop short of convergence in a flat
    # valley of the energy, so the maps agree to about 1e-2 here, as closely
    # as the same mesh mapped with 39 sweeps per level instead of 40
    # (exactly on a smoother mesh: tests/test_correspond.py, where the
    # numbering's order made them differ by 2% of the diagonal).
    V, F = small_creature
    perm = np.random.default_rng(4).permutation(len(V))
    inv = np.argsort(perm)
    Q = Rotation.from_euler("zyx", [1.1, 0.3, -0.7]).as_matrix()
    S1 = balanced_map(V, F).S
    S2 = balanced_map((V @ Q.T)[perm], inv[F]).S[inv]
    R, _ = Rotation.align_vectors(S2, S1)
    d = np.linalg.norm(R.apply(S1) - S2, axis=1)
    assert np.median(d) < 0.03 and d.max() < 0.2


def test_inward_winding_and_inputs_untouched():
    V, F = spherical.icosphere(2)
    V = V * np.array([1.8, 1.0, 0.6])
    Fi = F[:, ::-1].copy()
    V0, F0 = V.copy(), Fi.copy()
    r = balanced_map(V, Fi)
    assert np.array_equal(V, V0) and np.array_equal(Fi, F0)
    assert r.orientation == -1 and r.bijective
    assert independent_flips(r.S, Fi, orientation=-1) == 0


def test_a_tetrahedron_is_mapped():
    V = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]])
    F = np.array([[0, 1, 2], [0, 3, 1], [0, 2, 3], [1, 3, 2]])
    r = balanced_map(V, F)
    assert r.bijective and independent_flips(r.S, F) == 0


@pytest.mark.parametrize("kw, match", [
    ({"sweeps": -1}, "sweeps"), ({"max_sweeps": 0}, "max_sweeps"),
    ({"tol": -1.0}, "tol"), ({"sweeps": True}, "sweeps"),
    ({"area_weight": 0.0}, "area_weight"), ({"area_weight": float("inf")}, "area_weight"),
    ({"global_steps": -1}, "global_steps"), ({"global_steps": 2.0}, "global_steps"),
])
def test_bad_options(kw, match):
    V, F = spherical.icosphere(1)
    with pytest.raises(spherical.MeshError, match=match):
        balanced_map(V, F, **kw)


def test_local_sweeps_lower_the_energy_and_flip_nothing():
    # an icosphere mapped by a strong Moebius map: conformal, badly
    # area-distorted; the sweeps move it towards the identity
    V, F = spherical.icosphere(3)
    X = mobius_transform(V, [0.0, 0.0, 0.8])
    en = SymmetricDirichlet(V, F)
    sweeps = LocalSweeps(en, len(V))
    E = [en(X)[0]]
    for _ in range(15):
        assert sweeps.sweep(X) > 0
        E.append(en(X)[0])
        assert independent_flips(X, F) == 0
    assert np.all(np.diff(E) < 0) and E[-1] < 0.7 * E[0]


def test_rest_triangles_keep_fair_faces_and_the_target_areas():
    V, F = spherical.icosphere(1)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    targets = area.copy()
    targets[:5] *= 10.0  # faces that stand for far more than their own area
    (ra, rb, rc), kept = rest_triangles(V, F, targets, quality=2.0)
    rest_area = 0.5 * np.linalg.norm(np.cross(rb - ra, rc - ra), axis=1)
    np.testing.assert_allclose(rest_area, targets, rtol=1e-12)
    assert kept == pytest.approx(1 - 5 / len(F))
    # an unfair face becomes equilateral
    e = np.linalg.norm(np.stack([rb - ra, rc - rb, ra - rc], axis=1), axis=2)
    np.testing.assert_allclose(e[:5], e[:5, :1] * np.ones(3), rtol=1e-12)


def test_over_relaxed_sweeps_lower_the_energy_faster_and_flip_nothing():
    # the same start as above: steps of 1.9 times the Newton step, halved
    # until the star's energy drops, never raise the energy, never flip, and
    # take more off per sweep here than plain steps
    V, F = spherical.icosphere(3)
    X0 = mobius_transform(V, [0.0, 0.0, 0.8])
    en = SymmetricDirichlet(V, F)
    out = {}
    for omega in (1.0, 1.9):
        X = X0.copy()
        sweeps = LocalSweeps(en, len(V), omega=omega)
        E = [en(X)[0]]
        for _ in range(8):
            sweeps.sweep(X)
            E.append(en(X)[0])
            assert independent_flips(X, F) == 0
        assert np.all(np.diff(E) < 0)
        out[omega] = E[-1]
    assert out[1.9] < out[1.0]


@pytest.mark.parametrize("omega", [0.9, 2.0, True])
def test_over_relaxation_out_of_range(omega):
    V, F = spherical.icosphere(1)
    with pytest.raises(spherical.MeshError, match="omega"):
        LocalSweeps(SymmetricDirichlet(V, F), len(V), omega=omega)


@pytest.mark.parametrize("area_weight, omega", [(1.0, 1.0), (2.5, 1.0), (1.0, 1.9)])
def test_the_compiled_sweep_makes_the_numpy_sweeps_steps(area_weight, omega):
    V, F = spherical.icosphere(3)
    X = mobius_transform(V, [0.3, 0.0, 0.6])
    en = SymmetricDirichlet(V, F, area_weight=area_weight)
    sweeps = LocalSweeps(en, len(V), omega=omega)
    Xa, Xb = X.copy(), X.copy()
    for _ in range(5):
        assert sweeps.sweep(Xa, compiled=True) == sweeps.sweep(Xb, compiled=False)
    np.testing.assert_allclose(Xa, Xb, atol=1e-12)


@pytest.mark.parametrize("compiled", [True, False])
def test_a_sweep_reports_what_it_took_off_the_energy(compiled):
    # the stars of one colour class share no face, so the moved vertices'
    # decreases add up to the energy's (the level loop trusts this)
    V, F = spherical.icosphere(3)
    X = mobius_transform(V, [0.2, -0.1, 0.7])
    en = SymmetricDirichlet(V, F, area_weight=1.5)
    sweeps = LocalSweeps(en, len(V))
    for _ in range(3):
        E0 = en(X)[0]
        sweeps.sweep(X, compiled=compiled)
        assert sweeps.gained > 0
        assert E0 - en(X)[0] == pytest.approx(sweeps.gained, rel=1e-9)


def test_sweeps_move_only_the_movable_vertices_in_independent_classes():
    V, F = spherical.icosphere(3)
    X = mobius_transform(V, [0.0, 0.5, 0.5])
    movable = V[:, 2] > 0.3  # a cap
    sweeps = LocalSweeps(SymmetricDirichlet(V, F), len(V), movable)
    vs = np.concatenate([c[0] for c in sweeps.classes])
    assert np.array_equal(np.sort(vs), np.flatnonzero(movable))
    for c in sweeps.classes:
        inside = np.zeros(len(V), dtype=bool)
        inside[c[0]] = True
        assert inside[F].sum(axis=1).max() == 1  # no face holds two
    Y = X.copy()
    for _ in range(3):
        sweeps.sweep(Y)
    assert np.array_equal(Y[~movable], X[~movable]) and not np.allclose(Y, X)


def test_the_hierarchy_takes_the_geometric_order_it_would_compute(small_creature):
    V, F = small_creature
    H0, F0, a0 = build_hierarchy(V, F)
    H1, F1, a1 = build_hierarchy(V, F, order=geometric_order(V, F))
    assert len(H0.levels) == len(H1.levels)
    assert all(np.array_equal(x.removed, y.removed) and np.array_equal(x.target, y.target)
               for x, y in zip(H0.levels, H1.levels))
    assert np.array_equal(F0, F1) and np.array_equal(a0, a1)


def test_the_energy_gradient_with_an_area_weight():
    # central differences of |J|^2 + alpha |J^-1|^2 against its gradient
    V, F = spherical.icosphere(2)
    X = mobius_transform(V, [0.0, 0.4, 0.3])
    en = SymmetricDirichlet(V, F, area_weight=3.0)
    _, _, g = en(X, grad=True)
    rng = np.random.default_rng(0)
    D = rng.normal(size=X.shape)
    h = 1e-6
    fd = (en(X + h * D)[0] - en(X - h * D)[0]) / (2 * h)
    assert fd == pytest.approx(float(np.sum(g * D)), rel=1e-6)


def test_a_larger_area_weight_trades_angles_for_areas():
    # a flat ellipsoid, where the sweeps converge: the weight moves the
    # balance (on a shape with thin limbs convergence matters more)
    V, F = spherical.icosphere(3)
    V = V * [2.5, 1.0, 0.4]
    plain, heavy = balanced_map(V, F), balanced_map(V, F, area_weight=3.0)
    assert heavy.bijective and heavy.options["area_weight"] == 3.0
    d0, d1 = plain.report()["distortion"], heavy.report()["distortion"]
    assert d1["mean_abs_log_area_ratio"] < d0["mean_abs_log_area_ratio"]
    assert d1["conformal"]["mean"] > d0["conformal"]["mean"]


def test_extreme_faces_are_settled(small_creature):
    # the seams of a CSG union hold clusters of tiny faces next to slivers;
    # the sweeps leave some of them blown up hundreds of times, the last
    # pass brings them back within the bound
    V, F = small_creature
    check = spherical.prepare(V, F)
    Fo = check.F_outward
    r = balanced_map(V, F)
    q = area_ratios(check.V, Fo, r.S)
    assert r.details.extreme_left <= r.details.extreme_faces
    assert np.count_nonzero((q > 100) | (q < 0.01)) == r.details.extreme_left
    # on a map with blown-up faces, the pass lowers the worst one
    S = r.S.copy()
    worst = int(np.argmax(q))
    X = S.copy()
    found, left = settle_extremes(check.V, Fo, X, bound=0.5 * q[worst])
    assert found >= 1 and left < found
    assert area_ratios(check.V, Fo, X).max() < q[worst]
    assert independent_flips(X, Fo) == 0
    assert np.allclose(np.linalg.norm(X, axis=1), 1.0)


def test_refinements_of_a_crushed_map_start_from_the_balanced_map(small_creature):
    # the Tutte map of a creature crushes its limbs (largest area ratio 1e8):
    # a refinement from there stalls, so parameterize refines the balanced map
    V, F = small_creature
    tutte = spherical.parameterize(V, F, method="tutte")
    assert tutte.report()["distortion"]["max_area_ratio"] > 1e3
    r = spherical.parameterize(V, F, method="tutte", refine="isometric")
    assert r.method == "balanced" and r.requested_method == "tutte"
    assert "starts from the balanced map" in r.reason
    assert any("starts from the balanced map" in w for w in r.warnings)
    assert [a.method for a in r.attempts][-1] == "balanced"
    assert r.bijective and independent_flips(r.S, F) == 0
    d0, d1 = tutte.report()["distortion"], r.report()["distortion"]
    assert d1["mean_abs_log_area_ratio"] < 0.5 * d0["mean_abs_log_area_ratio"]


def test_refinements_of_a_fair_map_keep_it():
    # an ellipsoid's Tutte map has bounded areas: the refinement starts there
    V, F = spherical.icosphere(3)
    r = spherical.parameterize(V * [1.5, 1.0, 0.8], F, method="tutte", refine="area")
    assert r.method == "tutte" and "balanced" not in r.reason


def test_whole_mesh_steps_take_out_what_the_sweeps_leave(small_creature, creature_map):
    # the sweeps stall along the limbs; the whole-mesh proxy steps after them
    # lower the energy further, with no face flipped
    V, F = small_creature
    det = creature_map.details
    assert det.global_steps >= 1
    without = balanced_map(V, F, global_steps=0)
    assert without.details.global_steps == 0
    assert det.energy < without.details.energy
    assert creature_map.report()["distortion"]["conformal"]["mean"] < \
        without.report()["distortion"]["conformal"]["mean"]


def test_proxy_descent_descends_flip_free_and_stops_by_gain():
    from spherical.maps.refine_isometric import proxy_descent

    V, F = spherical.icosphere(3)
    X = mobius_transform(V, [0.0, 0.3, 0.7])
    X0 = X.copy()
    en = SymmetricDirichlet(V * np.array([1.5, 1.0, 0.8]), F)
    Y, E = proxy_descent(en, X, steps=30, min_gain=1e-3)
    assert np.array_equal(X, X0)  # the input is not modified
    assert np.all(np.diff(E) < 0) and independent_flips(Y, F) == 0
    assert np.allclose(np.linalg.norm(Y, axis=1), 1.0)
    # it stopped because the last step gained little, not at the cap
    assert len(E) - 1 < 30 and E[-2] - E[-1] < 1e-3 * E[-2]
    assert all(a - b >= 1e-3 * a for a, b in zip(E[:-2], E[1:-1]))


def test_the_same_mesh_gets_the_same_map_bit_for_bit():
    # the whole-mesh steps solve with PARDISO when it is installed, whose
    # threads sum in a varying order unless MKL's reproducible mode is on
    # (spherical.mesh.sparse turns it on before MKL loads; run in a fresh
    # process so that no earlier test has loaded MKL first).  The creature
    # has 16k unknowns, above the size where SuperLU is used instead.
    import os
    import subprocess
    import sys

    pytest.importorskip("pypardiso")
    code = ("import numpy as np\n"
            "from spherical.mesh.shapes import creature\n"
            "from spherical.maps.balanced import balanced_map\n"
            "V, F = creature(1)\n"
            "a, b = balanced_map(V, F), balanced_map(V, F)\n"
            "assert a.details.global_steps > 0\n"
            "print(np.array_equal(a.S, b.S))\n")
    env = {k: v for k, v in os.environ.items() if k != "MKL_CBWR"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split()[-1] == "True"
