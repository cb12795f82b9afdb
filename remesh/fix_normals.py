"""Repair a pulled-back sphere triangulation where its faces fold over.

A triangulation of the sphere pulled back through a bijective map is closed,
manifold and genus 0, but a coarse new triangle whose corners land on
different sides of a thin or sharply folded part of the surface can face
backwards: its normal opposes the original surface's normal where it lies
(the face of the original mesh under its centroid on the sphere, the measure
of :func:`remesh.normal_flips`).  :func:`fix_normals` repairs such faces
locally, on the sphere, so that the sphere triangulation stays an embedding
and the pulled-back mesh stays closed, manifold and genus 0:

1. edge flips: the diagonal shared by a backward face and a neighbour is
   flipped when the new diagonal is not an edge yet, both new triangles are
   positively wound on the sphere (the two old ones formed a convex
   quadrilateral there) and both new 3D triangles agree with the original
   surface; every flip removes at least one backward face and adds none;
2. relocation: a corner of a backward face moves inside its star on the
   sphere (towards a star face's centroid or far side) when that makes more
   faces of the star agree, every star face staying positively wound;
3. refinement: the longest 3D edge of each backward face that neither can
   repair is split on its sphere arc at
   the point that halves its pulled-back length (both triangles sharing it
   become two), the new vertex pulled back through the map; then flips and
   moves again.

With a distance ``limit`` a face lying farther than it from the surface
counts as bad too, so the same steps keep a remesh near the surface (and
refine it where it is not).

This is a heuristic: it stops after ``max_rounds`` refinements and reports
the backward faces left (some remain on maps made of long thin slivers, such
as the progressive map of a body with long thin legs);
:func:`remesh.sphere_triangulation_remesh` hands those to
:func:`remesh.conform_repair.conforming_repair` and then to
:func:`remesh.cavity.retriangulate_backward`.

All steps are vectorised over the backward faces and repeated a bounded
number of rounds.  The faces are held wound outward *on the sphere*; the
caller reverses them for an inward-wound original.
"""

from __future__ import annotations

import numpy as np

from spherical.sphere.pull_back import barycentric_sum

from .pulled_triangulation import (
    candidate_stars,
    choose_moves,
    match,
    min_angles,
    sphere_dets,
    star_candidates,
    star_incidences,
    surface_agreement,
)

__all__ = ["fix_normals"]

_NEXT = np.array([1, 2, 0])
_PREV = np.array([2, 0, 1])
# a new sphere triangle must have det[a, b, c] above this (unit vectors; the
# determinant is about twice the triangle's area)
_MIN_DET = 1e-15


def _agree(V0, F0, orientation, locator, P, X, T, limit=None):
    """Cosine between each triangle ``T`` (of ``X``) and the original normal.

    ``T`` holds vertex indices wound outward on the sphere ``P``; the normal
    of the original face under the triangle's sphere centroid is the
    reference (wound as the original: ``orientation``).  Positive means the
    triangle faces the same way as the surface; ``<= 0`` is a normal flip.
    """
    if len(T) == 0:
        return np.empty(0)
    return _agree_corners(V0, F0, orientation, locator, P[T], X[T], limit)


def _agree_corners(V0, F0, orientation, locator, Pt, Xt, limit=None):
    """:func:`_agree` of triangles given by their corners, ``(k, 3, 3)``
    arrays on the sphere (``Pt``) and on the surface (``Xt``)."""
    cos, face, bary = surface_agreement(V0, F0, orientation, locator, Pt, Xt)
    if limit is not None:
        # a triangle whose centroid lies farther than ``limit`` from the
        # surface point under it (it bridges across a fold or cuts a tip
        # off) counts as not agreeing, by a small negative margin
        far = np.linalg.norm(barycentric_sum(V0, F0, face, bary)
                             - Xt.mean(axis=1), axis=1) > limit
        # and at the midpoints of its edges
        for k in range(3):
            pm = Pt[:, k] + Pt[:, (k + 1) % 3]
            fm, bm = locator.locate(pm / np.linalg.norm(pm, axis=1)[:, None])
            xm = 0.5 * (Xt[:, k] + Xt[:, (k + 1) % 3])
            far |= np.linalg.norm(barycentric_sum(V0, F0, fm, bm) - xm,
                                  axis=1) > limit
        cos = np.where(far, np.minimum(cos, -1e-3), cos)
    return cos


def _sphere_det(P, T):
    return sphere_dets(P[T])


def _min_angle(X, T):
    """Smallest interior angle (radians) of each 3D triangle."""
    return min_angles(X[T])


def _half_edges(G, n):
    """Keys of the half-edges ``3 f + k`` (``G[f, k] -> G[f, k+1]``), twins."""
    a = G.ravel()
    b = G[:, _NEXT].ravel()
    key = a * n + b
    order = np.argsort(key, kind="stable")
    skey = key[order]
    pos = np.searchsorted(skey, b * n + a)
    twin = order[np.minimum(pos, len(key) - 1)]
    return key, skey, twin


def _flip_round(ctx, G, good, faces, *, improve=False, min_gain=1e-3):
    """Flip edges of ``faces``: those that repair a backward face, and (with
    ``improve``) those that raise the smallest 3D angle of the two triangles
    by more than ``min_gain`` radians without adding a backward face.

    A flip is allowed only when the new diagonal is not an edge yet and both
    new triangles are positively wound on the sphere (the quadrilateral is
    convex there, so the sphere triangulation stays an embedding).  Flips
    touching disjoint faces are applied together; the best one wins where
    they compete.  Returns the new faces, their agreement and the number of
    flips of each kind.
    """
    P, X = ctx["P"], ctx["X"]
    n = len(P)
    if len(faces) == 0:
        return G, good, 0, 0
    key, skey, twin = _half_edges(G, n)
    h = (3 * faces[:, None] + np.arange(3)).ravel()
    t = twin[h]
    h = np.unique(np.minimum(h, t))
    t = twin[h]
    f, k = h // 3, h % 3
    g, kt = t // 3, t % 3
    if not improve:
        keep = ~good[f] | ~good[g]
        f, k, g, kt = f[keep], k[keep], g[keep], kt[keep]
    a, b, c = G[f, k], G[f, _NEXT[k]], G[f, _PREV[k]]
    d = G[g, _PREV[kt]]
    # the new diagonal c-d must not be an edge already
    pos = np.searchsorted(skey, c * n + d)
    exists = skey[np.minimum(pos, len(skey) - 1)] == c * n + d
    T1 = np.stack([c, a, d], axis=1)
    T2 = np.stack([d, b, c], axis=1)
    ok = ~exists & (c != d)
    ok &= (_sphere_det(P, T1) > _MIN_DET) & (_sphere_det(P, T2) > _MIN_DET)
    sel = np.flatnonzero(ok)
    if len(sel) == 0:
        return G, good, 0, 0
    g1 = _agree(*ctx["orig"], P, X, T1[sel], ctx["limit"]) > 0
    g2 = _agree(*ctx["orig"], P, X, T2[sel], ctx["limit"]) > 0
    new_angle = np.minimum(_min_angle(X, T1[sel]), _min_angle(X, T2[sel]))
    old_bad = (~good[f[sel]]).astype(int) + (~good[g[sel]])
    repair = g1 & g2 & (old_bad > 0)
    gain = np.zeros(len(sel))
    if improve:
        old_angle = np.minimum(_min_angle(X, G[f[sel]]), _min_angle(X, G[g[sel]]))
        new_bad = (~g1).astype(int) + (~g2)
        gain = new_angle - old_angle
        better = (new_bad <= old_bad) & (gain > min_gain)
    else:
        better = np.zeros(len(sel), dtype=bool)
    use = repair | better
    sel, g1, g2, new_angle, repair, gain = (x[use] for x in
                                            (sel, g1, g2, new_angle, repair, gain))
    if len(sel) == 0:
        return G, good, 0, 0
    # repairs first (by the angle they leave), then improvements by gain
    score = np.where(repair, 10.0 + new_angle, gain)
    pick = match(f[sel], g[sel], score, len(G))
    keep = sel[pick]
    # two flips must not create the same new edge
    lo, hi = np.minimum(c[keep], d[keep]), np.maximum(c[keep], d[keep])
    _, first = np.unique(lo * n + hi, return_index=True)
    first = np.sort(first)
    keep, pick = keep[first], pick[first]
    G = G.copy()
    good = good.copy()
    G[f[keep]] = T1[keep]
    G[g[keep]] = T2[keep]
    good[f[keep]] = g1[pick]
    good[g[keep]] = g2[pick]
    nrep = int(np.sum(repair[pick]))
    return G, good, nrep, len(keep) - nrep


def _near(G, faces, n):
    """Faces sharing a vertex with ``faces``."""
    mark = np.zeros(n, dtype=bool)
    mark[G[faces].ravel()] = True
    return np.flatnonzero(mark[G].any(axis=1))


def _relocate_round(ctx, G, good, *, steps=(0.1, 0.25, 0.4, 0.55, 0.7, 0.85)):
    """Move corners of backward faces inside their star on the sphere.

    Candidate positions lie on the segments from the vertex towards the
    centroid of each face of its star and towards the midpoint of the far
    side of that face (on the sphere); a candidate is valid when every face
    of the star stays positively wound on the sphere, and it is taken when
    it makes more faces of the star agree with the surface (ties: the
    largest smallest 3D angle).  Vertices moved together share no face.
    This is local untangling by vertex relocation (Freitag and Plassmann,
    "Local optimization-based simplicial mesh untangling and improvement",
    IJNME 2000), with the count of agreeing faces as the objective.
    Returns the new agreement and the number of vertices moved.
    """
    P, X = ctx["P"], ctx["X"]
    n, m = len(P), len(G)
    bad = np.flatnonzero(~good)
    if len(bad) == 0:
        return good, 0
    mark = np.zeros(n, dtype=bool)
    mark[G[bad].ravel()] = True
    fi, ci, vv, verts, first, val, gid, a, b = star_incidences(G, mark)
    cand, cg = star_candidates(P, vv, a, b, gid, steps)
    cand, cg, pc, inc, tri, Pt, valid = candidate_stars(P, G, fi, ci, first,
                                                        val, cand, cg)
    face, bary = ctx["locator"].locate(cand)
    V0, F0, orientation, locator = ctx["orig"]
    xc = barycentric_sum(V0, F0, face, bary)
    Xt = X[tri]
    Xt[np.arange(len(pc)), ci[inc]] = xc[pc]
    # agreement of each moved star face
    cosv = _agree_corners(V0, F0, orientation, locator, Pt, Xt, ctx["limit"])
    cur = _agree(V0, F0, orientation, locator, P, X, G[fi], ctx["limit"])
    movers, pick = choose_moves(cosv, cur, pc, gid, cg, fi, valid,
                                min_angles(Xt), m, agree=0.0)
    if len(movers) == 0:
        return good, 0
    k = pick[movers]
    v = verts[movers]
    P = P.copy()
    X = X.copy()
    P[v] = cand[k]
    X[v] = xc[k]
    ctx["P"], ctx["X"] = P, X
    ctx["face"] = ctx["face"].copy()
    ctx["bary"] = ctx["bary"].copy()
    ctx["face"][v] = face[k]
    ctx["bary"][v] = bary[k]
    star = np.unique(fi[np.isin(gid, movers)])
    good = good.copy()
    good[star] = _agree(V0, F0, orientation, locator, P, X, G[star],
                        ctx["limit"]) > 0
    return good, len(v)


def _balanced_points(ctx, pa, pb, steps=16):
    """Point on each sphere arc ``pa -> pb`` halving its pulled-back length.

    The arc is sampled at ``steps`` intervals and pulled back; the sample
    where the cumulative 3D length of that polyline passes half its total is
    chosen (interior samples only, so the point is strictly inside the arc).
    """
    V0, F0 = ctx["orig"][0], ctx["orig"][1]
    t = np.linspace(0.0, 1.0, steps + 1)
    Q = pa[:, None, :] * (1 - t)[None, :, None] + pb[:, None, :] * t[None, :, None]
    Q /= np.linalg.norm(Q, axis=2)[..., None]
    q = len(pa)
    face, bary = ctx["locator"].locate(Q.reshape(-1, 3))
    Y = barycentric_sum(V0, F0, face, bary).reshape(q, steps + 1, 3)
    seg = np.linalg.norm(np.diff(Y, axis=1), axis=2)
    cum = np.cumsum(seg, axis=1)[:, :-1]           # length up to samples 1..steps-1
    half = 0.5 * seg.sum(axis=1)
    j = 1 + np.argmin(np.abs(cum - half[:, None]), axis=1)
    pick = np.arange(q) * (steps + 1) + j
    return (Q.reshape(-1, 3)[pick], face[pick], bary[pick],
            Y.reshape(-1, 3)[pick])


def _split_round(ctx, G, good):
    """Split the longest 3D edge of each backward face.

    The new vertex is the point of the edge's sphere arc that halves its
    pulled-back length (:func:`_balanced_points`).  An edge is split only
    when no other split in this round touches one of its two faces (the
    longest edge wins); the rest wait for the next round.  Returns the new
    faces, their agreement, the number of new vertices and the faces
    touched; ``ctx`` gets the new points.
    """
    P, X = ctx["P"], ctx["X"]
    n = len(P)
    bad = np.flatnonzero(~good)
    if len(bad) == 0:
        return G, good, 0, np.empty(0, dtype=np.int64)
    _, _, twin = _half_edges(G, n)
    # only the backward faces: splitting the long faces around them too
    # (tried) spreads new long faces along a map's thin slivers and stalls
    # the repair there
    T = G[bad]
    ln = np.stack([np.linalg.norm(X[T[:, (k + 1) % 3]] - X[T[:, k]], axis=1)
                   for k in range(3)], axis=1)
    k = np.argmax(ln, axis=1)
    h = 3 * bad + k
    t = twin[h]
    f, g = h // 3, t // 3
    kt = t % 3
    score = ln[np.arange(len(bad)), k]
    keep = match(f, g, score, len(G))
    # a pair of backward faces may both pick their shared edge: split it once
    lo = np.minimum(h[keep], t[keep])
    _, first = np.unique(lo, return_index=True)
    keep = keep[first]
    f, g, k, kt = f[keep], g[keep], k[keep], kt[keep]
    a, b, c = G[f, k], G[f, _NEXT[k]], G[f, _PREV[k]]
    d = G[g, _PREV[kt]]
    mid, face, bary, xm = _balanced_points(ctx, P[a], P[b])
    q = n + np.arange(len(keep))
    ctx["P"] = np.vstack([P, mid])
    ctx["X"] = np.vstack([ctx["X"], xm])
    ctx["face"] = np.concatenate([ctx["face"], face])
    ctx["bary"] = np.vstack([ctx["bary"], bary])
    G = G.copy()
    G[f] = np.stack([a, q, c], axis=1)
    G[g] = np.stack([b, q, d], axis=1)
    new = np.vstack([np.stack([q, b, c], axis=1), np.stack([q, a, d], axis=1)])
    G = np.vstack([G, new])
    touched = np.concatenate([f, g, np.arange(len(G) - len(new), len(G))])
    good = np.concatenate([good, np.ones(len(new), dtype=bool)])
    good[touched] = _agree(*ctx["orig"], ctx["P"], ctx["X"], G[touched],
                           ctx["limit"]) > 0
    return G, good, len(keep), touched


def fix_normals(V0, F0, P, G, X, face, bary, *, locator, orientation=1,
                max_rounds=30, max_flip_rounds=10, relocate=True, patience=6,
                max_insert=0.25, limit=None):
    """Repair backward faces of a pulled-back sphere triangulation.

    Parameters
    ----------
    V0 : (n, 3) numpy float64 array
    F0 : (m, 3) numpy int64 array
        The original mesh (validated).
    P : (k, 3) numpy float64 array
        Points on the unit sphere.
    G : (l, 3) numpy int64 array
        Their triangulation, wound outward on the sphere, closed.
    X : (k, 3) numpy float64 array
        ``P`` pulled back to the surface; ``face``, ``bary`` where it lies.
    face : (k,) numpy int64 array
    bary : (k, 3) numpy float64 array
    locator : spherical.sphere.locate.SphereLocator
        Built for ``(S, F0)``, ``S`` the original's bijective spherical map.
    orientation : {1, -1}, default: 1
        Winding of ``F0``.
    max_rounds : int, default: 30
        Refinement rounds (each splits edges of the backward faces left,
        then flips and relocates again); the repair stops earlier when no
        backward face is left.
    max_flip_rounds : int, default: 10
        At most this many flip and relocation rounds after each refinement
        (they stop earlier when a round changes nothing).
    relocate : bool, default: True
        Also move corners of backward faces inside their star on the sphere.
    patience : int, default: 6
        Stop when this many refinement rounds in a row found no state with
        fewer backward faces than the best one.
    max_insert : float, default: 0.25
        Stop refining once the inserted points exceed this fraction of ``P``.
    limit : float, optional
        Also repair faces lying farther than this from the surface (at their
        centroid or an edge midpoint, against the surface point under it),
        so that the flips and moves keep a remesh near the surface; faces
        facing backwards come first in choosing the state to return.

    Returns
    -------
    P, G, X, face, bary : numpy arrays
        The repaired triangulation (``G`` wound outward on the sphere) with
        the inserted points appended at the end.
    report : dict
        ``initial`` (backward faces before), ``flips``, ``moved`` (vertices
        relocated; both counted over all rounds), ``rounds`` (refinement
        rounds run), ``kept_round`` (the round whose state is returned: the
        one with the fewest backward faces), ``inserted`` (its new vertices)
        and ``remaining`` (its backward faces); with a ``limit``,
        ``initial_far`` and ``far`` (faces only too far away, before and
        after).
    """
    ctx = {"P": P, "X": X, "face": face, "bary": bary, "locator": locator,
           "orig": (V0, F0, orientation, locator), "limit": limit}
    good = _agree(V0, F0, orientation, locator, P, X, G, limit) > 0
    nback = int(np.sum(~good))
    if limit is not None:
        nback = int(np.sum(_agree(V0, F0, orientation, locator, P, X, G) <= 0))
    report = {"initial": nback, "flips": 0, "moved": 0,
              "inserted": 0, "rounds": 0, "remaining": 0}
    if limit is not None:
        report["initial_far"] = int(np.sum(~good)) - nback
    rounds = 0
    n0 = len(P)
    best = None
    touched = np.empty(0, dtype=np.int64)
    while True:
        for _ in range(max_flip_rounds):
            bad = np.flatnonzero(~good)
            G, good, nr, _ = _flip_round(ctx, G, good, bad)
            active = _near(G, np.concatenate([np.flatnonzero(~good), touched]),
                           len(ctx["P"]))
            G, good, nr2, ni = _flip_round(ctx, G, good, active, improve=True)
            report["flips"] += nr + nr2 + ni
            nm = 0
            if relocate and not good.all():
                good, nm = _relocate_round(ctx, G, good)
                report["moved"] += nm
            if nr + nr2 + ni + nm == 0:
                break
        nbad = int(np.sum(~good))
        if limit is not None:
            # faces facing backwards first, then those only too far away
            nback = int(np.sum(_agree(V0, F0, orientation, locator, ctx["P"],
                                      ctx["X"], G) <= 0))
            nbad = (nback, nbad)
        else:
            nbad = (nbad, nbad)
        if best is None or nbad < best[0]:
            # refinement can also make things worse (new long faces around
            # a split): the state with the fewest backward faces is returned
            # (the steps never modify arrays in place, so references do)
            best = (nbad, rounds, ctx["P"], G, ctx["X"], ctx["face"], ctx["bary"])
        if (nbad[1] == 0 or rounds >= max_rounds or rounds - best[1] >= patience
                or len(ctx["P"]) - n0 > max_insert * n0):
            break
        rounds += 1
        G, good, ns, touched = _split_round(ctx, G, good)
    nbad, kept, P, G, X, face, bary = best
    report["rounds"] = rounds
    report["kept_round"] = kept
    report["inserted"] = int(len(P) - n0)
    report["remaining"] = nbad[0]
    if limit is not None:
        report["far"] = nbad[1] - nbad[0]
    return P, G, X, face, bary, report
