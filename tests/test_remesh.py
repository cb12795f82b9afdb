"""Remeshing by pull-back: exact reproduction, closed genus-0 results, quality."""

import numpy as np
import pytest

from remesh import (
    delaunay_remesh,
    fibonacci_sphere,
    grid_remesh,
    remesh_quality,
    spherical_delaunay,
)
from spherical import errors, icosphere
from spherical.mesh.io import bundled_mesh, read_mesh
from spherical.mesh.validate import mesh_info, validate_mesh


@pytest.fixture(scope="module")
def blob():
    # the bundled blob is star-shaped about the origin (every face plane is
    # at least 0.6 from it), so the radial map from the origin is bijective
    V, F = read_mesh(bundled_mesh())
    S = V / np.linalg.norm(V, axis=1)[:, None]
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()
    return V, F, S


def diag(V):
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


@pytest.mark.parametrize("grid, kw", [("icosphere", {"level": 3}),
                                      ("uv", {"rows": 20, "cols": 40})])
def test_grid_remesh_is_closed_genus0_and_close(blob, grid, kw):
    V, F, S = blob
    r = grid_remesh(V, F, S, grid=grid, **kw, samples=5000)
    validate_mesh(r.V, r.F)  # closed, manifold, genus 0
    rep = r.report
    assert rep["closed"] and rep["manifold"] and rep["genus"] == 0
    assert rep["normal_flips"] == 0
    assert rep["hausdorff"] < 0.02
    assert rep["mean_distance"] < 0.002
    assert 0 < rep["min_angle"] <= rep["mean_min_angle"] <= 60


@pytest.mark.parametrize("sampling", ["fibonacci", "area", "curvature", "random"])
def test_delaunay_remesh(blob, sampling):
    V, F, S = blob
    r = delaunay_remesh(V, F, S, 1500, sampling=sampling, samples=5000)
    validate_mesh(r.V, r.F)
    assert len(r.F) == 2 * len(r.V) - 4
    assert r.report["normal_flips"] == 0
    assert r.report["hausdorff"] < 0.05


def test_inward_mesh_remesh_keeps_winding(blob):
    V, F, S = blob
    r = grid_remesh(V, F[:, ::-1], S, level=2, samples=2000)
    assert validate_mesh(r.V, r.F).orientation == -1
    assert r.report["normal_flips"] == 0


def test_spherical_delaunay_closed_and_hemisphere():
    P = fibonacci_sphere(200)
    G = spherical_delaunay(P)
    info = mesh_info(P, G)
    assert info["closed"] and info["genus"] == 0
    a, b, c = P[G[:, 0]], P[G[:, 1]], P[G[:, 2]]
    assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()
    # points in one hemisphere: an open disc, no lid, outward
    H = P[P[:, 2] > 0.2]
    G = spherical_delaunay(H)
    info = mesh_info(H, G)
    assert info["boundary_loops"] == 1 and info["euler"] == 1
    a, b, c = H[G[:, 0]], H[G[:, 1]], H[G[:, 2]]
    assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()


def test_spherical_delaunay_errors():
    with pytest.raises(errors.MeshError, match="at least 4 points"):
        spherical_delaunay(np.eye(3))
    t = np.linspace(0, 2 * np.pi, 10, endpoint=False)
    circle = np.stack([np.cos(t), np.sin(t), 0 * t], axis=1)
    with pytest.raises(errors.MeshError, match="great circle"):
        spherical_delaunay(circle)


def test_map_errors(blob):
    V, F, S = blob
    with pytest.raises(errors.ArrayShapeError, match="shape of V"):
        grid_remesh(V, F, S[:-1])
    with pytest.raises(errors.ArrayShapeError, match="not made of unit vectors"):
        grid_remesh(V, F, 2 * S)
    with pytest.raises(errors.OpenBoundaryError):
        grid_remesh(V, F[1:], S)
    with pytest.raises(ValueError, match="unknown grid"):
        grid_remesh(V, F, S, grid="hex")
    with pytest.raises(ValueError, match="unknown sampling"):
        delaunay_remesh(V, F, S, 100, sampling="poisson")


def test_a_prepared_mesh_is_validated_once(blob, monkeypatch):
    import spherical.mesh.validate as validate
    from remesh import sphere_triangulation_remesh

    V, F, S = blob
    calls = []
    real = validate.validate_mesh
    monkeypatch.setattr(validate, "validate_mesh",
                        lambda *a: calls.append(1) or real(*a))
    r = delaunay_remesh(V, F, S, 500, quality=False)
    assert calls == [1]  # and not again by sphere_triangulation_remesh
    check = validate.prepare(V, F)
    assert calls == [1, 1]
    again = delaunay_remesh(check, None, S, 500, quality=False)
    P, G = icosphere(2)
    grid = sphere_triangulation_remesh(check, None, S, P, G, quality=False,
                                       delaunay=True)
    assert calls == [1, 1]
    assert np.array_equal(again.V, r.V) and np.array_equal(again.F, r.F)
    assert np.array_equal(grid.V, grid_remesh(V, F, S, level=2, quality=False).V)
    with pytest.raises(errors.ArrayShapeError, match="MeshCheck already holds"):
        grid_remesh(check, F, S)


def test_quality_of_identical_meshes_is_zero_distance():
    V, F = icosphere(2)
    q = remesh_quality(V, F, V, F, samples=1000)
    assert q["hausdorff"] < 1e-12 and q["mean_distance"] < 1e-12
    assert q["closed"] and q["genus"] == 0


def test_area_sampling_of_an_unbalanced_map_still_closes(blob):
    # a map that crowds the surface into a small cap leaves most of the
    # sphere without area samples; the uniform share keeps the hull closed
    from spherical import flipped_faces, mobius_transform

    V, F, S = blob
    T = mobius_transform(S, [0.0, 0.0, 0.95])
    assert len(flipped_faces(T, F)) == 0
    pure = delaunay_remesh(V, F, T, 800, sampling="area", uniform_fraction=0.0,
                           quality=False, tolerance=None)
    assert not mesh_info(pure.V, pure.F)["closed"]  # the failure mode
    r = delaunay_remesh(V, F, T, 800, sampling="area", samples=2000)
    assert r.report["closed"] and r.report["genus"] == 0
    with pytest.raises(ValueError, match="uniform_fraction"):
        delaunay_remesh(V, F, T, 100, sampling="area", uniform_fraction=1.0)
