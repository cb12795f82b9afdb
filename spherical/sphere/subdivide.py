"""Chordal triangles drawn as spherical ones: subdivide and project.

A spherical map is a mesh whose vertices are on the unit sphere, but its faces
are flat (chordal) triangles: drawn as they are, a coarse map looks like a
polyhedron (a dumbbell's sphere, with long thin triangles around its middle,
like a cylinder).  :func:`subdivide_on_sphere` cuts every face into ``k * k``
triangles on its barycentric grid and pushes their corners onto the sphere,
:func:`arcs_on_sphere` does the same for edges, so a picture shows the sphere
and the great-circle arcs the map's edges stand for.  For pictures: the
metrics keep working on the chordal triangles.
"""

from __future__ import annotations

import numpy as np

__all__ = ["subdivide_on_sphere", "arcs_on_sphere", "subdivisions_for"]


def _to_sphere(P):
    """The points ``P`` projected to the unit sphere (the origin left there)."""
    norm = np.linalg.norm(P, axis=1, keepdims=True)
    return P / np.where(norm > 0, norm, 1.0)


def _pieces(chord, degrees):
    """How many pieces an arc of chord length ``chord`` needs so that each
    spans at most ``degrees`` (1 to 64)."""
    angle = np.degrees(2.0 * np.arcsin(np.clip(chord / 2.0, 0.0, 1.0)))
    return np.clip(np.ceil(angle / float(degrees) - 1e-9), 1, 64).astype(np.int64)


def _lattice(k):
    """Barycentric weights of the grid of one triangle and its k*k triangles."""
    ij = [(i, j) for i in range(k + 1) for j in range(k + 1 - i)]
    at = {p: n for n, p in enumerate(ij)}
    weights = np.array([(k - i - j, i, j) for i, j in ij], dtype=np.float64) / k
    tris = []
    for i in range(k):
        for j in range(k - i):
            tris.append((at[i, j], at[i + 1, j], at[i, j + 1]))
            if i + j < k - 1:
                tris.append((at[i + 1, j], at[i + 1, j + 1], at[i, j + 1]))
    return weights, np.asarray(tris, dtype=np.int64)


def subdivide_on_sphere(S, F, k):
    """Cut each triangle into ``k * k`` and project the corners to the sphere.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Points on the unit sphere (not modified).
    F : (m, 3) array_like of int
        Faces.
    k : int or (m,) array_like of int
        Subdivisions of each edge, ``>= 1`` (1 gives the face itself), the
        same for every face or one per face (:func:`subdivisions_for`).

    Returns
    -------
    P : (p, 3) numpy float64 array
        Unit vectors (each face has its own copies of its edge points:
        ``(k + 1) (k + 2) / 2`` per face).
    T : (t, 3) numpy int64 array
        Triangles into ``P`` (``k * k`` per face), wound as the face they
        come from.
    parent : (t,) numpy int64 array
        The face of ``F`` each triangle comes from (to carry per-face data).

    Examples
    --------
    >>> import numpy as np
    >>> P, T, parent = subdivide_on_sphere(np.eye(3), [[0, 1, 2]], 4)
    >>> P.shape, T.shape, bool(np.allclose(np.linalg.norm(P, axis=1), 1))
    ((15, 3), (16, 3), True)
    """
    S = np.asarray(S, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    ks = np.broadcast_to(np.asarray(k, dtype=np.int64), (len(F),))
    if len(ks) and ks.min() < 1:
        raise ValueError(f"k must be at least 1, found {int(ks.min())}")
    Ps, Ts, parents, offset = [], [], [], 0
    for kk in np.unique(ks):
        faces = np.flatnonzero(ks == kk)
        weights, tris = _lattice(int(kk))
        q = len(weights)
        P = np.einsum("pc,fcd->fpd", weights, S[F[faces]]).reshape(-1, 3)
        Ps.append(_to_sphere(P))
        Ts.append((offset + np.arange(len(faces), dtype=np.int64)[:, None, None] * q
                   + tris[None]).reshape(-1, 3))
        parents.append(np.repeat(faces, len(tris)))
        offset += len(faces) * q
    if not Ps:
        return (np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64),
                np.zeros(0, dtype=np.int64))
    return np.concatenate(Ps), np.concatenate(Ts), np.concatenate(parents)


def arcs_on_sphere(S, E, *, degrees=3.0):
    """Great-circle arcs for edges, cut into pieces of at most ``degrees``.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Points on the unit sphere.
    E : (e, 2) array_like of int
        Edges.
    degrees : float, default: 3
        The longest piece of an arc.

    Returns
    -------
    P : (p, 3) numpy float64 array
        Unit vectors along the edges.
    lines : (q,) numpy int64 array
        A VTK-style flat line array (``[count, p0, p1, ..., count, ...]``),
        one polyline per edge, for ``pyvista.PolyData(P, lines=lines)``.

    Examples
    --------
    >>> import numpy as np
    >>> P, lines = arcs_on_sphere(np.eye(3), [[0, 1]], degrees=30)
    >>> len(P), lines.tolist()
    (4, [4, 0, 1, 2, 3])
    """
    S = np.asarray(S, dtype=np.float64)
    E = np.asarray(E, dtype=np.int64).reshape(-1, 2)
    ks = _pieces(np.linalg.norm(S[E[:, 0]] - S[E[:, 1]], axis=1), degrees)
    Ps, lines, offset = [], [], 0
    for k in np.unique(ks):
        edges = E[ks == k]
        t = np.linspace(0.0, 1.0, int(k) + 1)[None, :, None]
        P = ((1.0 - t) * S[edges[:, 0]][:, None]
             + t * S[edges[:, 1]][:, None]).reshape(-1, 3)
        Ps.append(_to_sphere(P))
        idx = offset + np.arange(len(P), dtype=np.int64).reshape(-1, int(k) + 1)
        lines.append(np.hstack([np.full((len(edges), 1), k + 1, dtype=np.int64),
                                idx]).ravel())
        offset += len(P)
    if not Ps:
        return np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    return np.concatenate(Ps), np.concatenate(lines)


def subdivisions_for(S, F, *, degrees=3.0, max_triangles=400_000):
    """How finely to subdivide each face of a map for a picture.

    Parameters
    ----------
    S : (n, 3) array_like of float
    F : (m, 3) array_like of int
    degrees : float, default: 3
        Aim for sub-edges of at most this angle.
    max_triangles : int, default: 400000
        But never more triangles than this in all (the largest faces get
        fewer subdivisions first).

    Returns
    -------
    (m,) numpy int64 array
        ``k >= 1`` per face, for :func:`subdivide_on_sphere`.
    """
    S = np.asarray(S, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    if not len(F):
        return np.ones(0, dtype=np.int64)
    chord = np.max([np.linalg.norm(S[F[:, a]] - S[F[:, b]], axis=1)
                    for a, b in ((0, 1), (1, 2), (2, 0))], axis=0)
    want = _pieces(chord, degrees)
    top = int(want.max())
    while top > 1 and int((np.minimum(want, top) ** 2).sum()) > max_triangles:
        top -= 1
    return np.minimum(want, top)
