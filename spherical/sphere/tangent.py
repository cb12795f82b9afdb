"""Tangent frames of points on the unit sphere."""

from __future__ import annotations

import numpy as np

from ..mesh.geometry import cross

__all__ = ["tangent_basis"]


def tangent_basis(X):
    """Two unit tangent vectors at each point, orthogonal to each other.

    Parameters
    ----------
    X : (n, 3) numpy float64 array
        Unit vectors.

    Returns
    -------
    t1, t2 : (n, 3) numpy float64 arrays
        ``t1`` is ``X x e`` normalised, with ``e`` the first coordinate axis
        (the second where ``X`` is within 25 degrees of the first), and
        ``t2 = X x t1``; ``(t1, t2, X)`` is a right-handed orthonormal frame.
    """
    helper = np.zeros_like(X)
    use_x = np.abs(X[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    t1 = cross(X, helper)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    return t1, cross(X, t1)
