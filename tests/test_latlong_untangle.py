"""Flip-free longitude / latitude atlases of maps with thin sphere slivers.

The straight (u, v) triangles of an equirectangular layout fold where a
sliver's vertices lie along a great circle (curved in (u, v)).  Coarse-to-fine
maps are full of such slivers; these tests take one (the progressive map of
``bumpy.off``, whose straight layout has flipped faces) and a generated sphere
with a band of slivers along a tilted great circle, and check every property
of the atlas with formulas of their own.
"""

from __future__ import annotations

import sys

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from scipy.spatial.transform import Rotation

from cutting import latlong_atlas, read_obj_with_uv, weld, write_obj_with_uv
from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import unique_edges

LL = sys.modules["cutting.latlong_atlas"]  # the module (the package exports the function)


def _area2(uv):
    """Twice the signed area of (m, 3, 2) corner triangles (own formula)."""
    e, f = uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]
    return e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0]


def _band_sphere(k=12, eps_deg=0.5, step=15.0, tilt=60.0):
    """A UV-sphere-like mesh with a band of slivers along its equator, and a
    spherical map that is the same points tilted by ``tilt`` degrees, so the
    band follows a great circle that is curved in longitude / latitude."""
    lats = np.concatenate([np.arange(-90 + step, 0, step), [-eps_deg, 0.0, eps_deg],
                           np.arange(step, 90, step)])
    lats = np.unique(lats)
    P, rings = [[0.0, 0.0, -1.0]], []
    for r, la in enumerate(lats):
        lon = (np.arange(k) + 0.5 * (r % 2)) * 2 * np.pi / k
        t = np.radians(la)
        rings.append(len(P) + np.arange(k))
        P += np.stack([np.cos(t) * np.cos(lon), np.cos(t) * np.sin(lon),
                       np.full(k, np.sin(t))], axis=1).tolist()
    P.append([0.0, 0.0, 1.0])
    P = np.array(P)
    i = np.arange(k)
    j = (i + 1) % k
    F = [np.stack([np.zeros(k, int), rings[0][j], rings[0][i]], axis=1)]
    for r in range(len(rings) - 1):
        A, B = rings[r], rings[r + 1]
        if r % 2 == 0:  # ring r + 1 is shifted half a step forwards
            F += [np.stack([A[i], A[j], B[i]], 1), np.stack([B[i], A[j], B[j]], 1)]
        else:
            F += [np.stack([A[i], B[j], B[i]], 1), np.stack([A[i], A[j], B[j]], 1)]
    F.append(np.stack([np.full(k, len(P) - 1), rings[-1][i], rings[-1][j]], axis=1))
    F = np.concatenate(F).astype(np.int64)
    S = P @ Rotation.from_euler("x", tilt, degrees=True).as_matrix().T
    return P, F, S


@pytest.fixture(scope="module")
def bumpy_progressive():
    from conftest import corpus_path

    from spherical.maps.progressive import progressive_map

    V, F = read_mesh(corpus_path("good/bumpy.off"))
    return V, F, progressive_map(V, F)


def _check(V, F, S, at, tmp_path=None):
    """Every property of a latlong atlas, by formulas of this file."""
    m = len(F)
    uv = at.uv
    assert uv.shape == (m, 3, 2)
    assert uv.min() >= 0.0 and uv.max() <= 1.0
    flips = int((_area2(uv) <= 0).sum())
    assert flips == 0, f"{flips} flipped (u, v) faces"
    assert at.report["flipped"] == 0
    # no face wraps around the seam: the cut mesh is one disc, and the
    # corners of a face are never on both sides
    du = uv[:, :, 0].max(axis=1) - uv[:, :, 0].min(axis=1)
    assert du.max() < 0.5
    assert np.array_equal(at.UV_cut[at.F_cut], uv)
    Vw, Fw = weld(at.V_cut, at.F_cut, at.parent)
    assert np.array_equal(Vw, V) and np.array_equal(Fw, F)
    # seam copies exactly on u = 0 and u = 1, pole corners on the pole rows
    north, south = at.report["poles"]
    inner = np.setdiff1d(np.unique(at.seam), [north, south])
    for v in inner:
        assert np.unique(at.UV_cut[at.parent == v, 0]).tolist() == [0.0, 1.0]
        assert len(np.unique(at.UV_cut[at.parent == v, 1])) == 1
    Fp = at.parent[at.F_cut]
    assert (uv[Fp == north][:, 1] == 1.0).all() and (uv[Fp == south][:, 1] == 0.0).all()
    rest = (Fp != north) & (Fp != south)
    assert (uv[rest][:, 1] > 0.0).all() and (uv[rest][:, 1] < 1.0).all()
    if tmp_path is not None:
        path = tmp_path / "atlas.obj"
        write_obj_with_uv(path, V, F, uv)
        V2, F2, uv2 = read_obj_with_uv(path)
        assert np.array_equal(F2, F) and np.array_equal(uv2, uv)


@pytest.mark.parametrize("rotate", [False, True])
def test_progressive_map_of_bumpy_is_untangled(bumpy_progressive, rotate, tmp_path):
    V, F, S = bumpy_progressive
    at = latlong_atlas(V, F, S, rotate=rotate)
    _check(V, F, S, at, tmp_path)
    # the straight layout of this map does fold: the test exercises untangling
    assert at.report["raw_flipped"] > 0
    assert at.report["untangle"] in ("local", "global")
    assert 0 < at.report["untangled"] < len(at.UV_cut)


def test_global_convex_solve_alone_is_flip_free(bumpy_progressive, monkeypatch, tmp_path):
    # no local rounds: the global solve onto the convex boundary must do it
    monkeypatch.setattr(LL, "_RADII", ())
    V, F, S = bumpy_progressive
    at = latlong_atlas(V, F, S)
    assert at.report["raw_flipped"] > 0 and at.report["untangle"] == "global"
    assert at.report["untangle_rounds"] == 1
    _check(V, F, S, at, tmp_path)


@pytest.mark.parametrize("tilt", [30.0, 60.0, 75.0])
@pytest.mark.parametrize("radii", [None, ()])
def test_band_of_slivers(tilt, radii, monkeypatch):
    if radii is not None:
        monkeypatch.setattr(LL, "_RADII", radii)
    V, F, S = _band_sphere(tilt=tilt)
    at = latlong_atlas(V, F, S)
    _check(V, F, S, at)
    assert at.report["raw_flipped"] > 0
    assert at.report["untangle"] == ("local" if radii is None else "global")


def test_local_rounds_move_only_the_tangles(monkeypatch):
    """Only vertices within the last radius of the flipped faces move, and a
    vertex that moves never belongs to the held seam or pole fans."""
    seen = {}
    real = LL._untangle

    def spy(UV, F, fixed, W, boundary, **kw):
        out = real(UV, F, fixed, W, boundary, **kw)
        seen.update(UV=UV.copy(), F=F, fixed=fixed.copy(), out=out)
        return out

    monkeypatch.setattr(LL, "_untangle", spy)
    V, F, S = _band_sphere(k=24, eps_deg=0.3, step=10.0, tilt=60.0)
    at = latlong_atlas(V, F, S)
    assert at.report["untangle"] == "local"
    _check(V, F, S, at)
    UV, Fd, fixed = seen["UV"], seen["F"], seen["fixed"]
    out, how, rounds = seen["out"]
    moved = (out != UV).any(axis=1)
    assert moved.sum() == at.report["untangled"] > 0
    assert not moved[fixed].any()
    # vertices within 2 ** (rounds - 1) rings of the flipped faces
    n = len(UV)
    E = unique_edges(Fd, n_vertices=n)[0]
    A = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    A = (A + A.T).tocsr()
    near = np.zeros(n, dtype=bool)
    near[Fd[_area2(UV[Fd]) <= 0].ravel()] = True
    for _ in range(2 ** (rounds - 1)):
        near |= (A @ near.astype(float)) > 0
    assert not (moved & ~near).any()
    assert (~near).sum() > 0  # the test can see far vertices stay put


def test_a_map_without_folds_is_not_touched():
    m = trimesh.creation.icosphere(3)
    V, F = np.asarray(m.vertices), np.asarray(m.faces, dtype=np.int64)
    at = latlong_atlas(V, F, V)
    r = at.report
    assert (r["raw_flipped"], r["untangle"], r["untangled"]) == (0, "none", 0)
    assert r["max_untangle_shift"] == 0.0


@pytest.mark.parametrize("seed", range(4))
def test_random_rotations_of_the_band(seed):
    rng = np.random.default_rng(seed)
    V, F, S = _band_sphere(k=int(rng.integers(8, 20)), eps_deg=float(rng.uniform(0.05, 1.0)))
    S = S @ Rotation.random(random_state=seed).as_matrix().T
    _check(V, F, S, latlong_atlas(V, F, S))


def test_convex_chain():
    rng = np.random.default_rng(1)
    u = np.concatenate([[0.0], np.sort(rng.uniform(0, 1, 7)), [1.0]])
    v = rng.uniform(0.95, 0.99, len(u))
    v[-1] = v[0]
    for up, vv in ((True, v), (False, 1.0 - v)):
        out = LL._convex_chain(u, vv, up)
        s = 1.0 if up else -1.0
        w = s * out
        slope = np.diff(w) / np.diff(u)
        assert (np.diff(slope) < 0).all()  # strictly concave (convex when lower)
        assert out[0] == vv[0] and out[-1] == vv[-1]
        assert (s * (out - vv) >= -1e-15).all()  # only lifted towards the pole
        assert (out < 1.0).all() and (out > 0.0).all()
    bump = 0.9 + 0.05 * np.sin(np.pi * u)  # already strictly concave: unchanged
    assert np.array_equal(LL._convex_chain(u, bump, True), bump)


def test_no_chords_shortens_the_path():
    m = trimesh.creation.icosphere(2)
    F = np.asarray(m.faces, dtype=np.int64)
    n = len(m.vertices)
    E = unique_edges(F, n_vertices=n)[0]
    adj = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    adj = (adj + adj.T).tocsr()
    # a path that walks around a vertex's star: its ends are neighbours
    c = int(F[0, 0])
    ring = F[(F == c).any(axis=1)]
    nb = [int(x) for x in np.unique(ring) if x != c]
    order = [nb[0]]
    while len(order) < len(nb):  # walk the link of c
        cand = [x for x in nb if x not in order and adj[order[-1], x]]
        order.append(cand[0])
    path = np.array(order, dtype=np.int64)
    out = LL._no_chords(path, F, n)
    assert out[0] == path[0] and out[-1] == path[-1]
    assert all(adj[a, b] for a, b in zip(out[:-1], out[1:]))
    pos = {int(x): i for i, x in enumerate(out)}
    for a, b in E:
        if int(a) in pos and int(b) in pos:
            assert abs(pos[int(a)] - pos[int(b)]) == 1
    assert len(out) < len(path)


def test_mean_value_weights_reproduce_an_untangled_layout():
    from scipy.spatial import Delaunay

    rng = np.random.default_rng(3)
    g = np.stack(np.meshgrid(np.arange(7.0), np.arange(7.0)), axis=-1).reshape(-1, 2)
    P = (g + rng.uniform(-0.2, 0.2, g.shape)) / 6.0  # a jittered grid
    tri = Delaunay(P)
    F = tri.simplices.astype(np.int64)
    F[_area2(P[F]) < 0] = F[_area2(P[F]) < 0][:, ::-1]
    W = LL._mv_weights(P, F, len(P))
    assert np.allclose(np.asarray(W.sum(axis=1)).ravel(), 1.0)
    E = unique_edges(F, n_vertices=len(P))[0]
    assert (np.asarray(W[E[:, 0], E[:, 1]]).ravel() > 0).all()
    assert (np.asarray(W[E[:, 1], E[:, 0]]).ravel() > 0).all()
    # away from the grid's border every corner is far from flat
    interior = np.flatnonzero((g > 0).all(axis=1) & (g < 6).all(axis=1))
    assert np.allclose((W @ P)[interior], P[interior], atol=1e-12)
    # a folded vertex is not reproduced (its weights are still positive)
    Q = P.copy()
    Q[interior[0]] += 0.5
    Wq = LL._mv_weights(Q, F, len(Q))
    assert not np.allclose((Wq @ Q)[interior[0]], Q[interior[0]])


def test_errors_of_the_helpers():
    # a pole fan that closes on itself (no seam through the pole)
    Fd = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1]])
    with pytest.raises(errors.MethodError, match="do not form one fan"):
        LL._ring_chain(Fd, np.arange(3), np.zeros(3, dtype=np.int64))
    A = sp.csr_matrix(np.array([[1.0, 1.0], [1.0, 1.0]]))
    with pytest.raises(errors.MethodError, match="LU factorisation"):
        LL._solve(A, np.ones(2), "a step")


def test_convex_boundary_repairs_a_bad_seam_and_ring(monkeypatch):
    """The global solve's boundary re-spaces a seam whose latitude does not
    fall and a pole ring whose longitude does not rise; the result is still
    flip-free."""
    monkeypatch.setattr(LL, "_RADII", ())
    real = LL._convex_boundary
    seen = {}

    def spoiled(UV, Fd, f_pole, c_pole, pole_v, poles, Xd, lower, upper):
        UV = UV.copy()
        # seam latitudes out of order
        i = len(lower) // 2
        for side in (lower, upper):
            UV[side[[i, i + 1]], 1] = UV[side[[i + 1, i]], 1]
        # two vertices of the north ring swapped in longitude
        sel = pole_v == poles[0]
        chain = LL._ring_chain(Fd, f_pole[sel], c_pole[sel])
        UV[chain[[1, 2]], 0] = UV[chain[[2, 1]], 0]
        out, ring = real(UV, Fd, f_pole, c_pole, pole_v, poles, Xd, lower, upper)
        seen.update(out=out, chain=chain, lower=lower, upper=upper)
        return out, ring

    monkeypatch.setattr(LL, "_convex_boundary", spoiled)
    V, F, S = _band_sphere(k=12, eps_deg=0.5, tilt=60.0)
    at = latlong_atlas(V, F, S)
    assert at.report["untangle"] == "global"
    _check(V, F, S, at)
    out = seen["out"]
    vs = out[seen["lower"], 1]
    assert (np.diff(vs) < 0).all() and np.array_equal(vs, out[seen["upper"], 1])
    u, v = out[seen["chain"], 0], out[seen["chain"], 1]
    assert (np.diff(u) > 0).all()
    slope = np.diff(v) / np.diff(u)
    assert (np.diff(slope) < 0).all()  # the north ring is strictly concave
