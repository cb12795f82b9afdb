"""Sample points on the unit sphere for Delaunay remeshing."""

from __future__ import annotations

import operator

import numpy as np

from spherical.mesh.errors import MeshError
from spherical.mesh.geometry import double_areas

__all__ = ["fibonacci_sphere", "random_sphere", "area_samples", "sample_faces",
           "SAMPLINGS"]

SAMPLINGS = ("fibonacci", "random", "area", "curvature")


def _count(n):
    """``n`` as an int of at least 4, or a ValueError saying what it must be."""
    try:
        if isinstance(n, bool):
            raise TypeError
        k = operator.index(n)
    except TypeError:
        raise ValueError(f"the number of points must be a whole number >= 4, got "
                         f"{n!r}") from None
    if k < 4:
        raise ValueError(f"need at least 4 points on the sphere, got {k}")
    return k


def fibonacci_sphere(n):
    """``n`` nearly uniform points on the unit sphere (a Fibonacci spiral).

    Parameters
    ----------
    n : int
        Number of points (at least 4).

    Returns
    -------
    P : (n, 3) numpy float64 array
        Unit vectors, with equal-area spacing in z and golden-angle steps in
        longitude.

    Examples
    --------
    >>> P = fibonacci_sphere(100)
    >>> P.shape, bool(abs(np.linalg.norm(P, axis=1) - 1).max() < 1e-12)
    ((100, 3), True)
    """
    n = _count(n)
    k = np.arange(n, dtype=np.float64) + 0.5
    z = 1.0 - 2.0 * k / n
    r = np.sqrt(np.maximum(0.0, 1.0 - z * z))
    phi = np.pi * (3.0 - np.sqrt(5.0)) * k
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)


def random_sphere(n, *, seed=0):
    """``n`` points uniformly distributed on the unit sphere (fixed ``seed``)."""
    n = _count(n)
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 3))
    return P / np.linalg.norm(P, axis=1)[:, None]


def area_samples(V, F, S, n, *, density=None, seed=0):
    """Points spread by area on the surface, pushed to the sphere by the map.

    Faces are chosen with probability proportional to their 3D area (times
    ``density`` when given, e.g. ``1 + |curvature|``), a uniform point is drawn
    in each chosen face, and its barycentric coordinates are applied to the
    face's sphere triangle.  The result follows the surface's area, not the
    sphere's, so regions that the map shrinks still get their share.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    S : (n, 3) numpy float64 array
        The spherical map.
    n : int
        Number of samples.
    density : (m,) array_like of float, optional
        Non-negative per-face weights multiplying the areas.
    seed : int, default: 0

    Returns
    -------
    P : (n, 3) numpy float64 array
        Unit vectors.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`), ``S`` not
        one unit vector per vertex, or ``density`` not one finite value >= 0
        per face.
    ValueError
        ``n`` is not a whole number >= 4.
    """
    from spherical.mesh.validate import check_arrays, check_sphere_points

    n = _count(n)
    V, F = check_arrays(V, F)
    S = check_sphere_points(S, n=len(V))
    faces, bary = sample_faces(V, F, n, np.random.default_rng(seed),
                               density=density)
    P = np.einsum("qc,qcj->qj", bary, S[F[faces]])
    return P / np.linalg.norm(P, axis=1)[:, None]


def sample_faces(V, F, n, rng, *, density=None):
    """``n`` points uniformly distributed by area on a surface.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    n : int
        Number of points.
    rng : numpy.random.Generator
    density : (m,) array_like of float, optional
        Non-negative per-face weights multiplying the areas.

    Returns
    -------
    faces : (n,) numpy int64 array
        The face of each point, chosen with probability proportional to its
        (weighted) area.
    bary : (n, 3) numpy float64 array
        Its barycentric coordinates, uniform in the triangle.
    """
    # by hand rather than trimesh.sample.sample_surface: that is 1.2 to 2.3
    # times slower here and gives points, not faces and barycentric coordinates
    w = 0.5 * double_areas(V, F)
    if density is not None:
        from spherical.mesh.validate import check_values

        density = check_values(density, (None,), name="density")
        if density.shape != w.shape or (density < 0).any():
            raise MeshError(f"density must be one value >= 0 per face ({len(w)}), "
                            f"found shape {density.shape}"
                            + (" with negative values" if density.shape == w.shape
                               else ""))
        w = w * density
    cdf = np.cumsum(w)
    faces = np.searchsorted(cdf, rng.random(n) * cdf[-1], side="right")
    faces = np.minimum(faces, len(F) - 1)
    r1, r2 = rng.random(n), rng.random(n)
    s = np.sqrt(r1)
    bary = np.stack([1.0 - s, s * (1.0 - r2), s * r2], axis=1)
    return faces, bary
