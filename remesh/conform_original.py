"""Make a pulled-back sphere triangulation follow the original mesh locally.

Inside one face of the original spherical map, the pull-back is an exact
copy of a piece of that face: a new triangle whose sphere triangle lies in
one original face is flat on the surface and faces the same way.  A new
triangle facing backwards always straddles something of the original: an
original vertex inside it, or an original edge across it.
:func:`conform_to_original` removes both in a region chosen by the caller,
a set of original faces:

1. every original vertex of the region is inserted into the new
   triangulation at its own sphere point (so it pulls back exactly onto
   itself), splitting the new face (or edge) that holds it;
2. every original edge of the region is recovered as a chain of new edges:
   walking along its sphere arc from one end, each new edge it crosses is
   split at the crossing (the intersection of the two great circles, which
   pulls back onto the original edge), until the other end is reached.

Afterwards no new edge crosses an original edge of the region and no
original vertex lies inside a new face there, so every new triangle inside
the region lies in one original face and agrees with the surface.  New
triangles just outside the region are only cut along its boundary; the
caller grows the region where they face backwards.

This is the local common refinement of the two triangulations (an overlay,
as in the "map overlay" of Kraevoy and Sheffer's cross-parameterization,
2004), restricted to where it is needed; everything is vectorised over the
vertices and edges being inserted, one step of every walk per round.
"""

from __future__ import annotations

import numpy as np

from .pulled_triangulation import MIN_DET, match, sphere_dets

__all__ = ["conform_to_original", "locate_in"]

_NEXT = np.array([1, 2, 0])
_PREV = np.array([2, 0, 1])


def _dets3(P, G, f, Q):
    """``det[G[f, k], G[f, k+1], q]`` for k = 0, 1, 2: ``(len(f), 3)``, all
    positive when ``Q`` lies inside sphere face ``f``."""
    Pt = P[G[f]]
    return np.stack([np.einsum("ij,ij->i", Q, np.cross(Pt[:, k], Pt[:, (k + 1) % 3]))
                     for k in range(3)], axis=1)


def locate_in(T, Q, start, *, max_steps=10000):
    """Face of the new triangulation holding each sphere point ``Q``.

    A visibility walk from faces ``start``: the walk crosses the edge that
    the point lies most beyond, until no edge has it beyond.  Returns the
    faces and ``det[G[f, k], G[f, k+1], q]`` of each (``(q, 3)``; zero where
    the point lies on the edge ``k``).

    Raises
    ------
    RuntimeError
        A walk did not end in ``max_steps`` steps.
    """
    f = np.array(start, dtype=np.int64)
    todo = np.arange(len(Q))
    dets = np.zeros((len(Q), 3))
    for _ in range(max_steps):
        if len(todo) == 0:
            break
        d = _dets3(T.P, T.G, f[todo], Q[todo])
        dets[todo] = d
        k = np.argmin(d, axis=1)
        out = d[np.arange(len(todo)), k] < -1e-15
        todo = todo[out]
        f[todo] = T.twin[3 * f[todo] + k[out]] // 3
    else:
        raise RuntimeError("point location in the repaired triangulation did not "
                           f"end after {max_steps} steps")
    return f, dets


def _vertex_faces(G, n):
    """One face incident to each vertex."""
    vf = np.full(n, -1, dtype=np.int64)
    vf[G.ravel()] = np.repeat(np.arange(len(G)), 3)
    return vf


def _insert_vertices(T, W, known):
    """Insert original vertices ``W`` at their sphere points; ``known`` maps
    an original vertex to its new vertex (-1 if none) and is updated."""
    from scipy.spatial import cKDTree

    W = W[known[W] < 0]
    if len(W) == 0:
        return 0
    Q = T.S0[W]
    near = cKDTree(T.P).query(Q)[1]
    f = _vertex_faces(T.G, len(T.P))[near]
    added = 0
    for _ in range(64):
        if len(W) == 0:
            break
        f, d = locate_in(T, Q, f)
        scale = np.abs(d).max(axis=1)
        zero = d <= 1e-12 * scale[:, None]
        nz = zero.sum(axis=1)
        # on a vertex already (two dets vanish): that vertex stands for it;
        # the edge j that does not hold it is the one whose det is not zero
        at = nz >= 2
        if at.any():
            j = np.argmin(zero[at], axis=1)
            known[W[at]] = T.G[f[at], (j + 2) % 3]
        inside = nz == 0
        onedge = nz == 1
        # one insertion per face per round
        cand = np.flatnonzero(inside | onedge)
        if len(cand) == 0:
            W, Q, f = W[~at], Q[~at], f[~at]
            continue
        h = np.where(onedge[cand], 3 * f[cand] + np.argmax(zero[cand], axis=1), -1)
        fb = np.where(h >= 0, T.twin[np.maximum(h, 0)] // 3, f[cand])
        pick = match(f[cand], fb, -np.arange(len(cand), dtype=np.float64), len(T.G))
        sel = cand[pick]
        hs = h[pick]
        face, bary, X = T.pull(Q[sel])
        e = hs >= 0
        base = len(T.P)
        T.insert(f[sel[~e]], Q[sel[~e]], face[~e], bary[~e], X[~e])
        known[W[sel[~e]]] = base + np.arange(int((~e).sum()))
        base = len(T.P)
        T.split(hs[e], Q[sel[e]], face[e], bary[e], X[e])
        known[W[sel[e]]] = base + np.arange(int(e.sum()))
        added += len(sel)
        left = np.ones(len(W), dtype=bool)
        left[sel] = False
        left &= ~at
        W, Q, f = W[left], Q[left], f[left]
    return added


def _recover_edges(T, E, known, *, max_rounds, max_added):
    """Recover original edges ``E`` (pairs of original vertices, both already
    in the triangulation) as chains of new edges.

    Each walk follows the great circle from the vertex it stands on to its
    target, so the crossing with the far edge of the wedge it enters lies on
    that edge; a crossing numerically at an end of the edge steps onto that
    end.  Returns ``(added, finished)``: the new vertices, and whether every
    walk reached its target within ``max_rounds`` rounds and ``max_added``
    new vertices (otherwise the walks are left where they are).
    """
    S0 = T.S0
    cur = known[E[:, 0]].copy()
    dst = known[E[:, 1]]
    target = S0[E[:, 1]]
    todo = np.flatnonzero(cur != dst)
    added = 0
    for _ in range(max_rounds):
        if len(todo) == 0 or added > max_added:
            break
        pos = np.full(len(T.P), -1, dtype=np.int64)
        # several walks may stand on one vertex: handle one of them per round
        c = cur[todo]
        _, first = np.unique(c, return_index=True)
        act = todo[first]
        pos[cur[act]] = np.arange(len(act))
        fi, ci = np.nonzero(pos[T.G] >= 0)
        o = pos[T.G[fi, ci]]
        x = T.G[fi, (ci + 1) % 3]
        y = T.G[fi, (ci + 2) % 3]
        w = act[o]
        done = np.zeros(len(act), dtype=bool)
        np.logical_or.at(done, o, (x == dst[w]) | (y == dst[w]))
        pc = T.P[cur[w]]
        px, py = T.P[x], T.P[y]
        tq = target[w]
        d1 = np.einsum("ij,ij->i", np.cross(pc, px), tq)
        d2 = np.einsum("ij,ij->i", np.cross(pc, tq), py)
        # the target on the great circle through x, numerically: straight on
        # through x (d1 of either sign; d2 > 0 keeps x ahead, not behind)
        # (within rounding: relative to the edge, or as MIN_DET for tiny ones)
        on_x = np.abs(d1) <= np.maximum(
            1e-12 * np.linalg.norm(np.cross(pc, px), axis=1), MIN_DET)
        wedge = ((d1 >= 0) | on_x) & (d2 > 0) & ~done[o]
        sel = np.flatnonzero(wedge)
        # the one wedge of each walk holding the direction to its target
        # (straight on through a vertex first)
        sel = sel[np.lexsort((~on_x[sel], o[sel]))]
        _, firstw = np.unique(o[sel], return_index=True)
        sel = sel[firstw]
        fw, cw, xw, yw, ww = fi[sel], ci[sel], x[sel], y[sel], w[sel]
        thru = on_x[sel]
        cur[ww[thru]] = xw[thru]
        # otherwise split x -> y where the arc crosses it
        sp = ~thru
        h = 3 * fw[sp] + (cw[sp] + 1) % 3
        nrm = np.cross(T.P[cur[ww[sp]]], target[ww[sp]])
        n2 = np.cross(T.P[xw[sp]], T.P[yw[sp]])
        q = np.cross(nrm, n2)
        qn = np.linalg.norm(q, axis=1)
        q = q / np.where(qn > 0, qn, 1.0)[:, None]
        q *= np.where(np.einsum("ij,ij->i", q, T.P[xw[sp]] + T.P[yw[sp]]) < 0,
                      -1.0, 1.0)[:, None]
        g = T.twin[h] // 3
        pick = match(h // 3, g, -np.arange(len(h), dtype=np.float64), len(T.G))
        h, q, ws = h[pick], q[pick], ww[sp][pick]
        # the four new triangles must be positively wound; a crossing at (or
        # numerically at) an end of the edge: step onto that end instead
        a, b = T.ends(h)
        t = T.twin[h]
        cc = T.G[h // 3, (h % 3 + 2) % 3]
        dd = T.G[t // 3, (t % 3 + 2) % 3]
        P = T.P
        dets = [sphere_dets(np.stack(z, axis=1)) for z in
                ((P[a], q, P[cc]), (q, P[b], P[cc]), (P[b], q, P[dd]), (q, P[a], P[dd]))]
        ok = np.all([dd_ > MIN_DET for dd_ in dets], axis=0)
        near_a = ~ok & (np.einsum("ij,ij->i", q, P[a]) >= np.einsum("ij,ij->i", q, P[b]))
        cur[ws[~ok & near_a]] = a[~ok & near_a]
        cur[ws[~ok & ~near_a]] = b[~ok & ~near_a]
        h, q, ws = h[ok], q[ok], ws[ok]
        face, bary, X = T.pull(q)
        base = len(T.P)
        T.split(h, q, face, bary, X)
        cur[ws] = base + np.arange(len(h))
        added += len(h)
        fin = np.zeros(len(E), dtype=bool)
        fin[act[done]] = True
        todo = todo[~fin[todo] & (cur[todo] != dst[todo])]
    return added, len(todo) == 0


def conform_to_original(T, faces, known=None, *, budget=8):
    """Insert the vertices and recover the edges of original faces ``faces``.

    Parameters
    ----------
    T : remesh.pulled_triangulation.PulledTriangulation
        Edited in place; needs the original's sphere points ``T.S0``.
    faces : (k,) array_like of int
        Faces of the original mesh: the region.
    known : (n,) numpy int64 array, optional
        New vertex standing for each original vertex (-1 if none), updated
        in place; a fresh one is made when not given.
    budget : int, default: 8
        The edge walks stop after ``budget`` new vertices per original edge
        of the region (and ``budget`` rounds per edge, plus 64): the work is
        bounded by the region's size.

    Returns
    -------
    added : int
        The number of new vertices.
    finished : bool
        Whether every original edge of the region was recovered within the
        budget.  When it is False, ``T`` holds a partial refinement (still an
        embedding of the sphere); the caller may restore an earlier
        :meth:`~remesh.pulled_triangulation.PulledTriangulation.snapshot`.

    Examples
    --------
    The original mesh is an icosphere mapped to itself; a coarser icosphere
    pulled back through that map and conformed to all original faces gets
    every original vertex:

    >>> import numpy as np
    >>> from spherical import icosphere
    >>> from spherical.sphere.locate import SphereLocator
    >>> from spherical.sphere.pull_back import pull_back
    >>> from remesh.pulled_triangulation import PulledTriangulation
    >>> S, F = icosphere(1)
    >>> loc = SphereLocator(S, F)
    >>> P, G = icosphere(0)
    >>> pb = pull_back(S, F, S, P, locator=loc)
    >>> T = PulledTriangulation(S, F, P, G, pb.points, pb.face, pb.bary,
    ...                         locator=loc, S=S)
    >>> known = np.full(len(S), -1)
    >>> added, finished = conform_to_original(T, np.arange(len(F)), known)
    >>> finished, bool((known >= 0).all())
    (True, True)
    """
    faces = np.unique(np.asarray(faces, dtype=np.int64))
    if known is None:
        known = np.full(len(T.V0), -1, dtype=np.int64)
    F0 = T.F0[faces]
    W = np.unique(F0.ravel())
    try:
        added = _insert_vertices(T, W, known)
    except RuntimeError:        # a point location walk that did not end
        return 0, False
    E = np.concatenate([F0[:, [0, 1]], F0[:, [1, 2]], F0[:, [2, 0]]])
    E = np.unique(np.sort(E, axis=1), axis=0)
    E = E[(known[E] >= 0).all(axis=1)]
    more, finished = _recover_edges(T, E, known, max_rounds=budget * len(E) + 64,
                                    max_added=budget * len(E))
    finished = finished and bool((known[W] >= 0).all())
    return added + more, finished
