"""Longitude / latitude (equirectangular) atlas of a spherical map."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import breadth_first_order, dijkstra
from scipy.sparse.linalg import spsolve, spsolve_triangular

from spherical import errors
from spherical.topology import unique_edges
from spherical.validate import validate_mesh

from ._untangle import mean_value_weights as _mean_value_weights
from ._untangle import untangle as _untangle
from .atlas import Atlas, uv_distortion, uv_signed_area
from .cut import cut

__all__ = ["latlong_atlas"]

_TWO_PI = 2.0 * np.pi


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
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    A = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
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


def _no_seam_faces(path, F, n):
    """Shortcut the path across every face whose three vertices are on it.

    Such a face would have all its corners on one side of the seam at u = 0
    (or 1): degenerate.  Its first and last vertex along the path are joined
    by one of its edges, so the loop between them is dropped.
    """
    for _ in range(len(path)):  # each pass shortens the path
        pos = np.full(n, -1, dtype=np.int64)
        pos[path] = np.arange(len(path))
        on = (pos[F] >= 0).all(axis=1)
        if not on.any():
            break
        p = np.sort(pos[F[np.flatnonzero(on)[0]]])
        path = np.concatenate([path[: p[0] + 1], path[p[2]:]])
    return path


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
    W = (K @ _mean_value_weights(X, F, n) @ K).tocsr()
    Lap = (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()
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
    V : (n, 3) array_like of float
        Vertex positions of a closed genus-0 mesh.
    F : (m, 3) array_like of int
        Triangles.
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
        ``untangled`` (vertices moved off their longitude / latitude to undo
        flipped faces), ``max_untangle_shift`` (largest such move in (u, v)),
        ``unsnapped`` (seam copies left off u = 0 / 1 because snapping them
        flipped a face), ``distortion`` (:func:`cutting.uv_distortion`),
        ``seam_length``, ``relative_seam_length``, ``seconds``.

    Raises
    ------
    MeshError
        ``(V, F)`` is not closed genus 0, ``S`` is not (n, 3) finite, or ``S``
        is not bijective (flipped or collapsed faces on the sphere).
    MethodError
        The longitude does not lift on the cut mesh (a face winds around the
        polar axis): the map is folded.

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
       strictly falling (when such a path exists), and never running along
       two sides of one face.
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
       is curved in (u, v).  The few flipped faces are untangled by local
       convex-combination solves of their growing neighbourhoods (Floater's
       mean-value weights of the layout itself, which leave untangled stars
       in place), seam and pole fans held; the report says how many vertices
       moved and by how much.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> m = trimesh.creation.icosphere(2)
    >>> a = latlong_atlas(m.vertices, m.faces, m.vertices)
    >>> a.report["flipped"], bool(a.uv.min() >= 0 and a.uv.max() <= 1)
    (0, True)
    """
    t0 = time.perf_counter()
    check = validate_mesh(V, F)
    V, F = check.V, check.F
    n = len(V)
    S = np.asarray(S, dtype=np.float64)
    if S.shape != (n, 3):
        raise errors.ArrayShapeError(
            f"S must have shape ({n}, 3), one point per vertex, found {S.shape}"
        )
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
    path = _no_seam_faces(np.asarray(path[::-1], dtype=np.int64), F, n)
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
    # great circle that is curved in (u, v)) by re-solving their neighbourhood
    raw = UVd.copy()
    UVd[lower, 0], UVd[upper, 0] = 0.0, 1.0
    fixed = np.zeros(len(UVd), dtype=bool)
    fixed[lower], fixed[upper] = True, True
    fixed[Fd[np.isin(Fc, [north, south]).any(axis=1)].ravel()] = True  # pole fans
    snapped = np.zeros(len(UVd), dtype=bool)
    snapped[lower], snapped[upper] = True, True
    moved = np.zeros(len(UVd), dtype=bool)
    for _ in range(10):  # each pass un-snaps seam copies of faces it cannot free
        UVd, mv = _untangle(UVd, Fd, fixed)
        moved |= mv
        bad_f = uv_signed_area(UVd, Fd) <= 0
        undo = snapped & np.isin(np.arange(len(UVd)), Fd[bad_f])
        if not undo.any():
            break
        snapped &= ~undo
        UVd[undo, 0] = raw[undo, 0]
    disp = np.linalg.norm(UVd - raw, axis=1)
    disp[snapped] = 0.0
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
        "unsnapped": int(len(lower) + len(upper) - snapped.sum()),
        "untangled": int(moved.sum()),
        "max_untangle_shift": float(disp[moved].max()) if moved.any() else 0.0,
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
