"""Boundary loops of open discs and their placement on a circle or a polygon.

These are the fixed boundary conditions of the disc maps (:mod:`spherical.maps.tutte`,
:mod:`spherical.maps.hemispheres`): :func:`boundary_loop` orders the boundary,
:func:`map_to_circle` and :func:`map_to_polygon` place it by chord length.
"""

from __future__ import annotations

import numpy as np

from . import errors
from .topology import boundary_edges, edge_loops

__all__ = ["boundary_loop", "map_to_circle", "map_to_polygon"]


def _check_faces(F):
    """Return ``F`` as an (m, 3) int64 copy, or raise ArrayShapeError / FaceIndexError."""
    Fa = np.asarray(F)
    if Fa.dtype.kind not in "iu" or Fa.dtype == bool:
        raise errors.ArrayShapeError(
            f"F must hold integers, found dtype {Fa.dtype}; pass an (m, 3) int64 array"
        )
    if Fa.ndim != 2 or Fa.shape[1] != 3 or Fa.shape[0] == 0:
        raise errors.ArrayShapeError(
            f"F must have shape (m, 3) with m > 0, found {Fa.shape}"
        )
    Fc = np.array(Fa, dtype=np.int64, order="C", copy=True)
    neg = np.flatnonzero((Fc < 0).any(axis=1))
    if len(neg):
        raise errors.FaceIndexError(
            f"face index out of range: {len(neg)} faces have negative indices, "
            f"first at face {int(neg[0])} = {Fc[neg[0]].tolist()}; F must be 0-based",
            indices=neg[:5],
        )
    return Fc


def boundary_loop(F):
    """Ordered boundary loop (the one with most vertices) of an open mesh.

    Parameters
    ----------
    F : (m, 3) array_like of int
        Faces of an open, edge-manifold mesh (e.g. a disc).

    Returns
    -------
    loop : (b,) numpy int64 array
        Vertex indices of the longest boundary loop, in the direction of the
        boundary half-edges as the faces traverse them, so that the faces lie
        to the left: placed counter-clockwise on a circle, a disc keeps the
        orientation of its faces.

    Raises
    ------
    ArrayShapeError, FaceIndexError
        ``F`` is not an (m, 3) array of non-negative integers.
    OpenBoundaryError
        The mesh has no boundary (it is closed).
    NonManifoldVertexError
        A boundary vertex has more than one outgoing boundary edge (the
        boundary touches itself), so the loop order is not defined.

    Notes
    -----
    The indices are validated before calling :func:`igl.boundary_loop`, which
    crashes the interpreter on out-of-range input.

    Examples
    --------
    >>> import numpy as np
    >>> F = np.array([[0, 1, 2], [0, 2, 3]])
    >>> boundary_loop(F).tolist()
    [0, 1, 2, 3]
    """
    import igl

    F = _check_faces(F)
    n = int(F.max()) + 1
    B = boundary_edges(F, n_vertices=n)
    if len(B) == 0:
        raise errors.OpenBoundaryError(
            f"mesh has no boundary: all edges of the {len(F)} faces are shared by "
            "two faces; remove a face (or cut the mesh) to make a disc first"
        )
    out_deg = np.bincount(B[:, 0], minlength=n)
    in_deg = np.bincount(B[:, 1], minlength=n)
    bad = np.flatnonzero((out_deg > 1) | (in_deg > 1) | (out_deg != in_deg))
    if len(bad):
        raise errors.NonManifoldVertexError(
            f"boundary is not a set of simple loops: {len(bad)} vertices have "
            f"more than one boundary edge leaving or entering them, first at "
            f"vertex {int(bad[0])}; split non-manifold vertices "
            "(e.g. igl.split_nonmanifold) first",
            indices=bad[:5],
        )
    loops = edge_loops(B, n)
    longest = loops[0]
    # choose a start vertex in the longest loop and walk it with libigl;
    # libigl picks the longest loop itself, check that it agrees.
    loop = np.asarray(igl.boundary_loop(F), dtype=np.int64)
    if len(loop) != len(longest) or len(np.setdiff1d(longest, loop)):
        # fall back to walking the successor map ourselves (rare: ties)
        succ = np.full(n, -1, dtype=np.int64)
        succ[B[:, 0]] = B[:, 1]
        start = int(longest.min())
        loop = np.empty(len(longest), dtype=np.int64)
        v = start
        for k in range(len(longest)):
            loop[k] = v
            v = int(succ[v])
    # orient along the boundary half-edges of the faces
    succ = np.full(n, -1, dtype=np.int64)
    succ[B[:, 0]] = B[:, 1]
    if succ[loop[0]] != loop[1 % len(loop)]:
        loop = loop[::-1].copy()
    if np.any(succ[loop] != np.roll(loop, -1)):
        raise errors.MethodError(
            "boundary_loop: the ordered loop does not follow the boundary edges"
        )
    return loop


def _check_loop(V, loop):
    Va = np.asarray(V)
    if Va.dtype.kind not in "fiu" or Va.ndim != 2 or Va.shape[1] not in (2, 3):
        raise errors.ArrayShapeError(
            f"V must be an (n, 3) float array, found shape {Va.shape} dtype {Va.dtype}"
        )
    V = np.asarray(Va, dtype=np.float64)
    loop = np.asarray(loop)
    if loop.dtype.kind not in "iu" or loop.ndim != 1:
        raise errors.ArrayShapeError(
            f"loop must be a 1-D integer array, found shape {loop.shape} "
            f"dtype {loop.dtype}"
        )
    loop = loop.astype(np.int64)
    if len(loop) < 3:
        raise errors.ArrayShapeError(
            f"a boundary loop needs at least 3 vertices, found {len(loop)}"
        )
    bad = np.flatnonzero((loop < 0) | (loop >= len(V)))
    if len(bad):
        raise errors.FaceIndexError(
            f"loop index out of range: {len(bad)} entries outside 0..{len(V) - 1}, "
            f"first at position {int(bad[0])} (vertex {int(loop[bad[0]])})",
            indices=bad[:5],
        )
    if len(np.unique(loop)) != len(loop):
        raise errors.DegenerateFaceError(
            "loop repeats a vertex: a boundary loop must be simple"
        )
    return V, loop


def _chord_params(V, loop):
    """Cumulative chord length along the closed loop, normalised to [0, 1)."""
    P = V[loop]
    seg = np.linalg.norm(np.roll(P, -1, axis=0) - P, axis=1)
    total = float(seg.sum())
    if not np.isfinite(total) or total <= 0.0 or np.any(seg <= 0.0):
        k = np.flatnonzero(seg <= 0.0)
        raise errors.DegenerateFaceError(
            f"boundary loop has {len(k)} zero-length edges (first after position "
            f"{int(k[0]) if len(k) else -1}); chord-length placement needs "
            "distinct consecutive vertices"
        )
    t = np.concatenate([[0.0], np.cumsum(seg)[:-1]])
    return seg, t, total


def map_to_circle(V, loop):
    """Place a boundary loop on the unit circle by chord length.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    loop : (b,) array_like of int
        Ordered boundary loop (see :func:`boundary_loop`), ``b >= 3``.

    Returns
    -------
    UV : (b, 2) numpy float64 array
        ``UV[k] = (cos t_k, sin t_k)`` with ``t_k = 2 pi s_k / s``, ``s_k``
        the chord length along the loop from ``loop[0]`` to ``loop[k]`` and
        ``s`` the loop's length: counter-clockwise, ``loop[0]`` at (1, 0).

    Raises
    ------
    ArrayShapeError, FaceIndexError
        Bad array shapes or loop indices outside ``V``.
    DegenerateFaceError
        The loop repeats a vertex or has a zero-length edge.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]])
    >>> np.round(map_to_circle(V, [0, 1, 2, 3]), 6).tolist()
    [[1.0, 0.0], [0.0, 1.0], [-1.0, 0.0], [-0.0, -1.0]]
    """
    V, loop = _check_loop(V, loop)
    _, t, total = _chord_params(V, loop)
    ang = 2.0 * np.pi * t / total
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def map_to_polygon(V, loop, corners, *, polygon=None):
    """Place a boundary loop on a convex polygon by chord length between corners.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    loop : (b,) array_like of int
        Ordered boundary loop.
    corners : (c,) array_like of int
        Vertex indices (``c >= 3``) that go to the polygon's corners; they must
        lie on ``loop`` and are used in the loop's order (starting from the one
        that comes first in ``loop`` after rotating it to ``corners[0]``).
    polygon : (c, 2) array_like of float, optional
        Corner positions of a convex polygon, counter-clockwise.  Default: the
        regular c-gon inscribed in the unit circle with ``corners[0]`` at (1, 0).

    Returns
    -------
    UV : (b, 2) numpy float64 array
        Positions of the loop vertices in the order of ``loop``: each corner at
        its polygon vertex, the vertices between two corners on the segment
        between them, at distances proportional to chord length along the loop.

    Raises
    ------
    ArrayShapeError, FaceIndexError, DegenerateFaceError
        Bad arrays, see :func:`map_to_circle`.
    MeshError
        A corner is not on the loop, corners repeat, the corners are not in
        loop order, or ``polygon`` is not convex and counter-clockwise.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]])
    >>> UV = map_to_polygon(V, [0, 1, 2, 3], [0, 2, 3],
    ...                     polygon=[[0, 0], [1, 0], [0, 1]])
    >>> np.round(UV, 6).tolist()
    [[0.0, 0.0], [0.5, 0.0], [1.0, 0.0], [0.0, 1.0]]
    """
    V, loop = _check_loop(V, loop)
    corners = np.asarray(corners)
    if corners.dtype.kind not in "iu" or corners.ndim != 1 or len(corners) < 3:
        raise errors.ArrayShapeError(
            f"corners must be a 1-D integer array of at least 3 vertices, found "
            f"shape {corners.shape} dtype {corners.dtype}"
        )
    corners = corners.astype(np.int64)
    c = len(corners)
    pos = np.full(len(V), -1, dtype=np.int64)
    pos[loop] = np.arange(len(loop))
    inrange = (corners >= 0) & (corners < len(V))
    cpos = np.where(inrange, pos[np.clip(corners, 0, len(V) - 1)], -1)
    missing = np.flatnonzero(cpos < 0)
    if len(missing):
        raise errors.MeshError(
            f"{len(missing)} corners are not on the boundary loop, first corner "
            f"{int(corners[missing[0]])}; corners must be loop vertices",
            indices=corners[missing[:5]],
        )
    if len(np.unique(corners)) != c:
        raise errors.MeshError("corners repeat a vertex; give c distinct loop vertices")
    # rotate the loop so that corners[0] comes first; corners must then increase
    shift = int(cpos[0])
    rel = (cpos - shift) % len(loop)
    if np.any(np.diff(rel) <= 0):
        raise errors.MeshError(
            "corners are not in the order of the loop: give them in the "
            "direction of boundary_loop(F)"
        )
    if polygon is None:
        ang = 2.0 * np.pi * np.arange(c) / c
        P = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    else:
        P = np.asarray(polygon, dtype=np.float64)
        if P.shape != (c, 2) or not np.isfinite(P).all():
            raise errors.ArrayShapeError(
                f"polygon must be a finite ({c}, 2) array (one point per corner), "
                f"found shape {P.shape}"
            )
        e = np.roll(P, -1, axis=0) - P
        turn = e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0]
        if np.any(turn <= 0):
            raise errors.MeshError(
                f"polygon is not strictly convex and counter-clockwise: "
                f"{int(np.sum(turn <= 0))} corners turn the wrong way or not at all"
            )
    rot = np.roll(loop, -shift)
    seg, t, total = _chord_params(V, rot)
    tt = np.append(t, total)  # parameter of the closing vertex
    rel_end = np.append(rel, len(loop))
    UVr = np.empty((len(loop), 2))
    # side k runs from loop position rel[k] to rel_end[k + 1]
    side = np.searchsorted(rel_end, np.arange(len(loop)), side="right") - 1
    t0 = tt[rel_end[side]]
    t1 = tt[rel_end[side + 1]]
    lam = (t - t0) / (t1 - t0)
    A = P[side]
    Bp = P[(side + 1) % c]
    UVr = (1.0 - lam)[:, None] * A + lam[:, None] * Bp
    UV = np.empty_like(UVr)
    UV[(np.arange(len(loop)) + shift) % len(loop)] = UVr
    return UV
