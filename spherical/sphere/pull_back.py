"""Barycentric pull-back: points of the sphere back to the surface through a map.

A point of the unit sphere is located in the spherical triangulation ``(S, F)``
of a bijective map (a face and barycentric coordinates); the same coordinates
in the face's 3D triangle give the surface point, and any per-vertex attribute
is interpolated the same way.  Remeshing, morphing and correspondence are
built on this one core.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..mesh.errors import SHOW, ArrayShapeError, NonFiniteError, first_indices

__all__ = ["PullBack", "pull_back", "interpolate", "barycentric_sum",
           "check_attributes"]


@dataclass
class PullBack:
    """Points on a mesh found through a spherical map.

    Attributes
    ----------
    points : (q, 3) numpy float64 array
        The 3D points on the mesh.
    face : (q,) numpy int64 array
        The face of the map containing each query.
    bary : (q, 3) numpy float64 array
        Barycentric coordinates in that face (non-negative, sum 1).
    attributes : dict of str -> numpy array
        Every per-vertex attribute passed in, interpolated the same way
        (empty when none was passed).
    """

    points: np.ndarray
    face: np.ndarray
    bary: np.ndarray
    attributes: dict = field(default_factory=dict)


def interpolate(values, F, face, bary):
    """Interpolate per-vertex values at barycentric points.

    Parameters
    ----------
    values : (n,) or (n, k) array_like of float
        Per-vertex values (scalars, colours, normals, positions).
    F : (m, 3) array_like of int
        Faces.
    face : (q,) array_like of int
        Face of each point.
    bary : (q, 3) array_like of float
        Barycentric coordinates of each point in its face.

    Returns
    -------
    out : (q,) or (q, k) numpy float64 array
        ``sum_c bary[:, c] * values[F[face, c]]``.

    Raises
    ------
    MeshError
        ``values`` is not numbers, ``F`` not (m, 3) indices into it, ``face``
        not indices into ``F`` or ``bary`` not (q, 3) finite numbers.

    Examples
    --------
    >>> import numpy as np
    >>> F = np.array([[0, 1, 2]])
    >>> interpolate([0.0, 1.0, 2.0], F, [0], [[0.5, 0.25, 0.25]]).tolist()
    [0.75]
    """
    from ..mesh.validate import check_indices, check_values

    values = np.asarray(values)
    values = check_values(values, (None,) * max(values.ndim, 1), name="values",
                          finite=False, what="vertex")
    if values.ndim not in (1, 2):
        raise ArrayShapeError(
            f"values must have shape (n,) or (n, k), found {values.shape}")
    F = check_indices(F, len(values), (None, 3), name="F")
    face = check_indices(face, len(F), (None,), name="face", what="faces")
    bary = check_values(bary, (len(face), 3), name="bary")
    return barycentric_sum(values, F, face, bary)


def barycentric_sum(values, F, face, bary):
    """:func:`interpolate` without its checks, for arrays already checked.

    The repeated pull-backs inside a method (the mesh validated once at its
    entry, ``face`` and ``bary`` from a locator) call this, so that the whole
    mesh is not checked again for every batch of points.

    Parameters
    ----------
    values : (n,) or (n, k) numpy array
    F : (m, 3) numpy int array
    face : (q,) numpy int array
    bary : (q, 3) numpy float64 array

    Returns
    -------
    out : (q,) or (q, k) numpy float64 array
        ``sum_c bary[:, c] * values[F[face, c]]``.
    """
    corners = F[face]
    if values.ndim == 1:
        return np.einsum("qc,qc->q", values[corners], bary)
    return np.einsum("qck,qc->qk", values[corners], bary)


def check_attributes(attributes, n):
    """Check per-vertex attributes before interpolating them.

    Parameters
    ----------
    attributes : dict of str -> (n, ...) array_like, or None
        Per-vertex attributes.
    n : int
        Number of vertices.

    Returns
    -------
    attributes : dict
        A new dict with the same entries (empty for None).

    Raises
    ------
    ArrayShapeError
        An attribute does not have one row per vertex.
    """
    attributes = {} if attributes is None else dict(attributes)
    for name, val in attributes.items():
        rows = len(np.asarray(val))
        if rows != n:
            raise ArrayShapeError(
                f"attribute {name!r} has {rows} rows, expected one per vertex ({n})"
            )
    return attributes


def pull_back(V, F, S, Q, *, orientation=1, attributes=None, locator=None):
    """Pull points on the unit sphere back to the mesh through the map ``S``.

    Each query is located in the spherical triangulation ``(S, F)`` (face and
    barycentric coordinates on the chordal triangle the ray from the centre
    meets) and the same barycentric coordinates are applied to the 3D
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
    orientation : {1, -1}, default: 1
        +1 when ``F`` is wound outward, -1 when inward.
    attributes : dict of str -> (n, ...) array_like, optional
        Per-vertex attributes to interpolate at the same points.
    locator : spherical.sphere.locate.SphereLocator, optional
        A locator already built for ``(S, F)``, to reuse across calls.

    Returns
    -------
    PullBack
        ``points`` (q, 3), ``face``, ``bary`` and the interpolated
        ``attributes``.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`), ``S`` not
        of the shape of ``V``, ``Q`` not (q, 3) finite, an attribute without
        one row per vertex, or a locator error
        (:class:`spherical.sphere.locate.SphereLocator`).

    Notes
    -----
    The barycentric pull-back of Praun and Hoppe, "Spherical parametrization
    and remeshing", SIGGRAPH 2003.  Inputs are not modified.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical import icosphere
    >>> S, F = icosphere(2)
    >>> Q, _ = icosphere(3)
    >>> pb = pull_back(3 * S, F, S, Q)
    >>> bool(np.allclose(pb.points[: len(S)], 3 * S))  # the vertices themselves
    True
    """
    from ..mesh.validate import check_arrays
    from .locate import SphereLocator

    V, F = check_arrays(V, F)
    S = np.asarray(S, dtype=np.float64)
    if S.shape != V.shape:
        raise ArrayShapeError(
            f"S must have the shape of V {V.shape}, found {S.shape}"
        )
    Q = np.asarray(Q, dtype=np.float64)
    if Q.ndim != 2 or Q.shape[1] != 3:
        raise ArrayShapeError(f"Q must have shape (q, 3), found {Q.shape}")
    bad = np.flatnonzero(~np.isfinite(Q).all(axis=1))
    if len(bad):
        raise NonFiniteError(
            f"{len(bad)} query points are not finite, first at rows "
            f"{first_indices(bad)}",
            indices=bad[:SHOW],
        )
    attributes = check_attributes(attributes, len(V))
    if locator is None:
        locator = SphereLocator(S, F, orientation=orientation)
    face, bary = locator.locate(Q)
    points = barycentric_sum(V, F, face, bary)
    out = {name: interpolate(val, F, face, bary) for name, val in attributes.items()}
    return PullBack(points=points, face=face, bary=bary, attributes=out)
