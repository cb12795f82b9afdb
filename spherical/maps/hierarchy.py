"""Coarsening of a closed triangle mesh to a tetrahedron by batches of
half-edge collapses: the hierarchy of :mod:`spherical.maps.progressive` and of
the multiresolution schedule of :mod:`spherical.maps.relax`.

Each level removes an independent set of vertices (no two adjacent), each by a
half-edge collapse ``v -> u`` into one of its neighbours.  Because the removed
vertices are independent, their stars are disjoint and the collapses of one
level commute: they can be undone together, which is what the coarse-to-fine
refinement does.  Every face of every level is an original face in which some
corners were redirected to collapse targets, so a level is stored as the list
of redirected corners and the two faces each collapse deletes.

Rules of one level, all vectorised: a vertex of degree at most ``max_degree``
may collapse into a neighbour ``u`` when the edge passes the link condition
(exactly two common neighbours, from one sparse product ``A @ A``) and ``u``
does not get more than ``max_target_degree`` edges; each vertex picks its
cheapest such edge (3D length, with a penalty for high resulting degree); an
independent set is drawn from the candidates Luby-style with these costs as
priorities (cheapest first, like an edge-collapse queue); at most one
collapse per target is kept, and collapses whose new edges coincide with an
existing edge or with another collapse's new edge are dropped, so that the
level stays a closed simplicial 2-manifold (checked with ``check=True``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ..mesh.errors import MethodError

__all__ = ["Level", "Hierarchy", "adjacency", "build_hierarchy", "geometric_order"]

# lengths are compared after rounding to this many parts of the mean edge
_QUANTUM = float(2**26)


@dataclass
class Level:
    """One batch of half-edge collapses ``removed[i] -> target[i]``."""

    removed: np.ndarray  # (k,) int64 vertices removed at this level
    target: np.ndarray  # (k,) int64 the neighbour each one was collapsed into
    slots: np.ndarray  # (r,) int64 face slots whose corner was redirected
    corners: np.ndarray  # (r,) int64 which corner (0, 1, 2) of the slot
    owner: np.ndarray  # (r,) int64 removed vertex that corner held
    dead: np.ndarray  # (2k,) int64 face slots deleted by the collapses
    dead_owner: np.ndarray  # (2k,) int64 removed vertex of each deleted face


@dataclass
class Hierarchy:
    """The levels of collapses from a mesh down to a tetrahedron."""

    levels: list  # of Level, finest first
    F_coarse: np.ndarray  # (4, 3) faces of the final tetrahedron
    coarse_vertices: np.ndarray  # (4,) vertices of the tetrahedron


def _mean_edge(V, F):
    """The mean length of the faces' first edges (1 for a degenerate mesh):
    the unit of the hierarchy's rounding."""
    e0 = V[F[:, 1]] - V[F[:, 0]]
    return float(np.sqrt(np.einsum("ij,ij->i", e0, e0)).mean()) or 1.0


def geometric_order(V, F, scale=None):
    """A rank of the vertices that depends on the geometry, not the numbering.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    scale : float, optional
        The length unit of the rounding (default: the mean edge length).

    Returns
    -------
    rank : (n,) numpy int64 array
        A permutation of ``0 .. n-1``.

    Notes
    -----
    Vertices are ordered by their distance from the centroid, then by their
    coordinates in the principal frame of the vertices (axes by decreasing
    variance, each pointing to the side of positive third moment, the last
    one completing a right-handed frame, so that a mirror pair of a
    symmetric shape is told apart), all rounded to about 1e-8 of ``scale``
    so that round-off in a rotated copy changes no comparison.  The same
    vertices of a rotated, renumbered copy get the same rank; only exact
    ties of all keys fall back to a fixed random order.
    """
    n = len(V)
    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    if scale is None:
        scale = _mean_edge(V, F)
    P = (V - V[used].mean(axis=0)) / scale
    P[~used] = 0.0
    _, vecs = np.linalg.eigh(P[used].T @ P[used])
    axes = vecs[:, ::-1].T  # decreasing variance
    for k in range(2):
        if np.sum((P[used] @ axes[k]) ** 3) < 0:
            axes[k] = -axes[k]
    axes[2] = np.cross(axes[0], axes[1])
    Z = P @ axes.T
    q = _QUANTUM / 64.0  # coarser for the frame, whose axes carry round-off too
    keys = [np.random.default_rng(0).permutation(n)]
    keys += [np.rint(Z[:, k] * q).astype(np.int64) for k in (0, 1, 2)]
    keys.append(np.rint(np.linalg.norm(P, axis=1) * _QUANTUM).astype(np.int64))
    rank = np.empty(n, dtype=np.int64)
    rank[np.lexsort(keys)] = np.arange(n)
    return rank


def adjacency(Fa, n):
    """Undirected edges and adjacency matrix of a set of faces.

    Parameters
    ----------
    Fa : (k, 3) numpy int64 array
        Faces (e.g. the alive faces of a level).
    n : int
        Number of vertices.

    Returns
    -------
    E : (e, 2) numpy int64 array
        The edges ``(a, b)`` with ``a < b`` as they occur in ``Fa``.
    A : (n, n) scipy.sparse.csr_matrix of int32
        Symmetric adjacency with sorted indices.
    """
    H = np.concatenate([Fa[:, [0, 1]], Fa[:, [1, 2]], Fa[:, [2, 0]]])
    E = H[H[:, 0] < H[:, 1]]
    i = np.concatenate([E[:, 0], E[:, 1]])
    j = np.concatenate([E[:, 1], E[:, 0]])
    A = sp.csr_matrix(
        (np.ones(len(i), dtype=np.int32), (i, j)), shape=(n, n)
    )
    A.sum_duplicates()
    A.sort_indices()
    return E, A


def _check_level(Fa, n, where):
    """Every directed half-edge once and with its twin: a closed 2-manifold."""
    H = np.concatenate([Fa[:, [0, 1]], Fa[:, [1, 2]], Fa[:, [2, 0]]])
    key = H[:, 0] * n + H[:, 1]
    twin = H[:, 1] * n + H[:, 0]
    ks = np.sort(key)
    if np.any(ks[1:] == ks[:-1]):
        raise MethodError(
            f"progressive map, coarsening step {where}: a collapse produced a "
            "non-manifold edge (a half-edge is used twice); please report this "
            "mesh"
        )
    pos = np.searchsorted(ks, twin)
    pos = np.minimum(pos, len(ks) - 1)
    if np.any(ks[pos] != twin):
        raise MethodError(
            f"progressive map, coarsening step {where}: a collapse opened a "
            "boundary edge; please report this mesh"
        )


def _mis_rounds(cand, rank, A, rounds=4):
    """Independent set of candidates, Luby style with fixed priorities."""
    n = A.shape[0]
    indptr, indices = A.indptr, A.indices
    deg = np.diff(indptr)
    rows = np.flatnonzero(deg > 0)
    big = np.iinfo(np.int64).max
    sel = np.zeros(n, dtype=bool)
    cand = cand.copy()
    for _ in range(rounds):
        if not cand.any():
            break
        vals = np.where(cand[indices], rank[indices], big)
        rowmin = np.full(n, big, dtype=np.int64)
        rowmin[rows] = np.minimum.reduceat(vals, indptr[rows])
        new = cand & (rank < rowmin)
        if not new.any():
            break
        sel |= new
        nb = (A @ new.astype(np.int32)) > 0
        cand &= ~(new | nb)
    return np.flatnonzero(sel)


def build_hierarchy(V, F, *, max_degree=12, max_target_degree=18, check=False,
                    progress=None, order=None):
    """Coarsen ``(V, F)`` to a tetrahedron by levels of half-edge collapses.

    Parameters
    ----------
    V : (n, 3) float64 array
    F : (m, 3) int64 array
        Closed, manifold, genus-0, consistently oriented.
    max_degree : int
        Only vertices of at most this degree are removed (relaxed when no
        vertex qualifies).
    max_target_degree : int
        Bound on the degree of a collapse target after the collapse.
    check : bool
        Verify that every level is a closed 2-manifold (slower; for tests).
    progress : tqdm bar or None
        Updated with the number of vertices removed per level.
    order : (n,) numpy int64 array, optional
        :func:`geometric_order` of ``(V, F)``, when the caller has it.

    Returns
    -------
    hierarchy : Hierarchy
        The levels, finest first, and the final tetrahedron.
    Fc : (m, 3) int64 array
        The faces of the coarsest level (dead slots keep their last content);
        undoing the levels in reverse order restores ``F``.
    alive : (m,) bool array
        Which face slots the coarsest level uses (four).

    Raises
    ------
    MethodError
        A level cannot be coarsened further or stops being a closed
        2-manifold (not expected on valid input; the message says which).

    Notes
    -----
    The choices depend on the geometry only, not on the vertex numbering or
    on a rotation of the mesh: collapse costs are compared after rounding to
    about 1e-8 of the mean edge length (so that round-off in the lengths of
    a rotated copy changes no comparison), and equal costs are ordered by
    each vertex's distance from the centroid, rounded likewise; only exact
    geometric ties (a symmetric mesh) fall back to a fixed random order of
    the vertices.
    """
    n, m = len(V), len(F)
    scale = _mean_edge(V, F)
    Fc = F.copy()
    alive = np.ones(m, dtype=bool)
    active = np.zeros(n, dtype=bool)
    active[F.ravel()] = True
    n_act = int(active.sum())
    levels = []
    dmax, tmax = max_degree, max_target_degree
    if order is None:
        order = geometric_order(V, F, scale)  # rank of each vertex
    while n_act > 4:
        fa = np.flatnonzero(alive)
        Fa = Fc[fa]
        # work on the active vertices only, renumbered 0 .. nl-1
        act = np.flatnonzero(active)
        nl = len(act)
        loc = np.full(n, -1, dtype=np.int64)
        loc[act] = np.arange(nl)
        Fl = loc[Fa]
        Vl = V[act]
        ol = order[act]
        E, A = adjacency(Fl, nl)
        deg = np.diff(A.indptr).astype(np.int64)
        # common neighbours of every directed edge (row v, column u)
        C = (A @ A).multiply(A).tocsr()
        C.sort_indices()
        if C.nnz != A.nnz:
            raise MethodError(
                "progressive map, coarsening: an edge without common neighbours "
                "(the level is not a closed triangle mesh); please report this mesh"
            )
        rv = np.repeat(np.arange(nl), deg)  # row vertex v of each directed edge
        cu = A.indices.astype(np.int64)  # column vertex u
        common = C.data
        ok = (
            (common == 2)
            & (deg[rv] <= dmax)
            & (deg[cu] + deg[rv] - 4 <= tmax)
        )
        if not ok.any():
            if dmax < n_act or tmax < n_act:
                dmax, tmax = 2 * dmax, 2 * tmax
                continue
            raise MethodError(
                f"progressive map, coarsening: no edge of the {n_act}-vertex "
                "level can be collapsed; please report this mesh"
            )
        length = np.linalg.norm(Vl[rv] - Vl[cu], axis=1)
        cost = length * (1.0 + 0.05 * np.maximum(deg[cu] + deg[rv] - 10, 0))
        # costs rounded, then ordered by the target's geometric rank: an
        # integer per edge, distinct within a row
        qcost = np.rint(cost / scale * _QUANTUM).astype(np.int64) * n + ol[cu]
        # cheapest valid collapse of each vertex (rows of A are sorted by v)
        cmask = np.where(ok, qcost, np.iinfo(np.int64).max)
        rowmin = np.minimum.reduceat(cmask, A.indptr[:-1])
        hidx = np.flatnonzero(ok & (cmask == rowmin[rv]))
        hv = rv[hidx]
        firstmask = np.ones(len(hidx), dtype=bool)
        firstmask[1:] = hv[1:] != hv[:-1]
        best = hidx[firstmask]
        vv = rv[best]
        bu = cu[best]
        bcost = qcost[best]
        # priority: cheapest collapse first, ties by the vertices' geometric rank
        rank = np.full(nl, np.iinfo(np.int64).max, dtype=np.int64)
        o = np.lexsort((ol[vv], bcost))
        rank[vv[o]] = np.arange(len(vv))
        cand = np.zeros(nl, dtype=bool)
        cand[vv] = True
        tgt_of = np.full(nl, -1, dtype=np.int64)
        tgt_of[vv] = bu
        S = _mis_rounds(cand, rank, A)
        # at most one collapse into each target
        S = S[np.argsort(rank[S])]
        U = tgt_of[S]
        _, keep = np.unique(U, return_index=True)
        keep.sort()
        S, U = S[keep], U[keep]
        # new edges u - x, x in ring(v) not adjacent to u; must be unique
        ekey = np.sort(E[:, 0] * nl + E[:, 1])
        cnt = deg[S]
        own = np.repeat(np.arange(len(S)), cnt)
        ring = _ring_concat(A, S)
        uu = U[own]
        a = np.minimum(uu, ring)
        b = np.maximum(uu, ring)
        key = a * nl + b
        pos = np.minimum(np.searchsorted(ekey, key), len(ekey) - 1)
        exists = (ekey[pos] == key) | (ring == uu)
        newk = key[~exists]
        newo = own[~exists]
        if len(newk):
            srt = np.lexsort((newo, newk))
            k2, o2 = newk[srt], newo[srt]
            dup_after = np.zeros(len(k2), dtype=bool)
            dup_after[1:] = k2[1:] == k2[:-1]
            drop = np.zeros(len(S), dtype=bool)
            drop[o2[dup_after]] = True
            S, U = S[~drop], U[~drop]
        if len(S) == 0:
            raise MethodError(
                f"progressive map, coarsening: no collapse possible on the "
                f"{n_act}-vertex level; please report this mesh"
            )
        if n_act - len(S) < 4:
            S, U = S[: n_act - 4], U[: n_act - 4]
        # apply: redirect the corners of v to u, delete faces holding both
        isS = np.zeros(nl, dtype=bool)
        isS[S] = True
        tgt = np.full(nl, -1, dtype=np.int64)
        tgt[S] = U
        hit = isS[Fl]  # (ma, 3): at most one True per row (independent set)
        frow = np.flatnonzero(hit.any(axis=1))
        fcor = np.argmax(hit[frow], axis=1)
        fv = Fl[frow, fcor]
        fu = tgt[fv]
        holds_u = (Fl[frow] == fu[:, None]).any(axis=1)
        dead_rows = frow[holds_u]
        mod_rows = frow[~holds_u]
        lev = Level(
            removed=act[S],
            target=act[U],
            slots=fa[mod_rows],
            corners=fcor[~holds_u].astype(np.int64),
            owner=act[fv[~holds_u]],
            dead=fa[dead_rows],
            dead_owner=act[fv[holds_u]],
        )
        if len(lev.dead) != 2 * len(S):
            raise MethodError(
                "progressive map, coarsening: a collapse did not delete exactly "
                "two faces; please report this mesh"
            )
        Fc[lev.slots, lev.corners] = act[fu[~holds_u]]
        alive[lev.dead] = False
        active[act[S]] = False
        n_act -= len(S)
        levels.append(lev)
        if progress is not None:
            progress.update(len(S))
        if check:
            _check_level(Fc[alive], n, len(levels))
    coarse_vertices = np.flatnonzero(active)
    F_coarse = Fc[alive]
    if len(F_coarse) != 4 or len(coarse_vertices) != 4:
        raise MethodError(
            f"progressive map, coarsening: ended with {len(coarse_vertices)} "
            f"vertices and {len(F_coarse)} faces instead of a tetrahedron"
        )
    return Hierarchy(levels=levels, F_coarse=F_coarse,
                      coarse_vertices=coarse_vertices), Fc, alive


def _ring_concat(A, S):
    """Concatenated neighbour lists of the vertices ``S`` (CSR rows)."""
    start = A.indptr[S]
    cnt = A.indptr[S + 1] - start
    off = np.repeat(start - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
    return A.indices[np.arange(cnt.sum()) + off].astype(np.int64)
