"""Delaunay triangulation of points on the sphere: their convex hull."""

from __future__ import annotations

import numpy as np
from scipy.spatial import ConvexHull, QhullError

from spherical.mesh.errors import SHOW, ArrayShapeError, MeshError, first_indices
from spherical.mesh.validate import check_values

__all__ = ["spherical_delaunay"]


def spherical_delaunay(P):
    """Triangulate points on the unit sphere by their convex hull.

    The convex hull of points on a sphere is their spherical Delaunay
    triangulation.  Faces are wound counter-clockwise seen from outside.
    When the points lie in one open hemisphere the origin is outside the hull
    and the hull has a flat 'lid' that is not part of the sphere's
    triangulation; the lid is found with an extra point opposite the points'
    mean direction and dropped, so the result is an open disc.

    Parameters
    ----------
    P : (n, 3) array_like of float
        Points on the unit sphere (normalised here), at least 4, all distinct.

    Returns
    -------
    F : (m, 3) numpy int64 array
        Triangles over the indices of ``P``.  Closed (``2n - 4`` faces) when
        the points surround the origin, an open disc otherwise.

    Raises
    ------
    MeshError
        Fewer than 4 points, or all points on one great circle.

    Examples
    --------
    >>> from remesh.sample_sphere import fibonacci_sphere
    >>> F = spherical_delaunay(fibonacci_sphere(50))
    >>> F.shape
    (96, 3)
    """
    P = check_values(P, (None, 3), name="P", what="point")
    if len(P) < 4:
        raise ArrayShapeError(
            f"need at least 4 points of shape (n, 3), found {P.shape}")
    r = np.linalg.norm(P, axis=1)
    zero = np.flatnonzero(~(r > 0))
    if len(zero):
        raise MeshError(f"{len(zero)} points are the origin, first at rows "
                        f"{first_indices(zero)}: they have no direction on the "
                        "sphere", indices=zero[:SHOW])
    P = P / r[:, None]
    try:
        hull = ConvexHull(P)
    except QhullError as exc:
        raise MeshError(
            "cannot triangulate the points on the sphere: they lie on one "
            f"great circle or coincide ({str(exc).splitlines()[0]})"
        ) from exc
    # is the origin strictly inside the hull?
    inside = bool(np.all(hull.equations[:, 3] < -1e-12))
    if inside:
        F = hull.simplices.astype(np.int64)
    else:
        mean = P.mean(axis=0)
        norm = np.linalg.norm(mean)
        if norm < 1e-12:
            raise MeshError(
                "cannot triangulate the points on the sphere: they lie on a "
                "great circle"
            )
        extra = -mean / norm
        hull = ConvexHull(np.vstack([P, extra]))
        F = hull.simplices.astype(np.int64)
        F = F[(F < len(P)).all(axis=1)]
    # orient outward: the normal of each face must point away from the origin
    a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    F = np.where((det < 0)[:, None], F[:, ::-1], F)
    return np.ascontiguousarray(F)
