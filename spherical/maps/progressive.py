"""Coarse-to-fine bijective sphere map (progressive-mesh embedding).

Convex-combination maps onto a triangle, lifted by inverse stereographic
projection, pack the vertices of long protrusions exponentially densely: in
float64 their triangles collapse to zero area and flip (by thousands on a
shape with long legs or a long curled tail).  This module avoids that by never solving a
global system.  The mesh is coarsened by levels of half-edge collapses down to
a tetrahedron, the tetrahedron is embedded on the sphere, and the vertices are
put back level by level, each strictly inside the spherical kernel of its
one-ring, followed by a few flip-safe relaxation sweeps of an area-balancing
energy.  Every step keeps every spherical triangle positively oriented with a
margin, so the map is bijective by construction; the result is verified
independently before it is returned.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh.errors import MethodError
from ..mesh.geometry import cross
from ..mesh.validate import prepare
from ..sphere.tangent import tangent_basis
from .hierarchy import adjacency, build_hierarchy
from .result import Details, finish

__all__ = ["progressive_map", "ProgressiveDetails", "LevelState", "coarse_to_fine"]


@dataclass
class ProgressiveDetails(Details):
    """What :func:`progressive_map` did (``SphericalMap.details``).

    Attributes
    ----------
    levels : int
        Levels of the hierarchy, the tetrahedron included.
    attempt : int
        The relaxation setting that succeeded (0-based).
    failed_attempts : list of str
        The messages of the settings that failed before it.
    fallbacks : int
        Vertices placed by the fall-back rule (bisector of the wedge).
    seconds_coarsen, seconds_refine : float
        Time of the two phases.
    min_area : float
        Smallest chordal triangle area, relative to ``4 pi / m``.
    degree : float
        Covering degree from the sum of spherical excesses (1 for a bijection).
    """

    levels: int
    attempt: int
    failed_attempts: list = field(default_factory=list)
    fallbacks: int = 0
    seconds_coarsen: float = 0.0
    seconds_refine: float = 0.0
    min_area: float = 0.0
    degree: float = 1.0

# relative thresholds, in units of the mean face area 4 pi / m of a level
_VALID = 1e-12  # a spherical triangle must keep at least this area
_COLLAPSED = 1e-14  # final check: chordal area at most this is "collapsed"
_FINAL_FACTOR = 3  # the finest level gets this many times ``smooth`` sweeps

# Relaxation settings, tried in order until the embedding succeeds (the later
# ones relax longer and keep triangles rounder, at some cost in area balance):
#   lam        weight of the uniform Dirichlet regulariser
#   repulsion  edges much shorter than this times the mean edge are pushed apart
#   floor      below this times the mean area, a triangle may shrink by at most
#   shrink     this factor per relaxation sweep (1: not at all)
#   pre        sweeps of the new vertices alone, each within its own star
#   coarse     a level with m_l faces gets about coarse * m / m_l sweeps ...
#   max_coarse ... but at most this many
_ATTEMPTS = (
    dict(lam=1.0, repulsion=0.05, floor=0.1, shrink=0.7, pre=0,
         coarse=0.5, max_coarse=20),
    dict(lam=1.0, repulsion=0.05, floor=0.1, shrink=1.0, pre=0,
         coarse=0.5, max_coarse=20),
    dict(lam=4.0, repulsion=0.1, floor=0.1, shrink=1.0, pre=2,
         coarse=2.0, max_coarse=50),
)
# a result whose smallest triangle is below this (relative to 4 pi / m) is
# bijective but has a thin margin: the next setting is tried, the best kept
_HEALTHY = 1e-10


def _rowdot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _unit(P):
    """Each row of ``P`` divided by its length."""
    return P / np.linalg.norm(P, axis=1, keepdims=True)


def _det(X, F):
    """``det[a, b, c]`` of each face, computed as ``a . ((b - a) x (c - a))``."""
    # the same arithmetic in both branches, so that results are bitwise equal
    i, j, k = F[:, 0], F[:, 1], F[:, 2]
    if 8 * len(F) < len(X):
        ax, ay, az = X[i, 0], X[i, 1], X[i, 2]
        bx, by, bz = X[j, 0] - ax, X[j, 1] - ay, X[j, 2] - az
        cx, cy, cz = X[k, 0] - ax, X[k, 1] - ay, X[k, 2] - az
    else:
        x, y, z = np.ascontiguousarray(X.T)
        ax, ay, az = x[i], y[i], z[i]
        bx, by, bz = x[j] - ax, y[j] - ay, z[j] - az
        cx, cy, cz = x[k] - ax, y[k] - ay, z[k] - az
    return (
        ax * (by * cz - bz * cy) + ay * (bz * cx - bx * cz) + az * (bx * cy - by * cx)
    )


class _Level:
    """Per-level operators of the current mesh ``Fa`` (alive faces)."""

    def __init__(self, Fa, n, target_area, params, *, m_ref=None, group=None):
        act = np.unique(Fa)
        loc = np.full(n, -1)
        loc[act] = np.arange(len(act))
        self.act = act
        self.loc = loc
        Fl = loc[Fa]
        nl = len(act)
        self.F = Fl
        self.cols = tuple(np.ascontiguousarray(Fl[:, k]) for k in range(3))
        m = len(Fl)
        self.m = m
        _, A = adjacency(Fl, nl)
        self.A = A.astype(np.float64)
        self.deg = np.diff(A.indptr).astype(np.float64)
        self.ei = np.repeat(np.arange(nl), np.diff(A.indptr))
        self.ej = A.indices.astype(np.int64)
        self.mov = self.deg > 0
        # vertex -> corner incidence (corner index c * m + f)
        self.VF = sp.csr_matrix(
            (np.ones(3 * m), (Fl.T.ravel(), np.arange(3 * m))), shape=(nl, 3 * m)
        )
        self.T = target_area
        self.group = group
        self.m_ref = m if m_ref is None else m_ref
        mean = 4.0 * np.pi / self.m_ref
        self.thr = 2.0 * _VALID * mean  # det is twice the chordal area
        self.floor = 2.0 * params["floor"] * mean
        self.lam = params["lam"]
        self.repulsion = params["repulsion"]
        self.shrink = params["shrink"]

    def faces_of(self, verts):
        """Faces incident to the (local) vertices ``verts``, with repeats."""
        ip = self.VF.indptr
        start = ip[verts]
        cnt = ip[verts + 1] - start
        off = np.repeat(start - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
        return self.VF.indices[np.arange(cnt.sum()) + off] % self.m


def _newton_step(X, L):
    """Per-vertex (Jacobi) Newton step of the area-balancing energy.

    Energy: ``sum_f T_f (r_f + 1 / r_f) + lambda sum_edges |x_i - x_j|^2
    - mu sum_edges log |x_i - x_j|^2`` with ``r_f`` = chordal area / target
    area (targets scaled to the same total, per group if the level has
    groups).  The first term is the symmetric area distortion and a barrier
    against collapse, the second keeps triangles well shaped, the third keeps
    edges from getting much shorter than ``repulsion`` times the mean edge.
    Gauss-Newton Hessian, a 2x2 system per vertex in its tangent plane.

    Returns
    -------
    D : (n, 3) float64 array
        Tangent displacement of every vertex (zero for fixed ones).
    """
    n = len(X)
    x, y, z = np.ascontiguousarray(X.T)
    i0, i1, i2 = L.cols
    ax, ay, az = x[i0], y[i0], z[i0]
    bx, by, bz = x[i1], y[i1], z[i1]
    cx, cy, cz = x[i2], y[i2], z[i2]
    ux, uy, uz = bx - ax, by - ay, bz - az
    wx, wy, wz = cx - ax, cy - ay, cz - az
    nx = uy * wz - uz * wy
    ny = uz * wx - ux * wz
    nz = ux * wy - uy * wx
    ln = np.sqrt(nx * nx + ny * ny + nz * nz)
    area = 0.5 * ln
    if L.group is None:
        T = L.T * (area.sum() / L.T.sum())
    else:  # normalise within each group (the star of one new vertex)
        ng = int(L.group.max()) + 1
        scale = np.bincount(L.group, weights=area, minlength=ng) / np.bincount(
            L.group, weights=L.T, minlength=ng
        )
        T = L.T * scale[L.group]
    r = area / T
    d1 = 1.0 - 1.0 / r**2
    d2 = 2.0 / (r**3 * T)
    h = 0.5 / ln  # unit normal, times the 1/2 of the area gradient
    nx, ny, nz = nx * h, ny * h, nz * h
    t1, t2 = tangent_basis(X)
    t1x, t1y, t1z = np.ascontiguousarray(t1.T)
    t2x, t2y, t2z = np.ascontiguousarray(t2.T)
    G1 = np.zeros(n)
    G2 = np.zeros(n)
    H11 = np.zeros(n)
    H12 = np.zeros(n)
    H22 = np.zeros(n)
    # the area gradient w.r.t. a corner is n/2 x (opposite edge, CCW)
    vx, vy, vz = cx - bx, cy - by, cz - bz
    edges = ((vx, vy, vz), (ax - cx, ay - cy, az - cz), (ux, uy, uz))
    for vk, (ex, ey, ez) in zip(L.cols, edges):
        gx = ny * ez - nz * ey
        gy = nz * ex - nx * ez
        gz = nx * ey - ny * ex
        p1 = gx * t1x[vk] + gy * t1y[vk] + gz * t1z[vk]
        p2 = gx * t2x[vk] + gy * t2y[vk] + gz * t2z[vk]
        G1 += np.bincount(vk, weights=d1 * p1, minlength=n)
        G2 += np.bincount(vk, weights=d1 * p2, minlength=n)
        q1 = d2 * p1
        H11 += np.bincount(vk, weights=q1 * p1, minlength=n)
        H12 += np.bincount(vk, weights=q1 * p2, minlength=n)
        H22 += np.bincount(vk, weights=d2 * p2 * p2, minlength=n)
    lap = 2.0 * L.lam * (L.deg[:, None] * X - L.A @ X)
    G1 += _rowdot(lap, t1)
    G2 += _rowdot(lap, t2)
    reg = 2.0 * L.lam * L.deg
    if L.repulsion > 0:
        # barrier -mu log |x_i - x_j|^2 against edges much shorter than the mean
        mu = L.lam * L.repulsion**2 * 4.0 * (4.0 * np.pi / L.m_ref) / np.sqrt(3.0)
        ei, ej = L.ei, L.ej
        dx, dy, dz = x[ei] - x[ej], y[ei] - y[ej], z[ei] - z[ej]
        l2 = dx * dx + dy * dy + dz * dz
        w = -2.0 * mu / l2
        G1 += np.bincount(ei, weights=w * (dx * t1x[ei] + dy * t1y[ei] + dz * t1z[ei]),
                          minlength=n)
        G2 += np.bincount(ei, weights=w * (dx * t2x[ei] + dy * t2y[ei] + dz * t2z[ei]),
                          minlength=n)
        reg = reg + np.bincount(ei, weights=-w, minlength=n)
    H11 += reg
    H22 += reg
    det = H11 * H22 - H12**2
    ok = L.mov & (det > 0) & np.isfinite(det)
    det = np.where(ok, det, 1.0)
    e1 = np.where(ok, (H22 * G1 - H12 * G2) / det, 0.0)
    e2 = np.where(ok, (-H12 * G1 + H11 * G2) / det, 0.0)
    return -(e1[:, None] * t1 + e2[:, None] * t2)


def _relax(X, L, sweeps, *, only=None, step=0.8, backtracks=6):
    """Flip-safe relaxation sweeps (Jacobi Newton with per-vertex backtracking).

    All movable vertices move at once; a vertex whose move makes one of its
    triangles invalid (orientation below the level's margin, or a triangle
    already below the floor area shrinking by more than the allowed factor)
    halves its step, up to ``backtracks`` times, then stays where it was.  The
    state stays valid.

    Parameters
    ----------
    X : (n, 3) float64 array
        Current positions (global numbering); not modified.
    L : _Level
        The mesh of the level and its settings.
    sweeps : int
    only : array of int or None
        Global indices of the only vertices allowed to move.

    Returns
    -------
    X : (n, 3) float64 array
        New positions (a copy).
    """
    Xg = X
    X = Xg[L.act]
    n = len(X)
    mov = L.mov.copy()
    if only is not None:
        keep = np.zeros(n, dtype=bool)
        keep[L.loc[only]] = True
        mov &= keep
    idx = np.flatnonzero(mov)
    if len(idx) == 0:
        return Xg
    F = L.F
    for _ in range(sweeps):
        D = _newton_step(X, L)[idx]
        X0 = X[idx]
        stp = np.full(len(idx), step)

        def proposal(sel):
            Q = X0[sel] + stp[sel, None] * D[sel]
            return Q / np.linalg.norm(Q, axis=1, keepdims=True)

        d_old = _det(X, F)
        # below the floor a triangle may shrink by at most the factor
        # ``shrink`` per sweep (1: not at all, with slack for rounding)
        shrink = d_old * min(L.shrink, 1.0 - 1e-9)
        P = X.copy()
        P[idx] = proposal(np.arange(len(idx)))
        pos = np.full(n, -1)
        pos[idx] = np.arange(len(idx))
        moved = np.zeros(n, dtype=bool)
        moved[idx] = True
        d = d_old.copy()
        ci = None
        it = 0
        while True:
            if ci is None:
                d = _det(P, F)
                bad = (d <= L.thr) | ((d < shrink) & (d < L.floor))
                bf = np.flatnonzero(bad)
            else:
                d[ci] = _det(P, F[ci])
                dc = d[ci]
                bad_c = (dc <= L.thr) | ((dc < shrink[ci]) & (dc < L.floor))
                bf = np.unique(ci[bad_c])
            if len(bf) == 0:
                break
            flag = np.zeros(n, dtype=bool)
            flag[F[bf].ravel()] = True
            bv = np.flatnonzero(flag & moved)
            if len(bv) == 0:
                raise MethodError(
                    "progressive map, relaxation: the embedding became invalid "
                    "without a vertex to move back; please report this mesh"
                )
            if it < backtracks:
                sel = pos[bv]
                stp[sel] *= 0.5
                P[bv] = proposal(sel)
            else:
                P[bv] = X[bv]
                moved[bv] = False
            it += 1
            ci = L.faces_of(bv)
        X = P
    Xg = Xg.copy()
    Xg[L.act] = X
    return Xg


def _analytic_centre(X, S, SF, own, iters=10):
    """Move each new vertex to the analytic centre of its kernel.

    The kernel of the star of ``v`` is ``{p : p . (a x b) > 0}`` over its
    faces ``(v, a, b)``; in the gnomonic chart at the current (valid) position
    it is a convex polygon, and a few damped Newton steps on the sum of the
    logarithms of the constraint values move ``v`` well inside it.
    """
    k = len(S)
    isv = SF == S[own][:, None]
    r = np.argmax(isv, axis=1)
    ar = np.arange(len(SF))
    N = _unit(cross(X[SF[ar, (r + 1) % 3]], X[SF[ar, (r + 2) % 3]]))
    order = np.argsort(own, kind="stable")
    cnt = np.bincount(own, minlength=k)
    dmax = int(cnt.max())
    start = np.concatenate([[0], np.cumsum(cnt)[:-1]])
    slot = np.arange(len(own)) - start[own[order]]
    NN = np.zeros((k, dmax, 3))
    msk = np.zeros((k, dmax), dtype=bool)
    NN[own[order], slot] = N[order]
    msk[own[order], slot] = True
    p = X[S]
    helper = np.where(
        np.abs(p[:, :1]) < 0.9, np.array([[1.0, 0.0, 0.0]]), np.array([[0.0, 1.0, 0.0]])
    )
    t1 = _unit(cross(p, helper))
    t2 = cross(p, t1)
    c = np.where(msk, np.einsum("kdj,kj->kd", NN, p), 1.0)
    a1 = np.where(msk, np.einsum("kdj,kj->kd", NN, t1), 0.0)
    a2 = np.where(msk, np.einsum("kdj,kj->kd", NN, t2), 0.0)
    if not (c > 0).all():
        raise MethodError(
            "progressive map, insertion: a start point is outside its kernel"
        )
    s1 = np.zeros(k)
    s2 = np.zeros(k)
    for _ in range(iters):
        h = c + a1 * s1[:, None] + a2 * s2[:, None]
        w = 1.0 / h
        g1, g2 = (a1 * w).sum(1), (a2 * w).sum(1)
        w2 = w * w
        H11 = (a1 * a1 * w2).sum(1)
        H12 = (a1 * a2 * w2).sum(1)
        H22 = (a2 * a2 * w2).sum(1)
        reg = 1e-8 * (H11 + H22) + 1e-300
        H11 = H11 + reg
        H22 = H22 + reg
        det = H11 * H22 - H12**2
        good = np.isfinite(det) & (det > 0)
        det = np.where(good, det, 1.0)
        e1 = np.where(good, (H22 * g1 - H12 * g2) / det, 0.0)
        e2 = np.where(good, (-H12 * g1 + H11 * g2) / det, 0.0)
        step = np.ones(k)
        for _b in range(40):
            hn = c + a1 * (s1 + step * e1)[:, None] + a2 * (s2 + step * e2)[:, None]
            bad = (hn <= 0.05 * h).any(axis=1)
            if not bad.any():
                break
            step[bad] *= 0.5
        else:
            step[bad] = 0.0
        s1 += step * e1
        s2 += step * e2
    return _unit(p + s1[:, None] * t1 + s2[:, None] * t2)


def _insert(X, lev, Fc, thr, level_no):
    """Place the vertices removed at one level inside their kernels."""
    n = len(X)
    S, U = lev.removed, lev.target
    k = len(S)
    pos = np.full(n, -1)
    pos[S] = np.arange(k)
    slots = np.concatenate([lev.slots, lev.dead])
    own = pos[np.concatenate([lev.owner, lev.dead_owner])]
    SF = Fc[slots]
    isS = np.zeros(n, dtype=bool)
    isS[S] = True
    # first choice: the normalised mean of the ring (each ring vertex lies in
    # two faces of the star)
    contrib = np.where(isS[SF][:, :, None], 0.0, X[SF]).sum(axis=1)
    ringsum = np.zeros((k, 3))
    np.add.at(ringsum, own, contrib)
    nr = np.linalg.norm(ringsum, axis=1)
    cand = X[U].copy()
    okr = nr > 1e-9
    cand[okr] = ringsum[okr] / nr[okr, None]
    X[S] = cand
    d = _det(X, SF)
    fail = np.zeros(k, dtype=bool)
    fail[own[d <= thr]] = True
    n_fallback = int(fail.sum())
    if n_fallback:
        _wedge(X, lev, Fc, SF, own, pos, fail, thr, level_no)
    before = X[S].copy()
    X[S] = _analytic_centre(X, S, SF, own)
    d = _det(X, SF)
    if (d <= thr).any():
        # the centre step is damped and should not leave the kernel; undo it
        # for the rare vertex where rounding made it do so
        undo = np.unique(own[d <= thr])
        X[S[undo]] = before[undo]
        if (_det(X, SF) <= thr).any():
            raise MethodError(
                f"progressive map, insertion at level {level_no}: "
                f"{int((d <= thr).sum())} triangles invalid after centring"
            )
    return n_fallback


def _wedge(X, lev, Fc, SF, own, pos, fail, thr, level_no):
    """Fallback placement: along the bisector of the wedge at the target.

    The star of ``v`` is star-shaped with respect to its collapse target
    ``u`` (the coarse fan around ``u`` was valid), so the points just inside
    the bisector of the angle at ``u`` between the wings lie in the kernel;
    scan distances along it (halving) and keep the one whose smallest
    orientation over the star is largest.  A vertex still without a valid
    position gets the Chebyshev centre of its kernel (a small LP each).
    """
    S, U = lev.removed, lev.target
    k = len(S)
    D = Fc[lev.dead]
    dv = lev.dead_owner
    dow = pos[dv]
    r = np.argmax(D == dv[:, None], axis=1)
    ar = np.arange(len(D))
    D1, D2 = D[ar, (r + 1) % 3], D[ar, (r + 2) % 3]
    uu = U[dow]
    xw = np.full(k, -1)
    yw = np.full(k, -1)
    m1 = D1 == uu
    xw[dow[m1]] = D2[m1]
    m2 = D2 == uu
    yw[dow[m2]] = D1[m2]
    fi = np.flatnonzero(fail)
    if (xw[fi] < 0).any() or (yw[fi] < 0).any():
        raise MethodError(
            f"progressive map, insertion at level {level_no}: a collapse record "
            "has no wings; please report this mesh"
        )
    nu = X[U[fi]]
    e1 = X[xw[fi]] - nu
    e2 = X[yw[fi]] - nu
    h0 = 0.5 * np.minimum(np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1))
    e1 = _unit(e1 - _rowdot(e1, nu)[:, None] * nu)
    e2 = _unit(e2 - _rowdot(e2, nu)[:, None] * nu)
    th = np.mod(np.arctan2(_rowdot(nu, cross(e1, e2)), _rowdot(e1, e2)), 2 * np.pi)
    bis = np.cos(th / 2)[:, None] * e1 + np.sin(th / 2)[:, None] * cross(nu, e1)
    # scan distances along the bisector; keep the one with the largest
    # smallest orientation over the star
    sel = np.isin(own, fi)
    SFs, owns = SF[sel], own[sel]
    best_t = np.zeros(k)
    best_d = np.full(k, -np.inf)
    for t in 2.0 ** np.arange(3, -60, -1.0):
        X[S[fi]] = _unit(nu + (t * h0)[:, None] * bis)
        d = _det(X, SFs)
        mind = np.full(k, np.inf)
        np.minimum.at(mind, owns, d)
        better = mind > best_d
        best_d[better] = mind[better]
        best_t[better] = t
    X[S[fi]] = _unit(nu + (best_t[fi] * h0)[:, None] * bis)
    todo = fi[best_d[fi] <= thr]
    if len(todo) == 0:
        return
    # last resort, rare: the Chebyshev centre of the kernel by a small LP
    still = [j for j in todo if not _chebyshev_place(X, S[j], SF[own == j], thr)]
    if not still:
        return
    todo = np.array(still)
    raise MethodError(
        f"progressive map, insertion at level {level_no}: no valid position for "
        f"{len(todo)} vertices (first vertex {int(S[todo[0]])}) inside the kernel "
        "of their one-ring; the coarse embedding is too degenerate"
    )


def _chebyshev_place(X, v, star, thr):
    """Put ``v`` at the Chebyshev centre of its kernel; True if that is valid.

    The kernel is a convex polygon in the gnomonic chart at the current
    position of ``v``; a three-variable LP finds its largest inscribed disc.
    """
    from scipy.optimize import linprog

    r = np.argmax(star == v, axis=1)
    ar = np.arange(len(star))
    N = _unit(cross(X[star[ar, (r + 1) % 3]], X[star[ar, (r + 2) % 3]]))
    centre = X[v][None, :] / np.linalg.norm(X[v])
    t1, t2 = tangent_basis(centre)
    c0 = N @ centre[0]
    a1 = N @ t1[0]
    a2 = N @ t2[0]
    scale = np.hypot(a1, a2) + 1e-300
    # maximise s subject to c0 + a1 z1 + a2 z2 >= s * scale, |z| <= 1
    A_ub = np.stack([-a1, -a2, scale], axis=1)
    res = linprog(
        c=[0.0, 0.0, -1.0],
        A_ub=A_ub,
        b_ub=c0,
        bounds=[(-1.0, 1.0), (-1.0, 1.0), (None, 1.0)],
        method="highs",
    )
    if res.status != 0 or res.x[2] <= 0:
        return False
    old = X[v].copy()
    X[v] = _unit(centre + res.x[0] * t1 + res.x[1] * t2)[0]
    if (_det(X, star) > thr).all():
        return True
    X[v] = old
    return False


def _face_areas(V, F):
    e1 = V[F[:, 1]] - V[F[:, 0]]
    e2 = V[F[:, 2]] - V[F[:, 0]]
    return 0.5 * np.linalg.norm(cross(e1, e2), axis=1)


def _verify(S, F, step):
    """Independent check of a spherical map; returns facts, raises if not bijective."""
    m = len(F)
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    d = _rowdot(a, cross(b - a, c - a))
    area = 0.5 * np.linalg.norm(cross(b - a, c - a), axis=1)
    rel = area / (4.0 * np.pi / m)
    flipped = int((d <= 0).sum())
    collapsed = int((rel <= _COLLAPSED).sum())
    excess = 2.0 * np.arctan2(d, 1.0 + _rowdot(a, b) + _rowdot(b, c) + _rowdot(c, a))
    degree = float(excess.sum() / (4.0 * np.pi))
    norms = np.linalg.norm(S, axis=1)
    facts = dict(
        flipped=flipped,
        collapsed=collapsed,
        min_area=float(rel.min()),
        degree=degree,
        max_norm_error=float(np.abs(norms - 1.0).max()),
    )
    if flipped or collapsed or abs(degree - 1.0) > 1e-6 or not np.isfinite(S).all():
        raise MethodError(
            f"progressive map, {step}: the map is not bijective: {flipped} flipped "
            f"and {collapsed} collapsed faces (of {m}), covering degree "
            f"{degree:.6f}; please report this mesh"
        )
    return facts


@dataclass
class LevelState:
    """One level of :func:`coarse_to_fine`, just after its vertices went back.

    Attributes
    ----------
    index : int
        0 for the coarsest level put back, ``count - 1`` for the full mesh.
    count : int
        Number of levels.
    faces : (k, 3) numpy int64 array
        The faces of this level (indices into the full vertex array, wound
        outward).
    shares : (n,) numpy float64 array
        Each vertex's share of the fine-mesh area: at this level a vertex
        stands for the area of the vertices collapsed into it, shared
        equally among its faces.
    targets : (k,) numpy float64 array
        The 3D area each face stands for: the sum of its vertices' shares.
    removed : (r,) numpy int64 array
        The vertices this level put back.
    original : (k,) numpy bool array
        Which faces are faces of the full mesh (no corner redirected).
    X : (n, 3) numpy float64 array
        The map so far (rows of vertices not yet put back are meaningless);
        a caller may move the vertices of ``faces``, in place, as long as
        every face of ``faces`` keeps ``det[a, b, c] > 0``.
    fallbacks : int
        Vertices of this level placed by the fall-back rule.
    """

    index: int
    count: int
    faces: np.ndarray
    shares: np.ndarray
    targets: np.ndarray
    removed: np.ndarray
    original: np.ndarray
    X: np.ndarray
    fallbacks: int = 0

    @property
    def final(self):
        """Whether this is the full mesh."""
        return self.index == self.count - 1


def coarse_to_fine(V, F, H, Fc, alive):
    """Undo the levels of a collapse hierarchy on the sphere, yielding each.

    The base tetrahedron is placed on the sphere with positive orientation;
    then, level by level, the removed vertices are put back strictly inside
    the spherical kernel of their one-ring (the normalised ring mean when it
    lies there, else just inside the wedge at the collapse target, then the
    kernel's analytic centre), so every face keeps ``det[a, b, c] > 0``.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
        The mesh's vertices.
    F : (m, 3) numpy int64 array
        Its faces, wound outward.
    H, Fc, alive
        What :func:`spherical.maps.hierarchy.build_hierarchy` returned for
        ``(V, F)``; ``Fc`` and ``alive`` are modified (pass copies).

    Yields
    ------
    LevelState
        After each level's insertion; the caller's moves of ``state.X`` are
        kept for the next level.

    Raises
    ------
    MethodError
        An insertion left a face not positively oriented.
    """
    n = len(V)
    X = np.zeros((n, 3))
    tet = np.array([[1.0, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]]) / np.sqrt(3.0)
    cv = H.coarse_vertices
    X[cv] = tet
    if _det(X, H.F_coarse)[0] < 0:
        X[cv[[0, 1]]] = X[cv[[1, 0]]]
    if not (_det(X, H.F_coarse) > 0).all():
        raise MethodError("progressive map, base tetrahedron: inconsistent orientation")
    a3 = np.maximum(_face_areas(V, F), 1e-300)
    mass = np.bincount(F.ravel(), weights=np.repeat(a3 / 3.0, 3), minlength=n)
    for lev in H.levels:
        mass[lev.target] += mass[lev.removed]
    nlev = len(H.levels)
    if nlev == 0:  # the mesh is its own base tetrahedron
        deg = np.bincount(F.ravel(), minlength=n)
        share = mass / np.maximum(deg, 1)
        yield LevelState(index=0, count=1, faces=Fc[alive], shares=share,
                         targets=share[Fc[alive]].sum(axis=1),
                         removed=np.zeros(0, dtype=np.int64),
                         original=np.ones(int(alive.sum()), dtype=bool), X=X)
    for li, lev in enumerate(reversed(H.levels)):
        mass[lev.target] -= mass[lev.removed]
        Fc[lev.slots, lev.corners] = lev.owner
        alive[lev.dead] = True
        Fa = Fc[alive]
        thr = 2.0 * _VALID * 4.0 * np.pi / len(Fa)
        fallbacks = _insert(X, lev, Fc, thr, nlev - li)
        deg = np.bincount(Fa.ravel(), minlength=n)
        share = mass / np.maximum(deg, 1)
        state = LevelState(index=li, count=nlev, faces=Fa, shares=share,
                           targets=share[Fa].sum(axis=1), removed=lev.removed,
                           original=(Fa == F[alive]).all(axis=1), X=X,
                           fallbacks=fallbacks)
        yield state
        X = state.X
    if not (Fc == F).all() or not alive.all():
        raise MethodError("progressive map, refinement: the faces were not restored")


def _refine(V, F, H, Fc, alive, smooth, params, bar):
    """Undo the levels of ``H`` on the sphere with the area-balancing sweeps;
    returns positions and fallbacks."""
    n, m = len(V), len(F)
    n_fallback = 0
    X = None
    for st in coarse_to_fine(V, F, H, Fc, alive):
        n_fallback += st.fallbacks
        X, Fa, T = st.X, st.faces, st.targets
        m_cur = len(Fa)
        if not len(H.levels):
            continue
        lev = H.levels[st.count - 1 - st.index]
        if st.final:
            sweeps = _FINAL_FACTOR * smooth
        else:
            sweeps = max(
                smooth, min(params["max_coarse"], int(params["coarse"] * m / m_cur))
            )
        if smooth and params["pre"]:
            # first the new vertices alone, each within its own star
            pos = np.full(n, -1)
            pos[lev.removed] = np.arange(len(lev.removed))
            SF = Fc[np.concatenate([lev.slots, lev.dead])]
            grp = pos[np.concatenate([lev.owner, lev.dead_owner])]
            Ls = _Level(SF, n, st.shares[SF].sum(axis=1), params, m_ref=m_cur,
                        group=grp)
            st.X = _relax(X, Ls, params["pre"], only=lev.removed)
            X = st.X
        if smooth:
            st.X = _relax(X, _Level(Fa, n, T, params), sweeps)
        if bar is not None:
            bar.update(len(lev.removed))
    return _unit(st.X), n_fallback


def progressive_map(V, F=None, *, smooth=3, progress=False):
    """Bijective map of a closed genus-0 mesh onto the unit sphere, coarse to fine.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Triangles of a closed, manifold, connected genus-0 surface, wound
        consistently (outward or inward).
    smooth : int, default: 3
        Flip-safe relaxation sweeps of the area-balancing energy after each
        level's insertions (coarse levels get more, up to 20, because they are
        cheap; the finest gets ``3 * smooth``).  ``0`` only inserts, which is
        still bijective but badly distorted.
    progress : bool, default: False
        Show a tqdm progress bar.

    Returns
    -------
    SphericalMap
        Unit vectors ``.S``, one per vertex; every face keeps its orientation
        (``det[S[a], S[b], S[c]] * orientation > 0``, with the orientation of
        ``validate_mesh``) and no chordal triangle is collapsed;
        :class:`ProgressiveDetails`.

    Raises
    ------
    MeshError
        The input is not a valid closed genus-0 mesh (see
        :func:`spherical.mesh.validate.validate_mesh`).
    ValueError
        ``smooth`` is not a non-negative integer.
    MethodError
        A step failed numerically; the result is never returned unchecked.

    Notes
    -----
    Coarse-to-fine embedding in the spirit of Praun and Hoppe, "Spherical
    parametrization and remeshing" (SIGGRAPH 2003), with the level structure
    of Kirkpatrick's hierarchy and of MAPS (Lee et al., SIGGRAPH 1998): each
    level removes an independent set of vertices of bounded degree by
    half-edge collapses (link condition checked), so the vertex set of every
    level is a subset of the original one and the insertions of one level are
    independent and vectorised.  A re-inserted vertex is put at the mean of
    its ring if that lies in the spherical kernel of the ring, else just
    inside the bisector of the wedge at its collapse target, and then moved to
    the analytic centre of the kernel.  The relaxation is a Jacobi Newton
    iteration of ``sum_f T_f (r + 1/r)`` (``r`` = spherical / target area,
    targets from the fine-mesh area each vertex stands for) plus a uniform
    Dirichlet regulariser and a logarithmic barrier against very short
    edges; moves that would invalidate a triangle, or shrink one already below
    a tenth of the mean area by more than 30% in one sweep, are halved, then
    dropped.  If a step fails numerically, or the smallest triangle ends below
    1e-10 of the mean area, the refinement is redone with the next relaxation
    setting of ``_ATTEMPTS`` and the best bijective result is kept (on the
    test meshes the first setting always succeeded).  The final map is checked
    independently (orientation of every face, chordal areas above 1e-14 of
    the mean, covering degree 1 from the sum of spherical excesses).

    Cost: about ``O(m)`` work per level over ``O(log n)`` levels, all
    vectorised; a few seconds of CPU for 100k faces.

    Examples
    --------
    >>> import numpy as np
    >>> import trimesh
    >>> from spherical.maps.progressive import progressive_map
    >>> ico = trimesh.creation.icosphere(2)
    >>> r = progressive_map(ico.vertices * [1.0, 2.0, 3.0], ico.faces)
    >>> r.S.shape, r.flipped, r.collapsed
    ((162, 3), 0, 0)
    >>> bool(np.allclose(np.linalg.norm(r.S, axis=1), 1.0))
    True
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    integral = isinstance(smooth, (int, np.integer)) and not isinstance(smooth, bool)
    if not integral or smooth < 0:
        raise ValueError(
            f"smooth must be a non-negative int (relaxation sweeps per level), "
            f"got {smooth!r}"
        )
    smooth = int(smooth)
    V = check.V
    F = check.F_outward
    n = len(V)
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=2 * (n - 4), desc="progressive map", unit="vertex")
    H, Fc0, alive0 = build_hierarchy(V, F, progress=bar)
    t1 = time.perf_counter()
    failures = []
    best = None
    for attempt, params in enumerate(_ATTEMPTS):
        try:
            S, n_fallback = _refine(V, F, H, Fc0.copy(), alive0.copy(), smooth,
                                    params, bar)
            facts = _verify(S, F, "final check")
        except MethodError as exc:
            failures.append(str(exc))
        else:
            if best is None or facts["min_area"] > best[1]["min_area"]:
                best = (S, facts, attempt, n_fallback)
            if facts["min_area"] >= _HEALTHY:
                break
            failures.append(
                f"setting {attempt}: bijective, but the smallest triangle has "
                f"{facts['min_area']:.1e} of the mean area"
            )
        if bar is not None and attempt + 1 < len(_ATTEMPTS):
            bar.total += n - 4  # the next setting redoes the refinement
            bar.refresh()
    if bar is not None:
        bar.close()
    if best is None:
        raise MethodError(
            f"progressive map failed with all {len(_ATTEMPTS)} relaxation settings: "
            + "; ".join(failures)
        )
    S, facts, attempt, n_fallback = best
    t2 = time.perf_counter()
    details = ProgressiveDetails(
        levels=len(H.levels), attempt=attempt, failed_attempts=failures,
        fallbacks=int(n_fallback), seconds_coarsen=t1 - t0, seconds_refine=t2 - t1,
        min_area=float(facts["min_area"]), degree=float(facts["degree"]))
    return finish(check, S, method="progressive", details=details, started=t0,
                  options=dict(smooth=smooth))
