"""Pull points on the sphere back to the surface through a spherical map."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from spherical.mesh.errors import ArrayShapeError, NonFiniteError
from spherical.mesh.validate import check_arrays

__all__ = ["PullBack", "pull_back", "interpolate"]


@dataclass
class PullBack:
    """Points on the mesh found through a spherical map.

    Attributes
    ----------
    points : (q, 3) numpy float64 array
        The 3D points on the mesh.
    face : (q,) numpy int64 array
        The face of the map containing each query.
    bary : (q, 3) numpy float64 array
        Barycentric coordinates in that face (non-negative, sum 1).
    attributes : dict of str -> numpy array
        Every per-vertex attribute passed in, interpolated the same way.
    """

    points: np.ndarray
    face: np.ndarray
    bary: np.ndarray
    attributes: dict


def interpolate(values, F, face, bary):
    """Interpolate per-vertex values at barycentric points.

    Parameters
    ----------
    values : (n,) or (n, k) array_like
        Per-vertex values (scalars, colours, normals, positions).
    F : (m, 3) numpy int array
        Faces.
    face : (q,) numpy int array
        Face of each point.
    bary : (q, 3) numpy float array
        Barycentric coordinates of each point.

    Returns
    -------
    (q,) or (q, k) numpy float64 array
    """
    values = np.asarray(values, dtype=np.float64)
    corners = F[face]  # (q, 3)
    if values.ndim == 1:
        return np.einsum("qc,qc->q", values[corners], bary)
    return np.einsum("qck,qc->qk", values[corners], bary)


def pull_back(V, F, S, Q, *, attributes=None, locator=None, orientation=1):
    """Pull points on the unit sphere back to the mesh through the map ``S``.

    Each query is located in the spherical triangulation ``(S, F)`` (face and
    barycentric coordinates on the chordal triangle through the ray from the
    centre) and the same barycentric coordinates are applied to the 3D
    triangle.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Mesh vertices.
    F : (m, 3) array_like of int
        Faces.
    S : (n, 3) array_like of float
        A bijective spherical map of ``(V, F)``.
    Q : (q, 3) array_like of float
        Points on (or directions towards) the sphere.
    attributes : dict of str -> (n, ...) array_like, optional
        Per-vertex attributes to interpolate at the same points.
    locator : spherical.sphere.locate.SphereLocator, optional
        A locator already built for ``(S, F)``, to reuse across calls.
    orientation : int, default: 1
        +1 when ``F`` is wound outward, -1 when inward.

    Returns
    -------
    PullBack

    Examples
    --------
    >>> import numpy as np
    >>> from spherical import icosphere
    >>> V, F = icosphere(2)
    >>> pb = pull_back(2.0 * V, F, V, V)   # the vertices themselves
    >>> bool(np.allclose(pb.points, 2.0 * V))
    True
    """
    from spherical.sphere.locate import SphereLocator

    V, F = check_arrays(V, F)
    S = np.asarray(S, dtype=np.float64)
    if S.shape != V.shape:
        raise ArrayShapeError(
            f"S must have the shape of V {V.shape}, found {S.shape}"
        )
    Q = np.asarray(Q, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[1] != 3:
        raise ArrayShapeError(f"Q must have shape (q, 3), found {Q.shape}")
    if not np.isfinite(Q).all():
        bad = np.flatnonzero(~np.isfinite(Q).all(axis=1))
        raise NonFiniteError(
            f"{len(bad)} query points are not finite, first at {int(bad[0])}"
        )
    attributes = _check_attributes(attributes, len(V))
    if locator is None:
        locator = SphereLocator(S, F, orientation=orientation)
    face, bary = locator.locate(Q)
    points = interpolate(V, F, face, bary)
    out = {name: interpolate(val, F, face, bary) for name, val in attributes.items()}
    return PullBack(points=points, face=face, bary=bary, attributes=out)


def _check_attributes(attributes, n):
    """A dict copy of per-vertex ``attributes``, each with ``n`` rows."""
    attributes = {} if attributes is None else dict(attributes)
    for name, val in attributes.items():
        if len(np.asarray(val)) != n:
            raise ArrayShapeError(
                f"attribute {name!r} has {len(np.asarray(val))} rows, "
                f"expected one per vertex ({n})"
            )
    return attributes
