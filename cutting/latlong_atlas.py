"""Longitude / latitude (equirectangular) atlas of a spherical map."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, connected_components, dijkstra
from scipy.sparse.linalg import splu, spsolve, spsolve_triangular

from spherical import errors
from spherical.mesh.geometry import double_areas
from spherical.mesh.topology import unique_edges
from spherical.mesh.validate import check_values, prepare
from spherical.mesh.weights import laplacian, mean_value_weights, uniform_weights

from .atlas import Atlas, uv_distortion, uv_signed_area
from .cut import cut
from .untangle import within_rings

__all__ = ["latlong_atlas"]

_TWO_PI = 2.0 * np.pi
_RADII = (1, 2, 4, 8, 16, 32)  # rings around the flipped faces, local rounds
# mean-value weights of a layout: tan(a / 2) of a corner at most _MAX_TAN (its
# angle at most 176 degrees) and edges at least _MIN_LEN of the mean edge, so
# that no weight dwarfs the others by more than about 1e5
_MAX_TAN = 30.0
_MIN_LEN = 1e-3


def _fibonacci(k):
    i = np.arange(k) + 0.5
    z = 1.0 - 2.0 * i / k
    r = np.sqrt(1.0 - z * z)
    t = np.pi * (1.0 + 5**0.5) * i
    return np.stack([r * np.cos(t), r * np.sin(t), z], axis=1)


def _least_area_rotation(V, F, S, *, n_poles=48, n_meridians=16, width=0.1,
                         max_faces=5000):
    """Rotation that puts the meridian seam where the least 3D area maps.

    Each candidate seam (pole direction ``p`` and meridian direction ``m``) is
    scored by the 3D area of the faces whose spherical centroid lies near the
    half great circle from ``p`` through ``m`` to ``-p`` (Gaussian weight of the
    angular distance, ``width`` radians).
    """
    A = 0.5 * double_areas(V, F)
    C = S[F].sum(axis=1)
    C /= np.linalg.norm(C, axis=1, keepdims=True)
    step = max(1, len(F) // max_faces)
    A, C = A[::step], C[::step]
    P = _fibonacci(n_poles)
    best = (np.inf, None)
    for p in P:  # n_poles small; every meridian and face at once
        ref = np.array([1.0, 0, 0]) if abs(p[0]) < 0.9 else np.array([0, 1.0, 0])
        m0 = ref - p * (ref @ p)
        m0 /= np.linalg.norm(m0)
        w0 = np.cross(p, m0)
        t = np.arange(n_meridians) * (_TWO_PI / n_meridians)
        M = np.cos(t)[:, None] * m0 + np.sin(t)[:, None] * w0  # (k, 3)
        W = np.cross(p, M)
        cp = C @ p
        cm = M @ C.T  # (k, faces)
        cw = W @ C.T
        dist = np.where(
            cm >= 0,
            np.arcsin(np.clip(np.abs(cw), 0, 1)),
            np.arccos(np.clip(np.abs(cp), 0, 1))[None, :],
        )
        score = (np.exp(-((dist / width) ** 2)) * A[None, :]).sum(axis=1)
        j = int(np.argmin(score))
        if score[j] < best[0]:
            best = (score[j], (p, M[j]))
    p, m = best[1]
    return np.stack([m, np.cross(p, m), p])


def _integer_lift(n, E, jump, root, exclude):
    """Integers ``k`` with ``k[b] - k[a] = jump`` along a BFS tree of edges ``E``."""
    keep = ~(exclude[E[:, 0]] | exclude[E[:, 1]])
    E, jump = E[keep], jump[keep]
    # jump on (a, b) means k[b] = k[a] + jump; store both directions
    G = sp.coo_matrix(
        (np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n)
    ).tocsr()
    order, pred = breadth_first_order(G + G.T, root, directed=False)
    J = sp.coo_matrix(
        (np.concatenate([jump, -jump]).astype(np.float64),
         (np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([E[:, 1], E[:, 0]]))),
        shape=(n, n),
    ).tocsr()
    reached = np.zeros(n, dtype=bool)
    reached[order] = True
    pos = np.full(n, -1, dtype=np.int64)
    pos[order] = np.arange(len(order))
    child = order[1:]
    par = pred[child]
    rhs = np.zeros(len(order))
    rhs[1:] = np.asarray(J[par, child]).ravel()
    Lt = sp.csr_matrix(
        (np.concatenate([np.ones(len(order)), -np.ones(len(child))]),
         (np.concatenate([np.arange(len(order)), pos[child]]),
          np.concatenate([np.arange(len(order)), pos[par]]))),
        shape=(len(order), len(order)),
    )
    x = spsolve_triangular(Lt, rhs, lower=True, unit_diagonal=True)
    k = np.zeros(n, dtype=np.int64)
    k[order] = np.rint(x).astype(np.int64)
    return k, reached


def _no_chords(path, F, n):
    """Shortcut the path along every mesh edge joining two of its vertices.

    A chord (an edge between path vertices that are not consecutive on it)
    would join two vertices of one side of the seam, both at u = 0 (or 1):
    the faces between the chord and the seam would be squashed onto that
    side.  A face with its three vertices on the path has such a chord.  The
    chord replaces the part of the path between its ends, so the path stays
    simple and, when it was, monotone in latitude.
    """
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    for _ in range(len(path)):  # each pass shortens the path
        pos = np.full(n, -1, dtype=np.int64)
        pos[path] = np.arange(len(path))
        pa, pb = pos[E[:, 0]], pos[E[:, 1]]
        chord = (pa >= 0) & (pb >= 0) & (np.abs(pa - pb) > 1)
        if not chord.any():
            break
        span = np.where(chord, np.abs(pa - pb), 0)
        k = int(np.argmax(span))  # the longest chord first
        i, j = sorted((int(pa[k]), int(pb[k])))
        path = np.concatenate([path[: i + 1], path[j:]])
    return path


def _row_normalise(W):
    s = np.asarray(W.sum(axis=1)).ravel()
    return (sp.diags(1.0 / np.where(s > 0, s, 1.0)) @ W).tocsr()


def _mv_weights(UV, F, n):
    """Row-stochastic mean-value weights (Floater 2003) of a planar layout.

    Unsigned angles, so every weight is positive even where the layout is
    tangled; a vertex inside its own untangled star is reproduced exactly
    (linear precision), so a solve with these weights leaves such vertices
    where they are.  ``tan(a / 2) = |e x f| / (|e||f| + e . f)`` is
    evaluated without ``arccos``.  Near-degenerate corners (angle above 176
    degrees) and very short edges (below ``1e-3`` of the mean) are clipped:
    a tangled layout is full of them, and unclipped they glue a vertex onto
    the segment between two neighbours (on the seam, say) and squash its
    faces; only stars that extreme lose exact reproduction.  Every edge keeps
    a weight of at least ``1e-9`` of its row, so the weights are strictly
    positive as Tutte's theorem needs.
    """
    rows, cols, vals = [], [], []
    for c in range(3):  # the three corners, vectorised over faces
        i, j, k = F[:, c], F[:, (c + 1) % 3], F[:, (c + 2) % 3]
        e, f = UV[j] - UV[i], UV[k] - UV[i]
        if c == 0:
            h = float(np.linalg.norm(e, axis=1).mean()) or 1.0
        le = np.maximum(np.linalg.norm(e, axis=1), _MIN_LEN * h)
        lf = np.maximum(np.linalg.norm(f, axis=1), _MIN_LEN * h)
        cr = np.abs(e[:, 0] * f[:, 1] - e[:, 1] * f[:, 0])
        den = le * lf + np.einsum("ij,ij->i", e, f)  # 0 when the angle is pi
        ok = den > 1e-12 * cr
        t = np.full(len(F), _MAX_TAN)
        t[ok] = np.minimum(cr[ok] / den[ok], _MAX_TAN)
        rows += [i, i]
        cols += [j, k]
        vals += [t / le, t / lf]
    rows, cols = np.concatenate(rows), np.concatenate(cols)
    W = sp.coo_matrix((np.concatenate(vals), (rows, cols)), shape=(n, n)).tocsr()
    s = np.asarray(W.sum(axis=1)).ravel()
    floor = sp.coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    floor.data[:] = 1.0
    W = W + sp.diags(1e-9 * np.where(s > 0, s, 1.0)) @ floor
    return _row_normalise(W)


def _solve(A, b, step):
    """Sparse LU solve of ``A x = b`` (``b`` (k,) or (k, 2))."""
    try:
        return splu(sp.csc_matrix(A), permc_spec="COLAMD").solve(b)
    except RuntimeError as exc:
        raise errors.MethodError(
            f"latlong_atlas: {step}: the sparse LU factorisation of the "
            f"{A.shape[0]} x {A.shape[0]} convex-combination system failed ({exc})"
        ) from exc


def _ring_chain(Fd, f_pole, c_pole):
    """One pole's ring in the cut mesh, in order: ``a -> b`` for each face
    ``(pole, a, b)``, from one seam copy to the other."""
    a = Fd[f_pole, (c_pole + 1) % 3]
    b = Fd[f_pole, (c_pole + 2) % 3]
    succ = dict(zip(a.tolist(), b.tolist()))
    start = np.setdiff1d(a, b)
    if len(start) != 1:
        raise errors.MethodError(
            "latlong_atlas: the faces around a pole do not form one fan from "
            "one side of the seam to the other"
        )
    chain = [int(start[0])]
    while chain[-1] in succ and len(chain) <= len(a):  # the ring's degree
        chain.append(succ[chain[-1]])
    return np.asarray(chain, dtype=np.int64)


def _convex_chain(u, v, upper):
    """``v`` on a strictly concave (``upper``) or convex polyline over ``u``.

    ``u`` increases strictly.  A chain that already is strictly concave
    (convex) is returned as it is; otherwise the points are lifted onto their
    upper (lower) convex hull plus a small strictly concave bump that keeps
    the ends and stays inside ``(0, 1)``.
    """
    s = 1.0 if upper else -1.0
    w = s * v
    left = (w[1:-1] - w[:-2]) * (u[2:] - u[1:-1])
    right = (w[2:] - w[1:-1]) * (u[1:-1] - u[:-2])
    if len(u) <= 2 or bool((left > right).all()):
        return v.copy()
    hull = [0]
    for i in range(1, len(u)):  # monotone chain over a pole's few neighbours
        while len(hull) >= 2:
            o, a = hull[-2], hull[-1]
            if (u[a] - u[o]) * (w[i] - w[o]) - (w[a] - w[o]) * (u[i] - u[o]) >= 0:
                hull.pop()
            else:
                break
        hull.append(i)
    wh = np.interp(u, u[hull], w[hull])
    room = (1.0 if upper else 0.0) * s - wh.max()  # distance to the pole row
    t = (u - u[0]) / (u[-1] - u[0])
    return s * (wh + 2.0 * room * t * (1.0 - t))


def _convex_boundary(UV, Fd, f_pole, c_pole, pole_v, poles, Xd, lower, upper):
    """Boundary positions for a global convex-combination solve.

    The free region is the cut mesh without the two pole fans.  Its boundary
    is made a convex polygon: the seam copies on ``u = 0`` and ``u = 1`` with
    latitudes strictly falling from north to south (re-spaced by arc length
    when they are not), the north pole's ring on a strictly concave polyline
    and the south pole's on a strictly convex one (their ``u`` strictly
    increasing across the square, re-spaced by the angles around the pole
    when it is not).  Returns the new positions and the ring vertices.
    """
    out = UV.copy()
    north, south = poles
    vs = out[lower, 1]
    if len(vs) and not ((np.diff(vs) < 0).all() and vs[0] < 1.0 and vs[-1] > 0.0):
        P = np.concatenate([Xd[[north]], Xd[lower], Xd[[south]]])
        cum = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(P, axis=0), axis=1))])
        out[lower, 1] = out[upper, 1] = 1.0 - cum[1:-1] / cum[-1]
    ring = np.zeros(len(UV), dtype=bool)
    for p, up in ((north, True), (south, False)):
        sel = pole_v == p
        chain = _ring_chain(Fd, f_pole[sel], c_pole[sel])
        ring[chain] = True
        if not up:
            chain = chain[::-1]
        u = out[chain, 0]
        if not (np.diff(u) > 0).all():  # re-space by the angles around the pole
            T = Xd[chain] - (Xd[chain] @ Xd[p])[:, None] * Xd[p]
            T /= np.linalg.norm(T, axis=1, keepdims=True)
            ang = np.arccos(np.clip(np.einsum("ij,ij->i", T[:-1], T[1:]), -1, 1))
            cum = np.concatenate([[0.0], np.cumsum(ang)])
            u = u[0] + (u[-1] - u[0]) * cum / cum[-1]
            out[chain, 0] = u
        out[chain, 1] = _convex_chain(u, out[chain, 1], up)
    corner = Fd[f_pole, c_pole]
    o1, o2 = Fd[f_pole, (c_pole + 1) % 3], Fd[f_pole, (c_pole + 2) % 3]
    out[corner, 0] = 0.5 * (out[o1, 0] + out[o2, 0])
    return out, ring


def _untangle(UV, F, fixed, W, boundary, *, radii=None):
    """Remove the flipped faces of a layout by convex-combination solves.

    Rounds of growing radius ``r`` (``radii``, default ``_RADII``): the
    vertices within ``r`` rings of a flipped face (never the ``fixed`` ones)
    move to the convex combination of
    their neighbours with the row-stochastic weights ``W``, all others held;
    each connected group of moved vertices is kept only when every face it
    touches comes out positive, so a round never adds a flip and the groups
    that succeed stay put while the others grow.  When flips are left after
    the last radius, ``boundary()`` gives the positions of a convex boundary
    and the vertices it fixes; one global solve onto it is flip-free by
    Tutte's theorem in exact arithmetic, and the local rounds then clean up
    what rounding left.  Returns the layout, ``"local"`` or ``"global"`` and
    the number of solves made.
    """
    radii = _RADII if radii is None else radii
    n = len(UV)
    A = uniform_weights(F, n)
    VF = sp.coo_matrix(
        (np.ones(F.size), (F.ravel(), np.repeat(np.arange(len(F)), 3))), shape=(n, len(F))
    ).tocsr()
    Lap = (sp.eye(n, format="csr") - W).tocsr()
    UV = UV.copy()
    how, rounds = "local", 0

    def local(UV, fixed):
        nonlocal rounds
        for r in radii:
            bad = uv_signed_area(UV, F) <= 0
            if not bad.any():
                break
            rounds += 1
            near = within_rings(A, F[bad], r)
            free = np.flatnonzero(near & ~fixed)
            if not len(free):
                break
            held = np.flatnonzero(~(near & ~fixed))
            trial = UV.copy()
            trial[free] = _solve(Lap[free][:, free], -(Lap[free][:, held] @ UV[held]),
                                 "local untangle")
            k, lab = connected_components(A[free][:, free], directed=False)
            worse = (uv_signed_area(trial, F) <= 0).astype(np.float64)
            touch = np.asarray(VF[free] @ worse).ravel() > 0
            ok = ~(np.bincount(lab, weights=touch, minlength=k) > 0)[lab]
            UV[free[ok]] = trial[free[ok]]
        return UV

    UV = local(UV, fixed)
    if (uv_signed_area(UV, F) <= 0).any():
        how, rounds = "global", rounds + 1
        start, extra = boundary()
        fixed = fixed | extra
        free, held = np.flatnonzero(~fixed), np.flatnonzero(fixed)
        UV = start
        UV[free] = _solve(Lap[free][:, free], -(Lap[free][:, held] @ UV[held]),
                          "global convex-combination map")
        UV = local(UV, fixed)
    return UV, how, rounds


def _seam_gauge(X, F, inner, lon_inner, poles):
    """Harmonic function on the sphere mesh equal to ``lon_inner`` on ``inner``.

    Mean-value weights of the sphere triangles; the pole vertices are left out
    of the graph (their longitude is undefined).
    """
    n = len(X)
    g = np.zeros(n)
    if len(inner) == 0:
        return g
    keep = np.ones(n)
    keep[list(poles)] = 0.0
    K = sp.diags(keep)
    W = (K @ mean_value_weights(X, F) @ K).tocsr()
    Lap = laplacian(W)
    is_d = np.zeros(n, dtype=bool)
    is_d[inner] = True
    is_d[list(poles)] = True
    free = np.flatnonzero(~is_d)
    g[inner] = lon_inner
    if len(free):
        rhs = -(Lap[free][:, inner] @ lon_inner)
        g[free] = spsolve(Lap[free][:, free].tocsc(), rhs)
    return g


def latlong_atlas(V, F, S, *, rotate=False, seam_weight=10.0):
    """Longitude / latitude (u, v) atlas of a spherical map, seam on a meridian.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
        Vertex positions of a closed genus-0 mesh, or the mesh already
        validated (:func:`spherical.mesh.validate.prepare`).
    F : (m, 3) array_like of int, or None
        Triangles; None when ``V`` is a ``MeshCheck``.
    S : (n, 3) array_like of float
        A bijective spherical map of ``(V, F)``: one unit vector per vertex, no
        flipped face (rows are renormalised).
    rotate : bool, default: False
        First rotate the sphere so that the seam (and the two poles) fall where
        the least 3D area of the mesh maps; otherwise the poles are the
        vertices nearest ``+z`` and ``-z`` and the seam follows ``+x``.
    seam_weight : float, default: 10.0
        How strongly the seam path is pulled onto the meridian: edge cost is
        ``length * (1 + seam_weight * d / h)`` with ``d`` the endpoints' mean
        distance from the meridian half-plane and ``h`` the mean edge length.

    Returns
    -------
    atlas : Atlas
        ``layout="latlong"``.  ``uv[..., 0]`` is the longitude / 2 pi,
        ``uv[..., 1]`` the latitude mapped to [0, 1] (north pole 1).  The seam
        vertices have ``u = 0`` on one side and ``u = 1`` on the other.  Each
        pole vertex has one (u, v) per corner (its own copy in ``V_cut``):
        ``v`` = 1 (north) or 0 (south), ``u`` the mean of the face's two other
        corners, so the pole is a row of points and no pole face is
        degenerate.  ``report``: ``rotation`` (3, 3) applied to ``S``,
        ``poles`` (north, south vertex), ``monotone_seam`` (the seam's
        latitude falls strictly from pole to pole), ``flipped`` (faces with
        signed (u, v) area <= 0), ``max_du`` (largest u range within a face),
        ``raw_flipped`` (faces with signed area <= 0 in the straight
        longitude / latitude layout, before untangling), ``untangle``
        (``"none"``, ``"local"`` or ``"global"``: how they were removed, see
        Notes), ``untangle_rounds`` (convex-combination solves made),
        ``untangled`` (vertices moved off their longitude / latitude),
        ``max_untangle_shift`` (largest such move in (u, v)), ``unsnapped``
        (always 0: the seam copies stay on u = 0 / 1; kept for old readers),
        ``distortion`` (:func:`cutting.uv_distortion`),
        ``seam_length``, ``relative_seam_length``, ``seconds``.

    Raises
    ------
    MeshError
        ``(V, F)`` is not closed genus 0, ``S`` is not (n, 3) finite, or ``S``
        is not bijective (flipped or collapsed faces on the sphere).
    MethodError
        The longitude does not lift on the cut mesh (a face winds around the
        polar axis): the map is folded; or a sparse solve of the untangling
        fails.

    Notes
    -----
    ``u = phi / (2 pi)`` and ``v = 1 - theta / pi`` for longitude ``phi`` and
    polar angle ``theta``, the usual spherical texture coordinates.  Steps:

    1. Poles.  To make both poles vertices exactly, the longitude is measured
       around the chord through the two pole vertices and the latitude is
       ``v = a_S / (a_N + a_S)`` with ``a_N, a_S`` the angles to the north and
       south pole vertices: for antipodal poles this is exactly
       ``1 - theta / pi``.  Every face of a pole's fan then spans its own
       range of longitudes and gets a positive (u, v) area from the per-corner
       pole row.
    2. Seam.  A shortest path of mesh edges from pole to pole, its edge cost
       growing with the distance from the meridian half-plane, its latitude
       strictly falling (when such a path exists), then shortened along its
       chords so that no mesh edge joins two of its vertices that are not
       consecutive on it (such an edge would join two points of one side of
       the square).
    3. Lift.  The longitude is made continuous over the cut mesh along a
       breadth-first tree (integer multiples of 2 pi from one triangular
       solve); every face except the pole fans must then have winding number
       0 about the axis, which is checked.
    4. Seam gauge.  The path is not the meridian itself, so longitude is
       measured from ``g``, the mean-value-harmonic function equal to the
       seam's own longitude on the seam: the two sides of the seam are then
       exactly ``u = 0`` and ``u = 1`` and far from it ``g`` is nearly
       constant (a rotation about the axis).
    5. Check and untangle.  Straight (u, v) triangles of an equirectangular
       map can flip where a sliver's vertices lie along a great circle that
       is curved in (u, v) (coarse-to-fine maps have many such slivers, some
       spanning a tenth of the sphere).  Flipped faces are removed by
       convex-combination solves with the layout's own mean-value weights
       (Floater 2003; from unsigned angles, so positive even where the
       layout is tangled, and reproducing every vertex that lies inside its
       own untangled star, so only the tangles move; corner angles above 176
       degrees and edges shorter than 1e-3 of the mean are clipped, so that a
       degenerate corner cannot glue a vertex onto the segment between two
       neighbours and squash its faces).  Local rounds re-solve
       the vertices within 1, 2, 4, ... 32 rings of the flipped faces, seam
       and pole fans held; each connected group is kept only when all the
       faces it touches come out positive, so no round adds a flip.  If
       flips are left, one global solve is made onto a convex boundary: the
       cut mesh without its pole fans is a disc whose boundary is the seam
       copies on ``u = 0`` and ``u = 1`` (latitude strictly falling) and the
       two pole rings, which are lifted onto a strictly concave (north) and
       convex (south) polyline where they are not already; the seam has no
       chord (step 2), so no interior edge joins two vertices of one straight
       side, and by Tutte's theorem (Tutte 1963; Floater 2003 for any
       positive weights) the solve has no flipped face in exact arithmetic.
       The local rounds then clean up what rounding may leave, and the
       report counts the flipped faces of the result independently.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> m = trimesh.creation.icosphere(2)
    >>> a = latlong_atlas(m.vertices, m.faces, m.vertices)
    >>> a.report["flipped"], bool(a.uv.min() >= 0 and a.uv.max() <= 1)
    (0, True)
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    V, F = check.V, check.F
    n = len(V)
    S = check_values(S, (n, 3), name="S", finite=False, what="vertex")
    norm = np.linalg.norm(S, axis=1)
    bad = np.flatnonzero(~np.isfinite(norm) | (norm <= 0))
    if len(bad):
        raise errors.NonFiniteError(
            f"S has {len(bad)} non-finite or zero rows, first at vertex "
            f"{int(bad[0])}; pass a spherical map (unit vectors)",
            indices=bad[:5],
        )
    S = S / norm[:, None]
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b - a, c - a))
    orient = 1.0 if det.sum() > 0 else -1.0
    sflip = np.flatnonzero(orient * det <= 0)
    if len(sflip):
        raise errors.MeshError(
            f"S is not a bijective spherical map: {len(sflip)} faces are "
            f"flipped or collapsed on the sphere, first at faces "
            f"{sflip[:5].tolist()}; latlong_atlas needs a map without flips",
            indices=sflip[:5],
        )

    R = _least_area_rotation(V, F, S) if rotate else np.eye(3)
    X = S @ R.T
    north, south = int(np.argmax(X[:, 2])), int(np.argmin(X[:, 2]))
    d = X[north] - X[south]
    d /= np.linalg.norm(d)
    e1 = np.array([1.0, 0.0, 0.0]) - d * d[0]
    if np.linalg.norm(e1) < 1e-6:
        e1 = np.array([0.0, 1.0, 0.0]) - d * d[1]
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(d, e1)
    q = X - X[south]
    qx, qy = q @ e1, q @ e2
    phi = np.mod(np.arctan2(qy, qx), _TWO_PI)
    aN = np.arccos(np.clip(X @ X[north], -1.0, 1.0))
    aS = np.arccos(np.clip(X @ X[south], -1.0, 1.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        v = aS / (aN + aS)
    v[north], v[south] = 1.0, 0.0

    # seam: shortest path north -> south along the meridian half-plane
    E, _, _ = unique_edges(F, n_vertices=n)
    L = np.linalg.norm(X[E[:, 0]] - X[E[:, 1]], axis=1)
    dev = np.where(qx >= 0, np.abs(qy), np.hypot(qx, qy))
    dev[[north, south]] = 0.0
    cost = L * (1.0 + seam_weight * 0.5 * (dev[E[:, 0]] + dev[E[:, 1]]) / L.mean())
    # prefer a path whose latitude falls strictly from north to south: a seam
    # that turns back in v would fold the u = 0 and u = 1 borders over
    a_, b_ = np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([E[:, 1], E[:, 0]])
    down = v[b_] < v[a_]
    G = sp.coo_matrix(
        (np.concatenate([cost, cost])[down], (a_[down], b_[down])), shape=(n, n)
    ).tocsr()
    dist, pred = dijkstra(G, directed=True, indices=north, return_predecessors=True)
    monotone = bool(np.isfinite(dist[south]))
    if not monotone:
        G = sp.coo_matrix((cost, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
        _, pred = dijkstra(G, directed=False, indices=north, return_predecessors=True)
    path = [south]
    while path[-1] != north:  # the seam has O(sqrt(n)) vertices
        path.append(int(pred[path[-1]]))
    path = _no_chords(np.asarray(path[::-1], dtype=np.int64), F, n)
    seam = np.stack([path[:-1], path[1:]], axis=1)
    ct = cut(V, F, seam)
    Fc, parent = ct.F, ct.parent
    nc = len(parent)

    # lift the longitude over the cut mesh (pole vertices left out)
    Ec, _, _ = unique_edges(Fc, n_vertices=nc)
    pa, pb = phi[parent[Ec[:, 0]]], phi[parent[Ec[:, 1]]]
    jump = np.rint((pa - pb) / _TWO_PI).astype(np.int64)  # k[b] - k[a]
    exclude = np.isin(parent, [north, south])
    root = int(np.flatnonzero(~exclude)[0])
    k, reached = _integer_lift(nc, Ec, jump, root, exclude)
    if not reached[~exclude].all():
        raise errors.MethodError(
            "latlong_atlas: the cut mesh without its poles is not connected; "
            "cannot lift the longitude"
        )
    lon = phi[parent] + _TWO_PI * k
    keep = ~(exclude[Ec[:, 0]] | exclude[Ec[:, 1]])
    gap = np.abs(lon[Ec[keep, 1]] - lon[Ec[keep, 0]])
    if (gap >= np.pi).any():
        e = Ec[keep][np.argmax(gap)]
        raise errors.MethodError(
            "latlong_atlas: the longitude does not lift on the cut mesh (a "
            f"face winds around the polar axis near vertex {int(parent[e[0]])});"
            " the spherical map is folded there"
        )
    # seam copies: the lower and upper copy of each inner seam vertex
    inner = path[1:-1]
    extra = np.arange(n, nc)
    copy2 = np.full(n, -1, dtype=np.int64)
    copy2[parent[extra]] = extra
    c1, c2 = inner, copy2[inner]
    lower = np.where(lon[c1] <= lon[c2], c1, c2)
    upper = np.where(lon[c1] <= lon[c2], c2, c1)
    shift = np.rint(np.median(lon[lower]) / _TWO_PI) if len(lower) else 0.0
    lon = lon - _TWO_PI * shift
    # the seam is a path of edges, not the meridian itself: measure longitude
    # from a smooth "seam longitude" g (harmonic, equal to the seam's own
    # longitude on it), so that the seam's two sides are exactly u = 0 and 1
    g = _seam_gauge(X, F, inner, lon[lower], (north, south))
    u_raw = (lon - g[parent]) / _TWO_PI
    u_raw[lower], u_raw[upper] = 0.0, 1.0
    ok = ~exclude
    lo, hi = min(0.0, u_raw[ok].min()), max(1.0, u_raw[ok].max())
    u = (u_raw - lo) / (hi - lo)
    if orient < 0:  # inward-wound map: mirror so (u, v) faces wind CCW
        u = 1.0 - u
        lower, upper = upper, lower

    # pole corners: one copy per corner, u = mean of the two other corners
    UVc = np.stack([u, v[parent]], axis=1)
    is_pole = np.isin(Fc, [north, south])
    f_pole, c_pole = np.nonzero(is_pole)
    Fd = Fc.copy()
    pole_v = Fc[f_pole, c_pole]
    # the first corner of each pole keeps the pole's index, the others get
    # new copies
    again = np.ones(len(f_pole), dtype=bool)
    again[np.unique(pole_v, return_index=True)[1]] = False
    new_ids = nc + np.arange(int(again.sum()))
    Fd[f_pole[again], c_pole[again]] = new_ids
    parent_d = np.concatenate([parent, pole_v[again]])
    UVd = np.concatenate([UVc, np.zeros((len(new_ids), 2))])
    o1, o2 = Fc[f_pole, (c_pole + 1) % 3], Fc[f_pole, (c_pole + 2) % 3]
    pu = 0.5 * (u[o1] + u[o2])
    pv = np.where(pole_v == north, 1.0, 0.0)
    UVd[Fd[f_pole, c_pole]] = np.stack([pu, pv], axis=1)

    # snap the seam copies onto u = 0 and u = 1; then untangle the faces the
    # equirectangular projection flipped (slivers whose vertices lie on a
    # great circle that is curved in (u, v))
    UVd[lower, 0], UVd[upper, 0] = 0.0, 1.0
    raw = UVd.copy()
    fixed = np.zeros(len(UVd), dtype=bool)
    fixed[lower], fixed[upper] = True, True
    fixed[Fd[np.isin(Fc, [north, south]).any(axis=1)].ravel()] = True  # pole fans
    raw_flipped = int((uv_signed_area(UVd, Fd) <= 0).sum())
    how, rounds = "none", 0
    if raw_flipped:
        Xd = X[parent_d]
        W = _mv_weights(UVd, Fd, len(UVd))
        UVd, how, rounds = _untangle(
            UVd, Fd, fixed, W,
            lambda: _convex_boundary(raw, Fd, f_pole, c_pole, pole_v, (north, south),
                                     Xd, lower, upper),
        )
    disp = np.linalg.norm(UVd - raw, axis=1)
    uv = UVd[Fd]
    area = uv_signed_area(uv)
    du = uv[:, :, 0].max(axis=1) - uv[:, :, 0].min(axis=1)
    L3 = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).sum()
    sl = float(np.linalg.norm(V[seam[:, 0]] - V[seam[:, 1]], axis=1).sum())
    report = {
        "rotation": R,
        "poles": (north, south),
        "flipped": int((area <= 0).sum()),
        "max_du": float(du.max()),
        "monotone_seam": monotone,
        "raw_flipped": raw_flipped,
        "untangle": how,
        "untangle_rounds": rounds,
        "unsnapped": 0,
        "untangled": int((disp > 0).sum()),
        "max_untangle_shift": float(disp.max()),
        "distortion": uv_distortion(V, F, uv),
        "seam_length": sl,
        "relative_seam_length": sl / float(L3),
        "seconds": time.perf_counter() - t0,
    }
    return Atlas(
        uv=uv,
        V_cut=V[parent_d],
        F_cut=Fd,
        UV_cut=UVd,
        parent=parent_d,
        seam=ct.edges,
        layout="latlong",
        report=report,
    )
