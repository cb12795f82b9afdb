"""Re-triangulate the neighbourhood of a face that still faces backwards.

The last resort of :func:`remesh.sphere_triangulation_remesh`'s repair.  A
face left backwards by the flips, moves, splits and conforming of the
repairs before it typically wraps around a long thin protrusion: its corners
sit on different sides of it.  Here the stars of its corners (the
*cavity*, a disc on the sphere) lose their inner vertices and the polygon
around them is triangulated again, by dynamic programming over its
diagonals (the optimal polygon triangulation), with only triangles that are
positively wound on the sphere and whose 3D normal agrees with the surface
under them; among those, the one whose worst triangle has the largest
smallest 3D angle.  Every triangle being positively wound, the new faces tile
the cavity exactly once (the boundary winds once around each point inside),
so the sphere triangulation stays an embedding and the remesh stays closed,
manifold and genus 0.  When no such triangulation exists a larger cavity is
tried, up to ``max_rings``, and the face is otherwise left alone.
"""

from __future__ import annotations

import numpy as np

from .pulled_triangulation import min_angles, sphere_dets, surface_agreement

__all__ = ["retriangulate_backward"]

_MIN_DET = 1e-15


def _agree(V0, F0, orientation, locator, P, X, T):
    """True where triangle ``T`` (indices into ``P``/``X``, wound outward on
    the sphere) faces the way of the original surface under it."""
    return _agree_corners(V0, F0, orientation, locator, P[T], X[T])


def _agree_corners(V0, F0, orientation, locator, Pt, Xt):
    """:func:`_agree` of triangles given by their corners ``(k, 3, 3)``."""
    return surface_agreement(V0, F0, orientation, locator, Pt, Xt)[0] > 0


def _boundary_cycle(G, faces):
    """The boundary of the faces ``faces`` of the closed triangulation ``G``
    as one cycle of vertices wound like the faces, or None when it is not
    one simple cycle (the faces do not form a disc)."""
    T = G[faces]
    e = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    key = e[:, 0] * (G.max() + 1) + e[:, 1]
    rev = e[:, 1] * (G.max() + 1) + e[:, 0]
    bnd = e[~np.isin(key, rev)]
    if len(bnd) < 3 or len(np.unique(bnd[:, 0])) != len(bnd):
        return None
    nxt = dict(zip(bnd[:, 0].tolist(), bnd[:, 1].tolist()))
    start = int(bnd[0, 0])
    cycle = [start]
    while True:
        v = nxt[cycle[-1]]
        if v == start:
            break
        if len(cycle) > len(bnd):
            return None
        cycle.append(v)
    if len(cycle) != len(bnd):
        return None                          # more than one boundary loop
    return np.asarray(cycle, dtype=np.int64)


def _triple_tables(k, valid, score, tri):
    """``(k, k, k)`` tables of the triangle of polygon positions ``(a, b,
    c)`` in any cyclic rotation of a sorted triple ``tri``: allowed, score."""
    ok3 = np.zeros((k, k, k), dtype=bool)
    sc3 = np.full((k, k, k), -np.inf)
    i, m, j = tri.T
    for a, b, c in ((i, m, j), (m, j, i), (j, i, m)):
        ok3[a, b, c] = valid
        sc3[a, b, c] = np.where(valid, score, -np.inf)
    return ok3, sc3


def _chain_table(k, sc3):
    """Best worst-triangle score ``W[i, j]`` of triangulating the polygon
    chain from position ``i`` to ``j`` (closed by the edge ``j -> i``), over
    the doubled positions ``0 <= i < j < 2k``, ``j - i < k``; ``-inf`` when
    none is allowed.  ``C[i, j]`` is the apex chosen (or -1)."""
    n = 2 * k
    W = np.full((n, n), -np.inf)
    C = np.full((n, n), -1, dtype=np.int64)
    idx = np.arange(n - 1)
    W[idx, idx + 1] = np.inf
    for span in range(2, k):
        for i in range(0, n - span):
            j = i + span
            m = np.arange(i + 1, j)
            val = np.minimum(np.minimum(sc3[i % k, m % k, j % k], W[i, m]), W[m, j])
            b = int(np.argmax(val))
            if val[b] > -np.inf:
                W[i, j] = val[b]
                C[i, j] = m[b]
    return W, C


def _unfold_chain(C, i, j, k, out):
    """Append the triangles of chain ``(i, j)`` (positions mod ``k``)."""
    stack = [(i, j)]
    while stack:
        a, b = stack.pop()
        if b - a < 2:
            continue
        m = int(C[a, b])
        out.append((a % k, m % k, b % k))
        stack += [(a, m), (m, b)]


def _triangulate_polygon(poly, valid, score, tri):
    """Triangulation of the polygon ``poly`` with only the allowed triangles
    (``valid`` per sorted position triple ``tri``), maximising the worst
    ``score``.  Returns ``(value, triangles as position triples)`` or None."""
    k = len(poly)
    _, sc3 = _triple_tables(k, valid, score, tri)
    W, C = _chain_table(k, sc3)
    if W[0, k - 1] == -np.inf:
        return None
    out = []
    _unfold_chain(C, 0, k - 1, k, out)
    return float(W[0, k - 1]), out


def _triangulate_around(k, W, C, okq, scq):
    """Triangulation of the polygon with one more vertex ``q`` inside: a fan
    of triangles ``(b, c, q)`` between polygon positions, the chains between
    them triangulated as in :func:`_chain_table`.  ``okq``/``scq`` are the
    ``(k, k)`` tables of the triangles ``(b, c, q)``.  Returns ``(value,
    polygon triangles, fan edges (b, c))`` or None."""
    best = None
    for c1 in range(k):
        H = np.full(k + 1, -np.inf)              # positions c1 .. c1 + k
        arg = np.full(k + 1, -1, dtype=np.int64)
        H[0] = np.inf
        for t in range(1, k + 1):
            b = np.arange(max(0, t - k + 1), t)
            pa, pb = (c1 + b), (c1 + t)
            val = np.minimum(np.minimum(H[b], W[pa, pb]),
                             np.where(okq[pa % k, pb % k], scq[pa % k, pb % k],
                                      -np.inf))
            j = int(np.argmax(val))
            if val[j] > -np.inf:
                H[t], arg[t] = val[j], b[j]
        if H[k] > -np.inf and (best is None or H[k] > best[0]):
            best = (float(H[k]), c1, arg.copy())
    if best is None:
        return None
    value, c1, arg = best
    tris, fan, t = [], [], k
    while t > 0:
        b = int(arg[t])
        fan.append(((c1 + b) % k, (c1 + t) % k))
        _unfold_chain(C, c1 + b, c1 + t, k, tris)
        t = b
    return value, tris, fan


def _as_disc(G, faces):
    """``faces`` grown into a disc where it can be: the faces it encloses
    (every part of the rest but the largest) and the stars of vertices where
    its boundary pinches are added.  Returns the faces (sorted)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    faces = np.unique(faces)
    m = len(G)
    # the two faces of each edge (the triangulation is closed)
    e = np.concatenate([G[:, [0, 1]], G[:, [1, 2]], G[:, [2, 0]]])
    f = np.tile(np.arange(m), 3)
    key = np.minimum(e[:, 0], e[:, 1]) * (G.max() + 1) + np.maximum(e[:, 0], e[:, 1])
    o = np.argsort(key, kind="stable")
    a, b = f[o][0::2], f[o][1::2]
    for _ in range(4):
        inside = np.zeros(m, dtype=bool)
        inside[faces] = True
        # the rest, in parts joined across edges
        keep = ~inside[a] & ~inside[b]
        graph = coo_matrix((np.ones(int(keep.sum())), (a[keep], b[keep])), shape=(m, m))
        _, lab = connected_components(graph, directed=False)
        rest = ~inside
        sizes = np.bincount(lab[rest], minlength=lab.max() + 1)
        enclosed = rest & (lab != np.argmax(sizes))
        grown = np.union1d(faces, np.flatnonzero(enclosed))
        # pinched boundary vertices: their whole star joins
        T = G[grown]
        be = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
        n = G.max() + 1
        k1 = be[:, 0] * n + be[:, 1]
        bnd = be[~np.isin(k1, be[:, 1] * n + be[:, 0])]
        start, count = np.unique(bnd[:, 0], return_counts=True)
        pinch = start[count > 1]
        if len(pinch):
            grown = np.union1d(grown, np.flatnonzero(np.isin(G, pinch).any(axis=1)))
        if len(grown) == len(faces):
            break
        faces = grown
    return faces


def _cavities(G, f, max_rings):
    """Discs of faces around face ``f``, smallest first: ``f`` grown by
    whole vertex stars (1 to ``max_rings`` times) and by faces sharing an
    edge (1 to ``2 * max_rings`` times)."""
    out = []
    faces = np.array([f])
    for _ in range(max_rings):
        verts = np.unique(G[faces])
        faces = np.flatnonzero(np.isin(G, verts).any(axis=1))
        out.append(faces)
    faces = np.array([f])
    n = G.max() + 1
    Ga = np.sort(np.stack([G[:, [0, 1]], G[:, [1, 2]], G[:, [2, 0]]], axis=1), axis=2)
    Gkeys = Ga[..., 0] * n + Ga[..., 1]                   # every face's edges
    for _ in range(2 * max_rings):
        T = G[faces]
        e = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
        keys = e[:, 0] * n + e[:, 1]
        hit = np.isin(Gkeys, keys).any(axis=1)
        faces = np.flatnonzero(hit)
        out.append(faces)
    out.sort(key=len)
    return out


def _inside_points(S, P, T, limit):
    """Indices of the points ``S`` inside the sphere triangles ``P[T]`` (at
    most ``limit``, nearest the triangles' centre first)."""
    c = P[T].sum(axis=(0, 1))
    c /= np.linalg.norm(c)
    reach = np.min(P[T.ravel()] @ c)
    near = np.flatnonzero(S @ c >= reach - 1e-12)
    if len(near) == 0:
        return near
    Q = S[near]
    a, b, cc = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
    d0 = Q @ np.cross(a, b).T
    d1 = Q @ np.cross(b, cc).T
    d2 = Q @ np.cross(cc, a).T
    inside = ((d0 > 0) & (d1 > 0) & (d2 > 0)).any(axis=1)
    near = near[inside]
    order = np.argsort(-(S[near] @ c), kind="stable")
    return near[order[:limit]]


def retriangulate_backward(V0, F0, S, P, G, X, face, bary, *, locator,
                           orientation=1, max_rings=3, max_polygon=60,
                           max_steiner=24, max_passes=3):
    """Re-triangulate around each backward face, dropping inner vertices.

    Parameters
    ----------
    V0, F0, S : numpy arrays
        The original mesh and its spherical map.
    P, G, X, face, bary : numpy arrays
        A sphere triangulation wound outward on the sphere, closed, and its
        pull-back (as :func:`remesh.fix_normals.fix_normals` takes them).
    locator : spherical.sphere.locate.SphereLocator
        Point location in the original's spherical map.
    orientation : {1, -1}
        Winding of ``F0``.
    max_rings : int, default: 3
        Largest cavities tried: the faces within this many vertex rings of
        the backward face, or twice as many rings of faces sharing an edge.
    max_polygon : int, default: 60
        Cavities with a longer boundary are not tried (the dynamic program
        costs the cube of it).
    max_steiner : int, default: 24
        When the polygon alone has no allowed triangulation, one vertex
        inside it is kept: one of the cavity's own, or one of at most this
        many original vertices inside it (added, pulled back exactly).
    max_passes : int, default: 3
        Passes over the faces still backward (each pass stops the repair
        when it mends none).

    Returns
    -------
    P, G, X, face, bary : numpy arrays
        The vertices no face uses any more are removed (indices renumbered);
        original vertices kept inside a cavity are appended.
    report : dict
        ``initial`` and ``remaining`` backward faces, ``replaced`` cavities,
        ``removed`` and ``added`` vertices.
    """
    P = np.array(P, dtype=np.float64)
    X = np.array(X, dtype=np.float64)
    face = np.array(face, dtype=np.int64)
    bary = np.array(bary, dtype=np.float64)
    G = np.array(G, dtype=np.int64)
    alive = np.ones(len(G), dtype=bool)
    ref = (V0, F0, orientation, locator)
    back = np.flatnonzero(~_agree(*ref, P, X, G))
    report = {"initial": int(len(back)), "replaced": 0, "removed": 0, "added": 0}
    for _ in range(max_passes):
        # a face no cavity could mend may be mendable once its neighbours'
        # cavities were triangulated again: another pass over those left
        before = report["replaced"]
        for f in back.tolist():
            if not alive[f]:
                continue
            live = np.flatnonzero(alive)
            Gl = G[live]
            fl = int(np.searchsorted(live, f))
            if _agree(*ref, P, X, Gl[[fl]])[0]:
                continue                               # mended by an earlier cavity
            for cav in _cavities(Gl, fl, max_rings):
                poly = _boundary_cycle(Gl, cav)
                if poly is None:
                    cav = _as_disc(Gl, cav)
                    poly = _boundary_cycle(Gl, cav)
                if poly is None or len(poly) > max_polygon:
                    continue
                new = _fill(ref, S, P, X, Gl[cav], poly, max_steiner)
                if new is None:
                    continue
                tris, q = new
                if q is not None:                       # an original vertex kept
                    row = np.flatnonzero((F0 == q).any(axis=1))[0]
                    b = (F0[row] == q).astype(np.float64)
                    P = np.vstack([P, S[q]])
                    X = np.vstack([X, V0[q]])
                    face = np.append(face, row)
                    bary = np.vstack([bary, b])
                    tris = np.where(tris < 0, len(P) - 1, tris)
                    report["added"] += 1
                alive[live[cav]] = False
                G = np.vstack([G, tris])
                alive = np.concatenate([alive, np.ones(len(tris), dtype=bool)])
                report["replaced"] += 1
                break
        if report["replaced"] == before:
            break
        back = np.flatnonzero(alive)[~_agree(*ref, P, X, G[alive])]
    G = G[alive]
    used = np.zeros(len(P), dtype=bool)
    used[G.ravel()] = True
    if not used.all():
        remap = np.cumsum(used) - 1
        G = remap[G]
        P, X, face, bary = P[used], X[used], face[used], bary[used]
        report["removed"] = int(np.sum(~used))
    report["remaining"] = int(np.sum(~_agree(*ref, P, X, G)))
    return P, G, X, face, bary, report


def _fill(ref, S, P, X, cavity, poly, max_steiner):
    """The best allowed triangulation of the cavity's polygon: ``(faces,
    q)`` with ``q`` None, or an original vertex index whose row the faces
    name ``-1``, or None when there is none (see :func:`retriangulate_backward`)."""
    k = len(poly)
    tri = np.array([(i, m, j) for i in range(k) for m in range(i + 1, k)
                    for j in range(m + 1, k)], dtype=np.int64)
    T = poly[tri]
    valid = sphere_dets(P[T]) > _MIN_DET
    if valid.any():
        valid[valid] = _agree(*ref, P, X, T[valid])
    _, sc3 = _triple_tables(k, valid, min_angles(X[T]), tri)
    W, C = _chain_table(k, sc3)
    if W[0, k - 1] > -np.inf:
        out = []
        _unfold_chain(C, 0, k - 1, k, out)
        return poly[np.asarray(out, dtype=np.int64)], None
    # one vertex inside: the cavity's own, or an original one
    inner = np.setdiff1d(np.unique(cavity), poly)
    orig = _inside_points(S, P, cavity, max_steiner)
    cands = [(int(v), P[v], X[v]) for v in inner]
    cands += [(-1 - int(i), S[i], ref[0][i]) for i in orig]
    bi, ci = np.nonzero(~np.eye(k, dtype=bool))
    best = None
    for key, pq, xq in cands:
        Pt = np.stack([P[poly[bi]], P[poly[ci]], np.broadcast_to(pq, (len(bi), 3))], axis=1)
        Xt = np.stack([X[poly[bi]], X[poly[ci]], np.broadcast_to(xq, (len(bi), 3))], axis=1)
        ok = sphere_dets(Pt) > _MIN_DET
        if ok.any():
            ok[ok] = _agree_corners(*ref, Pt[ok], Xt[ok])
        okq = np.zeros((k, k), dtype=bool)
        scq = np.full((k, k), -np.inf)
        okq[bi, ci] = ok
        scq[bi, ci] = np.where(ok, min_angles(Xt), -np.inf)
        res = _triangulate_around(k, W, C, okq, scq)
        if res is not None and (best is None or res[0] > best[0]):
            best = (res[0], res[1], res[2], key)
    if best is None:
        return None
    _, tris, fan, key = best
    out = [poly[list(t)] for t in tris]
    vq = key if key >= 0 else -1
    out += [np.array([poly[b], poly[c], vq]) for b, c in fan]
    faces = np.asarray(out, dtype=np.int64).reshape(-1, 3)
    return faces, (None if key >= 0 else -1 - key)
