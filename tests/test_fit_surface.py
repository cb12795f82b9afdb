"""Remeshes that follow the surface: points inserted where a sphere grid or
Delaunay samples are too coarse for a part the map shrinks."""

import argparse

import numpy as np
import pytest

from remesh import delaunay_remesh, grid_remesh, normal_flips
from remesh.cli import quality_warnings
from remesh.fit_surface import TOLERANCE, check_tolerance
from spherical import balanced_map, icosphere
from spherical.mesh.shapes import creature
from spherical.mesh.validate import validate_mesh
from spherical.sphere.pull_back import pull_back


@pytest.fixture(scope="module")
def limbs():
    # a ball with bent thin limbs: the balanced map still shrinks the limbs
    # (area ratios near 100), so a level-4 icosphere misses their tips
    V, F = creature(1, edge=0.3)
    m = balanced_map(V, F)
    assert m.flipped == 0
    return m.V, m.F, m.S


@pytest.fixture(scope="module")
def grids(limbs):
    V, F, S = limbs
    raw = grid_remesh(V, F, S, level=4, tolerance=None, samples=5000)
    fit = grid_remesh(V, F, S, level=4, samples=5000)
    return raw, fit


def test_the_grid_alone_misses_the_limbs_and_the_fitted_one_does_not(limbs, grids):
    V, F, S = limbs
    raw, fit = grids
    assert raw.report["hausdorff"] > 0.015  # the case is real
    assert "surface_fit" not in raw.report
    rep = fit.report
    assert rep["hausdorff"] < 0.01 and rep["hausdorff"] < 0.5 * raw.report["hausdorff"]
    assert rep["mean_distance"] < raw.report["mean_distance"]
    # still closed, manifold, genus 0, and no face facing backwards
    validate_mesh(fit.V, fit.F)
    assert rep["closed"] and rep["genus"] == 0
    assert rep["normal_flips"] == 0 == normal_flips(V, F, S, fit.V, fit.F, fit.sphere)
    # the grid's points come first, unchanged but for those the repair
    # moved; every vertex is its sphere point pulled back through the map
    P, _ = icosphere(4)
    moved = np.sum(np.any(fit.sphere[: len(P)] != P, axis=1))
    assert moved <= rep["normal_fix"]["moved"] < 0.05 * len(P)
    assert np.allclose(pull_back(V, F, S, fit.sphere).points, fit.V, atol=1e-9)
    sf = rep["surface_fit"]
    assert sf["tolerance"] == TOLERANCE and sf["inserted"] > 0 and sf["rounds"] > 0
    assert sf["initial_deviation"] > TOLERANCE >= sf["deviation"]
    cav = rep["normal_fix"].get("cavities", {"added": 0, "removed": 0})
    assert len(fit.V) == (len(P) + sf["inserted"] + rep["normal_fix"]["inserted"]
                          + cav["added"] - cav["removed"])
    assert sf["inserted"] <= 0.25 * len(P)                 # the fit's budget


def test_delaunay_samples_are_completed_too(limbs):
    V, F, S = limbs
    copies = [x.copy() for x in (V, F, S)]
    raw = delaunay_remesh(V, F, S, 1500, tolerance=None, samples=5000)
    fit = delaunay_remesh(V, F, S, 1500, samples=5000)
    assert raw.report["hausdorff"] > 0.02
    assert fit.report["hausdorff"] < 0.5 * raw.report["hausdorff"]
    assert fit.report["normal_flips"] == 0 and fit.report["genus"] == 0
    assert len(fit.F) == 2 * len(fit.V) - 4
    for a, b in zip((V, F, S), copies):  # the caller's arrays are untouched
        assert np.array_equal(a, b)


def test_a_surface_the_grid_follows_gets_no_points():
    # an icosphere remeshed by the icosphere it was subdivided from: every
    # grid vertex is a mesh vertex, so nothing is far and nothing is added
    V, F = icosphere(3)
    r = grid_remesh(2.0 * V, F, V, level=3, samples=2000)
    assert r.report["surface_fit"]["inserted"] == 0
    assert len(r.V) == len(V) and r.report["hausdorff"] < 1e-9


def test_a_uv_grid_is_refined_only_by_the_repair(limbs):
    # a UV grid is not a Delaunay triangulation (its quads are cocircular),
    # so no hull is taken again: its faces are kept away from the repairs
    V, F, S = limbs
    r = grid_remesh(V, F, S, grid="uv", rows=12, cols=24, samples=2000)
    assert "surface_fit" not in r.report
    assert r.report["genus"] == 0 and r.report["closed"]


@pytest.mark.parametrize("bad", [-0.1, 1.0, "x", True, [0.1]])
def test_tolerance_errors_name_the_keyword(bad, limbs):
    with pytest.raises(ValueError, match="tolerance must be"):
        check_tolerance(bad)
    V, F, S = limbs
    with pytest.raises(ValueError, match="tolerance must be"):
        grid_remesh(V, F, S, level=1, tolerance=bad, quality=False)


def test_check_tolerance_values():
    assert check_tolerance(None) is None and check_tolerance(0) is None
    assert check_tolerance(0.01) == 0.01


def test_the_warning_names_the_tolerance_when_it_was_off():
    report = {"hausdorff": 0.02, "normal_flips": 0}
    args = argparse.Namespace(delaunay=None, sampling="fibonacci", tolerance=None,
                              no_repair=False, chart=None)
    (text,) = quality_warnings(report, {"method": "balanced"}, args)
    assert "2.00%" in text and "--tolerance" in text
    args.no_repair = True
    (text,) = quality_warnings(report, {"method": "balanced"}, args)
    assert "--no-repair" in text


def test_far_faces_are_split_and_the_embedding_kept():
    # a coarse icosphere pulled back onto a fine one: its big flat faces lie
    # up to 1.4% of the diagonal inside the round surface; the splits bring
    # them closer with every new face positively wound and facing outwards
    from remesh.fit_surface import split_far_faces
    from remesh.pulled_triangulation import AGREE, PulledTriangulation, sphere_dets
    from spherical.sphere.locate import SphereLocator

    V0, F0 = icosphere(4)
    P, G = icosphere(1)
    loc = SphereLocator(V0, F0)
    pb = pull_back(V0, F0, V0, P, locator=loc)
    diag = np.linalg.norm(V0.max(axis=0) - V0.min(axis=0))
    limit = 0.01 * diag
    args = (P.copy(), G.copy(), pb.points.copy(), pb.face.copy(), pb.bary.copy())
    before = [a.copy() for a in args]
    P2, G2, X2, face2, bary2, rep = split_far_faces(
        V0, F0, *args, locator=loc, orientation=1, limit=limit, max_insert=8.0)
    assert all(np.array_equal(a, b) for a, b in zip(args, before))  # inputs kept
    assert rep["far"] > 0 and rep["splits"] > 0
    assert rep["deviation"] < 0.6 * rep["initial_deviation"]
    assert np.array_equal(P2[:len(P)], P)  # the given points first, unmoved
    assert (sphere_dets(P2[G2]) > 0).all()
    assert len(P2) - len(G2) / 2 == 2     # closed, genus 0: V - E + F = 2
    validate_mesh(X2, G2)                  # raises unless closed, manifold, genus 0
    T = PulledTriangulation(V0, F0, P2, G2, X2, face2, bary2, locator=loc)
    assert (T.cos > AGREE).all()
    np.testing.assert_allclose(np.linalg.norm(X2, axis=1), 1.0, atol=0.01)
