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

__all__ = ["retriangulate_backward"]

_MIN_DET = 1e-15


def _agree(V0, F0, orientation, locator, P, X, T):
    """Cosine-free agreement test: True where triangle ``T`` (indices into
    ``P``/``X``, wound outward on the sphere) faces the way of the original
    face under its sphere centroid."""
    c = P[T].sum(axis=1)
    c /= np.linalg.norm(c, axis=1)[:, None]
    face, _ = locator.locate(c)
    tri = V0[F0[face]]
    n0 = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]) * orientation
    Xt = X[T]
    n1 = np.cross(Xt[:, 1] - Xt[:, 0], Xt[:, 2] - Xt[:, 0]) * orientation
    return np.einsum("ij,ij->i", n0, n1) > 0


def _min_angles(Xt):
    """Smallest interior angle of each 3D triangle ``(k, 3, 3)``."""
    out = np.full(len(Xt), np.pi)
    for k in range(3):
        u = Xt[:, (k + 1) % 3] - Xt[:, k]
        w = Xt[:, (k + 2) % 3] - Xt[:, k]
        den = np.linalg.norm(u, axis=1) * np.linalg.norm(w, axis=1)
        cos = np.einsum("ij,ij->i", u, w) / np.where(den > 0, den, 1.0)
        out = np.minimum(out, np.where(den > 0, np.arccos(np.clip(cos, -1, 1)), 0.0))
    return out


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


def _triangulate_polygon(poly, ok, score):
    """Triangulation of the polygon ``poly`` (k vertices) maximising its worst
    triangle's score, with only triangles ``ok``.

    ``ok`` and ``score`` are dictionaries keyed by ``(i, m, j)``, ``i < m <
    j`` positions on the polygon.  Returns a list of such triples or None.
    """
    k = len(poly)
    best = {}
    choice = {}
    for i in range(k - 1):
        best[i, i + 1] = np.inf
    for span in range(2, k):
        for i in range(k - span):
            j = i + span
            top, arg = -np.inf, None
            for m in range(i + 1, j):
                if not ok[i, m, j]:
                    continue
                val = min(score[i, m, j], best[i, m], best[m, j])
                if val > top:
                    top, arg = val, m
            best[i, j] = top
            choice[i, j] = arg
    if best[0, k - 1] == -np.inf:
        return None
    out = []
    stack = [(0, k - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        m = choice[i, j]
        if m is None:
            return None
        out.append((i, m, j))
        stack += [(i, m), (m, j)]
    return out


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
    for _ in range(2 * max_rings):
        T = G[faces]
        e = np.sort(np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
        n = G.max() + 1
        keys = e[:, 0] * n + e[:, 1]
        Ga = np.sort(np.stack([G[:, [0, 1]], G[:, [1, 2]], G[:, [2, 0]]], axis=1), axis=2)
        hit = np.isin(Ga[..., 0] * n + Ga[..., 1], keys).any(axis=1)
        faces = np.flatnonzero(hit)
        out.append(faces)
    out.sort(key=len)
    return out


def retriangulate_backward(V0, F0, P, G, X, face, bary, *, locator, orientation=1,
                           max_rings=3, max_polygon=60):
    """Re-triangulate around each backward face, dropping inner vertices.

    Parameters
    ----------
    V0, F0 : numpy arrays
        The original mesh.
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

    Returns
    -------
    P, G, X, face, bary : numpy arrays
        The vertices no face uses any more are removed (indices renumbered).
    report : dict
        ``initial`` and ``remaining`` backward faces, ``replaced`` cavities,
        ``removed`` vertices.
    """
    G = np.array(G, dtype=np.int64)
    alive = np.ones(len(G), dtype=bool)
    back = np.flatnonzero(~_agree(V0, F0, orientation, locator, P, X, G))
    report = {"initial": int(len(back)), "replaced": 0, "removed": 0}
    for f in back.tolist():
        if not alive[f]:
            continue
        live = np.flatnonzero(alive)
        Gl = G[live]
        fl = int(np.searchsorted(live, f))
        if _agree(V0, F0, orientation, locator, P, X, Gl[[fl]])[0]:
            continue                               # mended by an earlier cavity
        for cav in _cavities(Gl, fl, max_rings):
            poly = _boundary_cycle(Gl, cav)
            if poly is None or len(poly) > max_polygon:
                continue
            k = len(poly)
            tri = np.array([(i, m, j) for i in range(k) for m in range(i + 1, k)
                            for j in range(m + 1, k)], dtype=np.int64)
            T = poly[tri]
            det = np.einsum("ij,ij->i", P[T[:, 0]], np.cross(P[T[:, 1]], P[T[:, 2]]))
            valid = det > _MIN_DET
            if valid.any():
                valid[valid] = _agree(V0, F0, orientation, locator, P, X, T[valid])
            sc = _min_angles(X[T])
            keys = [tuple(t) for t in tri.tolist()]
            tris = _triangulate_polygon(poly, dict(zip(keys, valid.tolist())),
                                        dict(zip(keys, sc.tolist())))
            if tris is None:
                continue
            new = poly[np.asarray(tris, dtype=np.int64)]
            alive[live[cav]] = False
            G = np.vstack([G, new])
            alive = np.concatenate([alive, np.ones(len(new), dtype=bool)])
            report["replaced"] += 1
            break
    G = G[alive]
    used = np.zeros(len(P), dtype=bool)
    used[G.ravel()] = True
    if not used.all():
        remap = np.cumsum(used) - 1
        G = remap[G]
        P, X, face, bary = P[used], X[used], face[used], bary[used]
        report["removed"] = int(np.sum(~used))
    report["remaining"] = int(np.sum(~_agree(V0, F0, orientation, locator, P, X, G)))
    return P, G, X, face, bary, report
