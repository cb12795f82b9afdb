"""Tests of the (u, v) atlases (latlong, disk) and the OBJ export."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from scipy.spatial.transform import Rotation

from cutting import (
    Atlas,
    boundary_crossings,
    cut_to_disk,
    disk_atlas,
    latlong_atlas,
    read_obj_with_uv,
    weld,
    write_obj_with_uv,
)
from spherical import errors
from spherical.cli.common import CommandError
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import boundary_edges, edge_loops, unique_edges


def _ico(k):
    m = trimesh.creation.icosphere(k)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def _area2(uv):
    """Twice the signed area of (m, 3, 2) corner triangles (own formula)."""
    e, f = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]


def _radial(V, F):
    """Radial map from the vertex centroid; asserts it has no flipped face."""
    S = V - V.mean(axis=0)
    S /= np.linalg.norm(S, axis=1, keepdims=True)
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()
    return S


def _check_atlas(V, F, at, layout):
    assert isinstance(at, Atlas) and at.layout == layout
    m = len(F)
    assert at.uv.shape == (m, 3, 2) and at.uv.dtype == np.float64
    assert at.uv.min() >= 0.0 and at.uv.max() <= 1.0
    area = _area2(at.uv)
    assert (area > 0).sum() == m, f"{(area <= 0).sum()} flipped (u, v) faces"
    assert at.report["flipped"] == 0
    du = at.uv[:, :, 0].max(axis=1) - at.uv[:, :, 0].min(axis=1)
    assert du.max() < 0.5  # no face spans the seam
    # the duplicated mesh carries the same (u, v), and welds back exactly
    assert np.array_equal(at.UV_cut[at.F_cut], at.uv)
    assert np.array_equal(at.parent[at.F_cut], F)
    Vw, Fw = weld(at.V_cut, at.F_cut, at.parent)
    assert np.array_equal(Vw, V) and np.array_equal(Fw, F)
    # the seam edges are mesh edges and the cut mesh is one disc
    E = unique_edges(F)[0]
    key = E[:, 0] * len(V) + E[:, 1]
    s = np.sort(at.seam, axis=1)
    assert np.isin(s[:, 0] * len(V) + s[:, 1], key).all()
    B = boundary_edges(at.F_cut, n_vertices=len(at.V_cut))
    assert len(edge_loops(B, len(at.V_cut))) == 1


def _check_latlong_seam(at):
    """Seam copies at u = 0 and u = 1; pole corners at v = 1 and v = 0."""
    north, south = at.report["poles"]
    inner = np.setdiff1d(np.unique(at.seam), [north, south])
    assert at.report["unsnapped"] == 0
    for v in inner:
        us = np.unique(at.UV_cut[at.parent == v, 0])
        assert us.tolist() == [0.0, 1.0]
    Fp = at.parent[at.F_cut]
    assert (at.uv[Fp == north][:, 1] == 1.0).all()
    assert (at.uv[Fp == south][:, 1] == 0.0).all()
    # no other corner on the pole rows
    assert (at.uv[(Fp != north) & (Fp != south)][:, 1] < 1.0).all()
    assert (at.uv[(Fp != north) & (Fp != south)][:, 1] > 0.0).all()


@pytest.mark.parametrize("rotate", [False, True])
@pytest.mark.parametrize("sub", [1, 2, 4])
def test_latlong_on_icospheres(sub, rotate):
    V, F = _ico(sub)
    at = latlong_atlas(V, F, V, rotate=rotate)
    _check_atlas(V, F, at, "latlong")
    _check_latlong_seam(at)
    # away from the poles and the seam, u and v are longitude and latitude
    R = at.report["rotation"]
    X = V @ R.T
    north, south = at.report["poles"]
    Fp = at.parent[at.F_cut]
    keep = ~np.isin(Fp, np.unique(at.seam)) & (np.abs(X[Fp, 2]) < 0.8)
    lat = 1 - np.arccos(X[Fp[keep], 2]) / np.pi
    # the poles are vertices, not exactly on the axis: v is latitude up to
    # the poles' offset from the axis
    off = max(np.arccos(X[north, 2]), np.arccos(-X[south, 2])) / np.pi
    assert np.abs(at.uv[keep][:, 1] - lat).max() <= 1.5 * off + 1e-12


def test_latlong_on_a_rotated_sphere_map_and_an_inward_mesh():
    V, F = _ico(3)
    S = V @ Rotation.from_euler("xyz", [0.3, -1.1, 2.0]).as_matrix().T
    _check_atlas(V, F, latlong_atlas(V, F, S), "latlong")
    Fi = F[:, ::-1].copy()
    at = latlong_atlas(V, Fi, V)
    _check_atlas(V, Fi, at, "latlong")
    _check_latlong_seam(at)


def test_latlong_rotation_moves_the_seam_to_less_area():
    # a sphere map of a mesh whose +x side has much larger triangles in 3D
    V, F = _ico(3)
    V3 = V.copy()
    V3[V3[:, 0] > 0, 0] *= 4.0
    a0 = latlong_atlas(V3, F, V)
    a1 = latlong_atlas(V3, F, V, rotate=True)
    _check_atlas(V3, F, a1, "latlong")
    assert a1.report["seam_length"] < a0.report["seam_length"]
    R = a1.report["rotation"]
    assert np.allclose(R @ R.T, np.eye(3)) and np.linalg.det(R) == pytest.approx(1)


def test_latlong_on_a_star_shaped_corpus_mesh(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    S = _radial(V, F)
    for rotate in (False, True):
        at = latlong_atlas(V, F, S, rotate=rotate)
        _check_atlas(V, F, at, "latlong")
        _check_latlong_seam(at)


def test_latlong_errors():
    V, F = _ico(2)
    S = V.copy()
    S[[0, 50]] = S[[50, 0]]
    msg = "not a bijective spherical map: .* flipped"
    with pytest.raises(errors.MeshError, match=msg):
        latlong_atlas(V, F, S)
    with pytest.raises(errors.ArrayShapeError, match=r"S must have shape \(162, 3\)"):
        latlong_atlas(V, F, V[:-1])
    S = V.copy()
    S[3] = np.nan
    with pytest.raises(errors.NonFiniteError, match="vertex 3"):
        latlong_atlas(V, F, S)
    with pytest.raises(errors.OpenBoundaryError):
        latlong_atlas(V, F[1:], V)


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/bumpy.off"])
def test_disk_atlas_on_corpus_meshes(corpus, name):
    V, F = read_mesh(corpus(name))
    at = disk_atlas(V, F)
    _check_atlas(V, F, at, "disk")
    # aspect ratio kept: the longer side spans exactly [0, 1]
    ext = at.uv.reshape(-1, 2).max(axis=0) - at.uv.reshape(-1, 2).min(axis=0)
    assert ext.max() == 1.0 and at.uv.min() == 0.0
    assert at.report["boundary_crossings"] == boundary_crossings(at.UV_cut, at.F_cut)
    assert at.report["distortion"]["conformal"] < 1.5


def test_disk_atlas_repairs_the_faces_lscm_flips(corpus):
    # LSCM flips 4 faces of the knight's disc; they are re-solved locally (or
    # SLIM starts from Tutte) before SLIM runs
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    lscm = disk_atlas(V, F, method="lscm")
    assert lscm.report["lscm_flipped"] == lscm.report["flipped"] > 0
    assert (_area2(lscm.uv) <= 0).sum() == lscm.report["flipped"]
    slim = disk_atlas(V, F, method="slim")
    assert slim.report["init"] in ("lscm+untangle", "tutte")
    assert slim.report["flipped"] == 0 and (_area2(slim.uv) > 0).all()
    if slim.report["init"] == "lscm+untangle":
        assert slim.report["untangled"] > 0


def test_disk_atlas_falls_back_to_lscm_when_tutte_flips(monkeypatch):
    import sys

    mod = sys.modules["cutting.disk_atlas"]
    real = mod._tutte
    # _counter_clockwise mirrors a chart wound the wrong way as a whole: undo
    # that so the start stays flipped face by face (swap two interior rows)
    def scrambled(V, F, bnd):
        X = real(V, F, bnd).copy()
        inner = np.setdiff1d(np.arange(len(V)), bnd)
        X[inner[[0, 1]]] = X[inner[[1, 0]]]
        return X

    monkeypatch.setattr(mod, "_tutte", scrambled)
    V, F = _ico(2)
    at = disk_atlas(V, F)
    assert at.report["init"] in ("lscm", "lscm+untangle")
    assert "the tutte start flipped" in at.report["fallback"]
    assert at.report["lscm_flipped"] is not None
    _check_atlas(V, F, at, "disk")
    assert at.report["boundary_crossings"] == 0 and at.report["slim_iterations"] > 0
    # no flip-free start at all: SLIM is skipped and the flips are reported
    monkeypatch.setattr(mod, "_lscm", lambda V, chart, bnd: scrambled(V, chart.F, bnd))
    monkeypatch.setattr(mod, "untangle",
                        lambda U, F, fixed: (U, np.zeros(len(U), dtype=bool)))
    at = disk_atlas(V, F)
    assert "no flip-free start, SLIM skipped" in at.report["fallback"]
    assert at.report["flipped"] == (_area2(at.uv) <= 0).sum() > 0
    assert at.report["slim_iterations"] == 0 and at.report["slim_stop"] is None


def test_disk_atlas_starts_from_tutte_when_lscm_collapses_a_face(monkeypatch):
    import sys

    mod = sys.modules["cutting.disk_atlas"]
    real = mod._lscm

    def collapsed(V, chart, bnd):
        X = real(V, chart, bnd).copy()
        f = chart.F[0]
        X[f[1]] = X[f[2]] = X[f[0]]  # face 0 shrunk to a point: flipped
        return X

    monkeypatch.setattr(mod, "_lscm", collapsed)
    V, F = _ico(2)
    at = disk_atlas(V, F, allow_overlap=True)  # LSCM first, then Tutte
    assert at.report["lscm_flipped"] > 0 and at.report["init"] == "tutte"
    assert "the lscm start flipped" in at.report["fallback"]
    _check_atlas(V, F, at, "disk")


def test_untangle_refuses_a_layout_with_a_collapsed_face():
    from cutting.untangle import untangle

    UV = np.array([[0.0, 0], [1, 0], [1, 1], [0, 1], [1, 0]])  # 4 on top of 1
    F = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    with pytest.raises(errors.DegenerateFaceError, match="first at face 0"):
        untangle(UV, F, np.arange(5) < 4)


def test_disk_atlas_slim_never_lets_the_boundary_cross(corpus):
    # from LSCM, SLIM unfolds the cow's legs over each other; the default
    # (Tutte start, crossing-checked line search) keeps the chart injective
    V, F = read_mesh(corpus("good/spot.obj"))
    at = disk_atlas(V, F)
    _check_atlas(V, F, at, "disk")
    r = at.report
    assert r["init"] == "tutte" and r["fallback"] is None
    assert r["boundary_crossings"] == 0 == boundary_crossings(at.UV_cut, at.F_cut)
    assert r["slim_stop"] == "converged" and 0 < r["slim_iterations"] <= 60
    assert 1.0 <= r["slim_energy"] < 1.2
    assert r["distortion"]["conformal"] < 1.1 and r["distortion"]["area"] < 1.1
    kept = disk_atlas(V, F, allow_overlap=True)
    assert kept.report["init"] == "lscm" and kept.report["flipped"] == 0
    assert kept.report["boundary_crossings"] == boundary_crossings(
        kept.UV_cut, kept.F_cut) > 0


def _band(total_deg, nt=80, nr=4):
    """A flat annulus sector (radii 1..2) as a triangulated disc, CCW faces."""
    t = np.radians(np.linspace(0, total_deg, nt))
    T, R = np.meshgrid(t, np.linspace(1, 2, nr), indexing="ij")
    X = np.stack([R * np.cos(T), R * np.sin(T)], -1).reshape(-1, 2)
    idx = np.arange(nt * nr).reshape(nt, nr)
    a, b = idx[:-1, :-1].ravel(), idx[1:, :-1].ravel()
    c, d = idx[:-1, 1:].ravel(), idx[1:, 1:].ravel()
    F = np.concatenate([np.stack([a, d, b], 1), np.stack([a, c, d], 1)])
    return X, F


def test_slim_energy_gradient_and_scale():
    from cutting.disk_atlas import _Chart

    X, F = _band(200, 30, 3)
    V = np.concatenate([X, np.zeros((len(X), 1))], axis=1)
    chart = _Chart(V, F)
    # the flat layout is an isometry: energy 4 * area, zero gradient
    J = chart.jacobians(X)
    assert chart.energy(*J) == pytest.approx(4 * chart.A.sum())
    assert np.abs(chart.gradient(*J)).max() < 1e-9
    assert chart.best_scale(3.0 * X) == pytest.approx(1 / 3)
    # elsewhere the gradient is the energy's (central differences)
    rng = np.random.default_rng(0)
    U = 1.3 * X + 0.01 * rng.normal(size=X.shape)
    g = chart.gradient(*chart.jacobians(U))
    for _ in range(3):
        h = 1e-6 * rng.normal(size=X.shape)
        fd = (chart.energy(*chart.jacobians(U + h))
              - chart.energy(*chart.jacobians(U - h)))
        assert fd / 2 == pytest.approx(float(np.vdot(g, h)), rel=1e-5)
    # SLIM's quadratic is symmetric positive semi-definite
    M = chart.proxy_weights(*chart.jacobians(U))
    a, b = rng.normal(size=X.shape), rng.normal(size=X.shape)
    Ha, Hb = chart.proxy_apply(a, M), chart.proxy_apply(b, M)
    assert np.vdot(a, Hb) == pytest.approx(np.vdot(b, Ha))
    assert np.vdot(a, Ha) > 0
    assert np.abs(chart.proxy_apply(np.ones_like(X), M)).max() < 1e-9  # translations
    # a flipped face makes the energy infinite
    U[F[0, 0]] = U[F[0, 1]] + 10 * (U[F[0, 1]] - U[F[0, 0]])
    assert chart.energy(*chart.jacobians(U)) == np.inf


def test_line_search_keeps_the_boundary_from_crossing():
    from cutting.disk_atlas import _Boundary, _Chart, _line_search

    X, F = _band(330)
    V = np.concatenate([X, np.zeros((len(X), 1))], axis=1)
    chart = _Chart(V, F)
    boundary = _Boundary(F, len(X))
    assert boundary_crossings(X, F) == 0
    # turn the last quarter of the band on by 45 degrees: over its start
    d = np.zeros_like(X)
    end = np.arange(len(X)) >= 0.75 * len(X)
    c, s = np.cos(np.radians(45)), np.sin(np.radians(45))
    d[end] = X[end] @ np.array([[c, s], [-s, c]]) - X[end]
    assert boundary_crossings(X + d, F) > 0
    J = chart.jacobians(X)
    # g = -d: d is a descent direction; E = inf: every energy passes
    step = _line_search(chart, X, np.inf, -d, d, *J, boundary, True)
    assert step is not None
    Ut = step[0]
    assert boundary_crossings(Ut, F) == 0 and (_area2(Ut[F]) > 0).all()
    assert not np.array_equal(Ut, X)  # something moved
    moved = np.abs(Ut - X).max(axis=1) > 0
    assert moved.sum() < end.sum()  # the vertices near the crossing held
    # without freezing the whole step shrinks until nothing crosses
    step = _line_search(chart, X, np.inf, -d, d, *J, boundary, False)
    assert boundary_crossings(step[0], F) == 0
    assert np.allclose(step[0][~end], X[~end])
    # no boundary check: the crossing step is taken
    step = _line_search(chart, X, np.inf, -d, d, *J, None, False)
    assert boundary_crossings(step[0], F) > 0


def test_slim_from_a_squeezed_start(monkeypatch):
    import sys

    mod = sys.modules["cutting.disk_atlas"]

    X, F = _band(200, 30, 3)
    V = np.concatenate([X, np.zeros((len(X), 1))], axis=1)
    chart = mod._Chart(V, F)
    U0 = X * [1.0, 0.05]  # squeezed 20 times: far from isometric
    e0 = chart.energy(*chart.jacobians(U0)) / (4 * chart.A.sum())
    assert e0 > 3
    U, done, stop, e = mod._slim(chart, U0, 60)
    assert (_area2(U[F]) > 0).all() and boundary_crossings(U, F) == 0
    assert e < 1.01 and stop == "converged" and 0 < done < 60
    # a weighted factorisation that fails falls back to the cotangent one
    real = mod._Chart._factor

    def failing(self, weights):
        if weights is not None:
            raise errors.MethodError("no")
        return real(self, weights)

    monkeypatch.setattr(mod._Chart, "_factor", failing)
    U2, _, _, e2 = mod._slim(mod._Chart(V, F), U0, 60)
    assert (_area2(U2[F]) > 0).all() and e2 < 1.01
    # a flipped start is returned as it is
    U0[F[0, 0]] = U0[F[0, 1]] + 10 * (U0[F[0, 1]] - U0[F[0, 0]])
    U3, done, stop, e3 = mod._slim(chart, U0, 60)
    assert done == 0 and stop == "stalled" and e3 == np.inf
    assert np.array_equal(U3, U0)


def test_lscm_matches_libigl(corpus):
    import igl

    from cutting.disk_atlas import _Chart, _lscm

    c = cut_to_disk(*read_mesh(corpus("good/bumpy.off")))
    bnd = np.asarray(igl.boundary_loop(c.F), dtype=np.int64)
    ours = _lscm(c.V, _Chart(c.V, c.F), bnd)
    b0 = bnd[0]
    b1 = bnd[np.argmax(np.linalg.norm(c.V[bnd] - c.V[b0], axis=1))]
    d = np.linalg.norm(c.V[b1] - c.V[b0])
    ref, _ = igl.lscm(c.V, c.F, np.array([b0, b1]), np.array([[0.0, 0.0], [d, 0.0]]))
    assert np.abs(ours - ref).max() < 1e-8 * d


def _crossings_all_pairs(UV, F):
    """Reference: every pair of boundary edges, one by one."""
    B = boundary_edges(F, n_vertices=len(UV))

    def orient(p, q, r):
        return (q[0] - p[0]) * (r[1] - p[1]) - (q[1] - p[1]) * (r[0] - p[0])

    count = 0
    for i in range(len(B)):
        for j in range(i + 1, len(B)):
            if set(B[i]) & set(B[j]):
                continue
            p, q, r, s = UV[B[i, 0]], UV[B[i, 1]], UV[B[j, 0]], UV[B[j, 1]]
            if (orient(p, q, r) * orient(p, q, s) < 0
                    and orient(r, s, p) * orient(r, s, q) < 0):
                count += 1
    return count


def test_boundary_crossings_matches_all_pairs():
    rng = np.random.default_rng(7)
    for trial in range(120):
        k = int(rng.integers(3, 40))
        if trial % 3 == 0:  # a wobbly star polygon, sometimes self-crossing
            t = np.sort(rng.uniform(0, 2 * np.pi, k))
            r = 1 + rng.uniform(0, rng.uniform(0, 1.5), k)
            P = np.stack([r * np.cos(t), r * np.sin(t)], 1)
        else:  # random points: many crossings
            P = rng.normal(size=(k, 2)) * 10.0 ** rng.integers(-6, 6)
        if trial % 4 == 0:  # on a coarse grid: collinear and touching edges
            P = np.round(P * 2 / np.abs(P).max()) / 2
        if trial % 10 == 0:
            P[int(rng.integers(k))] = np.nan
        if trial % 7 == 0:  # one far outlier: very uneven edge lengths
            P[int(rng.integers(k))] *= 1e4
        UV = np.vstack([P, [0.0, 0.0]])
        F = np.stack([np.arange(k), (np.arange(k) + 1) % k, np.full(k, k)], 1)
        assert boundary_crossings(UV, F) == _crossings_all_pairs(UV, F), trial


def test_untangle_repairs_a_folded_vertex():
    from cutting.untangle import untangle

    k = 6
    x, y = np.meshgrid(np.arange(k + 1.0), np.arange(k + 1.0), indexing="xy")
    UV = np.stack([x.ravel(), y.ravel()], axis=1)
    idx = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    X = np.concatenate([UV, np.zeros((len(UV), 1))], axis=1)
    bad = UV.copy()
    bad[idx[3, 3]] += [1.7, 1.2]  # pushed past its neighbours: faces fold
    assert (_area2(bad[F]) <= 0).sum() > 0
    fixed = np.zeros(len(UV), dtype=bool)
    fixed[np.concatenate([idx[0], idx[-1], idx[:, 0], idx[:, -1]])] = True
    out, moved = untangle(bad, F, fixed, X)
    assert (_area2(out[F]) > 0).all()
    assert not moved[fixed].any() and moved[idx[3, 3]]
    assert np.array_equal(out[fixed], bad[fixed])


@pytest.mark.parametrize("method", ["slim", "lscm", "tutte"])
def test_disk_atlas_methods_on_an_icosphere(method):
    V, F = _ico(2)
    at = disk_atlas(V, F, method=method)
    _check_atlas(V, F, at, "disk")
    if method == "tutte":
        assert at.report["boundary_crossings"] == 0  # Tutte is an embedding
    Fi = F[:, ::-1].copy()
    _check_atlas(V, Fi, disk_atlas(V, Fi, method=method), "disk")


def test_disk_atlas_errors():
    V, F = _ico(1)
    with pytest.raises(errors.MeshError, match="unknown disk_atlas method 'arap'"):
        disk_atlas(V, F, method="arap")
    with pytest.raises(errors.OpenBoundaryError):
        disk_atlas(V, F[1:])


def test_boundary_crossings_sees_an_overlapping_band():
    # a band of triangles winding through 300 or 420 degrees around the origin
    def band(total_deg):
        t = np.radians(np.linspace(0, total_deg, 61))
        inner = np.stack([np.cos(t), np.sin(t)], 1)
        outer = 2 * inner
        UV = np.concatenate([inner, outer])
        i = np.arange(60)
        F = np.concatenate([np.stack([i, i + 61, i + 62], 1),
                            np.stack([i, i + 62, i + 1], 1)])
        return UV, F
    UV, F = band(300)
    assert (_area2(UV[F]) > 0).all() and boundary_crossings(UV, F) == 0
    UV, F = band(420)
    assert (_area2(UV[F]) > 0).all() and boundary_crossings(UV, F) > 0


def test_obj_round_trip(tmp_path, corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    for at in (latlong_atlas(V, F, _radial(V, F)), disk_atlas(V, F)):
        p = tmp_path / f"{at.layout}.obj"
        write_obj_with_uv(p, V, F, at.uv)
        V2, F2, uv2 = read_obj_with_uv(p)
        assert np.array_equal(V2, V) and np.array_equal(F2, F)
        assert np.array_equal(uv2, at.uv)
        # positions are shared: one v line per original vertex
        text = p.read_text()
        assert text.count("\nv ") == len(V)
        assert text.count("\nvt ") == len(np.unique(at.uv.reshape(-1, 2), axis=0))
        # the project's own reader sees the same positions and faces
        V3, F3 = read_mesh(p)
        assert np.array_equal(V3, V) and np.array_equal(F3, F)


def test_obj_errors(tmp_path):
    V, F = _ico(1)
    uv = np.zeros((len(F), 3, 2))
    msg = r"uv_corners must have shape \(80, 3, 2\)"
    with pytest.raises(errors.ArrayShapeError, match=msg):
        write_obj_with_uv(tmp_path / "a.obj", V, F, uv[:-1])
    bad = uv.copy()
    bad[5, 1, 0] = np.inf
    with pytest.raises(errors.NonFiniteError, match="face 5"):
        write_obj_with_uv(tmp_path / "a.obj", V, F, bad)
    with pytest.raises(ValueError, match="expected a .obj"):
        write_obj_with_uv(tmp_path / "a.ply", V, F, uv)
    write_obj_with_uv(tmp_path / "a.obj", V, F, uv)
    with pytest.raises(ValueError, match="will not overwrite"):
        write_obj_with_uv(tmp_path / "a.obj", V, F, uv, overwrite=False)
    (tmp_path / "b.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    with pytest.raises(errors.MeshReadError, match="texture indices"):
        read_obj_with_uv(tmp_path / "b.obj")
    with pytest.raises(errors.MeshReadError, match="no such file"):
        read_obj_with_uv(tmp_path / "c.obj")


def test_checkerboard_and_sampling():
    from cutting import checkerboard, sample_image

    img = checkerboard(8, 2)
    assert img.shape == (8, 8, 3) and img.dtype == np.uint8
    light, dark = img[0, 0].astype(float), img[0, 7].astype(float)
    assert not np.array_equal(light, dark)
    # (u, v) = (0, 1) is the top-left texel, (1, 0) the bottom-right one
    near = sample_image(img, [[0.0, 1.0], [1.0, 0.0], [0.99, 0.99]], mode="nearest")
    assert np.array_equal(near, [light, light, dark])
    # at a texel centre bilinear equals nearest; between two texels it averages
    uv_c = np.array([[(2 + 0.5) / 8, 1 - (1 + 0.5) / 8]])
    near_c = sample_image(img, uv_c, mode="nearest")
    assert np.array_equal(sample_image(img, uv_c), near_c)
    mid = sample_image(img, [[0.5, 0.9]])  # on the border of two squares
    assert np.allclose(mid, 0.5 * (light + dark))
    # outside [0, 1] clamps to the border; grey images work too
    assert np.array_equal(sample_image(img, [[-3.0, 7.0]]), [light])
    assert sample_image(img[:, :, 0], [[0.1, 0.1]]).shape == (1, 1)
    with pytest.raises(errors.MeshError, match="unknown sampling mode 'cubic'"):
        sample_image(img, [[0.1, 0.1]], mode="cubic")
    with pytest.raises(errors.ArrayShapeError, match="last axis of length 2"):
        sample_image(img, [[0.1, 0.1, 0.1]])


def test_texture_through_a_latlong_atlas_and_glb(tmp_path):
    from cutting import checkerboard, corner_colors, write_glb

    V, F = _ico(3)
    at = latlong_atlas(V, F, V)
    img = checkerboard(64, 4)
    col = corner_colors(at, img, mode="nearest")
    assert col.shape == (len(F), 3, 3)
    # a corner with v > 3/4 and u < 1/4 lies in the top-left square
    top = (at.uv[..., 1] > 0.8) & (at.uv[..., 0] < 0.2) & (at.uv[..., 0] > 0.05)
    assert top.any() and (col[top] == img[0, 0]).all()
    assert np.array_equal(np.unique(col.reshape(-1, 3), axis=0),
                          np.unique(img.reshape(-1, 3), axis=0))
    p = tmp_path / "ico.glb"
    write_glb(p, at, img)
    scene = trimesh.load(p, process=False)
    g = scene
    if not isinstance(scene, trimesh.Trimesh):
        g = list(scene.geometry.values())[0]
    assert np.array_equal(np.asarray(g.faces), at.F_cut)
    assert np.abs(np.asarray(g.visual.uv) - at.UV_cut).max() < 1e-6
    assert np.abs(np.asarray(g.vertices) - at.V_cut).max() < 1e-6
    with pytest.raises(ValueError, match="expected a .glb"):
        write_glb(tmp_path / "ico.gltf", at, img)
    with pytest.raises(ValueError, match="will not overwrite"):
        write_glb(p, at, img, overwrite=False)
    with pytest.raises(errors.MeshError, match="needs an Atlas"):
        corner_colors((at.uv,), img)


def _uv_command(argv):
    import argparse

    from cutting.cli import register

    parser = argparse.ArgumentParser(prog="spherical")
    register(parser.add_subparsers())
    args = parser.parse_args(["uv", *map(str, argv)])
    return args.func(args)


def test_uv_command(tmp_path, corpus, capsys):
    import json

    mesh = corpus("good/bumpy.off")
    out, rep, pic = tmp_path / "b.obj", tmp_path / "b.json", tmp_path / "b.png"
    assert _uv_command([mesh, "-o", out, "--report", rep, "--picture", pic]) == 0
    V, F = read_mesh(mesh)
    V2, F2, uv = read_obj_with_uv(out)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
    assert (_area2(uv) > 0).all() and uv.min() >= 0 and uv.max() <= 1
    summary = json.loads(rep.read_text())
    assert summary["layout"] == "latlong" and summary["flipped"] == 0
    assert pic.stat().st_size > 0
    assert "latlong atlas" in capsys.readouterr().out
    glb = tmp_path / "k.glb"
    knight = corpus("good/decimated-knight.off")
    assert _uv_command([knight, "--layout", "disk", "-o", glb, "-q"]) == 0
    g = trimesh.load(glb, process=False)
    g = g if isinstance(g, trimesh.Trimesh) else list(g.geometry.values())[0]
    assert len(g.faces) == len(read_mesh(knight)[1])
    # output problems are command-line errors (exit status 2 through main)
    with pytest.raises(CommandError, match=r"must end in \.obj or \.glb"):
        _uv_command([mesh, "-o", tmp_path / "x.ply"])
    with pytest.raises(CommandError, match="folder .*nope does not exist"):
        _uv_command([mesh, "-o", tmp_path / "nope" / "x.obj"])
