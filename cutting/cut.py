"""Cut a mesh open along a set of its edges, duplicating the vertices on the cut.

Each vertex's corners (the (face, corner) slots that refer to it) are grouped
into *wedges*: two corners at the same vertex belong to one wedge when their
faces share an edge through that vertex that is not cut.  Every wedge becomes
one vertex of the cut mesh.  An interior vertex where ``k >= 2`` cut edges meet
splits into ``k`` copies, an interior vertex at the end of a cut path keeps one,
and a boundary vertex that a cut reaches splits into ``k + 1`` copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from spherical import errors
from spherical.mesh.topology import face_components, unique_edges, vertex_fans
from spherical.mesh.validate import check_arrays, check_indices

__all__ = ["Cut", "CutError", "cut", "weld"]


class CutError(errors.MeshError):
    """The edges given are not a valid cut of the mesh.

    Either an edge is not an edge of the mesh, or the cut would split the mesh
    into more pieces than it had (the cut edges contain a closed loop that
    separates the surface).
    """


@dataclass
class Cut:
    """A mesh cut open along edges.

    Attributes
    ----------
    V : (n_cut, 3) numpy float64 array
        Vertices of the cut mesh; copies of the original positions.  The first
        ``n`` rows are the original vertices in their original order (one copy
        of each vertex keeps its index); the extra copies of cut vertices
        follow, sorted by the vertex they copy.
    F : (m, 3) numpy int64 array
        The original faces (same order, same corner order), re-indexed into
        ``V``.
    parent : (n_cut,) numpy int64 array
        ``parent[i]`` is the original vertex of new vertex ``i``;
        ``parent[:n] == arange(n)``.
    edges : (k, 2) numpy int64 array
        The cut edges, in original vertex indices, each once with
        ``edges[:, 0] < edges[:, 1]``, in the order first given.
    info : dict
        Extra facts recorded by the function that made the cut (e.g.
        :func:`cutting.cut_to_disk` stores the seam length and the vertices
        it was routed through).
    """

    V: np.ndarray
    F: np.ndarray
    parent: np.ndarray
    edges: np.ndarray
    info: dict = field(default_factory=dict)

    @property
    def n_original(self):
        """Number of vertices of the uncut mesh."""
        return int(self.parent.max()) + 1 if len(self.parent) else 0

    def weld(self):
        """Undo the cut: the original ``(V, F)`` (see :func:`weld`)."""
        return weld(self.V, self.F, self.parent)


def _edge_list(edges, n):
    try:
        E = np.asarray(edges)
    except Exception as exc:  # ragged input
        raise errors.ArrayShapeError(
            f"edges must be a (k, 2) integer array: could not convert ({exc})"
        ) from exc
    if E.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    if E.dtype.kind not in "iu" or E.dtype == bool:
        raise errors.ArrayShapeError(
            f"edges must hold integer vertex indices, found dtype {E.dtype}"
        )
    if E.ndim != 2 or E.shape[1] != 2:
        raise errors.ArrayShapeError(
            f"edges must have shape (k, 2) (pairs of vertex indices), found {E.shape}"
        )
    E = E.astype(np.int64)
    bad = np.flatnonzero(((E < 0) | (E >= n)).any(axis=1))
    if len(bad):
        raise CutError(
            f"cut edge index out of range: {len(bad)} edges refer to vertices "
            f"outside 0..{n - 1}, first at edge {int(bad[0])} = "
            f"{E[bad[0]].tolist()}",
            indices=bad[:5],
        )
    return E


def cut(V, F, edges):
    """Cut a mesh open along a set of its edges.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Triangles of an edge-manifold mesh with manifold vertices (open or
        closed, any genus).
    edges : (k, 2) array_like of int
        Mesh edges to cut, as vertex pairs in either order; repeats are
        ignored.  Cutting a boundary edge changes nothing, and neither does an
        isolated interior edge whose two ends are not split (a slit with
        both ends inside the surface cannot be told apart in an indexed
        mesh).

    Returns
    -------
    cut : Cut
        The cut mesh (``V``, ``F``), ``parent`` (new vertex -> original vertex)
        and the cut ``edges``.

    Raises
    ------
    CutError
        An edge is not an edge of the mesh (message names the first one), or
        the cut separates the mesh into more face components than it had
        (message names a cut edge between two of the new pieces).
    NonManifoldEdgeError, NonManifoldVertexError
        The mesh is not manifold, so its wedges are not defined.
    MeshError
        Bad arrays (see :func:`spherical.mesh.validate.check_arrays`).

    Notes
    -----
    The duplication rule is the classical one for cutting a closed surface
    before planar parameterization: duplicate each vertex on the cut and
    re-index the faces on one side to the copies [1]_.  It is computed here for
    all vertices at once with a graph on the ``3m`` corners, joined across every
    uncut interior edge; its connected components (scipy.sparse.csgraph) are
    the new vertices.

    .. [1] A. Sheffer and J. C. Hart, "Seamster: inconspicuous low-distortion
       texture seam layout", IEEE Visualization 2002.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1.]])
    >>> F = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    >>> c = cut(V, F, [[0, 1], [1, 2]])
    >>> len(c.V), c.parent.tolist()
    (5, [0, 1, 2, 3, 1])
    >>> Vw, Fw = weld(c.V, c.F, c.parent)
    >>> bool((Vw == V).all() and (Fw == F).all())
    True
    """
    V, F = check_arrays(V, F)
    n, m = len(V), len(F)
    E_in = _edge_list(edges, n)

    E, count, he_edge = unique_edges(F, n_vertices=n)
    if (count > 2).any():
        bad = np.flatnonzero(count > 2)
        raise errors.NonManifoldEdgeError(
            f"non-manifold edges: {len(bad)} edges have more than 2 faces, "
            f"first at edge {E[bad[0]].tolist()}; a cut needs a manifold mesh",
            indices=E[bad[:5]],
        )
    fans = vertex_fans(F, n, halfedge_edge=he_edge)
    if (fans > 1).any():
        bad = np.flatnonzero(fans > 1)
        raise errors.NonManifoldVertexError(
            f"non-manifold vertices: {len(bad)} vertices join several face "
            f"fans, first at vertex {int(bad[0])}; a cut needs a manifold mesh",
            indices=bad[:5],
        )

    # which mesh edge is each cut edge?
    lo = np.minimum(E_in[:, 0], E_in[:, 1])
    hi = np.maximum(E_in[:, 0], E_in[:, 1])
    key_in = lo * n + hi
    key_mesh = E[:, 0] * n + E[:, 1]
    pos = np.searchsorted(key_mesh, key_in)
    pos_c = np.minimum(pos, len(key_mesh) - 1)
    found = (pos < len(key_mesh)) & (key_mesh[pos_c] == key_in) & (lo != hi)
    if not found.all():
        bad = np.flatnonzero(~found)
        raise CutError(
            f"not a mesh edge: {len(bad)} of the {len(E_in)} cut edges are not "
            f"edges of the mesh, first at edge {int(bad[0])} = "
            f"{E_in[bad[0]].tolist()}; a cut runs along edges of F",
            indices=E_in[bad[:5]],
        )
    # unique cut edges in the order first given
    _, first = np.unique(pos_c, return_index=True)
    first.sort()
    cut_edge_ids = pos_c[first]
    E_cut = E[cut_edge_ids]
    is_cut = np.zeros(len(E), dtype=bool)
    is_cut[cut_edge_ids] = True

    # half-edge h = c*m + f goes from F[f, c] to F[f, (c+1)%3]; our corner id
    # is 3*f + c.  Pair the two half-edges of every interior, uncut edge.
    h = np.arange(3 * m)
    hc, hf = h // m, h % m
    order = np.argsort(he_edge, kind="stable")
    srt = he_edge[order]
    pair = np.flatnonzero(srt[1:] == srt[:-1])
    a, b = order[pair], order[pair + 1]
    keep = ~is_cut[he_edge[a]]
    a, b = a[keep], b[keep]
    # corners of a: start 3f+c, end 3f+(c+1)%3 ; join corners at equal vertices
    a_start = 3 * hf[a] + hc[a]
    a_end = 3 * hf[a] + (hc[a] + 1) % 3
    b_start = 3 * hf[b] + hc[b]
    b_end = 3 * hf[b] + (hc[b] + 1) % 3
    Fr = F.ravel()
    same = Fr[a_start] == Fr[b_start]  # inconsistent winding across the edge
    rows = np.concatenate([a_start, a_end])
    cols = np.concatenate(
        [np.where(same, b_start, b_end), np.where(same, b_end, b_start)]
    )
    A = sp.coo_matrix(
        (np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m)
    )
    n_lab, labels = connected_components(A, directed=False)

    # the wedge holding a vertex's lowest corner keeps the vertex's index
    lab_vertex = np.empty(n_lab, dtype=np.int64)
    lab_vertex[labels] = Fr
    lab_first = np.full(n_lab, 3 * m, dtype=np.int64)
    np.minimum.at(lab_first, labels, np.arange(3 * m))
    ordr = np.lexsort((lab_first, lab_vertex))  # by vertex, then first corner
    v_sorted = lab_vertex[ordr]
    is_head = np.ones(n_lab, dtype=bool)
    is_head[1:] = v_sorted[1:] != v_sorted[:-1]
    new_index = np.empty(n_lab, dtype=np.int64)
    new_index[ordr[is_head]] = v_sorted[is_head]
    extra = ordr[~is_head]
    new_index[extra] = n + np.arange(len(extra))
    parent = np.concatenate([np.arange(n, dtype=np.int64), lab_vertex[extra]])
    F_cut = new_index[labels].reshape(m, 3)
    V_cut = V[parent]

    k_before, _ = face_components(F, halfedge_edge=he_edge)
    if len(extra):
        k_after, comp = face_components(F_cut)
        if k_after > k_before:
            # a cut edge whose two faces now lie in different pieces
            f_of_h = hf
            e_a = he_edge[order[pair]]
            fa, fb = f_of_h[order[pair]], f_of_h[order[pair + 1]]
            sep = is_cut[e_a] & (comp[fa] != comp[fb])
            sep_edges = np.unique(e_a[sep])
            # report the first separating edge in the order given
            rank = np.full(len(E), len(E_in), dtype=np.int64)
            rank[cut_edge_ids] = np.arange(len(cut_edge_ids))
            worst = sep_edges[np.argmin(rank[sep_edges])]
            raise CutError(
                f"cut disconnects the mesh: it would split {k_before} "
                f"component(s) into {k_after}; the cut edges contain a closed "
                f"loop, e.g. through edge {E[worst].tolist()}; cut along a "
                "tree (or paths) of edges instead",
                indices=E[worst][None, :],
            )
    return Cut(V=V_cut, F=F_cut, parent=parent, edges=E_cut)


def weld(V, F, parent):
    """Undo a cut: merge every copy back into its original vertex.

    Parameters
    ----------
    V : (n_cut, d) array_like of float
        Per-vertex data of the cut mesh (positions, or any attribute).
    F : (m, 3) array_like of int
        Faces of the cut mesh.
    parent : (n_cut,) array_like of int
        Original vertex of each new vertex; every value ``0 .. n-1`` occurs.

    Returns
    -------
    V : (n, d) numpy array
        For each original vertex the row of its lowest-index copy (for a
        :class:`Cut` made by :func:`cut` that is the original row itself).
    F : (m, 3) numpy int64 array
        ``parent[F]``: the original faces.

    Raises
    ------
    CutError
        ``parent`` has the wrong length, or leaves an original index without a
        copy.
    MeshError
        ``V`` is not an array with a row per vertex, ``F`` not (m, 3) indices
        into it, or ``parent`` not non-negative integers.
    """
    V = np.asarray(V)
    if V.ndim == 0:
        raise errors.ArrayShapeError(
            f"V must have one row per vertex of the cut mesh, found a scalar {V!r}")
    F = check_indices(F, len(V), (None, 3), name="F")
    parent = check_indices(np.ravel(parent), None, (None,), name="parent",
                           what="original vertices")
    if len(parent) != len(V):
        raise CutError(
            f"parent has {len(parent)} entries but the cut mesh has {len(V)} "
            "vertices; pass the parent array of this cut"
        )
    n = int(parent.max()) + 1 if len(parent) else 0
    uniq, first = np.unique(parent, return_index=True)
    if len(uniq) != n:  # (check_indices refused negative entries)
        missing = np.setdiff1d(np.arange(n), uniq)
        raise CutError(
            f"parent does not cover the original vertices: {len(missing)} of "
            f"0..{n - 1} have no copy, first {missing[:5].tolist()}"
        )
    return V[first].copy(), parent[F]
