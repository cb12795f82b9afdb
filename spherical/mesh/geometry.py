"""Row-wise vector kernels for the hot paths, and per-vertex masses.

``np.cross`` on (m, 3) arrays moves its operands around before multiplying
and costs about three times the six products written out (88 ms against
28 ms for 954k rows here); the results are the same bits (the same
``a1 b2 - a2 b1`` in the same order).  ``np.linalg.norm(x, axis=1)`` is
likewise twice the cost of the square root of the row-wise dot product.
"""

from __future__ import annotations

import numpy as np

from . import errors

__all__ = ["cross", "unit_rows", "bbox_diagonal", "norms", "face_normals",
           "double_areas", "igl_arrays", "vertex_masses", "vertex_areas", "distinct_rows"]


def distinct_rows(P):
    """The distinct rows of ``P``, numbered in the order they first appear.

    Parameters
    ----------
    P : (n, d) numpy array
        Compared bit for bit (``-0.0`` and ``0.0`` differ: add ``0.0`` first
        to make them one).

    Returns
    -------
    first : (k,) numpy int64 array
        The row where each distinct value first appears, in increasing order.
    number : (n,) numpy int64 array
        The number (into ``first``) of each row's value, so
        ``P[first[number]] == P``.
    """
    _, first, inverse = np.unique(P, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return first[order], rank[inverse.ravel()]


def cross(u, w):
    """Row-wise cross product of two (k, 3) arrays."""
    out = np.empty(np.broadcast_shapes(u.shape, w.shape))
    out[:, 0] = u[:, 1] * w[:, 2] - u[:, 2] * w[:, 1]
    out[:, 1] = u[:, 2] * w[:, 0] - u[:, 0] * w[:, 2]
    out[:, 2] = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    return out


def unit_rows(x):
    """Each vector along the last axis of ``x`` divided by its length."""
    return x / np.linalg.norm(x, axis=-1)[..., None]


def bbox_diagonal(V):
    """Length of the diagonal of the bounding box of the points ``V``."""
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def norms(x):
    """Euclidean norm of each row of a (k, d) array."""
    return np.sqrt(np.einsum("ij,ij->i", x, x))


def face_normals(V, F):
    """``(b - a) x (c - a)`` for each face ``(a, b, c)``: not normalised,
    twice the area long."""
    a = V[F[:, 0]]
    return cross(V[F[:, 1]] - a, V[F[:, 2]] - a)


def double_areas(V, F):
    """Twice the area of each face: ``igl.doublearea``.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
        Indices in ``0 .. n-1`` (checked: libigl would crash on others).

    Returns
    -------
    (m,) numpy float64 array
        ``|(b - a) x (c - a)|`` per face (equal, to rounding, to the norms of
        :func:`face_normals`, and 15 times faster: 3 ms against 45 ms for
        328k faces).

    Raises
    ------
    FaceIndexError
        A face index outside ``0 .. n-1``.
    """
    import igl

    V, F = igl_arrays(V, F)
    if not len(F):
        return np.zeros(0)
    return np.asarray(igl.doublearea(V, F), dtype=np.float64).ravel()


def igl_arrays(V, F):
    """``V`` and ``F`` as libigl takes them, the face indices checked.

    libigl 2.6 crashes the interpreter on an out-of-range face index and
    reads a wrong dtype as garbage: this gives C-contiguous float64 ``(n,
    3)`` and int64 ``(m, 3)`` arrays (copies only when needed) and checks
    the indices, at a fraction of the cost of full validation.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int

    Returns
    -------
    V, F : numpy arrays

    Raises
    ------
    ArrayShapeError
        ``V`` or ``F`` is not (k, 3).
    FaceIndexError
        A face index outside ``0 .. n-1``.
    """
    V = np.ascontiguousarray(V, dtype=np.float64)
    F = np.ascontiguousarray(F, dtype=np.int64)
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"V must be (n, 3) and F (m, 3), found {V.shape} and {F.shape}")
    if len(F) and (F.min() < 0 or F.max() >= len(V)):
        raise errors.FaceIndexError(
            f"face indices must be in 0..{len(V) - 1}, found {int(F.min())} to "
            f"{int(F.max())}")
    return V, F


def vertex_masses(F, n, weights=None):
    """Per-vertex masses from per-face masses (a third to each corner).

    Parameters
    ----------
    F : (m, 3) numpy int64 array
        Faces, indices below ``n``.
    n : int
        Number of vertices.
    weights : (m,) or (n,) array_like of float, optional
        Masses per face (shared equally by the three corners) or, when there
        are ``n != m`` of them, per vertex (returned as they are).  Default:
        every face has mass 1.

    Returns
    -------
    masses : (n,) numpy float64 array

    Raises
    ------
    ArrayShapeError
        ``weights`` has neither ``m`` nor ``n`` entries.
    MeshError
        A weight is negative or not finite.
    """
    w = (np.ones(len(F)) if weights is None
         else np.asarray(weights, dtype=np.float64).ravel())
    if len(w) not in (len(F), n):
        raise errors.ArrayShapeError(
            f"weights must have one entry per face ({len(F)}) or per vertex ({n}), "
            f"found {len(w)}"
        )
    if not np.isfinite(w).all() or np.any(w < 0):
        raise errors.MeshError(
            "weights must be finite and non-negative: "
            f"{int(np.sum(~np.isfinite(w) | (w < 0)))} entries are not"
        )
    if len(w) == n and len(w) != len(F):
        return w
    out = np.zeros(n)
    for c in range(3):
        out += np.bincount(F[:, c], weights=w / 3.0, minlength=n)
    return out


def vertex_areas(V, F, double_areas=None):
    """A third of the area of the faces around each vertex (barycentric cells).

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    double_areas : (m,) numpy float64 array, optional
        Twice the face areas, when known (e.g.
        :attr:`spherical.mesh.validate.MeshCheck.double_areas`).

    Returns
    -------
    areas : (n,) numpy float64 array
        They sum to the surface area.
    """
    dbl = norms(face_normals(V, F)) if double_areas is None else double_areas
    return vertex_masses(F, len(V), 0.5 * np.asarray(dbl, dtype=np.float64))

