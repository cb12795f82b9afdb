"""Latitude / longitude sphere with one vertex at each pole."""

from __future__ import annotations

import operator

import numpy as np

__all__ = ["uv_sphere"]


def _check_count(name, value, minimum, meaning):
    if isinstance(value, (bool, np.bool_)):
        raise ValueError(
            f"{name} must be an integer >= {minimum} ({meaning}), found the "
            f"boolean {value!r}"
        )
    try:
        k = operator.index(value)
    except TypeError:
        raise ValueError(
            f"{name} must be an integer >= {minimum} ({meaning}), found "
            f"{value!r} of type {type(value).__name__}"
        ) from None
    if k < minimum:
        raise ValueError(
            f"{name} must be an integer >= {minimum} ({meaning}), found {k}"
        )
    return k


def uv_sphere(rows=16, cols=32):
    """Triangulated unit sphere on a latitude / longitude grid.

    The sphere is cut by ``rows - 1`` circles of latitude, equally spaced in
    polar angle, into ``rows`` bands, and by ``cols`` meridians, equally spaced
    in longitude.  Each pole is a single vertex: the two polar bands are fans of
    ``cols`` triangles around it, every other band is ``cols`` quads each split
    into two triangles, so no face is degenerate.

    Parameters
    ----------
    rows : int, default: 16
        Number of latitude bands from pole to pole, ``rows >= 2``.
    cols : int, default: 32
        Number of longitude segments around the axis, ``cols >= 3``.

    Returns
    -------
    V : (n, 3) numpy float64 array
        Unit vectors, ``n = (rows - 1) * cols + 2``: first the north pole
        ``(0, 0, 1)``, then the rings of latitude from north to south, each
        with ``cols`` vertices at longitudes ``2 pi j / cols`` (counter-
        clockwise seen from above, starting on the +x axis), last the south
        pole ``(0, 0, -1)``.
    F : (m, 3) numpy int64 array
        Triangles, ``m = 2 * cols * (rows - 1)``, counter-clockwise seen from
        outside (outward normals): first the north fan, then the bands from
        north to south (two triangles per quad, consecutive), last the south
        fan.

    Raises
    ------
    ValueError
        ``rows`` or ``cols`` is not an integer, or ``rows < 2`` or
        ``cols < 3``.

    Notes
    -----
    The mesh is closed, manifold and of genus 0: with ``(rows - 1) cols + 2``
    vertices, ``3 (rows - 1) cols`` edges and ``2 (rows - 1) cols`` faces its
    Euler characteristic is 2.  Unlike an icosphere its triangles shrink
    towards the poles; use :func:`spherical.mesh.icosphere.icosphere` for nearly
    uniform triangles.

    Examples
    --------
    >>> from spherical.mesh.uv_sphere import uv_sphere
    >>> V, F = uv_sphere(4, 6)
    >>> V.shape, F.shape
    ((20, 3), (36, 3))
    >>> V[0].tolist(), V[-1].tolist()
    ([0.0, 0.0, 1.0], [0.0, 0.0, -1.0])
    """
    rows = _check_count("rows", rows, 2, "latitude bands from pole to pole")
    cols = _check_count("cols", cols, 3, "longitude segments around the axis")
    r = rows - 1  # rings of latitude
    n = r * cols + 2
    south = n - 1

    theta = np.pi * np.arange(1, rows) / rows  # polar angle of each ring
    phi = 2.0 * np.pi * np.arange(cols) / cols
    sin_t = np.sin(theta)[:, None]
    V = np.empty((n, 3), dtype=np.float64)
    V[0] = (0.0, 0.0, 1.0)
    V[south] = (0.0, 0.0, -1.0)
    V[1:south, 0] = (sin_t * np.cos(phi)[None, :]).ravel()
    V[1:south, 1] = (sin_t * np.sin(phi)[None, :]).ravel()
    V[1:south, 2] = np.repeat(np.cos(theta), cols)

    j = np.arange(cols, dtype=np.int64)
    jn = (j + 1) % cols
    # ring[i, j]: index of the vertex on ring i (0 = northmost) at longitude j
    ring = 1 + np.arange(r, dtype=np.int64)[:, None] * cols
    F = np.empty((2 * cols * r, 3), dtype=np.int64)
    # north fan: (pole, ring 0 at j, ring 0 at j + 1)
    F[:cols, 0] = 0
    F[:cols, 1] = 1 + j
    F[:cols, 2] = 1 + jn
    # bands between ring i (upper) and ring i + 1 (lower): quad (lower j,
    # lower j + 1, upper j + 1, upper j) split along lower j - upper j + 1
    up_j = (ring[:-1] + j).ravel()
    up_jn = (ring[:-1] + jn).ravel()
    lo_j = (ring[1:] + j).ravel()
    lo_jn = (ring[1:] + jn).ravel()
    nb = len(up_j)
    band = F[cols:cols + 2 * nb].reshape(nb, 2, 3)  # a view: two per quad
    band[:, 0, 0] = lo_j
    band[:, 0, 1] = lo_jn
    band[:, 0, 2] = up_jn
    band[:, 1, 0] = lo_j
    band[:, 1, 1] = up_jn
    band[:, 1, 2] = up_j
    # south fan: (pole, last ring at j + 1, last ring at j)
    last = 1 + (r - 1) * cols
    F[-cols:, 0] = south
    F[-cols:, 1] = last + jn
    F[-cols:, 2] = last + j
    return V, F
