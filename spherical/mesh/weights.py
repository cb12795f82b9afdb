"""Edge weights of disc and sphere maps, as sparse (n, n) matrices.

Every function returns ``W`` with ``W[i, j] > 0`` (or any sign, for the
cotangent weights) exactly on the mesh edges and a zero diagonal; a
convex-combination map puts each free vertex at ``sum_j W[i, j] x_j /
sum_j W[i, j]``, i.e. solves ``laplacian(W) x = 0`` on the free rows.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import errors
from .geometry import cross, norms
from .validate import MeshCheck

__all__ = [
    "WEIGHTS",
    "edge_weights",
    "halfedge_cotangents",
    "uniform_weights",
    "cotangent_weights",
    "clamped_cotangent_weights",
    "mean_value_weights",
    "laplacian",
]


def _faces(F, n=None):
    Fa = np.asarray(F)
    if Fa.dtype.kind not in "iu" or Fa.dtype == bool or Fa.ndim != 2 or Fa.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"F must be an (m, 3) integer array, found shape {Fa.shape} dtype {Fa.dtype}"
        )
    if Fa.shape[0] == 0:
        raise errors.EmptyMeshError("F has no faces")
    Fc = np.asarray(Fa, dtype=np.int64)
    hi = n if n is not None else None
    bad = (Fc < 0).any(axis=1)
    if hi is not None:
        bad |= (Fc >= hi).any(axis=1)
    bad = np.flatnonzero(bad)
    if len(bad):
        raise errors.FaceIndexError(
            f"face index out of range: {len(bad)} faces refer to vertices outside "
            f"0..{(hi - 1) if hi is not None else 'n-1'}, first at face {int(bad[0])} "
            f"= {Fc[bad[0]].tolist()}",
            indices=bad[:5],
        )
    return Fc


def _vertices(V):
    Va = np.asarray(V)
    if Va.dtype.kind not in "fiu" or Va.ndim != 2 or Va.shape[1] not in (2, 3):
        raise errors.ArrayShapeError(
            f"V must be an (n, 3) float array, found shape {Va.shape} dtype {Va.dtype}"
        )
    V = np.asarray(Va, dtype=np.float64)
    if V.shape[1] == 2:
        V = np.concatenate([V, np.zeros((len(V), 1))], axis=1)
    if not np.isfinite(V).all():
        raise errors.NonFiniteError("V has NaN or infinite coordinates")
    return V


def _assemble(I, J, w, n, *, keep_zeros=False):
    off = I != J
    if not off.all():
        I, J, w = I[off], J[off], w[off]
    W = sp.csr_matrix((w, (I, J)), shape=(n, n))  # duplicates are summed
    if not keep_zeros:
        W.eliminate_zeros()
    return W


def _assemble_symmetric(a, b, w, n, *, keep_zeros=False):
    """Symmetric matrix with ``w`` added at ``(a, b)`` and at ``(b, a)``.

    The upper triangle is assembled (duplicates summed), then mirrored: half
    the entries of assembling both triangles at once.  The mirror is an
    assembly of the upper entries and their transposes, not ``U + U.T``:
    sparse addition drops entries that sum to zero, which ``keep_zeros``
    must keep (an edge whose two opposite angles are right angles)."""
    off = a != b
    if not off.all():
        a, b, w = a[off], b[off], w[off]
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    U = sp.coo_matrix((w, (lo, hi)), shape=(n, n)).tocsr()
    U.sum_duplicates()
    C = U.tocoo()
    W = sp.csr_matrix((np.concatenate([C.data, C.data]),
                       (np.concatenate([C.row, C.col]), np.concatenate([C.col, C.row]))),
                      shape=(n, n))
    W.sum_duplicates()  # none left: this only sorts each row
    if not keep_zeros:
        W.eliminate_zeros()
    return W


def uniform_weights(F, n):
    """Uniform (Tutte) weights: 1 on every edge.

    Parameters
    ----------
    F : (m, 3) array_like of int
        Faces.
    n : int
        Number of vertices.

    Returns
    -------
    W : (n, n) scipy.sparse.csr_matrix of float64
        Symmetric, ``W[i, j] = 1`` for every edge (i, j), zero diagonal.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError
        ``F`` is not an (m, 3) integer array with indices in ``0 .. n-1``.

    Notes
    -----
    Tutte, "How to draw a graph", Proc. London Math. Soc. 1963.

    Examples
    --------
    >>> import numpy as np
    >>> uniform_weights(np.array([[0, 1, 2]]), 3).toarray().tolist()
    [[0.0, 1.0, 1.0], [1.0, 0.0, 1.0], [1.0, 1.0, 0.0]]
    """
    F = _faces(F, int(n))
    I = np.concatenate([F[:, 0], F[:, 1], F[:, 2], F[:, 1], F[:, 2], F[:, 0]])
    J = np.concatenate([F[:, 1], F[:, 2], F[:, 0], F[:, 0], F[:, 1], F[:, 2]])
    W = sp.csr_matrix((np.ones(len(I)), (I, J)), shape=(int(n), int(n)))
    W.data[:] = 1.0  # an interior edge appears twice, a boundary edge once
    W.setdiag(0.0)
    W.eliminate_zeros()
    return W


def _corner_geometry(V, F):
    """Edge vectors and angles per corner: corner c of face f sits at F[f, c]."""
    P = [V[F[:, c]] for c in range(3)]
    # for corner c: edges to the next (c+1) and previous (c+2) vertex
    e_next = [P[(c + 1) % 3] - P[c] for c in range(3)]
    e_prev = [P[(c + 2) % 3] - P[c] for c in range(3)]
    return P, e_next, e_prev


def cotangent_weights(V, F):
    """Cotangent (discrete harmonic) weights.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Faces.

    Returns
    -------
    W : (n, n) scipy.sparse.csr_matrix of float64
        Symmetric, ``W[i, j] = (cot alpha_ij + cot beta_ij) / 2`` with the two
        angles opposite edge (i, j) (one on a boundary edge); zero diagonal.
        Entries may be negative (obtuse angles), so a map with these weights
        may fold.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad arrays.
    DegenerateFaceError
        A face has zero area (its cotangents are infinite).

    Notes
    -----
    Pinkall and Polthier, "Computing discrete minimal surfaces and their
    conjugates", Experimental Mathematics 1993.  ``laplacian(W)`` equals minus
    ``igl.cotmatrix(V, F)``.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> np.round(cotangent_weights(V, np.array([[0, 1, 2]])).toarray(), 6).tolist()
    [[0.0, 0.5, 0.5], [0.5, 0.0, 0.0], [0.5, 0.0, 0.0]]
    """
    return _cotangent(V, F)


def _cotangent(V, F, *, keep_zeros=False):
    V = _vertices(V)
    F = _faces(F, len(V))
    ch, cr = halfedge_cotangents(V, F)
    _require_area(cr)
    # each half-edge's cotangent at (tail, head); assembly sums the two sides
    return _assemble_symmetric(F.ravel(), F[:, [1, 2, 0]].ravel(), ch, len(V),
                               keep_zeros=keep_zeros)


def _require_area(cr):
    """Raise DegenerateFaceError for faces of zero doubled area ``cr``."""
    bad = np.flatnonzero(~(cr > 0.0))
    if len(bad):
        raise errors.DegenerateFaceError(
            f"cotangent weights: {len(bad)} faces have zero area, first at face "
            f"{int(bad[0])}; remove or collapse them",
            indices=bad[:5],
        )


def _clamp(W, floor):
    """Raise every entry of ``W`` to ``floor`` times the median positive one
    (in place; ``W`` is returned)."""
    pos = W.data[W.data > 0]
    ref = float(np.median(pos)) if len(pos) else 1.0
    np.maximum(W.data, float(floor) * ref, out=W.data)
    return W


def clamped_cotangent_weights(V, F=None, *, floor=1e-2):
    """Cotangent weights with the negative and tiny ones raised to a floor.

    Parameters
    ----------
    V : (n, 3) array_like of float or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None and the
        weights are gathered from the half-edges its validation grouped, with
        no sparse assembly: the same numbers).
    F : (m, 3) array_like of int
        Faces.
    floor : float, default: 1e-2
        Every weight is at least ``floor`` times the median cotangent weight.

    Returns
    -------
    W : (n, n) scipy.sparse.csr_matrix of float64
        Symmetric and positive on every edge, so a convex-combination map
        with these weights is an embedding (Tutte's theorem needs positive
        weights only), and the interior system is symmetric positive
        definite: one sparse Cholesky factorisation solves it.  Where the
        cotangent weights are positive (no obtuse pair of opposite angles)
        the map is the discrete harmonic one, so it is nearly conformal on
        well-shaped meshes.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad arrays.
    DegenerateFaceError
        A face has zero area.
    MeshError
        ``floor`` is not a positive number.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [3, 3, 0]])
    >>> W = clamped_cotangent_weights(V, np.array([[0, 1, 2], [1, 3, 2]]))
    >>> bool((W.data > 0).all())
    True
    """
    if not isinstance(floor, (int, float, np.floating)) or not floor > 0:
        raise errors.MeshError(f"floor must be a positive number, found {floor!r}")
    check = _prepared(V, F)
    if check is not None:
        if check.halfedges is not None:
            # each entry is the sum over the edge's two half-edges, gathered
            # into the pattern the validation already sorted
            ch, cr = halfedge_cotangents(check.V, check.F, check.double_areas)
            _require_area(cr)
            W = check.halfedges.matrix(ch)
            W.data += ch[check.halfedges.twin[check.halfedges.slot]]
            W.has_sorted_indices = True
            return _clamp(W, floor)
        V, F = check.V, check.F
    # every edge keeps its entry, even where the cotangents cancel exactly
    return _clamp(_cotangent(V, F, keep_zeros=True), floor)


def _prepared(V, F):
    """The MeshCheck passed as ``V`` (with ``F`` None), else None."""
    if isinstance(V, MeshCheck):
        if F is not None:
            raise errors.ArrayShapeError(
                "a MeshCheck already holds its faces: pass it alone, without F")
        return V
    if F is None:
        raise errors.ArrayShapeError("F is missing: pass V and F, or a MeshCheck")
    return None


def halfedge_cotangents(V, F, double_areas=None):
    """Half the cotangent of the corner opposite each half-edge.

    A building block on checked arrays (no input checks): half-edge
    ``h = 3 f + c`` runs from ``F[f, c]`` to ``F[f, (c + 1) % 3]``, opposite
    the corner ``(c + 2) % 3``.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    double_areas : (m,) numpy float64 array, optional
        Twice each face's area, when known.

    Returns
    -------
    half_cot : (3 m,) numpy float64 array
        ``cot / 2`` per half-edge (NaN on a face of zero area).
    double_areas : (m,) numpy float64 array
        Twice each face's area (the argument, or computed).
    """
    cr = double_areas
    P0, P1, P2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    u, v, w = P1 - P0, P2 - P1, P0 - P2  # the edges opposite corners 2, 0, 1
    if cr is None:
        cr = norms(cross(u, w))
    half = -0.5 / np.where(cr > 0, cr, np.nan)
    out = np.empty((len(F), 3))
    out[:, 0] = np.einsum("ij,ij->i", v, w) * half  # corner 2, opposite u
    out[:, 1] = np.einsum("ij,ij->i", w, u) * half  # corner 0, opposite v
    out[:, 2] = np.einsum("ij,ij->i", u, v) * half  # corner 1, opposite w
    return out.ravel(), cr


def mean_value_weights(V, F):
    """Mean-value weights (Floater 2003): positive on every mesh.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Faces.

    Returns
    -------
    W : (n, n) scipy.sparse.csr_matrix of float64
        Not symmetric: ``W[i, j] = (tan(a/2) + tan(b/2)) / |v_i - v_j|`` with
        ``a``, ``b`` the angles at ``v_i`` of the (one or two) faces on edge
        (i, j).  Every edge entry is positive, the diagonal is zero.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        Bad arrays.
    DegenerateFaceError
        A face has a zero-length edge or a straight angle (zero area), where
        the weight is undefined.

    Notes
    -----
    M. S. Floater, "Mean value coordinates", Computer Aided Geometric Design
    20(1), 2003.  Computed per corner: the angle ``a`` at ``v_i`` between the
    edges ``e1``, ``e2`` gives ``tan(a/2) = |e1 x e2| / (|e1| |e2| + e1 . e2)``,
    which stays accurate for small angles.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> W = mean_value_weights(V, np.array([[0, 1, 2]]))
    >>> round(float(W[1, 0]), 6), bool((W.data > 0).all())  # tan(22.5 deg) / 1
    (0.414214, True)
    """
    V = _vertices(V)
    F = _faces(F, len(V))
    n = len(V)
    P, e_next, e_prev = _corner_geometry(V, F)
    I, J, w = [], [], []
    for c in range(3):
        l1 = np.linalg.norm(e_next[c], axis=1)
        l2 = np.linalg.norm(e_prev[c], axis=1)
        cr = np.linalg.norm(np.cross(e_next[c], e_prev[c]), axis=1)
        den = l1 * l2 + np.einsum("ij,ij->i", e_next[c], e_prev[c])
        bad = np.flatnonzero((l1 <= 0) | (l2 <= 0) | (cr <= 0) | (den <= 0))
        if len(bad):
            raise errors.DegenerateFaceError(
                f"mean-value weights: {len(bad)} faces are degenerate (zero-length "
                f"edge or zero area), first at face {int(bad[0])}; remove them",
                indices=bad[:5],
            )
        t = cr / den
        i = F[:, c]
        I += [i, i]
        J += [F[:, (c + 1) % 3], F[:, (c + 2) % 3]]
        w += [t / l1, t / l2]
    return _assemble(np.concatenate(I), np.concatenate(J), np.concatenate(w), n)


def laplacian(W):
    """Graph Laplacian ``L = D - W`` of a weight matrix, ``D = diag(W 1)``.

    Parameters
    ----------
    W : (n, n) scipy.sparse matrix
        Edge weights (zero diagonal).

    Returns
    -------
    L : (n, n) scipy.sparse.csr_matrix of float64
        Rows sum to zero; positive semi-definite when ``W`` is symmetric and
        non-negative.

    Raises
    ------
    ArrayShapeError
        ``W`` is not a square sparse matrix.

    Examples
    --------
    >>> import numpy as np
    >>> L = laplacian(uniform_weights(np.array([[0, 1, 2]]), 3))
    >>> L.toarray().sum(axis=1).tolist()
    [0.0, 0.0, 0.0]
    """
    if not sp.issparse(W) or W.ndim != 2 or W.shape[0] != W.shape[1]:
        raise errors.ArrayShapeError(
            f"W must be a square scipy.sparse matrix, found {type(W).__name__} "
            f"with shape {getattr(W, 'shape', None)}"
        )
    W = sp.csr_matrix(W, dtype=np.float64)
    w_ii = W.diagonal()
    d = np.asarray(W.sum(axis=1)).ravel() - w_ii
    if np.any(w_ii):
        L = sp.diags(d) - W
        L.setdiag(d)
        return sp.csr_matrix(L)
    return sp.csr_matrix(sp.diags(d) - W)


#: The edge weights :func:`edge_weights` knows.
WEIGHTS = ("mean_value", "uniform", "cotangent", "clamped_cotangent")


def edge_weights(V, F=None, *, kind="mean_value"):
    """The edge weights called ``kind``.

    Parameters
    ----------
    V : (n, 3) array_like of float or MeshCheck
        Vertex positions, or a validated mesh (with ``F`` None), whose
        half-edges and areas the clamped cotangent weights reuse.
    F : (m, 3) array_like of int, optional
        Faces (the weights are the same for ``F`` and ``F[:, ::-1]``).
    kind : {"mean_value", "uniform", "cotangent", "clamped_cotangent"}
        See :func:`mean_value_weights`, :func:`uniform_weights`,
        :func:`cotangent_weights` and :func:`clamped_cotangent_weights`.

    Returns
    -------
    W : (n, n) scipy.sparse.csr_matrix of float64

    Raises
    ------
    MeshError
        Unknown ``kind`` (the message lists the known ones), or bad arrays.
    """
    if kind not in WEIGHTS:
        raise errors.MeshError(
            f"unknown weights {kind!r}: choose one of {', '.join(WEIGHTS)}")
    if kind == "clamped_cotangent":
        return clamped_cotangent_weights(V, F)
    check = _prepared(V, F)
    if check is not None:
        V, F = check.V, check.F
    if kind == "mean_value":
        return mean_value_weights(V, F)
    if kind == "uniform":
        return uniform_weights(F, len(V))
    return cotangent_weights(V, F)
