"""Insert sphere points where a pulled-back triangulation misses the surface.

A sphere triangulation pulled back through a map that shrinks some part of
the surface (a long thin protrusion, a sharp ear) gets few vertices there:
its coarse triangles cut the tip off or span across the protrusion, so the
remesh is far from the surface (a large Hausdorff distance) and some of its
faces may point backwards.  :func:`fit_to_surface` measures, in rounds, two
deviations against a tolerance:

- each original vertex's distance to the new mesh (the tip that was cut
  off): the farthest such vertex under each new face has its own sphere
  position inserted, so that the new mesh passes through it;
- each new face's *chord error*: the distance between its 3D centroid and
  the pull-back of its sphere centroid (a point of the surface under it);
  a face whose error is too large (it bridges across a fold) gets that
  sphere centroid inserted.

At most one point per face and round is inserted and the sphere points
are triangulated again by their convex hull (their spherical Delaunay
triangulation), so the result stays closed, manifold and genus 0, and away
from the inserted points it is the triangulation given (an icosphere and
the hull of Fibonacci or area samples are Delaunay already).
"""

from __future__ import annotations

import numpy as np

from spherical.mesh.geometry import bbox_diagonal, unit_rows
from spherical.sphere.pull_back import pull_back

from .defaults import TOLERANCE
from .spherical_delaunay import spherical_delaunay

__all__ = ["fit_to_surface", "check_tolerance", "TOLERANCE", "REPAIR_SLACK"]

#: The backward-face repair that follows may leave faces up to this many
#: tolerances from the surface (holding it to one tolerance leaves some
#: backward faces it could otherwise repair).
REPAIR_SLACK = 2.0

# inserted points closer than this to an existing one (unit sphere) are
# dropped: the hull would merge them and leave a vertex without faces
_MIN_SEPARATION = 1e-7
# where each new face is checked against the surface: its centroid, the
# midpoints of its edges and three points between centroid and corners
_BARY = np.array([[1, 1, 1], [1, 1, 0], [0, 1, 1], [1, 0, 1],
                  [4, 1, 1], [1, 4, 1], [1, 1, 4]], dtype=np.float64)
_BARY /= _BARY.sum(axis=1)[:, None]


def _distances(Q, X, G):
    """Distance of each point ``Q`` to the mesh ``(X, G)`` and the index of
    the nearest face (``igl.point_mesh_squared_distance``, an AABB tree)."""
    import igl

    d2, face, _ = igl.point_mesh_squared_distance(
        np.ascontiguousarray(Q, dtype=np.float64),
        np.ascontiguousarray(X, dtype=np.float64),
        np.ascontiguousarray(G, dtype=np.int64))
    return np.sqrt(np.maximum(d2, 0.0)), np.asarray(face, dtype=np.int64)


def check_tolerance(tolerance):
    """``tolerance`` as a float in (0, 1), or None for none (None or 0).

    Raises
    ------
    ValueError
        Not a number, negative, or not below 1 (the whole diagonal).
    """
    if tolerance is None:
        return None
    try:
        if isinstance(tolerance, bool):
            raise TypeError
        t = float(tolerance)
    except (TypeError, ValueError):
        raise ValueError(f"tolerance must be a fraction of the bounding-box "
                         f"diagonal in [0, 1), or None; got {tolerance!r}") from None
    if not 0.0 <= t < 1.0:
        raise ValueError(f"tolerance must be a fraction of the bounding-box "
                         f"diagonal in [0, 1), or None; got {tolerance!r}")
    return t if t > 0 else None


def fit_to_surface(V0, F0, S, P, G, X, face, bary, *, locator, orientation,
                   tolerance, max_rounds=8, max_insert=0.25):
    """Refine a pulled-back sphere triangulation until it follows the surface.

    Parameters
    ----------
    V0, F0, S : numpy arrays
        The original mesh and its bijective spherical map.
    P, G : numpy arrays
        Points on the unit sphere and their Delaunay triangulation (wound
        outward on the sphere).
    X, face, bary : numpy arrays
        The pull-back of ``P``: surface points, original faces and
        barycentric coordinates.
    locator : spherical.sphere.locate.SphereLocator
        Point location in ``(S, F0)``.
    orientation : int
        Winding of the original (1 outward, -1 inward).
    tolerance : float
        Largest deviation allowed, as a fraction of the original's
        bounding-box diagonal.
    max_rounds : int, default: 8
    max_insert : float, default: 0.25
        Stop inserting once the points added reach this fraction of ``P``
        (a map that shrinks a long protrusion by orders of magnitude would
        otherwise take many more points there, and the repair that follows
        costs in proportion).

    Returns
    -------
    P, G, X, face, bary : numpy arrays
        The refined triangulation and its pull-back; the first ``len(P)``
        points are the ones given.
    report : dict
        ``tolerance``, ``rounds``, ``inserted`` (points added),
        ``initial_deviation`` and ``deviation`` (the largest of both
        deviations before and after, as a fraction of the diagonal).
    """
    diag = bbox_diagonal(V0)
    limit = tolerance * diag
    budget = int(max_insert * len(P))
    inserted = 0
    rounds = 0
    first = None
    while True:
        cand_face, cand_dev, cand_point = [], [], []
        # original vertices far from the new mesh, by the new face nearest
        dv, near = _distances(V0, X, G)
        far = np.flatnonzero(dv > limit)
        cand_face.append(near[far])
        cand_dev.append(dv[far])
        cand_point.append(S[far])
        worst = float(dv.max(initial=0.0))
        # points of the new faces far from the surface
        Xs = np.einsum("sc,fcj->fsj", _BARY, X[G])
        Ps = np.einsum("sc,fcj->fsj", _BARY, P[G])
        ds, _ = _distances(Xs.reshape(-1, 3), V0, F0)
        ds = ds.reshape(len(G), len(_BARY))
        k = ds.argmax(axis=1)
        dmax = ds[np.arange(len(G)), k]
        far = np.flatnonzero(dmax > limit)
        cand_face.append(far)
        cand_dev.append(dmax[far])
        cand_point.append(Ps[far, k[far]])
        worst = max(worst, float(dmax.max(initial=0.0)))
        # faces whose centroid lies far from the surface point under it (a
        # face bridging across a fold can pass close to other surface parts)
        centres = unit_rows(P[G].sum(axis=1))
        under = pull_back(V0, F0, S, centres, locator=locator,
                          orientation=orientation)
        df = np.linalg.norm(under.points - X[G].mean(axis=1), axis=1)
        far = np.flatnonzero(df > limit)
        cand_face.append(far)
        cand_dev.append(df[far])
        cand_point.append(centres[far])
        worst = max(worst, float(df.max(initial=0.0)))
        if first is None:
            first = worst
        if worst <= limit or rounds >= max_rounds or inserted >= budget:
            break
        # one point per new face: the one farthest from where it should be
        cf = np.concatenate(cand_face)
        order = np.argsort(-np.concatenate(cand_dev), kind="stable")
        _, pick = np.unique(cf[order], return_index=True)
        pick = np.sort(pick)[: budget - inserted]        # the farthest first
        Q = unit_rows(np.vstack(cand_point)[order[pick]])
        if len(Q) == 0:
            break
        from scipy.spatial import cKDTree

        gap, _ = cKDTree(P).query(Q)
        Q = Q[gap > _MIN_SEPARATION]
        if len(Q) == 0:
            break
        # points of one round closer than that to each other: keep the first
        pairs = cKDTree(Q).query_pairs(_MIN_SEPARATION, output_type="ndarray")
        if len(pairs):
            Q = np.delete(Q, np.unique(pairs.max(axis=1)), axis=0)
        pb = pull_back(V0, F0, S, Q, locator=locator, orientation=orientation)
        P = np.vstack([P, Q])
        X = np.vstack([X, pb.points])
        face = np.concatenate([face, pb.face])
        bary = np.vstack([bary, pb.bary])
        G = spherical_delaunay(P)
        inserted += len(Q)
        rounds += 1
    report = {
        "tolerance": float(tolerance),
        "rounds": rounds,
        "inserted": inserted,
        "initial_deviation": first / diag if diag > 0 else 0.0,
        "deviation": worst / diag if diag > 0 else 0.0,
    }
    return P, G, X, face, bary, report
