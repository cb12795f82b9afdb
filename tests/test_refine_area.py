"""Flip-safe area refinement of bijective spherical maps (spherical.refine_area)."""

import numpy as np
import pytest
import scipy.sparse as sp

from spherical import errors
from spherical.maps.kernel import kernel_map
from spherical.maps.progressive import progressive_map
from spherical.maps.refine_area import _state, _System, refine_area
from spherical.maps.result import SphericalMap
from spherical.maps.tutte import tutte_map
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import vertex_colouring
from spherical.mesh.validate import validate_mesh
from spherical.sphere.metrics import distortion_summary, flipped_faces, triple_products
from spherical.sphere.mobius import mobius_transform


def _summary(V, F, S, orientation=1):
    return distortion_summary(V, F, S, orientation=orientation)


def _check_result(r, V, F, orientation=1):
    """Invariants of every refinement result, checked independently."""
    assert isinstance(r, SphericalMap)
    np.testing.assert_allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    s = _summary(V, F, r.S, orientation)
    assert r.flips == 0
    assert s["flipped"] == 0 and s["collapsed"] == 0
    assert len(flipped_faces(r.S, F, orientation=orientation)) == 0
    assert s["mean_abs_log_area_ratio"] == pytest.approx(
        r.details.mean_abs_log_area_ratio_after, rel=1e-9)
    return s


def test_bumpy_kernel_map_halves_area_distortion(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    S0 = kernel_map(V, F).S
    before = _summary(V, F, S0)["mean_abs_log_area_ratio"]
    r = refine_area(V, F, S0)
    assert r.details.mean_abs_log_area_ratio_before == pytest.approx(before, rel=1e-9)
    _check_result(r, V, F)
    assert r.details.mean_abs_log_area_ratio_after < 0.5 * before
    assert r.details.iterations >= 1
    # the energy never goes up
    assert np.all(np.diff(r.details.history["energy"]) < 0)


@pytest.mark.parametrize("name, at_most", [("good/spot.obj", 0.5),
                                           ("good/decimated-knight.off", 0.75)])
def test_non_star_shaped_meshes_from_a_tutte_map(corpus, name, at_most):
    V, F = read_mesh(corpus(name))
    c = validate_mesh(V, F)
    S0 = tutte_map(V, F).S
    s0 = _summary(c.V, c.F, S0, c.orientation)
    assert s0["flipped"] == 0  # a bijective start
    r = refine_area(c, S=S0, iters=12)
    _check_result(r, c.V, c.F, c.orientation)
    assert r.details.mean_abs_log_area_ratio_after < at_most * s0["mean_abs_log_area_ratio"]


def test_sliver_ridden_progressive_map_is_refined(corpus):
    """The coarse-to-fine map of the knight is full of long slivers along great
    circles, whose chordal area does not vanish as they flip: a refinement
    that measured chordal areas only stalled on it (1.236 -> 1.192)."""
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    c = validate_mesh(V, F)
    S0 = progressive_map(V, F).S
    s0 = _summary(c.V, c.F, S0, c.orientation)
    assert s0["flipped"] == 0 and s0["collapsed"] == 0  # a bijective start
    # nearly degenerate spherical triangles: chordal plane far from radial
    det, N = triple_products(S0, c.F_outward)
    slivers = np.sum(det < 0.1 * np.linalg.norm(N, axis=1))
    assert slivers >= 40  # 5% of the faces (the premise: a sliver-ridden start)
    r = refine_area(c, S=S0)
    _check_result(r, c.V, c.F, c.orientation)
    assert r.details.mean_abs_log_area_ratio_after < 0.5 * s0["mean_abs_log_area_ratio"]
    assert np.all(np.diff(r.details.history["energy"]) < 0)
    # and the slivers are opened up
    det1, N1 = triple_products(r.S, c.F_outward)
    assert np.sum(det1 < 0.1 * np.linalg.norm(N1, axis=1)) < 0.1 * slivers


def test_clipped_residuals_that_point_uphill_do_not_stall_it(corpus):
    """On the progressive map of bumpy the step of the clipped residuals goes
    uphill for the true energy after a few steps (it stalled at 0.48)."""
    V, F = read_mesh(corpus("good/bumpy.off"))
    S0 = progressive_map(V, F).S
    r = refine_area(V, F, S0)
    _check_result(r, V, F)
    assert r.details.stopped != "stalled"
    assert r.details.mean_abs_log_area_ratio_after < 0.25 * r.details.mean_abs_log_area_ratio_before


@pytest.mark.parametrize("kw", [{"sweeps": 0}, {"reuse": 1}, {"reuse": 3, "sweeps": 1}])
def test_options_keep_the_invariants(corpus, kw):
    V, F = read_mesh(corpus("good/bumpy.off"))
    S0 = kernel_map(V, F).S
    r = refine_area(V, F, S0, iters=6, **kw)
    _check_result(r, V, F)
    assert r.details.mean_abs_log_area_ratio_after < 0.5 * r.details.mean_abs_log_area_ratio_before
    assert np.all(np.diff(r.details.history["energy"]) < 0)
    assert len(r.details.history["stiffened"]) == r.details.iterations + 1


def test_refinement_is_deterministic():
    V, F = icosphere(2)
    S0 = mobius_transform(V, [0.1, 0.0, 0.6])
    r1 = refine_area(V * [1.5, 1.0, 0.7], F, S0, iters=5)
    r2 = refine_area(V * [1.5, 1.0, 0.7], F, S0, iters=5)
    assert np.array_equal(r1.S, r2.S)


def test_energy_is_a_barrier_against_flips():
    """The oriented area det[a, b, c] / 2 makes a flipped face cost +inf, even
    when its chordal area is that of a healthy face."""
    V, F = icosphere(2)
    w = np.full(len(F), 1.0 / len(F))
    st = _state(V, F, w, np.log(w))
    assert np.isfinite(st.E)
    S = V.copy()
    S[[0, 5]] = S[[5, 0]]  # folds the two stars
    bad = _state(S, F, w, np.log(w))
    assert bad.E == np.inf
    assert np.all(np.isfinite(bad.lr_c))  # the chordal areas do not see it


def test_sweep_classes_are_independent_sets_covering_every_vertex(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    n = len(V)
    system = _System(F, n, sweeps=1)
    colour = np.full(n, -1)
    for i, (C, f, loc, iq, ir) in enumerate(system.classes):
        assert np.all(colour[C] == -1)
        colour[C] = i
        # each corner: a face of C[loc], with iq, ir its other two vertices
        assert np.all(np.sort(np.column_stack([C[loc], iq, ir]), axis=1)
                      == np.sort(F[f], axis=1))
        assert len(f) == np.sum(np.isin(F, C))
    assert np.all(colour >= 0)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        assert not np.any(colour[F[:, a]] == colour[F[:, b]])
    assert len(system.classes) <= 12
    ei, ej = system.ei, system.ej
    assert len(vertex_colouring(F, n, ei, ej)) == len(system.classes)


def _bipyramid(k):
    """A closed mesh with two vertices of degree ``k`` (outward faces)."""
    t = 2 * np.pi * np.arange(k) / k
    V = np.vstack([np.column_stack([np.cos(t), np.sin(t), np.zeros(k)]),
                   [[0, 0, 1.5], [0, 0, -0.7]]])
    i = np.arange(k)
    j = (i + 1) % k
    F = np.vstack([np.column_stack([np.full(k, k), i, j]),
                   np.column_stack([np.full(k, k + 1), j, i])])
    return V, F.astype(np.int64)


def test_vertices_of_high_degree_are_coloured_and_refined():
    V, F = _bipyramid(80)  # two vertices with 80 neighbours (more than 62 bits)
    system = _System(F, len(V), sweeps=1)
    colour = np.full(len(V), -1)
    for i, (C, *_) in enumerate(system.classes):
        colour[C] = i
    assert np.all(colour >= 0)
    for a, b in ((0, 1), (1, 2), (2, 0)):
        assert not np.any(colour[F[:, a]] == colour[F[:, b]])
    S0 = (V - [0, 0, 0.3]) / np.linalg.norm(V - [0, 0, 0.3], axis=1)[:, None]
    r = refine_area(V, F, S0, iters=5)
    _check_result(r, V, F)
    assert r.details.mean_abs_log_area_ratio_after < r.details.mean_abs_log_area_ratio_before


def test_normal_matrix_pattern_matches_a_direct_assembly():
    V, F = icosphere(2)
    n, m = len(V), len(F)
    system = _System(F, n, sweeps=0)
    rng = np.random.default_rng(3)
    blocks = rng.random((m, 6, 6))
    rows = np.repeat(system.dof, 6, axis=1).ravel()
    cols = np.tile(system.dof, (1, 6)).ravel()
    direct = sp.csr_matrix((blocks.ravel(), (rows, cols)), shape=(2 * n, 2 * n))
    data = np.bincount(system.pos_h, weights=blocks.ravel(), minlength=system.nnz)
    ours = sp.csr_matrix((data, system.indices, system.indptr), shape=(2 * n, 2 * n))
    assert abs(direct - ours).max() < 1e-12
    np.testing.assert_allclose(data[system.pos_diag], direct.diagonal())
    # R: sum over edges of |T_i u_i - T_j u_j|^2
    t1 = np.cross(V, [0.3, 0.4, 0.5])
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    t2 = np.cross(V, t1)
    R = sp.csr_matrix((system.laplacian(t1, t2), system.indices, system.indptr),
                      shape=(2 * n, 2 * n))
    u = rng.standard_normal(2 * n)
    d = u[0::2, None] * t1 + u[1::2, None] * t2
    i, j = system.ei, system.ej
    assert u @ (R @ u) == pytest.approx(0.5 * np.sum((d[i] - d[j]) ** 2), rel=1e-12)


@pytest.mark.parametrize("a", [0.3, 0.7])
def test_zero_flips_in_zero_flips_out_on_crowded_maps(a):
    V, F = icosphere(3)
    S0 = mobius_transform(V, [0.2, -0.1, a])  # bijective, area crowded at a pole
    r = refine_area(V, F, S0, iters=10)
    _check_result(r, V, F)
    assert r.details.mean_abs_log_area_ratio_after < 0.2 * r.details.mean_abs_log_area_ratio_before


def test_inward_wound_mesh():
    V, F = icosphere(2)
    Fi = F[:, ::-1].copy()
    Vd = V * [1.8, 1.0, 0.6]
    S0 = V / np.linalg.norm(V, axis=1)[:, None]
    r = refine_area(Vd, Fi, S0, iters=10)
    _check_result(r, Vd, Fi, orientation=-1)
    assert r.details.mean_abs_log_area_ratio_after < 0.5 * r.details.mean_abs_log_area_ratio_before


def test_zero_iterations_returns_the_start():
    V, F = icosphere(2)
    S0 = mobius_transform(V, [0.0, 0.0, 0.5])
    r = refine_area(V, F, S0, iters=0)
    assert r.details.iterations == 0
    np.testing.assert_allclose(r.S, S0, atol=1e-15)
    assert r.details.mean_abs_log_area_ratio_after == pytest.approx(
        r.details.mean_abs_log_area_ratio_before)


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
    assert rep["method"] == "refine_area"
    assert rep["details"]["iterations"] == r.details.iterations
    assert rep["details"]["mean_abs_log_area_ratio_after"] <= rep["details"][
        "mean_abs_log_area_ratio_before"]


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
        ({"sweeps": -1}, "sweeps must be a non-negative integer"),
        ({"sweeps": 1.5}, "sweeps must be a non-negative integer"),
        ({"sweeps": True}, "sweeps must be a non-negative integer"),
        ({"reuse": True}, "reuse must be a positive integer"),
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


def test_start_with_nearly_collapsed_faces_stays_flip_free():
    # the clamped cotangent Tutte map of a thin-legged octopus: no flipped
    # face but 1,788 faces below float64's resolution (det ~ 1e-30); the
    # sweeps' affine determinant update and the metrics' own formula used to
    # round slivers there to different signs ("29 faces flipped after
    # normalisation; please report this mesh")
    from test_progressive import _octopus

    V, F = _octopus(edge=0.1)
    S0 = tutte_map(V, F, weights="clamped_cotangent", reweight=0, fallback=False).S
    s0 = _summary(V, F, S0)
    assert s0["flipped"] == 0 and s0["collapsed"] > 1000
    r = refine_area(V, F, S0, iters=4, target=0.0, tol=0.0)
    det, _ = triple_products(r.S, F)
    assert r.flips == 0 and np.all(det > 0)
    s = _summary(V, F, r.S)
    assert s["flipped"] == 0 and s["collapsed"] < 0.7 * s0["collapsed"]


def test_uncollapse_stops_as_soon_as_no_face_is_collapsed():
    from test_progressive import _octopus

    V, F = _octopus(edge=0.2)
    S0 = tutte_map(V, F, weights="clamped_cotangent", reweight=0, fallback=False).S
    assert _summary(V, F, S0)["collapsed"] > 100
    r = refine_area(V, F, S0, iters=60, target=0.0, tol=0.0, uncollapse=True)
    assert r.details.stopped == "uncollapsed" and 0 < r.details.iterations < 60
    s = _summary(V, F, r.S)
    assert s["flipped"] == 0 and s["collapsed"] == 0
    # and not one step later than needed: the step before still had some
    again = refine_area(V, F, S0, iters=r.details.iterations - 1, target=0.0, tol=0.0)
    assert _summary(V, F, again.S)["collapsed"] > 0
    # a start without collapsed faces comes back as it is (renormalised)
    r2 = refine_area(V, F, r.S, uncollapse=True)
    assert r2.details.stopped == "uncollapsed" and r2.details.iterations == 0
    np.testing.assert_allclose(r2.S, r.S, rtol=0, atol=1e-15)
