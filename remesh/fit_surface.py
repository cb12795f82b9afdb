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
from .pulled_triangulation import (
    AGREE,
    MIN_DET,
    PulledTriangulation,
    match,
    sphere_dets,
)
from .spherical_delaunay import spherical_delaunay

__all__ = ["fit_to_surface", "split_far_faces", "check_tolerance", "TOLERANCE",
           "REPAIR_SLACK"]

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


def split_far_faces(V0, F0, P, G, X, face, bary, *, locator, orientation, limit,
                    max_rounds=4, max_insert=0.05):
    """Split faces that lie too far from the surface.

    The last step of a remesh that follows the surface: the repairs before it
    (flips, moves, re-triangulated cavities) can leave long slivers that
    bridge over a neck of the surface, their middle farther from it than
    their corners.  Each face with a point farther than ``limit`` from the
    surface (nearest distance, at the points :func:`fit_to_surface` checks)
    is split, in rounds (no face in two splits of a round): one of its edges,
    the longest first, at the middle of its sphere arc (or a third of the way
    along it either way), or else the face itself at its farthest point; the
    new point is pulled back onto the surface.  A split is made only when its
    new faces are positively wound on the sphere and face the way of the
    surface under them, so no face turns backwards and the triangulation
    stays a closed embedding.

    Parameters
    ----------
    V0, F0 : numpy arrays
        The original mesh.
    P, G, X, face, bary : numpy arrays
        A closed sphere triangulation wound outward on the sphere and its
        pull-back.
    locator : spherical.sphere.locate.SphereLocator
        Point location in the original's spherical map.
    orientation : {1, -1}
        Winding of ``F0``.
    limit : float
        Largest distance allowed, in the mesh's units.
    max_rounds : int, default: 4
    max_insert : float, default: 0.05
        At most this fraction of ``len(P)`` points is added, the farthest
        faces first.

    Returns
    -------
    P, G, X, face, bary : numpy arrays
    report : dict
        ``far`` faces before, ``far_left`` after, ``splits`` made,
        ``initial_deviation`` and ``deviation`` (the largest distance before
        and after, in units of ``limit``).
    """
    T = PulledTriangulation(V0, F0, P, G, X, face, bary, locator=locator,
                            orientation=orientation)
    budget = int(max_insert * len(P))
    splits = 0
    first = None
    for rounds in range(max_rounds + 1):
        Xs = np.einsum("sc,fcj->fsj", _BARY, T.X[T.G])
        d, _ = _distances(Xs.reshape(-1, 3), V0, F0)
        d = d.reshape(len(T.G), len(_BARY))
        dev = d.max(axis=1)
        far = np.flatnonzero(dev > limit)
        if first is None:
            first, first_dev = len(far), float(dev.max(initial=0.0))
        if not len(far) or rounds == max_rounds or splits >= budget:
            break
        edge, face_in = _far_candidates(T, far, d[far].argmax(axis=1))
        ef, eh, eQ, epull = edge
        ff, fQ, fpull = face_in
        # one split per far face (its first allowed candidate), no face in two
        cand_f = np.concatenate([ef, ff])
        other = np.concatenate([T.twin[eh] // 3, ff])
        _, pick = np.unique(cand_f, return_index=True)
        keep = pick[match(cand_f[pick], other[pick], dev[cand_f[pick]], len(T.G))]
        keep = keep[np.argsort(-dev[cand_f[keep]], kind="stable")][: budget - splits]
        if not len(keep):
            break
        ke, kf = keep[keep < len(ef)], keep[keep >= len(ef)] - len(ef)
        T.split(eh[ke], eQ[ke], *(x[ke] for x in epull))
        T.insert(ff[kf], fQ[kf], *(x[kf] for x in fpull))
        splits += len(keep)
    P, G, X, face, bary = T.arrays()
    scale = 1.0 / limit if limit > 0 else 0.0
    report = {"far": int(first), "far_left": int(len(far)), "splits": int(splits),
              "initial_deviation": float(first_dev * scale),
              "deviation": float(dev.max(initial=0.0) * scale)}
    return P, G, X, face, bary, report


def _far_candidates(T, far, worst):
    """The allowed splits of the faces ``far`` (``worst``: the index in
    ``_BARY`` of each one's farthest point), in the order they are preferred:
    ``(faces, half-edges, points, (face, bary, X))`` of the edge splits and
    ``(faces, points, (face, bary, X))`` of the splits at the farthest point."""
    L = T.face_lengths(far)
    ranks = np.argsort(-L, axis=1)                    # longest edge first
    ef, eh, et = [], [], []
    for j in range(3):
        for t in (0.5, 1 / 3, 2 / 3):
            ef.append(far)
            eh.append(3 * far + ranks[:, j])
            et.append(np.full(len(far), t))
    ef, eh, et = np.concatenate(ef), np.concatenate(eh), np.concatenate(et)
    a, b = T.ends(eh)
    Q = T.arc_points(a, b, et)
    fq, bq, xq = T.pull(Q)
    ok = _allowed(T, *T.split_corners(eh, Q, xq))
    edge = (ef[ok], eh[ok], Q[ok], (fq[ok], bq[ok], xq[ok]))
    # the face itself at its farthest point
    R = unit_rows(np.einsum("fc,fcj->fj", _BARY[worst], T.P[T.G[far]]))
    gq, cq, yq = T.pull(R)
    ok = _allowed(T, *T.insert_corners(far, R, yq))
    face_in = (far[ok], R[ok], (gq[ok], cq[ok], yq[ok]))
    return edge, face_in


def _allowed(T, Pt, Xt):
    """Whether every triangle of each candidate, ``(s, k, 3, 3)`` corners on
    the sphere and on the surface, is positively wound on the sphere and
    faces the way of the surface under it."""
    s, k = Pt.shape[:2]
    ok = (sphere_dets(Pt.reshape(-1, 3, 3)) > MIN_DET).reshape(s, k).all(axis=0)
    cos = T.agreement_corners(Pt[:, ok].reshape(-1, 3, 3), Xt[:, ok].reshape(-1, 3, 3))
    ok[ok] = (cos.reshape(s, -1) > AGREE).all(axis=0)
    return ok
