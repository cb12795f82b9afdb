"""Geodesic spheres: a regular solid subdivided and pushed onto the unit sphere.

:func:`icosphere` splits every triangle of a tetrahedron, octahedron or
icosahedron into four, level after level, and renormalises the new vertices to
the unit sphere after every level.
"""

from __future__ import annotations

import operator

import numpy as np

from .topology import unique_edges

__all__ = ["icosphere", "MAX_SUBDIVISIONS", "BASES"]

#: Largest accepted ``subdivisions``: 10 levels of an icosahedron already give
#: 20 971 520 faces (about 1 GB of arrays); more is almost surely a typo.
MAX_SUBDIVISIONS = 10

_PHI = (1.0 + 5.0**0.5) / 2.0

# Base solids: vertices (any radius, renormalised below) and faces wound
# counter-clockwise seen from outside.
_BASE_SOLIDS = {
    "tetrahedron": (
        [[1, 1, 1], [1, -1, -1], [-1, 1, -1], [-1, -1, 1]],
        [[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]],
    ),
    "octahedron": (
        [[1, 0, 0], [-1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1], [0, 0, -1]],
        [[0, 2, 4], [0, 3, 5], [0, 4, 3], [0, 5, 2],
         [1, 2, 5], [1, 3, 4], [1, 4, 2], [1, 5, 3]],
    ),
    "icosahedron": (
        [[-1, _PHI, 0], [1, _PHI, 0], [-1, -_PHI, 0], [1, -_PHI, 0],
         [0, -1, _PHI], [0, 1, _PHI], [0, -1, -_PHI], [0, 1, -_PHI],
         [_PHI, 0, -1], [_PHI, 0, 1], [-_PHI, 0, -1], [-_PHI, 0, 1]],
        [[0, 1, 7], [0, 5, 1], [0, 7, 10], [0, 10, 11], [0, 11, 5],
         [1, 5, 9], [1, 8, 7], [1, 9, 8], [2, 3, 4], [2, 4, 11],
         [2, 6, 3], [2, 10, 6], [2, 11, 10], [3, 6, 8], [3, 8, 9],
         [3, 9, 4], [4, 5, 11], [4, 9, 5], [6, 7, 8], [6, 10, 7]],
    ),
}

#: Names accepted by ``icosphere(base=...)``.
BASES = tuple(_BASE_SOLIDS)


def _check_subdivisions(subdivisions):
    if isinstance(subdivisions, (bool, np.bool_)):
        raise ValueError(
            f"subdivisions must be a non-negative integer, found the boolean "
            f"{subdivisions!r}"
        )
    try:
        k = operator.index(subdivisions)
    except TypeError:
        raise ValueError(
            f"subdivisions must be a non-negative integer, found "
            f"{subdivisions!r} of type {type(subdivisions).__name__}"
        ) from None
    if k < 0:
        raise ValueError(
            f"subdivisions must be a non-negative integer, found {k}; "
            "use 0 for the base solid itself"
        )
    if k > MAX_SUBDIVISIONS:
        raise ValueError(
            f"subdivisions={k} is too many: the face count grows as 4**k "
            f"(k={k} gives {20 * 4**k:,} faces on an icosahedron); "
            f"use at most {MAX_SUBDIVISIONS}"
        )
    return k


def _normalize_rows(X):
    """Scale each row of ``X`` to unit length, in place; returns ``X``."""
    X /= np.sqrt(np.einsum("ij,ij->i", X, X))[:, None]
    return X


def icosphere(subdivisions=3, *, base="icosahedron"):
    """Triangulated unit sphere by midpoint subdivision of a regular solid.

    Each level splits every triangle into four by the midpoints of its edges;
    each edge's midpoint is created once and shared by the two faces on it, so
    the mesh stays closed and has no duplicate vertices.  The new vertices are
    pushed onto the unit sphere after every level (as
    ``trimesh.creation.icosphere`` does), which keeps the triangles closer to
    equal size than a single projection at the end.

    Parameters
    ----------
    subdivisions : int, default: 3
        Number of subdivision levels ``k``, ``0 <= k <= 10``.  ``0`` gives the
        base solid.
    base : {"icosahedron", "octahedron", "tetrahedron"}, default: "icosahedron"
        The solid that is subdivided.

    Returns
    -------
    V : (n, 3) numpy float64 array
        Unit vectors.  The first vertices are those of the base solid, each
        level appends its edge midpoints.
    F : (m, 3) numpy int64 array
        Triangles, counter-clockwise seen from outside (outward normals).  The
        four children of face ``f`` of the previous level are rows
        ``f + t m / 4``, ``t = 0..3`` (``t = 3`` is the middle triangle).

    Raises
    ------
    ValueError
        ``subdivisions`` is not an integer, is negative or is larger than
        ``MAX_SUBDIVISIONS`` (10); ``base`` is not one of :data:`BASES`.

    Notes
    -----
    With a base solid of ``f0`` faces and ``e0 = 3 f0 / 2`` edges, level ``k``
    has ``m = f0 4^k`` faces, ``e = e0 4^k`` edges and, since every level adds
    one vertex per edge, ``n = n0 + e0 (4^k - 1) / 3 = 2 + (f0 / 2) 4^k``
    vertices (Euler characteristic 2):

    ============  ===============  ==============
    base          vertices ``n``   faces ``m``
    ============  ===============  ==============
    tetrahedron   ``2 + 2 4^k``    ``4 4^k``
    octahedron    ``2 + 4 4^k``    ``8 4^k``
    icosahedron   ``2 + 10 4^k``   ``20 4^k``
    ============  ===============  ==============

    The icosahedron counts equal those of ``trimesh.creation.icosphere``, and
    so do the vertex positions (same base icosahedron, same renormalisation
    after every level; the vertex and face order differ).  Apart from the
    base solid's 6 to 30 edges, the subdivision is built without sorting or
    ``np.unique``: the edges of level
    ``k + 1`` are numbered directly from those of level ``k`` (edge ``i``
    splits into edges ``2i`` and ``2i + 1``, then the three inner edges of
    each face follow), so each level costs a few gathers of length ``m``.
    The construction is the class I geodesic sphere of R. Buckminster Fuller's
    geodesic domes; see also Kenner, *Geodesic Math and How to Use It* (1976).

    Examples
    --------
    >>> from spherical.mesh.icosphere import icosphere
    >>> V, F = icosphere(2)
    >>> V.shape, F.shape
    ((162, 3), (320, 3))
    >>> V, F = icosphere(1, base="octahedron")
    >>> len(V), len(F)
    (18, 32)
    """
    k = _check_subdivisions(subdivisions)
    if not isinstance(base, str) or base not in _BASE_SOLIDS:
        raise ValueError(
            f"unknown base {base!r}; choose one of {', '.join(map(repr, BASES))}"
        )
    V0, F0 = _BASE_SOLIDS[base]
    F0 = np.asarray(F0, dtype=np.int64)
    n0, m0 = len(V0), len(F0)
    n_final = 2 + (m0 // 2) * 4**k

    V = np.empty((n_final, 3), dtype=np.float64)
    V[:n0] = V0
    _normalize_rows(V[:n0])
    if k == 0:
        return V, F0.copy()

    # Per level: face corners (a, b, c); for each face side j (corner j to
    # corner j + 1) its edge index Ej and whether the edge is stored in the
    # same direction (Sj); the edges as endpoint arrays (eu, ev).
    E, _, he = unique_edges(F0, n_vertices=n0)
    a, b, c = F0[:, 0], F0[:, 1], F0[:, 2]
    E0, E1, E2 = he[:m0], he[m0:2 * m0], he[2 * m0:]
    eu, ev = E[:, 0], E[:, 1]
    S0, S1, S2 = eu[E0] == a, eu[E1] == b, eu[E2] == c
    n, m = n0, m0
    for _ in range(k - 1):
        e = len(eu)
        V[n:n + e] = _normalize_rows(V[eu] + V[ev])
        # midpoint vertices of the three sides of every face
        p0, p1, p2 = E0 + n, E1 + n, E2 + n
        # children: (a, p0, p2), (p0, b, p1), (p2, p1, c), (p0, p1, p2)
        a, b, c = (
            np.concatenate((a, p0, p2, p0)),
            np.concatenate((p0, b, p1, p1)),
            np.concatenate((p2, p1, c, p2)),
        )
        # Edge i = (u, v) splits into 2i = (u, mid) and 2i + 1 = (mid, v); the
        # inner edges of face f follow as 2e + f + j m, j = 0, 1, 2:
        # I0 = (p2, p0), I1 = (p0, p1), I2 = (p1, p2).
        inner = np.arange(2 * e, 2 * e + 3 * m, dtype=np.int64)
        I0, I1, I2 = inner[:m], inner[m:2 * m], inner[2 * m:]
        mids = np.arange(n, n + e, dtype=np.int64)
        eu_new = np.empty(2 * e + 3 * m, dtype=np.int64)
        ev_new = np.empty(2 * e + 3 * m, dtype=np.int64)
        eu_new[0:2 * e:2] = eu
        eu_new[1:2 * e:2] = mids
        ev_new[0:2 * e:2] = mids
        ev_new[1:2 * e:2] = ev
        eu_new[2 * e:] = np.concatenate((p2, p0, p1))
        ev_new[2 * e:] = np.concatenate((p0, p1, p2))
        eu, ev = eu_new, ev_new
        # The half of side j next to corner j ("first") is edge 2 Ej when the
        # side runs along its edge, else 2 Ej + 1; the other half ("second")
        # is the remaining one.  Both halves keep the side's direction flag.
        first0, second0 = 2 * E0 + ~S0, 2 * E0 + S0
        first1, second1 = 2 * E1 + ~S1, 2 * E1 + S1
        first2, second2 = 2 * E2 + ~S2, 2 * E2 + S2
        E0 = np.concatenate((first0, second0, I2, I1))
        E1 = np.concatenate((I0, first1, second1, I2))
        E2 = np.concatenate((second2, I1, first2, I0))
        ones = np.ones(m, dtype=bool)
        zeros = np.zeros(m, dtype=bool)
        S0 = np.concatenate((S0, S0, zeros, ones))
        S1 = np.concatenate((zeros, S1, S1, ones))
        S2 = np.concatenate((S2, zeros, S2, ones))
        n, m = n + e, 4 * m

    # last level: no edge bookkeeping, the children go straight into F
    e = len(eu)
    V[n:n + e] = _normalize_rows(V[eu] + V[ev])
    p0, p1, p2 = E0 + n, E1 + n, E2 + n
    F = np.empty((4 * m, 3), dtype=np.int64)
    Fb = F.reshape(4, m, 3)  # a view: child t of face f is row t m + f
    children = ((a, p0, p2), (p0, b, p1), (p2, p1, c), (p0, p1, p2))
    for t, corners in enumerate(children):
        for col, idx in enumerate(corners):
            Fb[t, :, col] = idx
    return V, F
