"""Combinatorial building blocks on face arrays: edges, components, fans.

All functions are vectorised with numpy / scipy.sparse.csgraph and take an
``F`` whose indices are already known to be in range (see
:func:`spherical.mesh.validate.check_arrays`).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

__all__ = [
    "directed_edges",
    "unique_edges",
    "unique_pairs",
    "face_components",
    "vertex_fans",
    "boundary_edges",
    "edge_loops",
    "vertex_colouring",
    "colour_classes",
]


def directed_edges(F):
    """The 3m directed half-edges of the faces.

    Parameters
    ----------
    F : (m, 3) numpy int array
        Faces.

    Returns
    -------
    H : (3m, 2) numpy int64 array
        ``H[k] = (F[f, c], F[f, (c + 1) % 3])`` with ``k = c * m + f``: the
        half-edge opposite corner ``(c + 2) % 3`` of face ``f``.
    """
    F = np.asarray(F, dtype=np.int64)
    return np.concatenate(
        [F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]], axis=0
    )


def unique_edges(F, *, n_vertices=None, halfedges=None):
    """Undirected edges of the faces and, for each, the number of faces on it.

    Parameters
    ----------
    F : (m, 3) numpy int array
        Faces.
    n_vertices : int, optional
        Number of vertices (default: ``F.max() + 1``).
    halfedges : (3m, 2) numpy int64 array, optional
        ``directed_edges(F)`` when the caller already has it.

    Returns
    -------
    E : (e, 2) numpy int64 array
        Unique edges with ``E[:, 0] < E[:, 1]``, sorted lexicographically.
    count : (e,) numpy int64 array
        How many half-edges (faces) lie on each edge.
    halfedge_edge : (3m,) numpy int64 array
        For each half-edge of :func:`directed_edges`, the index of its edge.
    """
    F = np.asarray(F, dtype=np.int64)
    n = int(F.max()) + 1 if n_vertices is None else int(n_vertices)
    H = directed_edges(F) if halfedges is None else halfedges
    lo = np.minimum(H[:, 0], H[:, 1])
    hi = np.maximum(H[:, 0], H[:, 1])
    return unique_pairs(lo, hi, n)


def unique_pairs(lo, hi, n, *, inverse=True):
    """Unique rows of ``(lo, hi)``, sorted, with their counts.

    A building block on checked arrays (no input checks).

    Parameters
    ----------
    lo, hi : (k,) numpy int64 arrays
        The pairs, indices below ``n``.
    n : int
    inverse : bool, default: True
        Whether to compute the index of each input pair among the unique ones.

    Returns
    -------
    pairs : (u, 2) numpy int64 array
        The unique pairs, in row-major order.
    count : (u,) numpy int64 array
        How often each occurs.
    index : (k,) numpy int64 array or None
        The row of ``pairs`` of each input pair (None when ``inverse`` is
        False).
    """
    if len(lo) == 0 or n >= 2**31:
        key = lo * n + hi
        ukey, inv, count = np.unique(key, return_inverse=True, return_counts=True)
        return np.stack([ukey // n, ukey % n], axis=1), count, inv.ravel()
    # a sparse matrix of the pairs does the grouping: COO to CSR is a
    # counting sort and each row is short, about 3 times faster than sorting
    # the keys (np.unique); its entries, in row-major order, are the sorted
    # unique pairs
    A = sp.csr_matrix((np.ones(len(lo), dtype=np.int64), (lo, hi)), shape=(n, n))
    A.sum_duplicates()
    count = A.data.astype(np.int64)
    rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(A.indptr))
    E = np.stack([rows, A.indices.astype(np.int64)], axis=1)
    if not inverse:
        return E, count, None
    A.data = np.arange(len(count), dtype=np.int64)
    return E, count, np.asarray(A[lo, hi]).ravel().astype(np.int64)


def face_components(F, *, halfedge_edge=None):
    """Edge-connected components of the faces.

    Parameters
    ----------
    F : (m, 3) numpy int array
        Faces.
    halfedge_edge : (3m,) numpy int array, optional
        As returned by :func:`unique_edges`; computed when not given.

    Returns
    -------
    n_components : int
    labels : (m,) numpy int array
        Component of each face; component 0 holds face 0.
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    if halfedge_edge is None:
        halfedge_edge = unique_edges(F)[2]
    faces = np.tile(np.arange(m), 3)
    n_e = int(halfedge_edge.max()) + 1 if len(halfedge_edge) else 0
    # bipartite graph faces <-> edges; faces sharing an edge are connected
    A = sp.coo_matrix(
        (np.ones(3 * m, dtype=np.int8), (faces, m + halfedge_edge)),
        shape=(m + n_e, m + n_e),
    )
    k, labels = connected_components(A, directed=False)
    labels = labels[:m]
    # renumber so that labels count from 0 in order of first face
    _, first, relabel = np.unique(labels, return_index=True, return_inverse=True)
    order = np.argsort(np.argsort(first))
    return int(len(first)), order[relabel.ravel()]


def vertex_fans(F, n_vertices, *, halfedge_edge=None):
    """Number of face fans around each vertex.

    Two corners at the same vertex are in one fan when their faces share an
    edge through that vertex.  A manifold vertex has exactly one fan.  The
    result is meaningful on edge-manifold meshes (at most two faces per edge).

    Parameters
    ----------
    F : (m, 3) numpy int array
        Faces.
    n_vertices : int
        Number of vertices.
    halfedge_edge : (3m,) numpy int array, optional
        As returned by :func:`unique_edges`.

    Returns
    -------
    fans : (n_vertices,) numpy int64 array
        Fans per vertex (0 for an unreferenced vertex).
    """
    F = np.asarray(F, dtype=np.int64)
    m = len(F)
    if halfedge_edge is None:
        halfedge_edge = unique_edges(F, n_vertices=n_vertices)[2]
    H = directed_edges(F)
    # corner ids: corner (f, c) -> c * m + f ; half-edge k = c*m+f starts at
    # corner (f, c) and ends at corner (f, (c+1)%3)
    k = np.arange(3 * m)
    c = k // m
    f = k % m
    start_corner = k
    end_corner = ((c + 1) % 3) * m + f
    # pair the half-edges of each edge (first two occurrences)
    order = np.argsort(halfedge_edge, kind="stable")
    he_sorted = halfedge_edge[order]
    same = he_sorted[1:] == he_sorted[:-1]
    a = order[:-1][same]
    b = order[1:][same]
    # corners at the same vertex: if H[a] = (i, j) and H[b] = (j, i) (consistent)
    # then start(a)~end(b) and end(a)~start(b); if H[b] = (i, j) (inconsistent)
    # then start(a)~start(b), end(a)~end(b)
    consistent = H[a, 0] == H[b, 1]
    u1 = start_corner[a]
    v1 = np.where(consistent, end_corner[b], start_corner[b])
    u2 = end_corner[a]
    v2 = np.where(consistent, start_corner[b], end_corner[b])
    rows = np.concatenate([u1, u2])
    cols = np.concatenate([v1, v2])
    A = sp.coo_matrix(
        (np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m)
    )
    _, labels = connected_components(A, directed=False)
    corner_vertex = F.T.ravel()  # corner c*m+f -> F[f, c]
    # every corner of one component sits at the same vertex
    label_vertex = np.empty(int(labels.max()) + 1, dtype=np.int64)
    label_vertex[labels] = corner_vertex
    return np.bincount(label_vertex, minlength=n_vertices).astype(np.int64)


def boundary_edges(F, *, n_vertices=None):
    """Directed boundary half-edges (edges with exactly one face).

    Returns
    -------
    B : (b, 2) numpy int64 array
        Boundary half-edges as they are oriented in their face.
    """
    F = np.asarray(F, dtype=np.int64)
    _, count, he = unique_edges(F, n_vertices=n_vertices)
    H = directed_edges(F)
    return H[count[he] == 1]


def edge_loops(B, n_vertices):
    """Connected components of a set of edges (e.g. boundary loops).

    Parameters
    ----------
    B : (b, 2) numpy int array
        Edges.
    n_vertices : int
        Number of vertices.

    Returns
    -------
    loops : list of numpy int64 arrays
        The vertices of each component, largest first (not ordered along the
        loop; see :func:`spherical.boundary_loop` for ordered loops).
    """
    B = np.asarray(B, dtype=np.int64).reshape(-1, 2)
    if len(B) == 0:
        return []
    A = sp.coo_matrix(
        (np.ones(len(B), dtype=np.int8), (B[:, 0], B[:, 1])),
        shape=(n_vertices, n_vertices),
    )
    _, labels = connected_components(A, directed=False)
    used = np.unique(B)
    lab = labels[used]
    groups = [used[lab == g] for g in np.unique(lab)]
    groups.sort(key=len, reverse=True)
    return groups


def vertex_colouring(F, n, ei=None, ej=None, *, priority=None):
    """Independent sets of vertices (no two in one face) covering all vertices.

    A building block on checked arrays (no input checks): the classes of a
    coloured Gauss-Seidel sweep, in which the vertices of one class can move
    at once because no face holds two of them.

    Parameters
    ----------
    F : (m, 3) numpy int64 array
    n : int
        Number of vertices.
    ei, ej : (2 e,) numpy int64 arrays, optional
        Both directions of every edge (default: from ``F``).
    priority : (n,) array_like of float, optional
        A key per vertex (ties by index) that fixes the colouring: the
        vertices' ranks by this key are scrambled by a fixed random
        permutation, so that priorities are spread like random ones (a
        smoothly varying key would make Jones-Plassmann need as many rounds as
        vertices).  Default: a fixed random order of the indices.  A key
        computed from the geometry makes the classes, and so a sweep's
        result, independent of the vertex numbering.

    Returns
    -------
    classes : list of tuples
        One ``(C, f, local, b, c)`` per colour: the vertices ``C``, their
        incident faces ``f`` (one entry per corner), the index into ``C`` of
        each corner's vertex, and the face's next two vertices ``b``, ``c``
        (so ``(C[local], b, c)`` is the face in its own cyclic order).

    Notes
    -----
    Jones-Plassmann colouring: in each round the uncoloured vertices whose
    random priority beats all their uncoloured neighbours' take the smallest
    colour none of their neighbours has (a bit mask per vertex), so a colour
    is reused across rounds and there are few classes (about 7 on
    typical meshes).  Each class comes with its corners: the incident faces ``f``,
    the class-local vertex of each corner and the two other vertices.
    """
    if ei is None:
        E = directed_edges(F)
        ei, ej = np.concatenate([E[:, 0], E[:, 1]]), np.concatenate([E[:, 1], E[:, 0]])
    if priority is None:
        prio = np.random.default_rng(0).random(n)
    else:  # the key's rank (ties by index), scrambled
        rank = np.empty(n, dtype=np.int64)
        rank[np.lexsort((np.arange(n), np.asarray(priority, dtype=np.float64)))] = (
            np.arange(n))
        prio = np.random.default_rng(0).permutation(n)[rank] / max(n, 1)
    colour = np.full(n, -1, dtype=np.int64)
    used = np.zeros(n, dtype=np.int64)  # bit c: a neighbour has colour c
    bits = 62  # colours kept in the mask; a vertex that finds them all taken
    full = (1 << bits) - 1  # (degree > 62) gets a colour of its own round
    left = np.ones(n, dtype=bool)
    rounds = 0
    while left.any():
        nb = np.full(n, -1.0)
        live = left[ej]
        np.maximum.at(nb, ei[live], prio[ej[live]])
        pick = np.flatnonzero(left & (prio > nb))
        u = used[pick] & full
        free = ~u & (u + 1)  # lowest zero bit
        c = np.log2(np.maximum(free, 1).astype(np.float64)).astype(np.int64)
        colour[pick] = np.where(u == full, bits + rounds, c)
        left[pick] = False
        new = np.zeros(n, dtype=bool)
        new[pick[colour[pick] < bits]] = True
        sel = new[ej]
        np.bitwise_or.at(used, ei[sel], np.left_shift(1, colour[ej[sel]]))
        rounds += 1
    return colour_classes(F, n, colour)


def colour_classes(F, n, colour):
    """The classes of a vertex colouring, with their corners.

    Parameters
    ----------
    F : (m, 3) numpy int64 array
    n : int
    colour : (n,) numpy int64 array
        A colour per vertex; no face may hold two vertices of one colour.

    Returns
    -------
    classes : list of tuples
        As :func:`vertex_colouring` returns them, one per colour, in
        increasing colour order.
    """
    fv = F.ravel()
    order = np.argsort(fv, kind="stable")
    f_of, k_of = order // 3, order % 3
    start = np.searchsorted(fv[order], np.arange(n + 1))
    classes = []
    for c in np.unique(colour):
        C = np.flatnonzero(colour == c)
        cnt = start[C + 1] - start[C]
        first = np.repeat(start[C] - np.concatenate([[0], np.cumsum(cnt)[:-1]]), cnt)
        idx = first + np.arange(cnt.sum())
        f, k = f_of[idx], k_of[idx]
        classes.append((C, f, np.repeat(np.arange(len(C)), cnt),
                        F[f, (k + 1) % 3], F[f, (k + 2) % 3]))
    return classes
