"""Remeshing of a (u, v) chart: triangulate the chart, pull back, weld the seam.

A disc chart of a surface (:func:`cutting.disk_atlas`, or a latitude /
longitude chart from :func:`cutting.latlong_atlas`) is triangulated afresh
(a triangular lattice, or well-spread samples by surface area, or points the
caller gives), every new vertex is located in the chart's triangles and placed
on the surface with the same barycentric coordinates.  The chart's boundary is
the seam traversed twice; it is sampled at the same 3D points on both of its
copies and those samples are welded, so a chart of a closed mesh gives a
closed mesh again.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from cutting.atlas import boundary_crossings, orient2d, uv_signed_area
from spherical.mesh.errors import (
    SHOW,
    ArrayShapeError,
    MeshError,
    MethodError,
    first_indices,
)
from spherical.mesh.topology import directed_edges, face_components, unique_edges
from spherical.mesh.validate import check_arrays
from spherical.sphere.pull_back import barycentric_sum, check_attributes, interpolate

from .constrained_delaunay import along_polygon, constrained_delaunay
from .quality import remesh_quality
from .result import Remesh
from .sample_sphere import sample_faces

__all__ = ["ChartRemesh", "chart_remesh", "CHART_SAMPLINGS"]

CHART_SAMPLINGS = ("grid", "area")

_BAND = 0.5  # interior points closer than this many spacings to the boundary go
_MAX_RESOLUTION = 4096
_ROUNDS = 20  # rounds of splits before the welding gives up
_INSIDE_TOL = 1e-9  # a chart point this close to a chart triangle is in it


@dataclass
class ChartRemesh(Remesh):
    """A new triangulation of a surface, made in one of its (u, v) charts.

    The attributes of :class:`remesh.Remesh` (``V``, ``F``, ``face``,
    ``bary``, ``report``); ``sphere`` is ``None`` (a chart remesh needs no
    spherical map), and:

    Attributes
    ----------
    uv : (m', 3, 2) numpy float64 array
        Chart position of each corner of ``F``; the welded seam vertices have
        one position per side, so the chart lives on corners.
    seam : (k, 2) numpy int64 array
        Edges of the new mesh on the welded chart boundary (the seam, and the
        mesh's own boundary if it has one), each once with
        ``seam[:, 0] < seam[:, 1]``.
    attributes : dict of str -> numpy array
        Every per-vertex attribute passed in, interpolated at the new
        vertices (see :func:`remesh.interpolate`).
    """

    uv: np.ndarray = None
    seam: np.ndarray = None
    attributes: dict = field(default_factory=dict)




# ---------------------------------------------------------------------------
# the chart and its boundary
# ---------------------------------------------------------------------------


def _check_atlas(V, F, atlas):
    """The chart's arrays, checked against the mesh ``F`` they claim to cut."""
    names = ("V_cut", "F_cut", "UV_cut", "parent")
    missing = [n for n in names if not hasattr(atlas, n)]
    if missing:
        raise MeshError(
            f"atlas must be a cutting.Atlas (from cutting.disk_atlas or "
            f"cutting.latlong_atlas); {type(atlas).__name__} has no "
            f"{', '.join(missing)}"
        )
    Vc = np.asarray(atlas.V_cut, dtype=np.float64)
    Fc = np.asarray(atlas.F_cut)
    UV = np.asarray(atlas.UV_cut, dtype=np.float64)
    parent = np.asarray(atlas.parent)
    if Fc.shape != F.shape or Fc.dtype.kind not in "iu":
        raise MeshError(
            f"atlas.F_cut must be an integer array with the shape of F "
            f"{F.shape} (the cut mesh keeps the faces), found {Fc.shape} "
            f"{Fc.dtype}; was the atlas made from this mesh?"
        )
    Fc = Fc.astype(np.int64)
    nc = len(Vc)
    if UV.shape != (nc, 2) or parent.shape != (nc,) or Vc.shape != (nc, 3):
        raise MeshError(
            f"atlas arrays disagree: V_cut {Vc.shape}, UV_cut {UV.shape}, "
            f"parent {parent.shape}; expected (n_cut, 3), (n_cut, 2), (n_cut,)"
        )
    if Fc.min() < 0 or Fc.max() >= nc:
        raise MeshError(
            f"atlas.F_cut indexes vertices 0..{int(Fc.max())} but the cut mesh "
            f"has {nc}"
        )
    if not np.isfinite(UV).all():
        bad = np.flatnonzero(~np.isfinite(UV).all(axis=1))
        raise MeshError(
            f"the chart has {len(bad)} non-finite (u, v), first at cut "
            f"vertices {first_indices(bad)}"
        )
    parent = parent.astype(np.int64)
    if parent.min() < 0 or parent.max() >= len(V):
        raise MeshError(
            f"atlas.parent refers to vertices {int(parent.min())}.."
            f"{int(parent.max())} but the mesh has {len(V)}; pass the mesh the "
            "atlas was made from"
        )
    wrong = np.flatnonzero((parent[Fc] != F).any(axis=1)
                           | (Vc[Fc] != V[F]).any(axis=(1, 2)))
    if len(wrong):
        raise MeshError(
            f"the atlas is not a chart of this mesh: {len(wrong)} faces of "
            f"the cut mesh differ from F or V (parent[F_cut] != F or "
            f"V_cut[F_cut] != V[F]), first at faces {first_indices(wrong)}; "
            "pass the mesh the atlas was made from",
            indices=wrong[:SHOW],
        )
    area = uv_signed_area(UV, Fc)
    flipped = np.flatnonzero(area <= 0)
    if len(flipped):
        raise MeshError(
            f"the chart has {len(flipped)} flipped or collapsed faces (signed "
            f"(u, v) area <= 0), first at faces {first_indices(flipped)}; chart "
            "remeshing needs a flip-free chart (cutting.disk_atlas with "
            "method='slim' gives one)",
            indices=flipped[:SHOW],
        )
    return Vc, Fc, UV, parent


def _boundary(Fc, nc):
    """The chart boundary as one loop of directed half-edges.

    Returns ``start, end, face, c_start, c_end`` in loop order: the chart
    lies on the left of each half-edge (it is wound as its face).
    """
    m = len(Fc)
    E, count, he = unique_edges(Fc, n_vertices=nc)
    if (count > 2).any():
        bad = np.flatnonzero(count > 2)
        raise MeshError(
            f"the chart is not a disc: {len(bad)} cut-mesh edges have more "
            f"than two faces, first {E[bad[0]].tolist()}"
        )
    n_comp, _ = face_components(Fc, halfedge_edge=he)
    used = np.unique(Fc)
    euler = len(used) - len(E) + m
    H = directed_edges(Fc)
    bnd = np.flatnonzero(count[he] == 1)
    if n_comp != 1 or euler != 1 or len(bnd) == 0:
        raise MeshError(
            f"the chart is not a disc: {n_comp} components, Euler "
            f"characteristic {euler} (a disc has 1 component and 1), "
            f"{len(bnd)} boundary edges; cut the mesh to a disc first "
            "(cutting.disk_atlas)"
        )
    starts = H[bnd, 0]
    out = np.full(nc, -1, dtype=np.int64)
    if np.bincount(starts, minlength=nc).max() > 1:
        pinch = np.flatnonzero(np.bincount(starts, minlength=nc) > 1)
        raise MeshError(
            f"the chart is not a disc: its boundary touches itself at "
            f"{len(pinch)} cut vertices, first {first_indices(pinch)}"
        )
    out[starts] = np.arange(len(bnd))
    order = np.empty(len(bnd), dtype=np.int64)
    k = 0
    for i in range(len(bnd)):  # one pass along the boundary loop
        order[i] = k
        k = out[H[bnd[k], 1]]
        if k == 0:
            break
    if i + 1 != len(bnd):
        raise MeshError(
            f"the chart is not a disc: its boundary has several loops (the "
            f"first has {i + 1} of {len(bnd)} boundary edges)"
        )
    hb = bnd[order]
    face, corner = hb % m, hb // m
    return H[hb, 0], H[hb, 1], face, corner, (corner + 1) % 3


def _sample_boundary(Vc, UV, parent, start, end, face, c0, c1, spacing3d, h):
    """Split every boundary half-edge at the same 3D points as its twin.

    Each chart boundary half-edge is the copy of a mesh edge; the two copies
    of a seam edge are split into the same number ``k`` of pieces at the
    same parameters along the 3D edge (``k`` from the longer chart copy and
    ``h``, or from the 3D length and ``spacing3d``), so their samples are
    the same surface points and get one weld id.

    Returns the polygon's (u, v), weld ids, faces and barycentric coordinates.
    """
    n = int(parent.max()) + 1
    pa, pb = parent[start], parent[end]
    lo, hi = np.minimum(pa, pb), np.maximum(pa, pb)
    key, inv, cnt = np.unique(lo * n + hi, return_inverse=True, return_counts=True)
    if cnt.max() > 2:
        raise MeshError(
            f"the chart boundary holds a mesh edge more than twice "
            f"({int(cnt.max())} times, edge {int(key[cnt.argmax()] // n)}-"
            f"{int(key[cnt.argmax()] % n)}); not a chart of a surface"
        )
    if spacing3d is None:
        L = np.linalg.norm(UV[end] - UV[start], axis=1)
        longest = np.zeros(len(key))
        np.maximum.at(longest, inv, L)
        k = np.maximum(1, np.ceil(longest / h - 1e-9)).astype(np.int64)
    else:
        L3 = np.linalg.norm(Vc[end] - Vc[start], axis=1)
        longest = np.zeros(len(key))
        np.maximum.at(longest, inv, L3)
        k = np.maximum(1, np.ceil(longest / spacing3d - 1e-9)).astype(np.int64)
    off = n + np.concatenate([[0], np.cumsum(k - 1)[:-1]])
    ke = k[inv]  # pieces of each half-edge
    he = np.repeat(np.arange(len(start)), ke)
    j = np.arange(len(he)) - np.repeat(np.cumsum(ke) - ke, ke)  # 0 .. k-1
    s = j / ke[he]
    P = (1.0 - s)[:, None] * UV[start[he]] + s[:, None] * UV[end[he]]
    forward = pa[he] < pb[he]
    jj = np.where(forward, j, ke[he] - j)  # sample index from the lower vertex
    wid = np.where(j == 0, pa[he], off[inv[he]] + jj - 1)
    bary = np.zeros((len(he), 3))
    rows = np.arange(len(he))
    bary[rows, c0[he]] = 1.0 - s
    bary[rows, c1[he]] += s
    return P, wid, face[he], bary


def _coarsen_boundary(PB, wid, L, n, short, *, rounds=4):
    """Drop the seam vertices that sit between boundary pieces much shorter
    than the spacing (the seam follows short mesh edges; kept, they would
    leave slivers along it).

    A mesh vertex on the boundary polygon is dropped, on every copy at once,
    when one of its copies has a piece shorter than ``short`` next to it
    (lengths from ``L``: chart or 3D positions of the polygon points), it is
    on two copies at most (a seam path or the open boundary; seam tips and
    branch points stay, or the seam would not close), and on each copy the
    triangle it cuts off holds no other boundary point (so the polygon stays
    simple).  Rounds of independent removals, shortest pieces first.

    Returns the indices of the polygon points kept, in order.
    """
    from scipy.spatial import cKDTree

    keep = np.arange(len(PB))
    for _ in range(rounds):  # each round drops an independent set
        P, w, X = PB[keep], wid[keep], L[keep]
        b = len(P)
        prv, nxt = np.roll(np.arange(b), 1), np.roll(np.arange(b), -1)
        _, inv, cnt = np.unique(w, return_inverse=True, return_counts=True)
        inv = inv.ravel()
        piece = np.minimum(np.linalg.norm(X - X[prv], axis=1),
                           np.linalg.norm(X[nxt] - X, axis=1))
        occ = np.flatnonzero((w < n) & (cnt[inv] <= 2) & (w[prv] != w[nxt]))
        if len(occ) == 0 or b <= 8:
            break
        # no other polygon point in the triangle a copy cuts off
        a, c = P[prv[occ]], P[nxt[occ]]
        r = np.maximum(np.linalg.norm(a - P[occ], axis=1),
                       np.linalg.norm(c - P[occ], axis=1))
        near = cKDTree(P).query_ball_point(P[occ], r * (1 + 1e-9))
        k = np.array([len(x) for x in near])
        who = np.repeat(np.arange(len(occ)), k)
        pts = np.fromiter((p for x in near for p in x), dtype=np.int64,
                          count=int(k.sum()))
        other = (pts != occ[who]) & (pts != prv[occ[who]]) & (pts != nxt[occ[who]])
        who, pts = who[other], pts[other]
        tri = np.stack([a[who], P[occ[who]], c[who]], axis=1)
        s = np.sign(orient2d(tri[:, 0], tri[:, 1], tri[:, 2]))[:, None]
        q = P[pts]
        inside = ((s * np.stack([orient2d(tri[:, 0], tri[:, 1], q),
                                 orient2d(tri[:, 1], tri[:, 2], q),
                                 orient2d(tri[:, 2], tri[:, 0], q)], axis=1))
                  >= 0).all(axis=1)
        blocked = np.zeros(len(occ), dtype=bool)
        blocked[who[inside]] = True
        # per weld id: every copy a candidate and unblocked, some copy short
        m = len(cnt)
        good = np.zeros(m, dtype=np.int64)
        np.add.at(good, inv[occ], ~blocked)
        shortest = np.full(m, np.inf)
        np.minimum.at(shortest, inv[occ], piece[occ])
        go = (good == cnt) & (shortest < short)
        if not go.any():
            break
        # independent: no dropped point next to another dropped one, the
        # shortest pieces first
        pr = np.where(go, -shortest, -np.inf)
        pr = pr + 1e-15 * np.arange(m) * np.isfinite(pr)
        rival = np.full(m, -np.inf)
        np.maximum.at(rival, inv, np.maximum(pr[inv[prv]], pr[inv[nxt]]))
        go &= pr > rival
        keep = keep[~go[inv]]
    return keep


# ---------------------------------------------------------------------------
# the welding
# ---------------------------------------------------------------------------


def _split(T, P, nb, wid):
    """Split the triangles and edges that the seam welding would break.

    A triangle with its three corners on the boundary could, once welded,
    coincide with its twin across the seam: it is split at its centroid.  An
    inner edge whose two ends weld to one point, or whose welded edge would
    have more than two faces (a seam tip with a small cone angle, a chart
    region narrower than the spacing), is split at its midpoint.  Local
    splits, a few vectorised rounds; returns ``T``, ``P`` (the new points
    appended) and how many points were added.
    """
    added = 0
    for _ in range(_ROUNDS):  # usually one round, rarely two or three
        m = len(T)
        wnum = np.concatenate([wid, wid.max() + 1 + np.arange(len(P) - nb)])
        allb = np.flatnonzero((T < nb).all(axis=1))
        W = wnum[T]
        E, cnt, he = unique_edges(W, n_vertices=int(wnum.max()) + 1)
        H = directed_edges(T)
        fwd, rev = along_polygon(H[:, 0], H[:, 1], nb)
        bad = ((cnt[he] > 2) | (E[he, 0] == E[he, 1])) & ~(fwd | rev)
        if len(allb) == 0 and not bad.any():
            return T, P, added
        if len(allb):
            c = len(P) + np.arange(len(allb))
            P = np.vstack([P, P[T[allb]].mean(axis=1)])
            a, b, cc = T[allb, 0], T[allb, 1], T[allb, 2]
            T = np.vstack([T, np.column_stack([b, cc, c]),
                           np.column_stack([cc, a, c])])
            T[allb, 2] = c
            added += len(allb)
            continue
        # midpoints of bad inner edges, no triangle split twice in a round
        faces = np.tile(np.arange(m), 3)
        key = H[:, 0] * len(P) + H[:, 1]
        order = np.argsort(key)
        rk = H[:, 1] * len(P) + H[:, 0]
        pos = np.minimum(np.searchsorted(key[order], rk), len(key) - 1)
        twin = order[pos]
        e = np.flatnonzero(bad & (H[:, 0] < H[:, 1]) & (key[twin] == rk))
        f1, f2 = faces[e], faces[twin[e]]
        # an edge is split now if it comes first at both its triangles
        lead = np.full(m, len(e))
        np.minimum.at(lead, f1, np.arange(len(e)))
        np.minimum.at(lead, f2, np.arange(len(e)))
        now = (lead[f1] == np.arange(len(e))) & (lead[f2] == np.arange(len(e)))
        e, f1, f2 = e[now], f1[now], f2[now]
        u, v = H[e, 0], H[e, 1]
        a = T[f1, (e // m + 2) % 3]
        b = T[f2, (twin[e] // m + 2) % 3]
        mid = len(P) + np.arange(len(e))
        P = np.vstack([P, 0.5 * (P[u] + P[v])])
        T[f1] = np.column_stack([u, mid, a])
        T[f2] = np.column_stack([v, mid, b])
        T = np.vstack([T, np.column_stack([mid, v, a]),
                       np.column_stack([mid, u, b])])
        added += len(e)
    raise MethodError(
        f"chart_remesh: welding the seam: triangles or edges that would break "
        f"it remain after {_ROUNDS} rounds of splitting"
    )


def _corner_angles(X, i, j, k):
    """Angle at ``k`` of the 3D triangles ``i, j, k`` (radians).

    By hand: the corners are those of candidate edge flips, not faces of a
    mesh, so igl.internal_angles (per face) does not apply."""
    u, w = X[i] - X[k], X[j] - X[k]
    c = np.einsum("ij,ij->i", u, w)
    s = np.linalg.norm(np.cross(u, w), axis=1)
    return np.arctan2(s, c)


def _flip_3d(T, P, X, W, nb, *, rounds=50):
    """Flip chart edges towards the Delaunay triangulation of the 3D points.

    An inner edge ``i j`` with opposite corners ``k`` and ``l`` is flipped to
    ``k l`` when the 3D angles at ``k`` and ``l`` add up to more than pi and
    to more than the angles at ``i`` and ``j`` would after the flip (Lawson's
    flip with 3D triangles; the second test makes every flip an improvement,
    so an edge never flips back), the quad is strictly convex in the chart
    (so the chart stays a triangulation) and the welded edge ``k l`` is not
    already in the mesh (so the welded mesh stays manifold).  The boundary
    polygon (points ``0 .. nb - 1``) is kept.  Each round flips an
    independent set of edges (no triangle twice), the worst first.

    Returns the new ``T`` and the number of flips.
    """
    T = T.copy()
    n = len(P)
    m = len(T)
    faces = np.tile(np.arange(m), 3)
    corner = np.repeat(np.arange(3), m)
    total = 0
    for _ in range(rounds):  # a handful of rounds: most flips come in the first
        H = directed_edges(T)
        key = H[:, 0] * n + H[:, 1]
        order = np.argsort(key)
        ks = key[order]
        fwd, rev = along_polygon(H[:, 0], H[:, 1], nb)
        e = np.flatnonzero((H[:, 0] < H[:, 1]) & ~(fwd | rev))
        rk = H[e, 1] * n + H[e, 0]
        pos = np.minimum(np.searchsorted(ks, rk), len(ks) - 1)
        has = ks[pos] == rk
        e, twin = e[has], order[pos[has]]
        i, j = H[e, 0], H[e, 1]
        k = T[faces[e], (corner[e] + 2) % 3]
        l = T[faces[twin], (corner[twin] + 2) % 3]
        pr = _corner_angles(X, i, j, k) + _corner_angles(X, i, j, l)
        ok = pr > np.pi + 1e-9
        e, twin, i, j, k, l, pr = (x[ok] for x in (e, twin, i, j, k, l, pr))
        after = _corner_angles(X, k, l, i) + _corner_angles(X, k, l, j)
        scale = np.abs(orient2d(P[i], P[j], P[k]))
        ok = (pr > after + 1e-9) & (W[k] != W[l]) & (
            orient2d(P[i], P[l], P[k]) > 1e-9 * scale) & (
            orient2d(P[l], P[j], P[k]) > 1e-9 * scale)
        e, twin, i, j, k, l, pr = (x[ok] for x in (e, twin, i, j, k, l, pr))
        if len(e) == 0:
            break
        # the welded edge k l must be new; it can exist already only when
        # both ends are on the seam (their other copies may be neighbours)
        nw = int(W.max()) + 1
        nk = np.minimum(W[k], W[l]) * nw + np.maximum(W[k], W[l])
        seam = (k < nb) | (l < nb)
        if seam.any():
            WH = W[H]
            have = np.sort(np.minimum(WH[:, 0], WH[:, 1]) * nw
                           + np.maximum(WH[:, 0], WH[:, 1]))
            q = nk[seam]
            p = np.minimum(np.searchsorted(have, q), len(have) - 1)
            clash = np.zeros(len(e), dtype=bool)
            clash[np.flatnonzero(seam)[have[p] == q]] = True
            e, twin, i, j, k, l, pr, nk = (
                x[~clash] for x in (e, twin, i, j, k, l, pr, nk))
        f1, f2 = faces[e], faces[twin]
        pr = pr + 1e-13 * np.arange(len(pr))  # distinct priorities
        best = np.full(m, -np.inf)
        np.maximum.at(best, f1, pr)
        np.maximum.at(best, f2, pr)
        ok = (pr == best[f1]) & (pr == best[f2])
        _, inv, cnt = np.unique(nk[ok], return_inverse=True, return_counts=True)
        sel = np.flatnonzero(ok)[cnt[inv.ravel()] == 1]
        if len(sel) == 0:
            break
        T[f1[sel]] = np.column_stack([i[sel], l[sel], k[sel]])
        T[f2[sel]] = np.column_stack([l[sel], j[sel], k[sel]])
        total += len(sel)
    return T, total


# ---------------------------------------------------------------------------
# interior samples
# ---------------------------------------------------------------------------


def _lattice(lo, hi, h):
    """Triangular lattice of spacing ``h`` covering the box ``[lo, hi]``."""
    dy = h * np.sqrt(3.0) / 2.0
    rows = int(np.ceil((hi[1] - lo[1]) / dy)) + 1
    cols = int(np.ceil((hi[0] - lo[0]) / h)) + 2
    r, c = np.meshgrid(np.arange(rows), np.arange(cols), indexing="ij")
    x = lo[0] - 0.5 * h + h * (c + 0.5 * (r % 2))
    y = lo[1] + dy * r
    return np.column_stack([x.ravel(), y.ravel()])


def _spread(X, r, rng):
    """A subset of the points ``X`` no two closer than ``r`` (a maximal
    independent set of the ``r``-neighbour graph, by random priorities:
    Luby's rounds)."""
    from scipy.spatial import cKDTree

    pairs = cKDTree(X).query_pairs(r, output_type="ndarray")
    n = len(X)
    rank = rng.permutation(n)
    state = np.zeros(n, dtype=np.int8)  # 0 undecided, 1 kept, -1 dropped
    i, j = pairs[:, 0], pairs[:, 1]
    while (state == 0).any():  # a few rounds (logarithmic in n)
        live = (state[i] == 0) & (state[j] == 0)
        beaten = np.zeros(n, dtype=bool)
        ii, jj = i[live], j[live]
        lose = np.where(rank[ii] > rank[jj], ii, jj)
        beaten[lose] = True
        win = (state == 0) & ~beaten
        state[win] = 1
        nb = np.zeros(n, dtype=bool)
        nb[j[win[i]]] = True
        nb[i[win[j]]] = True
        state[nb & (state == 0)] = -1
    return np.flatnonzero(state == 1)


# ---------------------------------------------------------------------------
# the remesh
# ---------------------------------------------------------------------------


def chart_remesh(V, F, atlas, *, resolution=64, sampling="grid", points=None,
                 flip=True, coarsen=True, attributes=None, seed=0, quality=True,
                 samples=20000):
    """Remesh a surface by triangulating one of its (u, v) charts.

    The chart (a disc: :func:`cutting.disk_atlas`, or
    :func:`cutting.latlong_atlas`) is sampled, the samples are triangulated
    by a constrained Delaunay triangulation that keeps the chart boundary,
    and every new vertex is located in the chart's triangles and pulled back
    to the surface with the same barycentric coordinates (the barycentric
    pull-back of the remeshing slides).  The chart boundary is the seam,
    traversed twice: each seam edge is split at the same 3D points on both
    of its copies, and those samples are one vertex of the new mesh, so a
    chart of a closed genus-0 mesh gives a closed, manifold, genus-0 mesh.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertices of the mesh the atlas was made from.
    F : (m, 3) array_like of int
        Its faces (``parent[F_cut] == F``).
    atlas : cutting.Atlas
        A flip-free, non-overlapping chart of ``(V, F)`` whose cut mesh is a
        disc.
    resolution : int, default: 64
        The chart spacing is ``h = 1 / resolution`` (the chart spans
        ``[0, 1]`` along its longer side), between 2 and 4096.
    sampling : {"grid", "area"}, default: "grid"
        ``"grid"``: a triangular lattice of spacing ``h`` in the chart
        (equilateral triangles in the chart), the seam split into pieces no
        longer than ``h`` on either side of the chart.  ``"area"``: about as
        many points as the lattice would have, spread evenly by area on the
        surface (uniform random candidates thinned so that no two are closer
        in 3D than 0.62 times the spacing ``s`` of an equilateral lattice
        with that many points; random with ``seed``), the seam split by 3D
        length at ``s``; this compensates the chart's area distortion.
    points : (q, 2) array_like of float, optional
        Use these chart points as the interior samples instead (each must lie
        in the chart); the seam is split at spacing ``h``.
    flip : bool, default: True
        Then flip inner edges towards the Delaunay triangulation of the new
        3D vertices, where the flip keeps the chart a triangulation and the
        welded mesh manifold (better angles where the chart is anisotropic).
        The vertices stay those of the lattice or samples.
    coarsen : bool, default: True
        Drop the mesh vertices on the seam that lie between pieces shorter
        than half the spacing (the seam runs along short mesh edges; kept,
        they leave slivers), where the boundary polygon stays simple.  Seam
        tips and branch points always stay.
    attributes : dict of str -> (n, ...) array_like, optional
        Per-vertex attributes of ``(V, F)`` to interpolate at the new
        vertices, like :func:`spherical.sphere.pull_back.pull_back` does.
    seed : int, default: 0
        Seed of the ``"area"`` sampling.
    quality : bool, default: True
        Add the quality report of :func:`remesh.remesh_quality` (distances
        to the original, angles, closedness, genus).
    samples : int, default: 20000
        Area samples for the distance measures.

    Returns
    -------
    ChartRemesh
        ``V, F`` the new mesh, wound like ``F``; ``face, bary`` where each
        new vertex lies on the original mesh; ``uv`` the chart position of
        each corner; ``seam`` the welded boundary edges; ``attributes``.
        ``report``: ``sampling``, ``resolution``, ``spacing`` (``h``),
        ``boundary_samples`` (new vertices on the seam), ``interior_samples``,
        ``steiner_points`` (points added so the welding cannot break: see
        Notes), ``recovered_segments`` (boundary pieces the plain Delaunay
        triangulation missed), ``edge_flips``, ``seam_vertices_dropped``,
        ``normal_flips`` (new faces whose normal opposes the original face
        under their chart centroid: a new triangle spanning a sharp crease
        of a coarse mesh) and, with ``quality``, the entries of
        :func:`remesh.remesh_quality`.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`); the atlas does
        not belong to ``(V, F)``, its chart has flipped faces, is not a disc
        or overlaps itself; ``resolution`` or ``sampling`` is invalid;
        ``points`` outside the chart; attributes of the wrong length.
    MethodError
        The constrained triangulation or the welding failed (the message
        names the step).

    Notes
    -----
    The triangulation is the constrained Delaunay triangulation of the
    samples inside the boundary polygon
    (:func:`remesh.constrained_delaunay.constrained_delaunay`: Qhull's
    Delaunay triangulation with the few boundary pieces it misses forced in,
    after Anglada 1997).  Interior samples closer than half a spacing
    to the boundary are dropped so the band along it is not crowded.
    Welding the seam identifies chart points; two kinds of chart triangles
    could then collapse or pile up: a triangle with all three corners on the
    boundary (it can meet its twin across the seam) is split at its
    centroid, and an inner edge whose welded copy would have more than two
    faces (at a seam tip of small cone angle) at its midpoint.  Faces are
    counter-clockwise in the chart, which is how the chart winds the
    original faces, so the new mesh is wound like ``F``.  The chart is only
    as good as its distortion: where it shrinks a region a thousandfold
    (a Tutte start that SLIM could not relax), a chart lattice misses it,
    and ``"area"`` sampling helps only so far.

    Examples
    --------
    >>> from spherical import icosphere
    >>> from cutting import disk_atlas
    >>> V, F = icosphere(2)
    >>> r = chart_remesh(V, F, disk_atlas(V, F), resolution=12, quality=False)
    >>> from spherical.mesh.validate import mesh_info
    >>> info = mesh_info(r.V, r.F)
    >>> info["closed"], info["manifold"], info["genus"]
    (True, True, 0)
    """
    import igl

    V, F = check_arrays(V, F)
    if (isinstance(resolution, bool) or not isinstance(resolution, (int, np.integer))
            or not 2 <= int(resolution) <= _MAX_RESOLUTION):
        raise MeshError(
            f"resolution must be an integer in 2..{_MAX_RESOLUTION} (chart "
            f"spacing 1 / resolution), found {resolution!r}"
        )
    if sampling not in CHART_SAMPLINGS:
        raise MeshError(
            f"unknown sampling {sampling!r}; use one of {', '.join(CHART_SAMPLINGS)}"
        )
    attributes = check_attributes(attributes, len(V))
    Vc, Fc, UV, parent = _check_atlas(V, F, atlas)

    start, end, bface, c0, c1 = _boundary(Fc, len(Vc))
    crossings = boundary_crossings(UV, Fc)
    if crossings:
        raise MeshError(
            f"the chart overlaps itself: {crossings} pairs of its boundary "
            "edges cross; chart remeshing needs an injective chart "
            "(cutting.disk_atlas with allow_overlap=False)"
        )
    h = 1.0 / float(resolution)
    UV3 = np.column_stack([UV, np.zeros(len(UV))])
    area_uv = 0.5 * uv_signed_area(UV, Fc).sum()
    n_lattice = area_uv / (0.5 * np.sqrt(3.0) * h * h)
    rng = np.random.default_rng(seed)

    spacing3d = None
    if sampling == "area" and points is None:
        a3 = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
        area3 = 0.5 * float(np.linalg.norm(a3, axis=1).sum())
        spacing3d = np.sqrt(area3 / (0.5 * np.sqrt(3.0) * max(n_lattice, 4.0)))
    PB, wid, fb, bb = _sample_boundary(Vc, UV, parent, start, end, bface, c0, c1,
                                       spacing3d, h)
    if coarsen:
        L = PB if spacing3d is None else barycentric_sum(V, F, fb, bb)
        kept = _coarsen_boundary(PB, wid, L, len(V), 0.5 * (
            h if spacing3d is None else spacing3d))
        dropped = len(np.unique(wid)) - len(np.unique(wid[kept]))
        PB, wid, fb, bb = PB[kept], wid[kept], fb[kept], bb[kept]
    else:
        dropped = 0
    nb = len(PB)

    # interior samples: chart position, face and barycentric coordinates
    if points is not None:
        Q = np.asarray(points, dtype=np.float64)
        if Q.ndim != 2 or Q.shape[1] != 2 or not np.isfinite(Q).all():
            raise ArrayShapeError(
                f"points must be a finite (q, 2) array of chart positions, "
                f"found shape {Q.shape}"
            )
        qf, qb, d2 = _locate(Q, UV3, Fc)
        out = np.flatnonzero(d2 > _INSIDE_TOL ** 2)
        if len(out):
            raise MeshError(
                f"{len(out)} of the points lie outside the chart, first at rows "
                f"{first_indices(out)} ((u, v) = {Q[out[0]].round(6).tolist()})",
                indices=out[:SHOW],
            )
    elif sampling == "grid":
        Q = _lattice(UV.min(axis=0), UV.max(axis=0), h)
        qf, qb, d2 = _locate(Q, UV3, Fc)
        inside = d2 <= _INSIDE_TOL ** 2
        Q, qf, qb = Q[inside], qf[inside], qb[inside]
    else:
        # candidates by area on the surface, thinned to an even spread
        qf, qb = sample_faces(V, F, int(np.ceil(3 * max(n_lattice, 4.0))), rng)
        X = np.einsum("qc,qcj->qj", qb, V[F[qf]])
        keep = _spread(X, 0.62 * spacing3d, rng)
        qf, qb = qf[keep], qb[keep]
        Q = np.einsum("qc,qcj->qj", qb, UV[Fc[qf]])
    # drop the samples in the band along the boundary
    seg = np.column_stack([np.arange(nb), np.roll(np.arange(nb), -1)])
    dB2, near, _ = igl.point_mesh_squared_distance(
        np.column_stack([Q, np.zeros(len(Q))]),
        np.column_stack([PB, np.zeros(nb)]), seg)
    band = _BAND * (h if spacing3d is None else
                    np.linalg.norm(PB[seg[near, 1]] - PB[seg[near, 0]], axis=1))
    keep = np.sqrt(dB2) >= band
    Q, qf, qb = Q[keep], qf[keep], qb[keep]
    nq = len(Q)

    P = np.vstack([PB, Q])
    T, recovered = constrained_delaunay(P, nb)
    T, P, steiner = _split(T, P, nb, wid)
    # the points added by the splits, located in the chart
    sf, sb, _ = _locate(P[nb + nq:], UV3, Fc)

    # new vertex numbering: welded boundary ids first, then the other points
    uw, first, winv = np.unique(wid, return_index=True, return_inverse=True)
    nbw = len(uw)
    newid = np.full(len(P), -1, dtype=np.int64)
    newid[:nb] = winv.ravel()
    newid[nb:nb + nq] = nbw + np.arange(nq)
    newid[nb + nq:] = nbw + nq + np.arange(steiner)
    face = np.concatenate([fb[first], qf, sf])
    bary = np.vstack([bb[first], qb, sb])
    Vn = barycentric_sum(V, F, face, bary)
    n_flipped = 0
    if flip:
        T, n_flipped = _flip_3d(T, P, Vn[np.maximum(newid, 0)], newid, nb)
    Fn = newid[T]
    _check_welded(Fn, len(Vn))
    uv = P[T]
    seam = np.unique(np.sort(newid[seg], axis=1), axis=0)

    # normals against the original face under each new face's chart centroid
    fc, _, _ = _locate(uv.mean(axis=1), UV3, Fc)
    n0 = np.cross(V[F[fc, 1]] - V[F[fc, 0]], V[F[fc, 2]] - V[F[fc, 0]])
    n1 = np.cross(Vn[Fn[:, 1]] - Vn[Fn[:, 0]], Vn[Fn[:, 2]] - Vn[Fn[:, 0]])
    flips = int(np.sum(np.einsum("ij,ij->i", n0, n1) <= 0))

    report = {
        "sampling": "points" if points is not None else sampling,
        "resolution": int(resolution),
        "spacing": h,
        "boundary_samples": int(nbw),
        "interior_samples": int(nq),
        "steiner_points": int(steiner),
        "recovered_segments": int(recovered),
        "edge_flips": int(n_flipped),
        "seam_vertices_dropped": int(dropped),
    }
    if quality:
        report.update(remesh_quality(V, F, Vn, Fn, normal_flips=flips,
                                     samples=samples))
    else:
        report["normal_flips"] = flips
    out = {name: interpolate(val, F, face, bary) for name, val in attributes.items()}
    return ChartRemesh(V=Vn, F=Fn, sphere=None, face=face, bary=bary,
                       report=report, uv=uv, seam=seam, attributes=out)


def _check_welded(Fn, n):
    """The welded faces have three distinct corners and no edge more than
    two faces (the splits and the flip tests guarantee it; checked)."""
    deg = (Fn[:, 0] == Fn[:, 1]) | (Fn[:, 1] == Fn[:, 2]) | (Fn[:, 2] == Fn[:, 0])
    _, cnt, _ = unique_edges(Fn, n_vertices=n)
    if deg.any() or (cnt > 2).any():
        raise MethodError(
            f"chart_remesh: welding the seam gave {int(deg.sum())} collapsed "
            f"faces and {int((cnt > 2).sum())} edges with more than two faces"
        )


def _locate(Q, UV3, Fc):
    """Face, barycentric coordinates and squared distance of chart points.

    The nearest chart triangle (libigl's AABB tree, the chart embedded at
    ``z = 0``); for points inside the chart the distance is zero (rounding)
    and the clamped barycentric coordinates are exact.
    """
    import igl

    if len(Q) == 0:
        return np.zeros(0, dtype=np.int64), np.zeros((0, 3)), np.zeros(0)
    d2, f, _ = igl.point_mesh_squared_distance(
        np.column_stack([Q, np.zeros(len(Q))]), UV3, Fc)
    f = np.asarray(f, dtype=np.int64)
    A, B, Cc = (UV3[Fc[f, k], :2] for k in range(3))
    den = orient2d(A, B, Cc)
    w = np.stack([orient2d(Q, B, Cc), orient2d(A, Q, Cc), orient2d(A, B, Q)], axis=1)
    w = np.maximum(w / den[:, None], 0.0)
    return f, w / w.sum(axis=1)[:, None], np.asarray(d2)
