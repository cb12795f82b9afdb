"""Tests of spherical.kernel: the kernel polyhedron and the radial kernel map."""

from __future__ import annotations

import importlib

import manifold3d as m3d
import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.maps.kernel import Kernel, is_star_shaped, kernel, kernel_map
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import validate_mesh

# the module itself (``spherical.kernel`` may also name the function once the
# package re-exports it)
kernel_module = importlib.import_module("spherical.maps.kernel")

# ---------------------------------------------------------------------------
# helpers, written independently of the module under test


def dets(S, F):
    """det[S_a, S_b, S_c] per face."""
    return np.einsum("ij,ij->i", S[F[:, 0]], np.cross(S[F[:, 1]], S[F[:, 2]]))


def plane_margins(V, F, x):
    """Signed distance of x to every face plane, positive on the inner side
    of an outward-wound face, relative to the bounding-box diagonal."""
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n = np.cross(b - a, c - a)
    n /= np.linalg.norm(n, axis=1)[:, None]
    diag = np.linalg.norm(V.max(0) - V.min(0))
    return np.einsum("ij,ij->i", n, a - x) / diag


def icosphere(subdivisions=3):
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices, np.float64), np.asarray(m.faces, np.int64)


def radial_mesh(r_of_u, subdivisions=3):
    """Icosphere with each vertex moved to radius r(u): star-shaped from 0."""
    V, F = icosphere(subdivisions)
    u = V / np.linalg.norm(V, axis=1)[:, None]
    return u * r_of_u(u)[:, None], F


def bumpy(seed, subdivisions=3, amp=0.25):
    rng = np.random.default_rng(seed)
    freqs = rng.uniform(1.5, 4.0, size=(4, 3))
    phases = rng.uniform(0, 2 * np.pi, size=(4, 3))
    amps = amp * rng.uniform(0.3, 1.0, size=4)

    def r(u):
        out = np.ones(len(u))
        for f, p, a in zip(freqs, phases, amps):
            out += a * np.prod(np.sin(u * f + p), axis=1)
        return out

    return radial_mesh(r, subdivisions)


def volume(V, F):
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6.0


def dumbbell():
    """Two balls joined by a thin bar: closed genus 0, not star-shaped."""
    ball = m3d.Manifold.sphere(1.0, 32)
    bar = m3d.Manifold.cylinder(4.0, 0.25, -1.0, 16, True).rotate([0, 90, 0])
    mesh = (ball.translate([-2, 0, 0]) + ball.translate([2, 0, 0]) + bar).to_mesh()
    V = np.asarray(mesh.vert_properties, np.float64)[:, :3]
    F = np.asarray(mesh.tri_verts, np.int64)
    return V, F


def assert_good_map(V, F, S, orientation=1):
    assert S.shape == V.shape and S.dtype == np.float64
    np.testing.assert_allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    D = dets(S, F) * orientation
    assert int(np.sum(D <= 0)) == 0, f"{int(np.sum(D <= 0))} flipped faces"


# ---------------------------------------------------------------------------
# maps of star-shaped meshes


@pytest.mark.parametrize("name", ["good/bumpy.off", "good/boat.obj"])
def test_corpus_star_shaped_maps_without_flips(corpus, name):
    V, F = read_mesh(corpus(name))
    V0, F0 = V.copy(), F.copy()
    S = kernel_map(V, F).S
    assert_good_map(V, F, S)
    np.testing.assert_array_equal(V, V0)  # inputs untouched
    np.testing.assert_array_equal(F, F0)
    # both are non-convex: the kernel is a proper part of the solid
    K = kernel(V, F)
    assert 0 < K.volume < 0.9 * volume(V, F)
    # the centre of projection is inside every face plane (independent check)
    assert plane_margins(V, F, K.center).min() > 0
    # S is the radial projection from K.center
    Y = V - K.center
    np.testing.assert_allclose(S, Y / np.linalg.norm(Y, axis=1)[:, None], atol=1e-12)


def test_corpus_margins_match_manifest(corpus):
    # MANIFEST.md: bumpy +0.109, boat +0.034, knight -0.324 of the diagonal
    for name, expected in [
        ("good/bumpy.off", 0.109),
        ("good/boat.obj", 0.034),
        ("good/decimated-knight.off", -0.324),
    ]:
        ok, margin = is_star_shaped(*read_mesh(corpus(name)))
        assert ok == (expected > 0)
        assert margin == pytest.approx(expected, abs=1e-3)


def test_kernel_polyhedron_properties(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    K = kernel(V, F)
    assert isinstance(K, Kernel)
    diag = np.linalg.norm(V.max(0) - V.min(0))
    # every kernel vertex is inside (or on) every face plane
    margins = np.stack([plane_margins(V, F, p) for p in K.vertices])
    assert margins.min() > -1e-12
    # and each lies on at least three face planes (it is a vertex of the kernel)
    assert (np.sum(np.abs(margins) < 1e-9, axis=1) >= 3).all()
    # the triangles are outward and close up: signed volume == K.volume > 0
    assert volume(K.vertices, K.faces) == pytest.approx(K.volume, rel=1e-9)
    assert K.faces.dtype == np.int64 and K.faces.min() >= 0
    assert K.faces.max() < len(K.vertices)
    # the kernel is convex: its volume is that of the hull of its vertices
    hull = trimesh.Trimesh(K.vertices, K.faces, process=False).convex_hull
    assert hull.volume == pytest.approx(K.volume, rel=1e-9)
    # the Chebyshev ball fits: distance to the nearest plane is the inradius
    m = plane_margins(V, F, K.chebyshev_center)
    assert m.min() == pytest.approx(K.relative_inradius, abs=1e-7)
    assert K.inradius == pytest.approx(K.relative_inradius * diag)
    assert K.relative_inradius == pytest.approx(0.109, abs=1e-3)
    # the centre is the centroid of the kernel polyhedron
    c = trimesh.Trimesh(K.vertices, K.faces, process=False).center_mass
    np.testing.assert_allclose(K.center, c, atol=1e-9 * diag)


def test_convex_mesh_is_its_own_kernel():
    V, F = icosphere(3)
    K = kernel(V, F)
    assert K.volume == pytest.approx(volume(V, F), rel=1e-9)
    assert len(K.vertices) == len(V)
    assert K.n_planes == len(F)
    np.testing.assert_allclose(K.center, 0.0, atol=1e-12)
    # a unit icosphere maps to itself
    np.testing.assert_allclose(kernel_map(V, F).S, V, atol=1e-12)


def test_box_with_coplanar_faces_is_its_own_kernel():
    box = trimesh.creation.box(extents=(1.0, 2.0, 3.0)).subdivide().subdivide()
    V, F = np.asarray(box.vertices), np.asarray(box.faces, np.int64)
    K = kernel(V, F)
    assert K.volume == pytest.approx(6.0, rel=1e-12)
    assert len(K.vertices) == 8  # the 6 planes repeat over 192 faces
    assert K.relative_inradius == pytest.approx(0.5 / np.sqrt(14.0))
    assert_good_map(V, F, kernel_map(V, F).S)


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_perturbed_icospheres_map_without_flips(seed):
    V, F = bumpy(seed)
    S = kernel_map(V, F).S
    assert_good_map(V, F, S)
    K = kernel(V, F)
    assert K.volume < volume(V, F)  # non-convex
    assert plane_margins(V, F, K.center).min() > 0


def test_l_shape_kernel_is_the_corner_cube():
    # two 5x1x1 bars joined in an L: the kernel is exactly the unit corner
    # cube, and every centroid of the L lies outside it (so the Chebyshev LP
    # gives the interior point); projecting from the vertex centroid flips
    # faces, projecting from the kernel does not
    mesh = (m3d.Manifold.cube([5, 1, 1]) + m3d.Manifold.cube([1, 5, 1])).to_mesh()
    V = np.asarray(mesh.vert_properties, np.float64)[:, :3]
    F = np.asarray(mesh.tri_verts, np.int64)
    assert volume(V, F) == pytest.approx(9.0)
    for naive in [V.mean(axis=0), trimesh.Trimesh(V, F, process=False).center_mass]:
        assert plane_margins(V, F, naive).min() < 0
    Y = V - V.mean(axis=0)
    assert np.sum(dets(Y / np.linalg.norm(Y, axis=1)[:, None], F) <= 0) > 0
    K = kernel(V, F)
    assert K.volume == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_allclose(np.sort(K.vertices, axis=0),
                               np.repeat([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]], 4, axis=0),
                               atol=1e-12)
    np.testing.assert_allclose(K.center, 0.5, atol=1e-12)
    np.testing.assert_allclose(K.chebyshev_center, 0.5, atol=1e-7)
    assert K.inradius == pytest.approx(0.5, abs=1e-9)
    assert_good_map(V, F, kernel_map(V, F).S)


def test_inward_wound_copy_maps_with_its_own_winding(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    Fin = F[:, ::-1].copy()
    assert validate_mesh(V, Fin).orientation == -1
    S_out = kernel_map(V, F).S
    S_in = kernel_map(V, Fin).S
    np.testing.assert_allclose(S_in, S_out, atol=1e-14)  # per vertex: same map
    assert (dets(S_in, Fin) < 0).all()  # correct for inward faces
    assert_good_map(V, Fin, S_in, orientation=-1)
    K_in, K_out = kernel(V, Fin), kernel(V, F)
    assert K_in.volume == pytest.approx(K_out.volume, rel=1e-12)


def test_inward_perturbed_icosphere():
    V, F = bumpy(7)
    Fin = F[:, ::-1]
    S = kernel_map(V, Fin).S
    assert (dets(S, Fin) < 0).all()


def test_a_validated_mesh_is_reused(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    check = validate_mesh(V, F)
    r = kernel_map(check)
    S, K = r.S, r.details.kernel
    np.testing.assert_array_equal(S, kernel_map(V, F).S)
    np.testing.assert_array_equal(K.center, kernel(V, F).center)
    check_in = validate_mesh(V, F[:, ::-1])
    S_in = kernel_map(check_in).S
    assert_good_map(V, check_in.F, S_in, -1)
    # with a given centre the kernel is not computed
    r_c = kernel_map(check, center=K.center)
    S_c, K_c = r_c.S, r_c.details.kernel
    assert K_c is None
    np.testing.assert_allclose(S_c, S)


# ---------------------------------------------------------------------------
# the centre= option


def test_given_center_inside_the_kernel(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    K = kernel(V, F)
    np.testing.assert_allclose(kernel_map(V, F, center=K.center).S, kernel_map(V, F).S)
    S = kernel_map(V, F, center=list(K.chebyshev_center)).S
    assert_good_map(V, F, S)
    Y = V - K.chebyshev_center
    np.testing.assert_allclose(S, Y / np.linalg.norm(Y, axis=1)[:, None], atol=1e-12)


def test_given_center_outside_the_kernel_raises(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    K = kernel(V, F)
    outside = K.center + 0.5 * (V.max(0) - V.min(0)) * np.array([1.0, 0.0, 0.0])
    msg = r"not inside the kernel.*outside the plane of face"
    with pytest.raises(errors.NotStarShaped, match=msg) as info:
        kernel_map(V, F, center=outside)
    bad = info.value.indices
    assert len(bad) > 0 and (plane_margins(V, F, outside)[bad] <= 1e-6).all()
    # inside the kernel but closer to a face plane than the safe margin
    with pytest.raises(errors.NotStarShaped,
                       match=r"min_inradius=0.5: it is only 0\.1.* inside the plane"):
        kernel_map(V, F, center=K.center, min_inradius=0.5)


@pytest.mark.parametrize(
    "center, err, match",
    [
        ([0.0, 0.0], errors.ArrayShapeError, r"shape \(3,\)"),
        ([0.0, np.nan, 0.0], errors.NonFiniteError, "finite"),
        (["a", "b", "c"], errors.ArrayShapeError, "3 real numbers"),
    ],
)
def test_given_center_must_be_a_point(center, err, match):
    V, F = icosphere(1)
    with pytest.raises(err, match=match):
        kernel_map(V, F, center=center)


# ---------------------------------------------------------------------------
# meshes that are not star-shaped, or barely


def test_knight_is_not_star_shaped(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    with pytest.raises(errors.NotStarShaped, match=r"not star-shaped.*0\.324 of the "
                       r"bounding-box diagonal outside.*method='tutte'") as info:
        kernel_map(V, F)
    assert info.value.inradius == pytest.approx(-0.324, abs=1e-3)
    with pytest.raises(errors.NotStarShaped, match="not star-shaped"):
        kernel(V, F)
    assert is_star_shaped(V, F)[0] is False


def test_horse_inward_and_not_star_shaped(corpus):
    V, F = read_mesh(corpus("good/horse.ply"))
    with pytest.raises(errors.NotStarShaped, match="not star-shaped") as info:
        kernel_map(V, F)
    assert info.value.inradius == pytest.approx(-0.381, abs=2e-3)


def test_dumbbell_is_not_star_shaped():
    V, F = dumbbell()
    validate_mesh(V, F)  # a valid closed genus-0 mesh
    with pytest.raises(errors.NotStarShaped, match="not star-shaped") as info:
        kernel_map(V, F)
    r = info.value.inradius
    assert r < 0
    # the worst faces really are that far from the best point: no point of
    # the mesh's bounding box does better than r (checked on a grid)
    g = np.linspace(-1, 1, 9)
    grid = np.stack(np.meshgrid(2.5 * g, g, g), -1).reshape(-1, 3)
    best = max(plane_margins(V, F, x).min() for x in grid)
    assert best <= r + 1e-9
    ok, margin = is_star_shaped(V, F)
    assert not ok and margin == pytest.approx(r)


def test_thin_kernel_raises():
    # a convex slab 1e-7 thick: star-shaped, but its kernel (itself) is too thin
    slab = trimesh.creation.box(extents=(1.0, 1.0, 1e-7))
    V, F = np.asarray(slab.vertices), np.asarray(slab.faces, np.int64)
    with pytest.raises(errors.NotStarShaped, match=r"too thin.*inradius is 3\.54e-08 "
                       r"of the bounding-box diagonal, below.*min_inradius=1e-06"):
        kernel_map(V, F)
    with pytest.raises(errors.NotStarShaped, match="too thin") as info:
        kernel(V, F)
    assert info.value.inradius == pytest.approx(0.5e-7 / np.sqrt(2.0), rel=1e-3)
    ok, margin = is_star_shaped(V, F)
    assert not ok and margin == pytest.approx(info.value.inradius, rel=1e-3)
    assert is_star_shaped(V, F, min_inradius=0.0)[0] is True
    # with a smaller safe margin it maps fine
    assert_good_map(V, F, kernel_map(V, F, min_inradius=1e-9).S)


def test_min_inradius_threshold_on_a_real_mesh(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    with pytest.raises(errors.NotStarShaped,
                       match=r"inradius is 0\.109.*min_inradius=0\.2"):
        kernel(V, F, min_inradius=0.2)
    with pytest.raises(ValueError, match="min_inradius must be"):
        kernel(V, F, min_inradius=-1.0)


def test_flips_after_projection_are_never_returned(corpus, monkeypatch):
    # simulate a numerically wrong kernel centre: the flip check must catch it
    V, F = read_mesh(corpus("good/bumpy.off"))
    good = kernel(V, F)
    wrong = good.center + np.array([2.0 * (V[:, 0].max() - good.center[0]), 0, 0])
    bad = Kernel(**{**good.__dict__, "center": wrong})
    monkeypatch.setattr(kernel_module, "kernel", lambda check, **kw: bad)
    with pytest.raises(errors.MethodError, match=r"flipped \d+ faces"):
        kernel_map(V, F)


# ---------------------------------------------------------------------------
# invalid input


@pytest.mark.parametrize("fn", [kernel, kernel_map, is_star_shaped])
def test_invalid_meshes_raise_validation_errors(corpus, fn):
    V, F = icosphere(1)
    with pytest.raises(errors.OpenBoundaryError, match="not closed"):
        fn(V, F[1:])
    with pytest.raises(errors.FaceIndexError, match="out of range"):
        fn(V, np.where(F == 0, len(V), F))
    with pytest.raises(errors.ArrayShapeError, match=r"shape \(n, 3\)"):
        fn(V[:, :2], F)
    with pytest.raises(errors.GenusError, match="genus"):
        fn(*read_mesh(corpus("bad/torus_genus1.obj")))


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/horse.ply"])
def test_auto_decision_stops_early_with_a_true_bound(corpus, name):
    # ``decide`` (used by --method auto) stops the cutting-plane LP at the
    # first subset of planes that proves the mesh is not star-shaped: the
    # answer is the same, and its violation never exceeds the exact one
    V, F = read_mesh(corpus(name))
    check = validate_mesh(V, F)
    with pytest.raises(errors.NotStarShaped) as exact:
        kernel_module.kernel(check)
    with pytest.raises(errors.NotStarShaped, match="at least") as early:
        kernel_module.kernel(check, decide=True)
    assert exact.value.inradius <= early.value.inradius <= 0
    assert len(early.value.indices) > 0


def test_auto_decision_refutes_a_large_mesh_on_sampled_planes(corpus, monkeypatch):
    # above 4 * _SAMPLE faces the planes of every k-th face are tried first;
    # on the horse they already prove it is not star-shaped, so the planes
    # of all faces (``_candidates``) are never built
    V, F = read_mesh(corpus("good/horse.ply"))
    check = validate_mesh(V, F)
    assert len(check.F) > 4 * kernel_module._SAMPLE

    def no_full_planes(check):
        raise AssertionError("the sampled planes should have decided")

    monkeypatch.setattr(kernel_module, "_candidates", no_full_planes)
    with pytest.raises(errors.NotStarShaped, match="at least") as early:
        kernel_module.kernel(check, decide=True)
    # the violation found on the sample is a true lower bound of the exact one
    assert -0.381 - 2e-3 <= early.value.inradius <= 0


def test_auto_decision_keeps_a_large_star_shaped_mesh():
    # a perturbed icosphere of 81,920 faces: the sample refutes nothing and
    # the full test returns the kernel, as without ``decide``
    m = trimesh.creation.icosphere(subdivisions=6)
    V = np.asarray(m.vertices, dtype=np.float64)
    F = np.asarray(m.faces, dtype=np.int64)
    rng = np.random.default_rng(3)
    V = V * (1.0 + 0.05 * rng.standard_normal(len(V)))[:, None]
    check = validate_mesh(V, F)
    assert len(check.F) > 4 * kernel_module._SAMPLE
    a = kernel_module.kernel(check, decide=True)
    b = kernel_module.kernel(check)
    assert a.relative_inradius == pytest.approx(b.relative_inradius)


def test_an_lp_with_numerical_difficulties_is_solved_again():
    # a 42-vertex CSG union found by the property tests: HiGHS at the kernel's
    # tight tolerances stopped with 'model status Unknown' (numerical
    # difficulties), which made `auto` fail with a MethodError; the LP is
    # solved again at HiGHS's own tolerances, and auto gives way on a kernel
    # failure as on an empty kernel
    from pathlib import Path

    from spherical.maps.parameterize import parameterize

    V, F = read_mesh(Path(__file__).with_name("data") / "kernel_lp_retry.obj")
    r = kernel_map(V, F)
    assert r.flipped == 0 and r.collapsed == 0
    assert parameterize(V, F).bijective
