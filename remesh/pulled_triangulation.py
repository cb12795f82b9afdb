"""A sphere triangulation pulled back to a surface, edited by local operations.

:class:`PulledTriangulation` holds a triangulation ``(P, G)`` of the unit
sphere, its vertices pulled back to the surface through a bijective spherical
map (``X``, with the original face and barycentric coordinates of each), the
half-edge twins of ``G`` and, per face, the agreement of its 3D normal with
the original surface where it lies.  The repairs of a pull-back remesh
(:func:`remesh.fix_normals.fix_normals`,
:func:`remesh.conform_original.conform_to_original`) edit it with four local
operations, each vectorised over a batch of places that share no face:

- :meth:`~PulledTriangulation.flip`: flip an edge (two faces become two);
- :meth:`~PulledTriangulation.split`: split an edge at a point of its sphere
  arc (its two faces become four);
- :meth:`~PulledTriangulation.insert`: insert a point inside a face (one face
  becomes three);
- :meth:`~PulledTriangulation.move`: move vertices inside their stars.

:meth:`~PulledTriangulation.snapshot` and :meth:`~PulledTriangulation.restore`
let a caller undo a batch of edits that did not help.

A batch rewrites only its own faces and appends the new ones; the twins are
matched again among the half-edges of the rewritten region and the ones
around it (a sort of a few dozen keys per operation, not of the whole mesh),
and only the rewritten faces' agreement is measured again.  The callers keep
the triangulation an embedding of the sphere: a flip only inside a convex
quadrilateral, a split or an insertion only strictly inside the arc or face
(all new faces positively wound).  In an embedding a flip inside a convex
quadrilateral cannot create an edge that exists already (that edge's arc
would cross the two faces), so the result stays manifold.
"""

from __future__ import annotations

import numpy as np

from spherical.sphere.pull_back import interpolate

__all__ = ["surface_agreement", "choose_moves", "star_incidences", "star_candidates",
           "candidate_stars", "PulledTriangulation", "AGREE", "MIN_DET", "sphere_dets",
           "min_angles", "half_edge_twins", "match", "match_touching"]

#: a face agrees with the surface when the cosine between its normal and the
#: original normal under its centroid is above this (a small margin above 0,
#: so that rounding in another count of the same faces cannot disagree)
AGREE = 1e-6
#: a new sphere triangle must have ``det[a, b, c]`` above this (unit vectors;
#: the determinant is about twice the triangle's area)
MIN_DET = 1e-15

_NEXT = np.array([1, 2, 0])
_PREV = np.array([2, 0, 1])
_K3 = np.arange(3)


def sphere_dets(Pt):
    """``det[a, b, c]`` of triangles given by their corners, ``(k, 3, 3)``."""
    return np.einsum("ij,ij->i", Pt[:, 0], np.cross(Pt[:, 1], Pt[:, 2]))


def min_angles(Xt):
    """Smallest interior angle (radians) of triangles given by their corners
    ``(k, 3, 3)``; 0 for a triangle with a zero-length edge."""
    e0 = Xt[:, 1] - Xt[:, 0]
    e1 = Xt[:, 2] - Xt[:, 1]
    e2 = Xt[:, 0] - Xt[:, 2]
    L = np.stack([np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2)], axis=1)
    # the smallest angle is opposite the shortest edge (law of cosines)
    k = np.argmin(L, axis=1)
    r = np.arange(len(Xt))
    a2 = L[r, k]
    b2, c2 = L[r, (k + 1) % 3], L[r, (k + 2) % 3]
    den = 2.0 * np.sqrt(b2 * c2)
    cosang = np.where(den > 0, (b2 + c2 - a2) / np.where(den > 0, den, 1.0), 1.0)
    return np.arccos(np.clip(cosang, -1.0, 1.0))


def surface_agreement(V0, F0, orientation, locator, Pt, Xt):
    """How far each new triangle faces the way of the surface under it.

    ``Pt`` and ``Xt`` are the triangles' corners ``(k, 3, 3)`` on the sphere
    (wound outward there) and on the surface; the reference is the face of
    the original ``(V0, F0)`` (wound as ``orientation`` says) under each
    triangle's sphere centroid, found with ``locator``.  Returns the cosine
    between the two normals (0 for a degenerate triangle; ``<= 0`` is a face
    facing backwards), and that original face and the centroid's
    barycentric coordinates in it.
    """
    if len(Pt) == 0:
        return np.empty(0), np.empty(0, dtype=np.int64), np.empty((0, 3))
    c = Pt.sum(axis=1)
    c /= np.linalg.norm(c, axis=1)[:, None]
    under, bary = locator.locate(c)
    tri = V0[F0[under]]
    n0 = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) * orientation
    n1 = np.cross(Xt[:, 1] - Xt[:, 0], Xt[:, 2] - Xt[:, 0])
    den = np.linalg.norm(n0, axis=1) * np.linalg.norm(n1, axis=1)
    dot = np.einsum("ij,ij->i", n0, n1)
    return np.where(den > 0, dot / np.where(den > 0, den, 1.0), 0.0), under, bary


def vertex_sharpness(V, F, U):
    """How sharply the surface turns at each vertex: the smallest cosine
    between the unit normal ``U`` of one of its faces and their area-weighted
    mean (1 on a flat piece, -1 at a knife-edge tip)."""
    n = len(V)
    N = np.zeros((n, 3))
    tri = V[F]
    w = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    for k in range(3):
        np.add.at(N, F[:, k], w)
    nn = np.linalg.norm(N, axis=1)
    N /= np.where(nn > 0, nn, 1.0)[:, None]
    out = np.ones(n)
    for k in range(3):
        np.minimum.at(out, F[:, k], np.einsum("ij,ij->i", U, N[F[:, k]]))
    return out


def half_edge_twins(G):
    """Twin of every half-edge ``3 f + k`` (``G[f, k] -> G[f, k + 1]``) of a
    closed manifold triangulation.

    Raises
    ------
    RuntimeError
        A half-edge has no twin or shares its ends with another (the
        triangulation is open or not manifold).
    """
    n = int(G.max()) + 1 if len(G) else 0
    return _match_twins(G.ravel(), G[:, _NEXT].ravel(), np.arange(3 * len(G)),
                        np.arange(3 * len(G)), n, "the triangulation")


def _match_twins(a, b, ids, want, n, what):
    """Among half-edges ``ids`` (from ``a`` to ``b``), the twin of each of
    ``ids[want]``; raises when one is missing or a key repeats."""
    key = a * n + b
    order = np.argsort(key, kind="stable")
    skey = key[order]
    if len(skey) > 1 and (skey[1:] == skey[:-1]).any():
        raise RuntimeError(f"{what} is not manifold: an edge is used twice "
                           "in the same direction")
    rev = b[want] * n + a[want]
    pos = np.minimum(np.searchsorted(skey, rev), len(skey) - 1)
    if len(rev) and not (skey[pos] == rev).all():
        raise RuntimeError(f"{what} is not closed: a half-edge has no twin")
    return ids[order[pos]]


class PulledTriangulation:
    """A closed sphere triangulation, its pull-back and its half-edge twins.

    Parameters
    ----------
    V0 : (n, 3) numpy float64 array
    F0 : (m, 3) numpy int64 array
        The original mesh.
    P : (k, 3) array_like of float
        Points on the unit sphere.
    G : (l, 3) array_like of int
        Their triangulation, closed, wound outward on the sphere.
    X : (k, 3) array_like of float
        ``P`` pulled back to the surface; ``face``, ``bary`` where it lies.
    face : (k,) array_like of int
    bary : (k, 3) array_like of float
    locator : spherical.sphere.locate.SphereLocator
        Built for ``(S, F0)``, ``S`` the original's bijective spherical map.
    orientation : {1, -1}, default: 1
        Winding of ``F0``.

    Attributes
    ----------
    P, X, face, bary, G : numpy arrays
        Copies of the inputs, edited in place by the operations (new points
        and faces appended at the end).
    twin : (3 l,) numpy int64 array
        Twin of each half-edge ``3 f + k`` (``G[f, k] -> G[f, (k + 1) % 3]``).
    cos : (l,) numpy float64 array
        Cosine between each face's 3D normal and the original normal under
        its centroid on the sphere (:meth:`agreement`); the face faces
        backwards when it is at most :data:`AGREE`.
    touched : (l,) numpy bool array
        Faces rewritten or created by an operation.
    n_input : int
        Number of input points (the first rows of ``P``).
    """

    def __init__(self, V0, F0, P, G, X, face, bary, *, locator, orientation=1,
                 S=None):
        self.V0, self.F0 = V0, F0
        self.S0 = S
        self.locator = locator
        self.orientation = orientation
        tri = V0[F0]
        n0 = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) * orientation
        nn = np.linalg.norm(n0, axis=1)
        self.U0 = n0 / np.where(nn > 0, nn, 1.0)[:, None]
        self.sharpness = vertex_sharpness(V0, F0, self.U0)
        self.P = np.array(P, dtype=np.float64)
        self.X = np.array(X, dtype=np.float64)
        self.face = np.array(face, dtype=np.int64)
        self.bary = np.array(bary, dtype=np.float64)
        self.G = np.array(G, dtype=np.int64)
        self.n_input = len(self.P)
        self.twin = half_edge_twins(self.G)
        self.cos = self.agreement(self.G)
        self.touched = np.zeros(len(self.G), dtype=bool)

    # -- measures ---------------------------------------------------------
    def agreement(self, T):
        """:attr:`cos` of triangles ``T`` (vertex indices, ``(k, 3)``)."""
        return self.agreement_corners(self.P[T], self.X[T])

    def agreement_corners(self, Pt, Xt):
        """:meth:`agreement` of triangles given by their corners, ``(k, 3, 3)``
        on the sphere (``Pt``) and on the surface (``Xt``)."""
        return surface_agreement(self.V0, self.F0, self.orientation,
                                 self.locator, Pt, Xt)[0]

    def backward(self):
        """Indices of the faces facing backwards (ascending)."""
        return np.flatnonzero(self.cos <= AGREE)

    def arc_samples(self, a, b, t):
        """Points at fractions ``t`` (shared, ``(s,)``) of the sphere arcs
        ``P[a] -> P[b]`` (by chord, renormalised), ``(len(a), s, 3)``."""
        t = np.asarray(t, dtype=np.float64)
        pa, pb = self.P[a], self.P[b]
        Q = pa[:, None, :] * (1 - t)[None, :, None] + pb[:, None, :] * t[None, :, None]
        return Q / np.linalg.norm(Q, axis=2)[..., None]

    def arc_points(self, a, b, t):
        """The point at fraction ``t[i]`` of each sphere arc ``P[a[i]] ->
        P[b[i]]`` (by chord, renormalised), ``(len(a), 3)``."""
        t = np.asarray(t, dtype=np.float64)[:, None]
        Q = self.P[a] * (1 - t) + self.P[b] * t
        return Q / np.linalg.norm(Q, axis=1)[:, None]

    def pull(self, Q):
        """Pull unit vectors ``Q`` back: ``(face, bary, points)``."""
        face, bary = self.locator.locate(Q)
        return face, bary, interpolate(self.V0, self.F0, face, bary)

    def ends(self, h):
        """Start and end vertex of half-edges ``h``."""
        f, k = h // 3, h % 3
        return self.G[f, k], self.G[f, _NEXT[k]]

    def lengths(self, h, *, sphere=False):
        """3D (or, with ``sphere``, chordal sphere) length of half-edges ``h``."""
        a, b = self.ends(h)
        Y = self.P if sphere else self.X
        return np.linalg.norm(Y[b] - Y[a], axis=1)

    def face_lengths(self, faces, *, sphere=False):
        """3D (or chordal sphere) lengths of the three half-edges of each
        face, ``(k, 3)``."""
        T = self.G[faces]
        Yt = (self.P if sphere else self.X)[T]
        return np.linalg.norm(Yt[:, _NEXT] - Yt, axis=2)

    def arrays(self):
        """Copies of ``P, G, X, face, bary``."""
        return (self.P.copy(), self.G.copy(), self.X.copy(), self.face.copy(),
                self.bary.copy())

    def snapshot(self):
        """The edited state (copies), for :meth:`restore`."""
        return tuple(getattr(self, k).copy() for k in self._STATE)

    def restore(self, state):
        """Return to a :meth:`snapshot`."""
        for k, v in zip(self._STATE, state):
            setattr(self, k, v.copy())

    _STATE = ("P", "X", "face", "bary", "G", "twin", "cos", "touched")

    # -- operations -------------------------------------------------------
    def _rewrite(self, faces, rows, new_rows):
        """Replace faces ``faces`` by ``rows``, append ``new_rows``, and match
        the twins of the rewritten region again."""
        old = (3 * faces[:, None] + _K3).ravel()
        outer = self.twin[old]
        self.G[faces] = rows
        base = len(self.G)
        if len(new_rows):
            self.G = np.vstack([self.G, new_rows])
            self.twin = np.concatenate([self.twin, np.full(3 * len(new_rows), -1)])
            self.cos = np.concatenate([self.cos, np.zeros(len(new_rows))])
            self.touched = np.concatenate([self.touched,
                                           np.zeros(len(new_rows), dtype=bool)])
        region = np.concatenate([faces, np.arange(base, len(self.G))])
        mine = np.zeros(len(self.G), dtype=bool)
        mine[region] = True
        outer = outer[~mine[outer // 3]]
        H = (3 * region[:, None] + _K3).ravel()
        ids = np.concatenate([H, outer])
        a, b = self.ends(ids)
        tw = _match_twins(a, b, ids, np.arange(len(H)), len(self.P),
                          "the repaired triangulation")
        self.twin[H] = tw
        self.twin[tw] = H
        self.cos[region] = self.agreement(self.G[region])
        self.touched[region] = True
        return region

    def _add_points(self, Q, face, bary, X):
        q = len(self.P) + np.arange(len(Q))
        self.P = np.vstack([self.P, Q])
        self.X = np.vstack([self.X, X])
        self.face = np.concatenate([self.face, face])
        self.bary = np.vstack([self.bary, bary])
        return q

    def move(self, v, Q, face, bary, X):
        """Move vertices ``v`` (distinct, no two on one face) to sphere points
        ``Q``, pulled back to ``face``, ``bary``, ``X``; the caller checks that
        their stars stay positively wound."""
        if len(v) == 0:
            return
        self.P[v] = Q
        self.X[v] = X
        self.face[v] = face
        self.bary[v] = bary
        mark = np.zeros(len(self.P), dtype=bool)
        mark[v] = True
        star = np.flatnonzero(mark[self.G].any(axis=1))
        self.cos[star] = self.agreement(self.G[star])
        self.touched[star] = True

    def flip_rows(self, h):
        """The two faces that flipping half-edges ``h`` would give, and the
        faces ``f``, ``g`` they replace: ``(f, g, T1, T2)``."""
        t = self.twin[h]
        f, k = h // 3, h % 3
        g, kt = t // 3, t % 3
        a, b, c = self.G[f, k], self.G[f, _NEXT[k]], self.G[f, _PREV[k]]
        d = self.G[g, _PREV[kt]]
        return f, g, np.stack([c, a, d], axis=1), np.stack([d, b, c], axis=1)

    def flip(self, h):
        """Flip the edges of half-edges ``h`` (no face in two of them)."""
        if len(h) == 0:
            return
        f, g, T1, T2 = self.flip_rows(h)
        self._rewrite(np.concatenate([f, g]), np.vstack([T1, T2]),
                      np.empty((0, 3), dtype=np.int64))

    def split_corners(self, h, Q, X):
        """Corners of the four faces :meth:`split` would make of half-edges
        ``h`` at sphere points ``Q`` (pulled back to ``X``): ``(Pt, Xt)``, on
        the sphere and on the surface, each ``(4, len(h), 3, 3)``."""
        t = self.twin[h]
        f, k = h // 3, h % 3
        g, kt = t // 3, t % 3
        a, b, c = self.G[f, k], self.G[f, _NEXT[k]], self.G[f, _PREV[k]]
        d = self.G[g, _PREV[kt]]
        out = []
        for Y, Yq in ((self.P, Q), (self.X, X)):
            out.append(np.stack([np.stack([Y[a], Yq, Y[c]], axis=1),
                                 np.stack([Yq, Y[b], Y[c]], axis=1),
                                 np.stack([Y[b], Yq, Y[d]], axis=1),
                                 np.stack([Yq, Y[a], Y[d]], axis=1)]))
        return tuple(out)

    def insert_corners(self, faces, Q, X):
        """Corners of the three faces :meth:`insert` would make of ``faces``
        at sphere points ``Q`` (pulled back to ``X``): ``(Pt, Xt)``, each
        ``(3, len(faces), 3, 3)``."""
        a, b, c = self.G[faces].T
        out = []
        for Y, Yq in ((self.P, Q), (self.X, X)):
            out.append(np.stack([np.stack([Y[a], Y[b], Yq], axis=1),
                                 np.stack([Y[b], Y[c], Yq], axis=1),
                                 np.stack([Y[c], Y[a], Yq], axis=1)]))
        return tuple(out)

    def split(self, h, Q, face, bary, X):
        """Split the edges of half-edges ``h`` (no face in two of them) at
        points ``Q`` of their sphere arcs, pulled back to ``face``, ``bary``,
        ``X``; each edge's two faces become four."""
        if len(h) == 0:
            return
        t = self.twin[h]
        f, k = h // 3, h % 3
        g, kt = t // 3, t % 3
        a, b, c = self.G[f, k], self.G[f, _NEXT[k]], self.G[f, _PREV[k]]
        d = self.G[g, _PREV[kt]]
        q = self._add_points(Q, face, bary, X)
        rows = np.vstack([np.stack([a, q, c], axis=1), np.stack([b, q, d], axis=1)])
        new = np.vstack([np.stack([q, b, c], axis=1), np.stack([q, a, d], axis=1)])
        self._rewrite(np.concatenate([f, g]), rows, new)

    def insert(self, faces, Q, face, bary, X):
        """Insert points ``Q`` strictly inside faces ``faces`` (distinct),
        pulled back to ``face``, ``bary``, ``X``; each face becomes three."""
        if len(faces) == 0:
            return
        a, b, c = self.G[faces].T
        q = self._add_points(Q, face, bary, X)
        rows = np.stack([a, b, q], axis=1)
        new = np.vstack([np.stack([b, c, q], axis=1), np.stack([c, a, q], axis=1)])
        self._rewrite(faces, rows, new)


def match(fa, fb, score, m):
    """Pick candidates so that no face is touched by two: best score wins.

    Candidate ``i`` touches faces ``fa[i]`` and ``fb[i]``; see
    :func:`match_touching`.
    """
    i = np.arange(len(score))
    return match_touching(np.concatenate([i, i]), np.concatenate([fa, fb]),
                          score, m)


def match_touching(cand, faces, score, m):
    """Candidates that touch no face another, better one touches.

    Candidate ``cand[j]`` touches face ``faces[j]`` (any number of faces per
    candidate); a candidate is kept when it has the best (score, then lowest
    index) rank among all candidates touching any of its faces.  The best
    candidate overall is always kept.  Returns the kept indices, ascending.
    """
    k = len(score)
    rank = np.empty(k, dtype=np.int64)
    rank[np.lexsort((np.arange(k), -score))] = np.arange(k)
    best = np.full(m, k, dtype=np.int64)
    np.minimum.at(best, faces, rank[cand])
    mine = np.ones(k, dtype=bool)
    np.logical_and.at(mine, cand, best[faces] == rank[cand])
    return np.flatnonzero(mine)


def choose_moves(cosv, cur, pc, gid, cg, fi, valid, angles, m, *, agree):
    """Which vertices move, and where, in a round of relocation.

    Each vertex (group ``g``) has candidate positions; each candidate ``c``
    has one row per face of the vertex's star in ``cosv`` (its agreement
    there, ``pc`` the candidate of each row, ``angles`` the smallest 3D
    angle there).  ``cur`` and ``gid`` are the star's faces now (agreement,
    group of each row; ``fi`` the face).  A candidate is better when more of
    the star agrees (above ``agree``), or as many and the disagreeing ones
    disagree less; ``valid`` says which candidates keep the star positively
    wound.  Vertices moved together share no face (the best one wins, see
    :func:`match_touching`).

    Returns
    -------
    movers : numpy int64 array
        Groups that move.
    pick : numpy int64 array
        The candidate each group moves to (``pick[movers]``).
    """
    nc = len(valid)
    ng = int(gid.max()) + 1 if len(gid) else 0
    ngood = np.bincount(pc, weights=cosv > agree, minlength=nc)
    neg = np.bincount(pc, weights=np.minimum(cosv, 0.0), minlength=nc)
    minang = np.full(nc, np.pi)
    np.minimum.at(minang, pc, angles)
    now = np.bincount(gid, weights=cur > agree, minlength=ng)
    neg0 = np.bincount(gid, weights=np.minimum(cur, 0.0), minlength=ng)
    gain = ngood - now[cg]
    less = neg - neg0[cg]                   # how much less backward (>= 0 better)
    better = (gain > 0) | ((gain == 0) & (less > 1e-3))
    score = np.where(valid & better, gain + 0.5 * np.tanh(less) + 0.01 * minang, -1.0)
    # best candidate of each vertex
    best = np.full(ng, -1.0)
    np.maximum.at(best, cg, score)
    is_best = (score == best[cg]) & (score > 0)
    pick = np.full(ng, -1, dtype=np.int64)
    idx = np.flatnonzero(is_best)
    pick[cg[idx[::-1]]] = idx[::-1]                     # lowest index wins
    movers = np.flatnonzero(pick >= 0)
    if len(movers) == 0:
        return movers, pick
    # vertices moved together share no face: the best-scoring one wins
    mg = np.full(ng, -1, dtype=np.int64)
    mg[movers] = np.arange(len(movers))
    sel = mg[gid] >= 0
    movers = movers[match_touching(mg[gid[sel]], fi[sel], best[movers], m)]
    return movers, pick


def star_incidences(G, mark):
    """Every (face, corner) of ``G`` at a marked vertex, grouped by vertex.

    Returns ``fi, ci`` (face and corner of each incidence, sorted by
    vertex), ``vv`` (its vertex), ``verts``, ``first``, ``val`` (the marked
    vertices, where each one's incidences start, how many), ``gid`` (group
    of each incidence), ``a, b`` (the star face's other two corners).
    """
    fi, ci = np.nonzero(mark[G])
    vv = G[fi, ci]
    o = np.argsort(vv, kind="stable")
    fi, ci, vv = fi[o], ci[o], vv[o]
    verts, first, val = np.unique(vv, return_index=True, return_counts=True)
    gid = np.repeat(np.arange(len(verts)), val)
    a = G[fi, (ci + 1) % 3]
    b = G[fi, (ci + 2) % 3]
    return fi, ci, vv, verts, first, val, gid, a, b


def star_candidates(P, vv, a, b, gid, steps):
    """Candidate positions of each star's vertex: on the arcs towards each
    star face's centroid and towards the midpoint of its far side, at the
    fractions ``steps``.  Returns the points and their group."""
    pv = P[vv]
    cen = pv + P[a] + P[b]
    cen /= np.linalg.norm(cen, axis=1)[:, None]
    mid = P[a] + P[b]
    mid /= np.linalg.norm(mid, axis=1)[:, None]
    st = np.asarray(steps)
    tgt = np.concatenate([cen, mid])
    src = np.concatenate([pv, pv])
    cand = (src[:, None, :] * (1 - st)[None, :, None]
            + tgt[:, None, :] * st[None, :, None]).reshape(-1, 3)
    cand /= np.linalg.norm(cand, axis=1)[:, None]
    return cand, np.repeat(np.concatenate([gid, gid]), len(st))


def candidate_stars(P, G, fi, ci, first, val, cand, cg):
    """Every (candidate, star face) pair, the candidate in its vertex's place.

    Candidates are sorted by group first.  Returns ``cand, cg`` (sorted),
    ``pc`` (candidate of each pair), ``inc`` (its incidence), ``tri`` (the
    star face), ``Pt`` (its sphere corners with the candidate) and
    ``valid`` (candidates whose whole star stays positively wound).
    """
    oc = np.argsort(cg, kind="stable")
    cand, cg = cand[oc], cg[oc]
    reps = val[cg]
    pc = np.repeat(np.arange(len(cand)), reps)
    off = np.arange(len(pc)) - np.repeat(np.cumsum(reps) - reps, reps)
    inc = first[cg[pc]] + off
    tri = G[fi[inc]]
    Pt = P[tri]
    Pt[np.arange(len(pc)), ci[inc]] = cand[pc]
    valid = np.ones(len(cand), dtype=bool)
    np.logical_and.at(valid, pc, sphere_dets(Pt) > MIN_DET)
    return cand, cg, pc, inc, tri, Pt, valid
