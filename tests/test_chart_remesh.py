"""Chart remeshing: a disc chart triangulated, pulled back, its seam welded."""

import dataclasses

import numpy as np
import pytest

from cutting import Atlas, disk_atlas, latlong_atlas
from remesh import ChartRemesh, chart_remesh, normal_flips
from spherical import errors, icosphere
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import mesh_info


def diag(V):
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def distance_to(V, F, P):
    import igl

    d2, _, _ = igl.point_mesh_squared_distance(P, V, F)
    return np.sqrt(np.maximum(d2, 0.0))


@pytest.fixture(scope="module")
def blob():
    # a bumpy icosphere: star-shaped about the origin, so V / |V| is a
    # bijective spherical map to check normals with remesh.normal_flips
    S, F = icosphere(3)
    V = S * (1.0 + 0.15 * np.sin(3.0 * S[:, :1]) * np.cos(2.0 * S[:, 1:2]))
    return V, F, S, disk_atlas(V, F)


@pytest.fixture(scope="module")
def bumpy(request):
    from conftest import corpus_path

    V, F = read_mesh(corpus_path("good/bumpy.off"))
    return V, F, disk_atlas(V, F)


@pytest.fixture(scope="module")
def spot():
    from conftest import corpus_path

    V, F = read_mesh(corpus_path("good/spot.obj"))
    return V, F, disk_atlas(V, F)


def assert_closed_genus0(r):
    info = mesh_info(r.V, r.F)
    assert info["closed"] and info["manifold"], info["problems"]
    assert info["genus"] == 0 and info["components"] == 1
    assert info["degenerate_faces"] == 0 and info["duplicate_faces"] == 0
    assert r.report["closed"] and r.report["genus"] == 0


def assert_on_surface(V, F, r):
    # every new vertex is its barycentric point on its original face ...
    P = np.einsum("qc,qcj->qj", r.bary, V[F[r.face]])
    assert np.abs(P - r.V).max() <= 1e-12 * diag(V)
    assert (r.bary >= 0).all() and np.allclose(r.bary.sum(axis=1), 1.0)
    # ... and so on the original surface
    assert distance_to(V, F, r.V).max() <= 1e-9 * diag(V)


@pytest.mark.parametrize("sampling", ["grid", "area"])
def test_blob_chart_remesh_closes_up(blob, sampling):
    V, F, S, atlas = blob
    r = chart_remesh(V, F, atlas, resolution=24, sampling=sampling)
    assert isinstance(r, ChartRemesh) and r.sphere is None
    assert r.V.dtype == np.float64 and r.F.dtype == np.int64
    assert_closed_genus0(r)
    assert_on_surface(V, F, r)
    # wound like the original: positive volume and no face against the map
    assert mesh_info(r.V, r.F)["orientation"] == "outward"
    Sn = r.V / np.linalg.norm(r.V, axis=1)[:, None]
    assert normal_flips(V, F, S, r.V, r.F, Sn) == 0
    assert r.report["normal_flips"] == 0
    assert r.report["hausdorff"] < 0.02


def test_seam_is_welded_and_sampled_on_both_sides(blob):
    V, F, _, atlas = blob
    r = chart_remesh(V, F, atlas, resolution=24, quality=False)
    # the seam: welded chart boundary, every seam edge between two faces
    from spherical.mesh.topology import unique_edges

    E, count, _ = unique_edges(r.F)
    n = len(r.V)
    where = np.searchsorted(E[:, 0] * n + E[:, 1], r.seam[:, 0] * n + r.seam[:, 1])
    assert (count[where] == 2).all()
    # a seam vertex has one chart position per seam edge at it (two along a
    # seam path, one at a seam tip, three at a branch), the others one
    corners = r.F.ravel()
    uv = r.uv.reshape(-1, 2)
    seam_v, degree = np.unique(r.seam, return_counts=True)
    distinct = np.array([len(np.unique(uv[corners == v].round(12), axis=0))
                         for v in seam_v])
    assert np.array_equal(distinct, degree)
    assert (degree == 2).sum() > 0.8 * len(seam_v)
    inner = np.setdiff1d(np.arange(n), seam_v)[:50]
    assert all(len(np.unique(uv[corners == v].round(12), axis=0)) == 1
               for v in inner)
    # the seam vertices lie on the original seam edges
    A, B = V[atlas.seam[:, 0]], V[atlas.seam[:, 1]]
    P = r.V[seam_v]
    t = np.clip(np.einsum("pej,ej->pe", P[:, None] - A[None], B - A)
                / np.einsum("ej,ej->e", B - A, B - A), 0, 1)
    d = np.linalg.norm(P[:, None] - (A[None] + t[..., None] * (B - A)[None]), axis=2)
    assert d.min(axis=1).max() < 1e-12 * diag(V)
    # each seam edge is split finely: no seam piece longer than the chart spacing
    assert np.linalg.norm(r.uv[:, 1] - r.uv[:, 0], axis=1).max() < 0.2


def test_without_flips_and_coarsening(blob):
    V, F, _, atlas = blob
    r = chart_remesh(V, F, atlas, resolution=24, flip=False, coarsen=False)
    assert_closed_genus0(r)
    assert r.report["edge_flips"] == 0 and r.report["seam_vertices_dropped"] == 0
    # every mesh vertex on the seam is then a vertex of the new mesh
    seam_v = np.unique(atlas.seam)
    d = np.linalg.norm(r.V[:, None] - V[seam_v][None], axis=2).min(axis=0)
    assert d.max() < 1e-12
    # the flips improve the 3D angles; coarsening keeps the surface as close
    r2 = chart_remesh(V, F, atlas, resolution=24)
    assert r2.report["mean_min_angle"] >= r.report["mean_min_angle"]
    assert r2.report["edge_flips"] > 0


def test_linear_attribute_is_reproduced_exactly(blob):
    V, F, _, atlas = blob
    A = np.array([[1.0, -2.0, 0.5], [0.3, 0.0, 4.0]])
    f = V @ A.T + np.array([7.0, -1.0])
    r = chart_remesh(V, F, atlas, resolution=16, quality=False,
                     attributes={"f": f, "x": V[:, 0]})
    assert np.allclose(r.attributes["f"], r.V @ A.T + [7.0, -1.0], rtol=0,
                       atol=1e-12)
    assert np.allclose(r.attributes["x"], r.V[:, 0], rtol=0, atol=1e-13)
    assert r.attributes["f"].shape == (len(r.V), 2)


def test_inward_winding_is_kept(blob):
    V, F, S, _ = blob
    Fi = F[:, ::-1].copy()
    r = chart_remesh(V, Fi, disk_atlas(V, Fi), resolution=16)
    assert_closed_genus0(r)
    assert mesh_info(r.V, r.F)["orientation"] == "inward"
    Sn = r.V / np.linalg.norm(r.V, axis=1)[:, None]
    assert normal_flips(V, Fi, S, r.V, r.F, Sn, orientation=-1) == 0


def test_inputs_are_not_modified(blob):
    V, F, _, atlas = blob
    before = [x.copy() for x in (V, F, atlas.UV_cut, atlas.F_cut, atlas.parent)]
    pts = atlas.UV_cut[atlas.F_cut[:40]].mean(axis=1)
    pc = pts.copy()
    chart_remesh(V, F, atlas, resolution=8, points=pts, quality=False)
    for a, b in zip((V, F, atlas.UV_cut, atlas.F_cut, atlas.parent), before):
        assert np.array_equal(a, b)
    assert np.array_equal(pts, pc)


def test_given_points_are_vertices(blob):
    V, F, _, atlas = blob
    # the centroids of some chart triangles, well inside the chart
    from spherical.mesh.topology import boundary_edges

    B = np.unique(boundary_edges(atlas.F_cut))
    inner = ~np.isin(atlas.F_cut, B).any(axis=1)
    f = np.flatnonzero(inner)[::7]
    pts = atlas.UV_cut[atlas.F_cut[f]].mean(axis=1)
    r = chart_remesh(V, F, atlas, resolution=10, points=pts)
    assert_closed_genus0(r)
    assert r.report["sampling"] == "points"
    # the pulled-back centroids are the 3D centroids of their faces
    want = V[F[f]].mean(axis=1)
    d = np.linalg.norm(r.V[:, None] - want[None], axis=2).min(axis=0)
    assert (d < 1e-12).sum() >= 0.9 * len(f)  # a few fall in the boundary band


def test_deterministic(blob):
    V, F, _, atlas = blob
    r1 = chart_remesh(V, F, atlas, resolution=16, sampling="area", seed=3,
                      quality=False)
    r2 = chart_remesh(V, F, atlas, resolution=16, sampling="area", seed=3,
                      quality=False)
    assert np.array_equal(r1.V, r2.V) and np.array_equal(r1.F, r2.F)


def test_latlong_chart_closes_up(blob):
    V, F, S, _ = blob
    atlas = latlong_atlas(V, F, S)
    r = chart_remesh(V, F, atlas, resolution=24)
    assert_closed_genus0(r)
    assert_on_surface(V, F, r)
    Sn = r.V / np.linalg.norm(r.V, axis=1)[:, None]
    assert normal_flips(V, F, S, r.V, r.F, Sn) == 0


@pytest.mark.parametrize("sampling", ["grid", "area"])
def test_bumpy(bumpy, sampling):
    V, F, atlas = bumpy
    r = chart_remesh(V, F, atlas, resolution=64, sampling=sampling)
    assert_closed_genus0(r)
    assert_on_surface(V, F, r)
    assert mesh_info(r.V, r.F)["orientation"] == mesh_info(V, F)["orientation"]
    q = r.report
    assert q["normal_flips"] == 0
    assert q["hausdorff"] < 0.01 and q["mean_distance"] < 0.002
    assert q["min_angle"] > 5.0 and q["mean_min_angle"] > 35.0
    # finer chart spacing -> closer to the surface
    r2 = chart_remesh(V, F, atlas, resolution=16, sampling=sampling)
    assert r2.report["mean_distance"] > q["mean_distance"]


def test_spot(spot):
    V, F, atlas = spot
    r = chart_remesh(V, F, atlas, resolution=96, sampling="area")
    assert_closed_genus0(r)
    assert_on_surface(V, F, r)
    assert r.report["hausdorff"] < 0.015
    assert r.report["normal_flips"] <= 2


# --- errors -------------------------------------------------------------------


def test_not_an_atlas(blob):
    V, F, _, _ = blob
    with pytest.raises(errors.MeshError, match="must be a cutting.Atlas"):
        chart_remesh(V, F, object())


def test_atlas_of_another_mesh(blob):
    V, F, _, atlas = blob
    F2 = np.roll(F, 1, axis=0)
    with pytest.raises(errors.MeshError, match="not a chart of this mesh"):
        chart_remesh(V, F2, atlas)
    with pytest.raises(errors.MeshError, match="not a chart of this mesh"):
        chart_remesh(2.0 * V, F, atlas)  # the atlas of the unscaled mesh
    Vs, Fs = icosphere(1)
    with pytest.raises(errors.MeshError, match="shape of F"):
        chart_remesh(Vs, Fs, atlas)
    with pytest.raises(errors.MeshError, match="atlas arrays disagree"):
        chart_remesh(V, F, dataclasses.replace(atlas, parent=atlas.parent[:-1]))


def test_non_disc_chart(blob):
    V, F, _, atlas = blob
    # the uncut closed mesh laid out as if it were a chart: no boundary
    closed = dataclasses.replace(atlas, V_cut=V, F_cut=F, UV_cut=V[:, :2] * 0.0,
                                 parent=np.arange(len(V)))
    with pytest.raises(errors.MeshError, match="flipped"):
        chart_remesh(V, F, closed)
    # a flip-free chart of two triangles that share only a vertex (pinched)
    Vt = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0.0]])
    Ft = np.array([[0, 1, 2], [0, 3, 4]])
    pinched = Atlas(uv=Vt[Ft][:, :, :2], V_cut=Vt, F_cut=Ft, UV_cut=Vt[:, :2],
                    parent=np.arange(5), seam=np.zeros((0, 2), dtype=np.int64),
                    layout="disk")
    with pytest.raises(errors.MeshError, match="not a disc"):
        chart_remesh(Vt, Ft, pinched)
    # an annulus: a square with a square hole
    X = np.array([[0, 0], [3, 0], [3, 3], [0, 3], [1, 1], [2, 1], [2, 2], [1, 2.0]])
    Fa = np.array([[0, 1, 5], [0, 5, 4], [1, 2, 6], [1, 6, 5], [2, 3, 7],
                   [2, 7, 6], [3, 0, 4], [3, 4, 7]])
    Va = np.column_stack([X, np.zeros(8)])
    ring = Atlas(uv=X[Fa] / 3, V_cut=Va, F_cut=Fa, UV_cut=X / 3,
                 parent=np.arange(8), seam=np.zeros((0, 2), dtype=np.int64),
                 layout="disk")
    with pytest.raises(errors.MeshError, match="not a disc.*Euler characteristic 0"):
        chart_remesh(Va, Fa, ring)


def test_flipped_and_overlapping_charts(blob):
    V, F, _, atlas = blob
    UV = atlas.UV_cut.copy()
    inner = np.setdiff1d(np.arange(len(UV)), np.unique(atlas.seam))[0]
    UV[inner] += 0.5  # drags its faces over their neighbours
    bad = dataclasses.replace(atlas, UV_cut=UV)
    with pytest.raises(errors.MeshError, match="flipped or collapsed"):
        chart_remesh(V, F, bad)
    UV = atlas.UV_cut.copy()
    UV[:, 0] *= -1.0  # mirrored: every face clockwise
    with pytest.raises(errors.MeshError, match="flipped"):
        chart_remesh(V, F, dataclasses.replace(atlas, UV_cut=UV))
    UV = atlas.UV_cut.copy()
    UV[0] = np.nan
    with pytest.raises(errors.MeshError, match="non-finite"):
        chart_remesh(V, F, dataclasses.replace(atlas, UV_cut=UV))


def test_overlapping_chart():
    # a strip winding 1.3 times round a circle: every triangle counter-
    # clockwise (locally injective), but the chart covers part of itself twice;
    # in 3D the strip climbs a helix, so the surface itself is fine
    k = 24
    t = np.linspace(0.0, 2.6 * np.pi, k + 1)
    ring = np.concatenate([np.column_stack([np.cos(t), np.sin(t)]),
                           2.0 * np.column_stack([np.cos(t), np.sin(t)])])
    i = np.arange(k)
    Fs = np.concatenate([np.column_stack([i, i + 1, k + 2 + i]),
                         np.column_stack([i, k + 2 + i, k + 1 + i])])
    from cutting import uv_signed_area

    Fs[uv_signed_area(ring, Fs) < 0] = Fs[uv_signed_area(ring, Fs) < 0][:, ::-1]
    V = np.column_stack([ring, np.concatenate([t, t])])
    U = (ring + 2.0) / 4.0
    atlas = Atlas(uv=U[Fs], V_cut=V, F_cut=Fs, UV_cut=U, parent=np.arange(len(V)),
                  seam=np.zeros((0, 2), dtype=np.int64), layout="disk")
    with pytest.raises(errors.MeshError, match="overlaps itself"):
        chart_remesh(V, Fs, atlas)
    # the same strip winding 0.9 times is a fine chart of an open surface
    t = np.linspace(0.0, 1.8 * np.pi, k + 1)
    ring = np.concatenate([np.column_stack([np.cos(t), np.sin(t)]),
                           2.0 * np.column_stack([np.cos(t), np.sin(t)])])
    V = np.column_stack([ring, np.concatenate([t, t])])
    U = (ring + 2.0) / 4.0
    atlas = dataclasses.replace(atlas, V_cut=V, UV_cut=U, uv=U[Fs])
    r = chart_remesh(V, Fs, atlas, resolution=20)
    info = mesh_info(r.V, r.F)
    assert info["boundary_loops"] == 1 and info["euler"] == 1
    assert_on_surface(V, Fs, r)


@pytest.mark.parametrize("res", [0, 1, 2.5, True, 5000, "64"])
def test_bad_resolution(blob, res):
    V, F, _, atlas = blob
    with pytest.raises(errors.MeshError, match="resolution must be an integer"):
        chart_remesh(V, F, atlas, resolution=res)


def test_bad_options(blob):
    V, F, _, atlas = blob
    with pytest.raises(errors.MeshError, match="unknown sampling 'hex'"):
        chart_remesh(V, F, atlas, sampling="hex")
    with pytest.raises(errors.MeshError, match="2 of the points lie outside"):
        chart_remesh(V, F, atlas, points=[[0.5, 0.5], [-1.0, 0.3], [5.0, 5.0]])
    with pytest.raises(errors.ArrayShapeError, match="points must be a finite"):
        chart_remesh(V, F, atlas, points=[[0.5, np.nan]])
    with pytest.raises(errors.ArrayShapeError, match="attribute 'c' has 3 rows"):
        chart_remesh(V, F, atlas, attributes={"c": np.zeros(3)})
