"""The (u, v) atlas result type and the checks every atlas passes.

Data across a seam lives on corners: ``Atlas.uv`` holds one (u, v) per face
corner.  The vertex-duplicated mesh (``V_cut``, ``F_cut``, ``UV_cut``,
``parent``) is there for tools that need one (u, v) per vertex.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from spherical.mesh.validate import check_arrays, check_indices, check_values

__all__ = ["Atlas", "uv_signed_area", "uv_distortion", "uv_face_distortion",
           "boundary_crossings", "orient2d", "crossing_pairs", "flat_triangles"]


@dataclass
class Atlas:
    """A (u, v) chart of a mesh cut open along a seam.

    Attributes
    ----------
    uv : (m, 3, 2) numpy float64 array
        (u, v) of each face corner, in ``[0, 1]^2``; ``uv[f, c]`` belongs to
        vertex ``F[f, c]`` of the original mesh.
    V_cut : (n_cut, 3) numpy float64 array
        Vertices of the cut mesh (copies of the original positions).
    F_cut : (m, 3) numpy int64 array
        Faces of the cut mesh (same order as the original faces).
    UV_cut : (n_cut, 2) numpy float64 array
        (u, v) per cut vertex: ``UV_cut[F_cut] == uv``.
    parent : (n_cut,) numpy int64 array
        Original vertex of each cut vertex; ``weld(V_cut, F_cut, parent)``
        gives back the original ``(V, F)``.
    seam : (k, 2) numpy int64 array
        The cut edges, in original vertex indices.
    layout : str
        ``"latlong"`` or ``"disk"``.
    report : dict
        What the method did and found: ``flipped`` (faces with signed (u, v)
        area <= 0), ``seam_length``, ``relative_seam_length``, distortion and
        method-specific entries (see each function).
    """

    uv: np.ndarray
    V_cut: np.ndarray
    F_cut: np.ndarray
    UV_cut: np.ndarray
    parent: np.ndarray
    seam: np.ndarray
    layout: str
    report: dict = field(default_factory=dict)


def uv_signed_area(uv, F=None):
    """Twice the signed area of each (u, v) triangle (> 0: counter-clockwise).

    Parameters
    ----------
    uv : (m, 3, 2) array_like of float, or (n, 2) with ``F``
        Per-corner (u, v), or per-vertex (u, v) and faces.
    F : (m, 3) array_like of int, optional

    Returns
    -------
    a : (m,) numpy float64 array
        NaN where a corner is not finite.

    Raises
    ------
    MeshError
        ``uv`` is not numbers of the shape above, or ``F`` not (m, 3) indices
        into it.
    """
    if F is None:
        uv = check_values(uv, (None, 3, 2), name="uv", finite=False)
    else:
        uv = check_values(uv, (None, 2), name="uv", finite=False)
        uv = uv[check_indices(F, len(uv), (None, 3), name="F")]
    return orient2d(uv[:, 0], uv[:, 1], uv[:, 2])


def orient2d(p, q, r):
    """Twice the signed area of the planar triangles ``p, q, r``.

    Parameters
    ----------
    p, q, r : (..., 2) array_like of float
        Corners; the leading shapes broadcast (one point against many).

    Returns
    -------
    a : (...) numpy float64 array
        ``> 0`` where ``p, q, r`` turn counter-clockwise, ``< 0`` clockwise,
        ``0`` when they are collinear (the orientation predicate, evaluated in
        floating point).

    Examples
    --------
    >>> float(orient2d([0.0, 0.0], [1.0, 0.0], [0.0, 1.0]))
    1.0
    """
    p, q, r = (np.asarray(x, dtype=np.float64) for x in (p, q, r))
    return (q[..., 0] - p[..., 0]) * (r[..., 1] - p[..., 1]) - (
        q[..., 1] - p[..., 1]
    ) * (r[..., 0] - p[..., 0])


def uv_distortion(V, F, uv):
    """Area-weighted distortion of a chart (3D triangle -> (u, v) triangle).

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
    uv : (m, 3, 2) array_like of float
        Per-corner (u, v).

    Returns
    -------
    d : dict
        ``conformal``: mean of ``0.5 (s1/s2 + s2/s1)``; ``area``: mean of
        ``0.5 (det + 1/det)`` after scaling the chart to the mesh's total area;
        ``max_conformal``.  Means are weighted by 3D area; flipped or collapsed
        faces are left out (count them with :func:`uv_signed_area`).

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`), or ``uv``
        not (m, 3, 2) finite numbers.
    """
    conformal, log_ratio, _, A3 = _face_measures(V, F, uv)
    ok = np.isfinite(conformal)
    w = A3[ok] / A3[ok].sum() if ok.any() else A3[ok]
    conf = conformal[ok]
    det = np.exp(log_ratio[ok])  # of the Jacobian of the chart scaled to the mesh's area
    return {
        "conformal": float((w * conf).sum()),
        "area": float((w * 0.5 * (det + 1.0 / det)).sum()),
        "max_conformal": float(conf.max()) if len(conf) else float("nan"),
    }


def _face_measures(V, F, uv):
    """Per face: conformal distortion, log area ratio (NaN where undefined),
    flipped, 3D area (the arrays checked first)."""
    V, F = check_arrays(V, F)
    uv = check_values(uv, (len(F), 3, 2), name="uv", what="face")
    P, dbl = flat_triangles(V, F)
    A2 = 0.5 * uv_signed_area(uv)
    A3 = 0.5 * dbl
    flipped = ~(A2 > 0)
    ok = ~flipped & (A3 > 0) & np.isfinite(P).all(axis=(1, 2))
    conformal = np.full(len(A2), np.nan)
    log_ratio = np.full(len(A2), np.nan)
    if ok.any():
        Q = np.stack([uv[:, 1] - uv[:, 0], uv[:, 2] - uv[:, 0]], axis=2)  # (m,2,2)
        s = np.linalg.svd(Q[ok] @ np.linalg.inv(P[ok]), compute_uv=False)
        s2 = np.maximum(s[:, 1], 1e-300)
        conformal[ok] = 0.5 * (s[:, 0] / s2 + s2 / s[:, 0])
        scale = A3[ok].sum() / A2[ok].sum()
        log_ratio[ok] = np.log(scale * A2[ok] / A3[ok])
    return conformal, log_ratio, flipped, A3


def uv_face_distortion(V, F, uv):
    """Per-face distortion of a chart (3D triangle -> (u, v) triangle).

    The per-face values whose weighted means :func:`uv_distortion` gives.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
    uv : (m, 3, 2) array_like of float
        Per-corner (u, v).

    Returns
    -------
    conformal : (m,) numpy float64 array
        ``0.5 (s1/s2 + s2/s1)``; NaN on flipped, collapsed or degenerate faces.
    log_area_ratio : (m,) numpy float64 array
        ``log`` of the (u, v) area over the 3D area, after scaling the chart
        to the mesh's total area (0: the face keeps its share of the area);
        NaN where ``conformal`` is.
    flipped : (m,) numpy bool array
        Signed (u, v) area ``<= 0``.

    Raises
    ------
    MeshError
        As :func:`uv_distortion`.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> K, L, flipped = uv_face_distortion(V, [[0, 1, 2]], [[[0, 0], [2, 0], [0, 1]]])
    >>> round(float(K[0]), 6), round(float(L[0]), 6), bool(flipped[0])
    (1.25, 0.0, False)
    """
    conformal, log_ratio, flipped, _ = _face_measures(V, F, uv)
    return conformal, log_ratio, flipped


def flat_triangles(V, F):
    """Each 3D triangle laid flat in its own orthonormal frame.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int

    Returns
    -------
    P : (m, 2, 2) numpy float64 array
        The edges ``b - a`` and ``c - a`` of face ``(a, b, c)`` as the columns
        of ``P[f] = [[l1, p12], [0, p22]]``, in the frame whose x axis runs
        along ``b - a`` and whose y axis is the face normal crossed with it
        (``p22 > 0``: the flat triangle is counter-clockwise).  The Jacobian
        of a chart of the face is ``[uv_b - uv_a, uv_c - uv_a] @ inv(P[f])``.
    double_area : (m,) numpy float64 array
        Twice each face's area, ``|(b - a) x (c - a)|`` (``= l1 * p22``).

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`).

    Notes
    -----
    A face with a zero-length first edge or zero area has no frame: its row
    of ``P`` is not finite.

    Examples
    --------
    >>> import numpy as np
    >>> V = np.array([[0.0, 0, 0], [0, 2, 0], [0, 0, 1]])
    >>> P, dbl = flat_triangles(V, [[0, 1, 2]])
    >>> P[0].round(12).tolist(), dbl.tolist()
    ([[2.0, 0.0], [0.0, 1.0]], [2.0])
    """
    V, F = check_arrays(V, F)
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    e1, e2 = b - a, c - a
    l1 = np.linalg.norm(e1, axis=1)
    x = e1 / l1[:, None]
    nrm = np.cross(e1, e2)
    dbl = np.linalg.norm(nrm, axis=1)
    y = np.cross(nrm / dbl[:, None], x)
    P = np.zeros((len(F), 2, 2))
    P[:, 0, 0] = l1
    P[:, 0, 1] = np.einsum("ij,ij->i", e2, x)
    P[:, 1, 1] = np.einsum("ij,ij->i", e2, y)
    return P, dbl


def boundary_crossings(UV, F):
    """How many pairs of boundary edges of a chart cross each other.

    A chart with no flipped face and no crossing boundary edges is globally
    injective (it covers its image once); a crossing means the chart overlaps
    itself, which a free-boundary flattening such as SLIM can produce.

    Parameters
    ----------
    UV : (n, 2) array_like of float
        (u, v) per vertex of a cut mesh.
    F : (m, 3) array_like of int
        Faces of the cut mesh (a disc, or any mesh with boundary).

    Returns
    -------
    count : int
        Pairs of non-adjacent boundary edges that properly intersect (an edge
        with a non-finite end crosses nothing).

    Raises
    ------
    MeshError
        ``UV`` is not (n, 2) numbers or ``F`` not (m, 3) indices into it.

    Notes
    -----
    Candidate pairs come from a uniform grid of cells about one typical edge
    long (edges whose bounding boxes share no cell cannot cross), so the cost
    is about linear in the number of boundary edges, not quadratic.
    """
    from spherical.mesh.topology import boundary_edges

    UV = check_values(UV, (None, 2), name="UV", finite=False)
    F = check_indices(F, len(UV), (None, 3), name="F")
    B = boundary_edges(F, n_vertices=len(UV))
    return len(crossing_pairs(UV[B[:, 0]], UV[B[:, 1]], B))


def crossing_pairs(P, Q, E):
    """The pairs of planar segments that cross each other.

    Parameters
    ----------
    P, Q : (k, 2) numpy float64 array
        The two ends of each segment ``P[i] Q[i]``; a segment with a
        non-finite end crosses nothing.
    E : (k, 2) numpy int array
        The segments' end vertex ids: segments sharing an end are adjacent
        and never counted.

    Returns
    -------
    pairs : (c, 2) numpy int64 array
        Index pairs ``(i, j)``, ``i < j``, of segments that properly cross
        (strict orientation tests on both segments: touching or collinear
        segments do not count).

    Raises
    ------
    MeshError
        ``P``, ``Q`` are not (k, 2) numbers or ``E`` not (k, 2) integers.

    Notes
    -----
    Candidate pairs come from a uniform grid of cells about one typical
    segment long, so the cost is about linear in ``k`` (see
    :func:`boundary_crossings`, which applies this to a chart's boundary).

    Examples
    --------
    >>> import numpy as np
    >>> P = np.array([[0.0, 0.0], [0.0, 1.0], [5.0, 5.0]])
    >>> Q = np.array([[1.0, 1.0], [1.0, 0.0], [6.0, 5.0]])
    >>> crossing_pairs(P, Q, np.array([[0, 1], [2, 3], [4, 5]])).tolist()
    [[0, 1]]
    """
    P = check_values(P, (None, 2), name="P", finite=False)
    Q = check_values(Q, (len(P), 2), name="Q", finite=False)
    E = check_indices(E, None, (len(P), 2), name="E")
    none = np.zeros((0, 2), dtype=np.int64)
    ok = np.isfinite(P).all(axis=1) & np.isfinite(Q).all(axis=1)
    idx = np.flatnonzero(ok)
    if len(idx) < 2:
        return none
    lo = np.minimum(P[idx], Q[idx])
    hi = np.maximum(P[idx], Q[idx])
    org = lo.min(axis=0)
    ext = float((hi.max(axis=0) - org).max())
    if not ext > 0:
        return none
    # cells about a typical edge long, at most ~16 k of them; coarser while
    # the edges' boxes cover too many cells
    h = max(float(np.median((hi - lo).max(axis=1))), ext / (4.0 * np.sqrt(len(idx))))
    while True:
        c0 = np.floor((lo - org) / h).astype(np.int64)
        c1 = np.floor((hi - org) / h).astype(np.int64)
        nc = c1 - c0 + 1
        cnt = nc[:, 0] * nc[:, 1]
        if cnt.sum() <= 8 * len(idx) or h >= ext:
            break
        h *= 2.0
    tot = int(cnt.sum())
    seg = np.repeat(np.arange(len(idx)), cnt)
    loc = np.arange(tot) - np.repeat(np.cumsum(cnt) - cnt, cnt)
    nx = nc[seg, 0]
    key = (c0[seg, 0] + loc % nx) * (int(c1[:, 1].max()) + 1) + c0[seg, 1] + loc // nx
    o = np.argsort(key, kind="stable")
    key, seg = key[o], seg[o]
    # all pairs inside each cell: entry p pairs with the later entries of its
    # cell, p + 1 .. end - 1
    first = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    size = np.diff(np.r_[first, tot])
    end = np.repeat(first + size, size)
    partners = end - np.arange(tot) - 1
    n_pairs = int(partners.sum())
    if n_pairs == 0:
        return none
    if n_pairs > len(idx) * (len(idx) - 1) // 2:
        # degenerate clustering: every pair once is cheaper
        a, b = np.triu_indices(len(idx), 1)
    else:
        a = np.repeat(seg, partners)
        start = np.repeat(np.arange(tot) + 1, partners)
        off = np.arange(n_pairs) - np.repeat(np.cumsum(partners) - partners, partners)
        b = seg[start + off]
        a, b = np.minimum(a, b), np.maximum(a, b)
        pk = np.unique(a * len(idx) + b)
        a, b = pk // len(idx), pk % len(idx)
    a, b = idx[a], idx[b]
    Ea, Eb = E[a], E[b]
    share = ((Ea[:, 0] == Eb[:, 0]) | (Ea[:, 0] == Eb[:, 1])
             | (Ea[:, 1] == Eb[:, 0]) | (Ea[:, 1] == Eb[:, 1]))
    a, b = a[~share], b[~share]
    pa, qa, pb, qb = P[a], Q[a], P[b], Q[b]
    hit = (orient2d(pa, qa, pb) * orient2d(pa, qa, qb) < 0) & (
        orient2d(pb, qb, pa) * orient2d(pb, qb, qa) < 0
    )
    return np.stack([a[hit], b[hit]], axis=1).astype(np.int64)
