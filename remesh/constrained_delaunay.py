"""Constrained Delaunay triangulation of a simple polygon and points inside it."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from cutting.atlas import orient2d
from spherical.mesh.errors import (
    SHOW,
    ArrayShapeError,
    MeshError,
    MethodError,
    NonFiniteError,
    first_indices,
)
from spherical.mesh.topology import directed_edges
from spherical.mesh.validate import check_indices

__all__ = ["constrained_delaunay", "along_polygon"]

_FRAME = 12  # points of the frame around the input, so that none is on the hull


def constrained_delaunay(P, n_boundary):
    """Constrained Delaunay triangulation of a polygon with points inside it.

    Parameters
    ----------
    P : (n, 2) array_like of float
        Points.  The first ``n_boundary`` rows are the vertices of a simple
        polygon in counter-clockwise order, whose edges
        ``(i, i + 1 mod n_boundary)`` are kept as constraints; the other rows
        lie strictly inside it.
    n_boundary : int
        Number of polygon vertices, at least 3.

    Returns
    -------
    T : (k, 3) numpy int64 array
        Triangles (indices into ``P``), counter-clockwise, covering the
        polygon exactly once; every polygon edge is an edge of ``T`` and every
        point is a vertex of it.  Every edge of ``T`` that is not a polygon
        edge is locally Delaunay: the two angles opposite it add up to at most
        pi.
    recovered : int
        How many polygon edges the plain Delaunay triangulation of ``P``
        missed and were forced in.

    Raises
    ------
    ArrayShapeError
        ``P`` is not an (n, 2) array of numbers, or ``n_boundary`` is not an
        integer in ``3 .. n``.
    NonFiniteError
        ``P`` has NaN or infinite coordinates.
    MeshError
        The polygon is wound clockwise (or has no area), or points lie
        outside it.
    MethodError
        The triangulation failed: coincident points, a point on a polygon
        edge, or a polygon that crosses itself (the message names the step).

    Notes
    -----
    The Delaunay triangulation of ``P`` and a frame of points far outside it
    (Qhull, through ``scipy.spatial.Delaunay``) holds most polygon edges
    already; each missing one is forced in by removing the triangles it
    crosses and triangulating the two polygons on either side of it, each by
    the constrained-Delaunay choice of apex (the vertex that sees the edge
    under the largest angle), recursively (Anglada, "An improved incremental
    algorithm for constructing restricted Delaunay triangulations",
    Computers & Graphics 21(2), 1997).  The triangles inside the polygon are
    those reached from the left of a polygon edge without crossing one.

    Examples
    --------
    >>> import numpy as np
    >>> P = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0], [0.5, 0.5]])
    >>> T, recovered = constrained_delaunay(P, 4)  # the square around its centre
    >>> len(T), recovered, bool((orient2d(P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]) > 0).all())
    (4, 0, True)
    """
    try:
        P = np.array(P, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ArrayShapeError(
            f"P must be an (n, 2) array of points: could not convert it ({exc})"
        ) from exc
    if P.ndim != 2 or P.shape[1] != 2:
        raise ArrayShapeError(f"P must have shape (n, 2), found {P.shape}")
    if (isinstance(n_boundary, bool) or not isinstance(n_boundary, (int, np.integer))
            or not 3 <= n_boundary <= len(P)):
        raise ArrayShapeError(
            f"n_boundary must be an integer in 3..{len(P)} (the polygon's "
            f"vertices are the first rows of P), found {n_boundary!r}"
        )
    nb = int(n_boundary)
    bad = np.flatnonzero(~np.isfinite(P).all(axis=1))
    if len(bad):
        raise NonFiniteError(
            f"P has {len(bad)} non-finite points, first at rows "
            f"{first_indices(bad)}",
            indices=bad[:SHOW],
        )
    poly = P[:nb]
    area = 0.5 * float(orient2d(poly[0], poly[1:-1], poly[2:]).sum())
    if not area > 0:
        raise MeshError(
            f"the polygon (the first {nb} points) must be counter-clockwise, "
            f"found signed area {area:.6g}; reverse its order"
        )
    lo, hi = P.min(axis=0), P.max(axis=0)
    ang = np.linspace(0.0, 2.0 * np.pi, _FRAME, endpoint=False)
    frame = 0.5 * (lo + hi) + 2.0 * float(np.linalg.norm(hi - lo)) * np.column_stack(
        [np.cos(ang), np.sin(ang)])
    T, recovered = _cdt(np.vstack([P, frame]), nb)
    T = T[_inside(T, nb)]
    used = np.zeros(len(P), dtype=bool)
    used[T.ravel()] = True
    out = np.flatnonzero(~used)
    if len(out):
        raise MeshError(
            f"{len(out)} points lie outside the polygon, first at rows "
            f"{first_indices(out)}; the points after the polygon must be "
            "inside it",
            indices=out[:SHOW],
        )
    return T, recovered


def along_polygon(u, v, n_boundary):
    """Which half-edges run along a polygon, forwards or backwards.

    Parameters
    ----------
    u, v : (k,) numpy int array
        Tails and heads of half-edges.
    n_boundary : int
        The polygon is the points ``0 .. n_boundary - 1`` in order (as in
        :func:`constrained_delaunay`).

    Returns
    -------
    forward, backward : (k,) numpy bool array
        ``u -> v`` is a polygon edge in its own direction (the polygon's
        inside on its left), or in the opposite one.

    Examples
    --------
    >>> import numpy as np
    >>> f, b = along_polygon(np.array([0, 1, 3, 0]), np.array([1, 0, 0, 2]), 4)
    >>> f.tolist(), b.tolist()
    ([True, False, True, False], [False, True, False, False])
    """
    u = check_indices(u, None, (None,), name="u")
    v = check_indices(v, None, (len(u),), name="v")
    if isinstance(n_boundary, bool) or not isinstance(n_boundary, (int, np.integer)):
        raise ArrayShapeError(f"n_boundary must be an integer, found {n_boundary!r}")
    nb = int(n_boundary)
    fwd = (u < nb) & (v == np.where(u + 1 == nb, 0, u + 1))
    rev = (v < nb) & (u == np.where(v + 1 == nb, 0, v + 1))
    return fwd, rev


def _fill(P, a, b, chain):
    """Triangulate the polygon ``a, chain..., b`` (counter-clockwise) whose
    chain is seen from the edge ``a b``: the constrained Delaunay choice of
    apex (the chain vertex seeing ``a b`` under the largest angle), then the
    same on both sides."""
    out = []
    stack = [(a, b, list(chain))]
    while stack:  # one entry per new triangle
        a, b, ch = stack.pop()
        if not ch:
            continue
        Q = P[ch]
        u, w = P[a] - Q, P[b] - Q
        cosang = np.einsum("ij,ij->i", u, w) / (
            np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1))
        i = int(np.argmin(cosang))
        c = ch[i]
        out.append((a, c, b))
        stack.append((a, c, ch[:i]))
        stack.append((c, b, ch[i + 1:]))
    return out


def _insert_segment(P, T, X, alive, p, q):
    """Force the edge ``p q`` into the triangulation (cavity re-triangulation).

    The triangles the open segment crosses are removed and the two polygons
    on either side are triangulated again (Anglada 1997).  ``T``/``X`` grow,
    ``alive`` marks the triangles in use.
    """
    a, b = P[p], P[q]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    cand = np.flatnonzero(alive & (X.max(axis=1) >= lo).all(axis=1)
                          & (X.min(axis=1) <= hi).all(axis=1))
    Tc, Xc = T[cand], X[cand]
    if ((Tc == p).any(axis=1) & (Tc == q).any(axis=1)).any():
        return T, X, alive  # already an edge
    s = np.stack([orient2d(a, b, Xc[:, k]) for k in range(3)], axis=1)
    s[(Tc == p) | (Tc == q)] = 0.0
    d = b - a
    t = np.einsum("tkj,j->tk", Xc - a, d) / float(d @ d)
    on = (s == 0.0) & (Tc != p) & (Tc != q) & (t > 0.0) & (t < 1.0)
    if on.any():
        raise MethodError(
            f"constrained_delaunay: point {int(Tc[on][0])} lies on the polygon "
            f"edge {p}-{q}"
        )
    crossed = np.zeros(len(cand), dtype=bool)
    for i, j in ((0, 1), (1, 2), (2, 0)):
        x, y = Xc[:, i], Xc[:, j]
        crossed |= (s[:, i] * s[:, j] < 0) & (
            orient2d(x, y, a) * orient2d(x, y, b) < 0)
    dead = cand[crossed]
    H = directed_edges(T[dead])
    n = len(P)
    k = H[:, 0] * n + H[:, 1]
    rim = H[~np.isin(k, H[:, 1] * n + H[:, 0])]
    nxt = dict(zip(rim[:, 0].tolist(), rim[:, 1].tolist()))
    chains = []
    for u, v in ((p, q), (q, p)):
        ch, cur = [], nxt.get(u)
        while cur is not None and cur != v and len(ch) <= len(rim):
            ch.append(cur)
            cur = nxt.get(cur)
        if cur != v:
            raise MethodError(
                f"constrained_delaunay: the triangles crossed by polygon edge "
                f"{p}-{q} do not form a strip"
            )
        chains.append((u, v, ch))
    new = np.array([t for u, v, ch in chains for t in _fill(P, u, v, ch)],
                   dtype=np.int64).reshape(-1, 3)
    alive[dead] = False
    return (np.vstack([T, new]), np.concatenate([X, P[new]]),
            np.concatenate([alive, np.ones(len(new), dtype=bool)]))


def _cdt(P, nb):
    """Constrained Delaunay triangulation of all the points ``P`` (n, 2)
    whose first ``nb`` rows are a closed polygon, kept as segments;
    triangles counter-clockwise.  Returns the triangles and how many
    segments had to be forced in."""
    from scipy.spatial import Delaunay, QhullError

    try:
        tri = Delaunay(P)
    except QhullError as exc:
        raise MethodError(
            f"constrained_delaunay: the Delaunay triangulation failed ({exc})"
        ) from exc
    if len(tri.coplanar):
        raise MethodError(
            f"constrained_delaunay: the Delaunay triangulation left out "
            f"{len(tri.coplanar)} coincident points, first at rows "
            f"{first_indices(tri.coplanar[:, 0])}"
        )
    T = tri.simplices.astype(np.int64)
    X = P[T]
    neg = orient2d(X[:, 0], X[:, 1], X[:, 2]) < 0
    T[neg] = T[neg][:, ::-1]
    X[neg] = X[neg][:, ::-1]
    H = directed_edges(T)
    fwd, rev = along_polygon(H[:, 0], H[:, 1], nb)
    present = np.zeros(nb, dtype=bool)
    present[H[fwd, 0]] = True
    present[H[rev, 1]] = True
    missing = np.flatnonzero(~present)
    alive = np.ones(len(T), dtype=bool)
    for p in missing.tolist():  # the few polygon edges Delaunay missed
        T, X, alive = _insert_segment(P, T, X, alive, p, (p + 1) % nb)
    return T[alive], len(missing)


def _inside(T, nb):
    """Triangles inside the polygon (points ``0 .. nb - 1``, its inside on
    the left): those reached from the left of a polygon edge without
    crossing one."""
    m = len(T)
    H = directed_edges(T)
    tri = np.tile(np.arange(m), 3)
    fwd, rev = along_polygon(H[:, 0], H[:, 1], nb)
    if fwd.sum() != nb:
        raise MethodError(
            f"constrained_delaunay: {nb - int(fwd.sum())} polygon edges are "
            "missing from the triangulation"
        )
    n = int(T.max()) + 1
    ukey = np.minimum(H[:, 0], H[:, 1]) * n + np.maximum(H[:, 0], H[:, 1])
    order = np.argsort(ukey)
    ks = ukey[order]
    pair = np.flatnonzero(ks[1:] == ks[:-1])
    i, j = order[pair], order[pair + 1]
    keep = ~(fwd[i] | rev[i])  # polygon edges separate inside and out
    A = sp.coo_matrix((np.ones(int(keep.sum())), (tri[i[keep]], tri[j[keep]])),
                      shape=(m, m))
    _, lab = connected_components(A, directed=False)
    ins = np.zeros(int(lab.max()) + 1, dtype=bool)
    ins[lab[tri[fwd]]] = True
    if ins[lab[tri[rev]]].any():
        raise MethodError(
            "constrained_delaunay: the polygon does not separate inside from "
            "outside (it crosses itself?)"
        )
    return ins[lab]
