"""Row-wise vector kernels for the hot paths.

``np.cross`` on (m, 3) arrays moves its operands around before multiplying
and costs about three times the six products written out (88 ms against
28 ms for 954k rows here); the results are the same bits (the same
``a1 b2 - a2 b1`` in the same order).  ``np.linalg.norm(x, axis=1)`` is
likewise twice the cost of the square root of the row-wise dot product.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "norms", "face_normals", "double_areas"]


def cross(u, w):
    """Row-wise cross product of two (k, 3) arrays."""
    out = np.empty(np.broadcast_shapes(u.shape, w.shape))
    out[:, 0] = u[:, 1] * w[:, 2] - u[:, 2] * w[:, 1]
    out[:, 1] = u[:, 2] * w[:, 0] - u[:, 0] * w[:, 2]
    out[:, 2] = u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]
    return out


def norms(x):
    """Euclidean norm of each row of a (k, d) array."""
    return np.sqrt(np.einsum("ij,ij->i", x, x))


def face_normals(V, F):
    """``(b - a) x (c - a)`` for each face ``(a, b, c)``: not normalised,
    twice the area long."""
    a = V[F[:, 0]]
    return cross(V[F[:, 1]] - a, V[F[:, 2]] - a)


def double_areas(V, F):
    """Twice the area of each face."""
    return norms(face_normals(V, F))
