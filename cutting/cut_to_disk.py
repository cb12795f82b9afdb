"""Seam layout: cut a closed genus-0 mesh into a topological disc.

The seam is a tree of mesh edges (any tree with at least one edge cuts a
sphere into a disc).  It joins a few well-spread vertices of high Gaussian
curvature (the tips where a flattening is most distorted) and any vertices the
caller asks for, along shortest paths: an approximate Steiner tree built from
the minimum spanning tree of their metric closure.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra, minimum_spanning_tree

from spherical import errors
from spherical.mesh.topology import boundary_edges, edge_loops, unique_edges
from spherical.mesh.validate import check_arrays, check_indices, check_values, prepare

from .cut import cut

__all__ = ["cut_to_disk", "angle_defect", "seam_length"]


def angle_defect(V, F):
    """Discrete Gaussian curvature: ``2 pi`` minus the angles at each vertex.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array

    Returns
    -------
    K : (n,) numpy float64 array
        Angle defect per vertex (integrated Gaussian curvature); on a closed
        surface ``K.sum() == 2 pi chi``.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`: shape, dtype,
        index range, NaN).
    """
    # by hand: igl.gaussian_curvature gives these sums to 4e-15 and is 1.8
    # times faster, but the seam ranks them and its last bits change the seam,
    # for 0.1 s of a cut that takes seconds
    V, F = check_arrays(V, F)
    ang = np.empty(F.shape)
    for c in range(3):  # three corners, vectorised over faces
        p = V[F[:, c]]
        e1 = V[F[:, (c + 1) % 3]] - p
        e2 = V[F[:, (c + 2) % 3]] - p
        cr = np.linalg.norm(np.cross(e1, e2), axis=1)
        ang[:, c] = np.arctan2(cr, np.einsum("ij,ij->i", e1, e2))
    K = np.full(len(V), 2.0 * np.pi)
    np.subtract.at(K, F.ravel(), ang.ravel())
    return K


def seam_length(V, edges):
    """Total 3D length of a set of edges ``(k, 2)`` of vertices ``V``.

    Raises
    ------
    MeshError
        ``V`` is not (n, 3) finite numbers or ``edges`` not (k, 2) indices
        into it.
    """
    V = check_values(V, (None, 3), name="V")
    if np.size(edges) == 0:
        return 0.0
    E = check_indices(edges, len(V), (None, 2), name="edges")
    return float(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).sum())


def _pick_extremes(K_region, D_from, k, min_dist):
    """Greedy: the highest regional curvature, then the next one far enough."""
    chosen = []
    free = np.ones(len(K_region), dtype=bool)
    order = np.argsort(-K_region, kind="stable")
    for v in order:  # k is small; stop as soon as k are chosen
        if len(chosen) == k:
            break
        if not free[v] or K_region[v] <= 0:
            continue
        chosen.append(int(v))
        d = dijkstra(D_from, indices=int(v), limit=min_dist)
        free &= ~np.isfinite(d)
    return chosen


def cut_to_disk(V, F=None, *, through=None, n_points=6, spread=0.15):
    """Cut a closed genus-0 mesh along a tree of edges into a topological disc.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
        Vertex positions of a closed, manifold, connected genus-0 mesh; or
        the mesh already validated (:func:`spherical.mesh.validate.prepare`),
        which is not checked again.
    F : (m, 3) array_like of int, optional
        Triangles; None when ``V`` is a ``MeshCheck`` (or any mesh form
        :func:`spherical.mesh.validate.prepare` reads).
    through : array_like of int, optional
        Vertices the seam must visit (e.g. landmarks, or places where a seam is
        acceptable).  Added to the curvature points.
    n_points : int, default: 6
        How many high-curvature vertices the seam joins (fewer when the mesh has
        fewer well-separated curvature peaks; 0 to use only ``through``).
    spread : float, default: 0.15
        Two curvature points are at least ``spread`` times the bounding-box
        diagonal apart (geodesic along edges).

    Returns
    -------
    cut : Cut
        The cut mesh: one boundary loop, Euler characteristic 1.
        ``cut.info`` holds ``terminals`` (the vertices joined),
        ``seam_length`` (sum of the 3D lengths of the cut edges),
        ``edge_length_sum`` (of all mesh edges) and ``relative_seam_length``.

    Raises
    ------
    MeshError
        The mesh is not a closed genus-0 manifold (see
        :func:`spherical.mesh.validate.validate_mesh`), ``F`` is given with a
        ``MeshCheck``, or ``through`` holds indices outside ``0 .. n-1``.
    MethodError
        The result is not a disc (a bug: reported, never returned).

    Notes
    -----
    Seams through the high-curvature tips, kept short with a spanning tree, are
    the seam layout of Sheffer and Hart [1]_ (the "spanning tree seams" idea
    [2]_).  Curvature is the angle defect, summed over each vertex's 2-ring to
    find regional peaks.  The tree is the minimum spanning tree of the
    shortest-path distances between the chosen vertices, expanded into mesh
    paths, re-spanned and pruned of non-chosen leaves (the Steiner tree
    heuristic of Kou, Markowsky and Berman [3]_).

    .. [1] A. Sheffer and J. C. Hart, "Seamster: inconspicuous low-distortion
       texture seam layout", IEEE Visualization 2002.
    .. [2] A. Sheffer, "Spanning tree seams for reducing parameterization
       distortion of triangulated surfaces", Shape Modeling International
       2002.
    .. [3] L. Kou, G. Markowsky and L. Berman, "A fast algorithm for Steiner
       trees", Acta Informatica 15, 1981.

    Examples
    --------
    >>> import trimesh
    >>> from spherical.mesh.topology import unique_edges
    >>> m = trimesh.creation.icosphere(2)
    >>> c = cut_to_disk(m.vertices, m.faces)
    >>> len(c.V) - len(unique_edges(c.F)[0]) + len(c.F)  # Euler characteristic
    1
    """
    check = prepare(V, F)
    V, F = check.V, check.F
    n = len(V)
    E, _, _ = unique_edges(F, n_vertices=n)
    L = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    G = sp.coo_matrix((L, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    G = (G + G.T).tocsr()

    terminals = []
    if through is not None:
        t = np.atleast_1d(np.asarray(through))
        if t.size and (t.dtype.kind not in "iu" or t.min() < 0 or t.max() >= n):
            raise errors.MeshError(
                f"through must hold vertex indices in 0..{n - 1}, found "
                f"{t.ravel()[:5].tolist()}"
            )
        terminals = [int(x) for x in dict.fromkeys(t.ravel().tolist())]

    if n_points > 0:
        K = angle_defect(V, F)
        A = sp.coo_matrix(
            (np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n)
        ).tocsr()
        A = A + A.T + sp.identity(n, format="csr")
        K_region = A @ (A @ K)  # sum over the 2-ring (with multiplicity)
        extremes = _pick_extremes(
            K_region, G, n_points, spread * check.bbox_diagonal
        )
        terminals += [v for v in extremes if v not in terminals]

    if len(terminals) < 2:
        # a single vertex is no cut: add the vertex farthest from it
        start = terminals[0] if terminals else 0
        d = dijkstra(G, indices=start)
        far = int(np.argmax(d))
        terminals = [start, far] if far != start else [start, int(E[0, 1])]
    T = np.asarray(terminals, dtype=np.int64)

    # metric closure of the terminals, its MST, expanded into mesh paths
    D, pred = dijkstra(G, indices=T, return_predecessors=True)
    closure = D[:, T]
    # distinct vertices are at positive distance, so no closure entry is a
    # missing (zero) edge
    mst = minimum_spanning_tree(sp.csr_matrix(np.triu(closure, 1))).tocoo()
    path_edges = []
    for i, j in zip(mst.row, mst.col):  # k - 1 paths, each walked back
        v = T[j]
        while v != T[i]:
            p = pred[i, v]
            path_edges.append((min(p, v), max(p, v)))
            v = p
    PE = np.unique(np.asarray(path_edges, dtype=np.int64).reshape(-1, 2), axis=0)
    # the union of paths may hold cycles: span it again, then prune leaves
    w = np.linalg.norm(V[PE[:, 0]] - V[PE[:, 1]], axis=1)
    sub = sp.coo_matrix((w, (PE[:, 0], PE[:, 1])), shape=(n, n)).tocsr()
    st = minimum_spanning_tree(sub + sub.T).tocoo()
    tree = np.stack([st.row, st.col], axis=1).astype(np.int64)
    is_term = np.zeros(n, dtype=bool)
    is_term[T] = True
    while len(tree) > 1:
        deg = np.bincount(tree.ravel(), minlength=n)
        leaf = (deg == 1) & ~is_term
        drop = leaf[tree[:, 0]] | leaf[tree[:, 1]]
        if not drop.any():
            break
        tree = tree[~drop]
    tree = np.sort(tree, axis=1)

    result = cut(V, F, tree)
    B = boundary_edges(result.F, n_vertices=len(result.V))
    nb = len(B)
    loops = edge_loops(B, len(result.V))
    chi = len(result.V) - (3 * len(result.F) + nb) // 2 + len(result.F)
    if len(loops) != 1 or chi != 1:
        raise errors.MethodError(
            f"cut_to_disk: seam tree of {len(tree)} edges gave {len(loops)} "
            f"boundary loops and Euler characteristic {chi}, expected 1 and 1"
        )
    total = float(L.sum())
    sl = seam_length(V, tree)
    result.info.update(
        terminals=T,
        seam_length=sl,
        edge_length_sum=total,
        relative_seam_length=sl / total,
    )
    return result
