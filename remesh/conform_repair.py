"""Repair the backward faces a pulled-back sphere triangulation keeps.

The second repair of :func:`remesh.sphere_triangulation_remesh`, run where
:func:`remesh.fix_normals.fix_normals` (flips, moves and splits that also
keep the remesh near the surface) leaves faces facing backwards.

Backward faces are measured as in :func:`remesh.normal_flips`.
:func:`conforming_repair` mends them locally, on the sphere, keeping the
sphere triangulation an embedding (the remesh closed, manifold, genus 0):

1. edge flips: an edge of a backward face is flipped when its two faces form
   a convex quadrilateral on the sphere and the flip leaves fewer backward
   faces among the two (repeated while any such flip is left);
2. refinement by longest-edge bisection (Rivara's LEPP): each backward face
   left has its longest 3D edge split, or, when the face across that edge
   has a longer one, the longest edge of the first face along that path
   whose longest edge is shared with the next (so that the neighbours are
   halved along their longest edges too and no sliver appears); the new
   vertex lies on the edge's sphere arc, near the point that halves its
   pulled-back length, and is pulled back through the map; then flips again;
3. conforming: where faces are still backward, the original vertices and
   edges under each connected group of them are inserted
   (:func:`remesh.conform_original.conform_to_original`, a local common
   refinement), within a budget proportional to the group's original edges;
   a group whose conforming does not finish within it, or does not leave
   fewer backward faces, is undone.

Every loop is bounded by a function of the faces being repaired, and the
result never has more backward faces than the input (a repair that would
leave more is not applied).

A backward face is a new triangle too coarse for the surface under it: its
corners sit around a long thin protrusion or on both sides of a sharp fold,
where the map's pull-back bends within one triangle.  Halving it shrinks
that bend geometrically, and a triangle inside one face of the original map
is an exact affine copy of a piece of that face, so the refinement ends
where the new triangles are about as fine as the original ones there (a few
levels below the grid on a limb that the map shrinks).  After the repair,
edges inside the repaired places are flipped where that raises the smallest
3D angle of their two triangles without adding a backward face.

The vertices of the input triangulation are kept as the first rows
(unchanged but for the corners that relocation moves); the faces change only
around the repaired places.  All steps are
vectorised over the backward faces (:class:`remesh.pulled_triangulation.PulledTriangulation`
edits the triangulation in place, matching twins only around each edit),
so a round costs time in proportion to the faces it repairs, not to the mesh.
The faces are held wound outward *on the sphere*; the caller reverses them
for an inward-wound original.
"""

from __future__ import annotations

import numpy as np

from spherical.mesh.geometry import unit_rows

from .conform_original import conform_to_original
from .pulled_triangulation import (
    AGREE,
    MIN_DET,
    PulledTriangulation,
    candidate_stars,
    choose_moves,
    match,
    match_touching,
    min_angles,
    sphere_dets,
    star_candidates,
    star_incidences,
)

__all__ = ["conforming_repair", "repair_flips", "improve_flips", "refine_faces", "relocate",
           "balanced_points", "bend_points"]

_K3 = np.arange(3)


def _edges_of(T, faces, *, both=False):
    """One half-edge per edge of ``faces`` (the lower id of the two); with
    ``both``, only the edges whose two faces are both in ``faces``."""
    h = (3 * faces[:, None] + _K3).ravel()
    t = T.twin[h]
    if both:
        mine = np.zeros(len(T.G), dtype=bool)
        mine[faces] = True
        keep = mine[t // 3]
        h, t = h[keep], t[keep]
    return np.unique(np.minimum(h, t))


def repair_flips(T, *, max_iter=50):
    """Flip edges of backward faces while that leaves fewer backward faces.

    A flip is allowed when the two faces of the edge form a convex
    quadrilateral on the sphere (both new triangles positively wound), and
    taken when the two new triangles have fewer backward faces than the two
    old ones; ties are broken by the agreement left.  Flips that share no
    face are applied together, the best one where they compete, and the
    round is repeated until no flip helps.  Every flip removes a backward
    face, so this ends.  Returns the number of flips.
    """
    total = 0
    for _ in range(max_iter):
        bad = T.backward()
        if len(bad) == 0:
            break
        h = _edges_of(T, bad)
        f, g, T1, T2 = T.flip_rows(h)
        ok = ((sphere_dets(T.P[T1]) > MIN_DET) & (sphere_dets(T.P[T2]) > MIN_DET)
              & (T1[:, 0] != T1[:, 2]))
        sel = np.flatnonzero(ok)
        if len(sel) == 0:
            break
        c1, c2 = T.agreement(T1[sel]), T.agreement(T2[sel])
        old = (T.cos[f[sel]] <= AGREE).astype(int) + (T.cos[g[sel]] <= AGREE)
        new = (c1 <= AGREE).astype(int) + (c2 <= AGREE)
        use = new < old
        if not use.any():
            break
        sel = sel[use]
        score = (old - new)[use] + 0.25 * (1.0 + np.minimum(c1, c2)[use])
        pick = match(f[sel], g[sel], score, len(T.G))
        T.flip(h[sel[pick]])
        total += len(pick)
    return total


def improve_flips(T, faces, *, max_iter=8, min_gain=1e-3):
    """Flip edges inside ``faces`` that raise the smallest 3D angle.

    An edge is flipped when both its faces are in ``faces``, the quadrilateral
    is convex on the sphere, the smallest 3D angle of the two triangles grows
    by more than ``min_gain`` radians and no backward face is added.  Faces
    made by the flips join ``faces``' region (same indices).  Returns the
    number of flips.
    """
    total = 0
    faces = np.asarray(faces, dtype=np.int64)
    for _ in range(max_iter):
        if len(faces) == 0:
            break
        h = _edges_of(T, faces, both=True)
        if len(h) == 0:
            break
        f, g, T1, T2 = T.flip_rows(h)
        ok = ((sphere_dets(T.P[T1]) > MIN_DET) & (sphere_dets(T.P[T2]) > MIN_DET)
              & (T1[:, 0] != T1[:, 2]))
        old_ang = np.minimum(min_angles(T.X[T.G[f]]), min_angles(T.X[T.G[g]]))
        new_ang = np.minimum(min_angles(T.X[T1]), min_angles(T.X[T2]))
        gain = new_ang - old_ang
        sel = np.flatnonzero(ok & (gain > min_gain))
        if len(sel) == 0:
            break
        c1, c2 = T.agreement(T1[sel]), T.agreement(T2[sel])
        old = (T.cos[f[sel]] <= AGREE).astype(int) + (T.cos[g[sel]] <= AGREE)
        new = (c1 <= AGREE).astype(int) + (c2 <= AGREE)
        sel = sel[new <= old]
        if len(sel) == 0:
            break
        pick = match(f[sel], g[sel], gain[sel], len(T.G))
        T.flip(h[sel[pick]])
        total += len(pick)
    return total


def balanced_points(T, a, b, *, steps=16, margin=0.25):
    """Point of each sphere arc ``P[a] -> P[b]`` halving its pulled-back length.

    The arc is sampled at ``steps`` intervals and pulled back; of the samples
    at least ``margin`` of the arc away from both ends, the one where the
    cumulative 3D length of that polyline comes closest to half its total is
    chosen.  The margin keeps the point away from the ends on the sphere too,
    so that halving an edge where the map stretches one end does not leave a
    sliver on the sphere.  Returns the fractions of the arcs (by chord).
    """
    t = np.linspace(0.0, 1.0, steps + 1)
    q = len(a)
    _, _, Y = T.pull(T.arc_samples(a, b, t).reshape(-1, 3))
    Y = Y.reshape(q, steps + 1, 3)
    seg = np.linalg.norm(np.diff(Y, axis=1), axis=2)
    cum = np.cumsum(seg, axis=1)[:, :-1]     # length up to samples 1..steps-1
    half = 0.5 * seg.sum(axis=1)
    lo = max(1, int(np.ceil(margin * steps)))
    hi = max(lo, steps - lo)
    j = lo + np.argmin(np.abs(cum[:, lo - 1:hi] - half[:, None]), axis=1)
    return t[j]


def _deviation(Y0, Ym, Y1):
    """Distance of ``Ym`` from the line ``Y0 Y1``, relative to ``|Y1 - Y0|``."""
    d = Y1 - Y0
    L2 = np.einsum("ij,ij->i", d, d)
    w = Ym - Y0
    cr = np.cross(d, w)
    return np.sqrt(np.einsum("ij,ij->i", cr, cr)) / np.where(L2 > 0, L2, 1.0)


def bend_points(T, a, b, *, steps=8, iters=14):
    """Where the pull-back of each sphere arc ``P[a] -> P[b]`` bends most.

    Inside one face of the original map a great-circle arc pulls back to a
    straight segment (its central projection onto the face's plane is a
    line), so the pulled-back arc is a polyline that bends only where it
    crosses an original edge: over a fold of the surface, or where the map
    stretches the two faces differently.  The arc is sampled at ``steps``
    intervals, the sample farthest (relatively) from the line through its
    two neighbours brackets the sharpest bend, and the bracket is halved
    ``iters`` times, keeping the half whose middle strays more from its
    chord.  Returns ``(cos, t)``: the cosine of the turning angle there (1
    for a straight pull-back) and the fraction of the arc (by chord).
    """
    q = len(a)
    r = np.arange(q)
    t = np.linspace(0.0, 1.0, steps + 1)
    fs, _, Y = T.pull(T.arc_samples(a, b, t).reshape(-1, 3))
    Y = Y.reshape(q, steps + 1, 3)
    dev = np.stack([_deviation(Y[:, j - 1], Y[:, j], Y[:, j + 1])
                    for j in range(1, steps)], axis=1)
    j = 1 + np.argmax(dev, axis=1)
    t0, t1 = t[j - 1], t[j + 1]
    Y0, Y1 = Y[r, j - 1], Y[r, j + 1]
    tm, Ym = t[j], Y[r, j]
    for _ in range(iters):
        tl, tr = 0.5 * (t0 + tm), 0.5 * (tm + t1)
        _, _, Yq = T.pull(np.concatenate([T.arc_points(a, b, tl),
                                          T.arc_points(a, b, tr)]))
        Yl, Yr = Yq[:q], Yq[q:]
        left = _deviation(Y0, Yl, Ym) >= _deviation(Ym, Yr, Y1)
        L = left[:, None]
        t0, t1 = np.where(left, t0, tm), np.where(left, tm, t1)
        Y0, Y1 = np.where(L, Y0, Ym), np.where(L, Ym, Y1)
        tm, Ym = np.where(left, tl, tr), np.where(L, Yl, Yr)
    u, v = Ym - Y0, Y1 - Ym
    den = np.linalg.norm(u, axis=1) * np.linalg.norm(v, axis=1)
    cos = np.where(den > 0, np.einsum("ij,ij->i", u, v) / np.where(den > 0, den, 1.0), 1.0)
    return cos, tm, fs.reshape(q, steps + 1)


#: original vertices where the surface turns more sharply than this (the
#: smallest cosine between a face normal and the vertex normal, see
#: :func:`remesh.pulled_triangulation.vertex_sharpness`) are candidate
#: positions for new or moved vertices: the tip of a protrusion or a point of
#: a sharp fold, where a new triangle needs a corner to follow the surface
SHARP = 0.9


def _lepp(T, faces, depth=12):
    """The edge to bisect for each face: its longest edge, or the terminal
    edge of its longest-edge propagating path (Rivara)."""
    L = T.face_lengths(faces)
    k = np.argmax(L, axis=1)
    h = 3 * faces + k
    lh = L[np.arange(len(faces)), k]
    for _ in range(depth):
        g = T.twin[h] // 3
        Lg = T.face_lengths(g)
        kg = np.argmax(Lg, axis=1)
        lg = Lg[np.arange(len(g)), kg]
        longer = lg > lh * (1.0 + 1e-9)
        if not longer.any():
            break
        h = np.where(longer, 3 * g + kg, h)
        lh = np.where(longer, lg, lh)
    return h


def _inside(T, faces, Q):
    """Whether each point ``Q[i]`` lies strictly inside sphere face
    ``faces[i]`` (each of the three sub-triangles wound positively)."""
    Pt = T.P[T.G[faces]]
    ok = np.ones(len(faces), dtype=bool)
    for k in range(3):
        Ps = Pt.copy()
        Ps[:, k] = Q
        ok &= sphere_dets(Ps) > MIN_DET
    return ok


def _quad(T, h):
    """Corners ``a, b, c, d`` of the two faces of half-edges ``h`` (``a -> b``
    in the first face, ``c`` and ``d`` opposite it in the first and second)."""
    t = T.twin[h]
    f, k = h // 3, h % 3
    g, kt = t // 3, t % 3
    return (T.G[f, k], T.G[f, (k + 1) % 3], T.G[f, (k + 2) % 3],
            T.G[g, (kt + 2) % 3])


def _star_corners(kind, P, X, idx, Pq, Xq):
    """Corners of the triangles around a new point ``q``: ``kind`` 0 puts it
    in the quadrilateral ``a, b, c, d`` of an edge (four triangles), 1 inside
    the face ``a, b, c`` (three, the fourth repeats the third)."""
    a, b, c, d = idx
    quad = [(a, None, c), (None, b, c), (b, None, d), (None, a, d)]
    tri = [(a, b, None), (b, c, None), (c, a, None), (c, a, None)]
    Pt, Xt = [], []
    for (u, v, w), (u2, v2, w2) in zip(quad, tri):
        rows_p, rows_x = [], []
        for x, x2 in ((u, u2), (v, v2), (w, w2)):
            pq = np.where(kind[:, None] == 0,
                          P[x] if x is not None else Pq, P[x2] if x2 is not None else Pq)
            xq = np.where(kind[:, None] == 0,
                          X[x] if x is not None else Xq, X[x2] if x2 is not None else Xq)
            rows_p.append(pq)
            rows_x.append(xq)
        Pt.append(np.stack(rows_p, axis=1))
        Xt.append(np.stack(rows_x, axis=1))
    return np.stack(Pt), np.stack(Xt)


def refine_faces(T, faces):
    """Add one vertex at each face of ``faces``, where it leaves the fewest
    backward faces.

    For each face, new vertices are tried inside the quadrilateral of each of
    its edges (the edge is then removed and the vertex joined to the four
    corners: an edge split when the vertex lies on the edge's arc) and
    inside the face itself (the face becomes three): on each edge's arc where
    its pull-back bends most (:func:`bend_points`: the crossing of a fold or
    of a jump in the map's stretch), near the middle of its pulled-back
    length (:func:`balanced_points`) and at fixed fractions; inside the
    quadrilateral between the edge and either opposite corner; at original
    vertices where the surface turns sharply that lie inside the face; at
    the face's centroid and towards its corners.  Every candidate whose
    triangles are all positively wound on the sphere is measured, and the
    one with the fewest backward triangles (then the best agreement of the
    worst one) is taken for the face when it leaves fewer backward faces
    than there were; otherwise the face's longest-edge path edge
    (:func:`_lepp`) is bisected (the face is too coarse for any local
    change, so it is made finer).  Changes that share no face are applied
    together, the best first.  Returns the number of new vertices.
    """
    if len(faces) == 0:
        return 0
    q = len(faces)
    r = np.arange(q)
    P, X = T.P, T.X
    h3 = (3 * faces[:, None] + _K3).ravel()
    a3, b3 = T.ends(h3)
    _, tb, fs = bend_points(T, a3, b3)
    tl = balanced_points(T, a3, b3)
    A, B, C, D = _quad(T, h3)
    # points in each edge's quadrilateral, (3 q, s, 3)
    pts = [T.arc_points(a3, b3, tb), T.arc_points(a3, b3, tl)]
    pts += [T.arc_points(a3, b3, np.full(3 * q, w)) for w in (0.5, 0.3, 0.7)]
    for w in (0.5, 1.0, 2.0):
        pts += [unit_rows(P[A] + P[B] + w * P[C]), unit_rows(P[A] + P[B] + w * P[D])]
    Qe = np.stack(pts, axis=1)
    ne = Qe.shape[1]
    # points inside the face, (q, s2, 3)
    G = T.G[faces]
    Pf = P[G]
    fp = [unit_rows(Pf.sum(axis=1))]
    for k in range(3):
        fp.append(unit_rows(Pf.sum(axis=1) + Pf[:, k]))
    # sharp original vertices inside the face
    cf = np.concatenate([fs.reshape(q, -1), T.face[G]], axis=1)
    cv = T.F0[cf].reshape(q, -1)
    cs = T.sharpness[cv]
    cs = np.where(_inside_many(T, faces, cv), cs, np.inf)
    j = np.argmin(cs, axis=1)
    vin = np.where(np.isfinite(cs[r, j]) & (cs[r, j] < SHARP), cv[r, j], -1)
    fp.append(np.where((vin >= 0)[:, None], T.S0[np.maximum(vin, 0)], fp[0]))
    Qf = np.stack(fp, axis=1)
    nf = Qf.shape[1]
    # every candidate: kind 0 (edge quadrilateral, h) or 1 (face)
    kind = np.concatenate([np.zeros(3 * q * ne, dtype=np.int64),
                           np.ones(q * nf, dtype=np.int64)])
    owner = np.concatenate([np.repeat(r, 3 * ne), np.repeat(r, nf)])
    hc = np.concatenate([np.repeat(h3, ne), np.repeat(3 * faces, nf)])
    Q = np.concatenate([Qe.reshape(-1, 3), Qf.reshape(-1, 3)])
    a, b, c, d = _quad(T, hc)
    fidx = np.repeat(G, nf, axis=0)
    a = np.where(kind == 0, a, np.concatenate([a[:3 * q * ne], fidx[:, 0]]))
    b = np.where(kind == 0, b, np.concatenate([b[:3 * q * ne], fidx[:, 1]]))
    c = np.where(kind == 0, c, np.concatenate([c[:3 * q * ne], fidx[:, 2]]))
    face, bary, Xq = T.pull(Q)
    Pt, Xt = _star_corners(kind, P, X, (a, b, c, d), Q, Xq)
    ns = Pt.shape[0]
    det = sphere_dets(Pt.reshape(-1, 3, 3)).reshape(ns, -1)
    ok = (det > MIN_DET).all(axis=0)
    cos = np.full((ns, len(Q)), -1.0)
    cos[:, ok] = T.agreement_corners(Pt[:, ok].reshape(-1, 3, 3),
                                     Xt[:, ok].reshape(-1, 3, 3)).reshape(ns, -1)
    f0 = hc // 3
    g0 = np.where(kind == 0, T.twin[hc] // 3, f0)
    old = (T.cos[f0] <= AGREE).astype(int) + np.where(kind == 0, T.cos[g0] <= AGREE, 0)
    nbad = (cos <= AGREE)
    nbad[3] &= kind == 0          # a face insertion makes three triangles
    new = nbad.sum(axis=0)
    worst = np.where(kind == 0, cos.min(axis=0), cos[:3].min(axis=0))
    score = np.where(ok, (old - new) + 0.25 * (1.0 + worst), -np.inf)
    best = np.full(q, -np.inf)
    np.maximum.at(best, owner, score)
    win = np.flatnonzero((score == best[owner]) & (score > 0.5))   # old - new >= 1
    _, first = np.unique(owner[win], return_index=True)
    win = win[first]
    stuck = np.ones(q, dtype=bool)
    stuck[owner[win]] = False
    # faces no change improves: bisect their longest-edge path edge
    hl = _lepp(T, faces[stuck])
    hl = np.unique(np.minimum(hl, T.twin[hl]))
    al, bl = T.ends(hl)
    Ql = T.arc_points(al, bl, balanced_points(T, al, bl))
    fl, bal, Xl = T.pull(Ql)
    Pl = T.split_corners(hl, Ql, Xl)[0]
    okl = (sphere_dets(Pl.reshape(-1, 3, 3)).reshape(4, -1) > MIN_DET).all(axis=0)
    hl, Ql, fl, bal, Xl = hl[okl], Ql[okl], fl[okl], bal[okl], Xl[okl]
    # apply changes sharing no face
    nw, nl = len(win), len(hl)
    cid = np.concatenate([np.arange(nw), np.arange(nw), nw + np.arange(nl), nw + np.arange(nl)])
    cfaces = np.concatenate([f0[win], g0[win], hl // 3, T.twin[hl] // 3])
    cscore = np.concatenate([10.0 + score[win], T.lengths(hl) / (1.0 + T.lengths(hl).max() if nl else 1.0)])
    pick = match_touching(cid, cfaces, cscore, len(T.G))
    pw, pl = win[pick[pick < nw]], pick[pick >= nw] - nw
    e = pw[kind[pw] == 0]
    fi = pw[kind[pw] == 1]
    T.split(hc[e], Q[e], face[e], bary[e], Xq[e])
    T.insert(f0[fi], Q[fi], face[fi], bary[fi], Xq[fi])
    T.split(hl[pl], Ql[pl], fl[pl], bal[pl], Xl[pl])
    return len(pw) + len(pl)


def relocate(T, *, steps=(0.1, 0.25, 0.4, 0.55, 0.7, 0.85), movable=None):
    """Move corners of backward faces inside their star on the sphere.

    Candidate positions lie on the segments from the vertex towards the
    centroid of each face of its star and towards the midpoint of the far
    side of that face (on the sphere), and at the original vertices where
    the surface turns sharply that lie in the star; a candidate is valid when
    every face of the star stays positively wound on the sphere, and it is
    taken when it makes more faces of the star agree with the surface (ties:
    less backward, then the largest smallest 3D angle).  Vertices moved
    together share no face.  This is local untangling by vertex relocation
    (Freitag and Plassmann, "Local optimization-based simplicial mesh
    untangling and improvement", IJNME 2000), with the count of agreeing
    faces as the objective.  ``movable`` (bool per vertex) restricts which
    vertices may move.  Returns the number of vertices moved.
    """
    P, X, G = T.P, T.X, T.G
    n, m = len(P), len(G)
    bad = T.backward()
    if len(bad) == 0:
        return 0
    mark = np.zeros(n, dtype=bool)
    mark[G[bad].ravel()] = True
    if movable is not None:
        mark &= movable[:n] if len(movable) >= n else np.concatenate(
            [movable, np.ones(n - len(movable), dtype=bool)])
    fi, ci, vv, verts, first, val, gid, a, b = star_incidences(G, mark)
    if len(fi) == 0:
        return 0
    cand, cg = star_candidates(P, vv, a, b, gid, steps)
    if T.S0 is not None:
        # sharp original vertices at the corners of the original faces under
        # the star's corners
        ov = T.F0[T.face[np.concatenate([a, b])]].ravel()
        og = np.repeat(np.concatenate([gid, gid]), 3)
        sh = T.sharpness[ov] < SHARP
        cand = np.vstack([cand, T.S0[ov[sh]]])
        cg = np.concatenate([cg, og[sh]])
    cand, cg, pc, inc, tri, Pt, valid = candidate_stars(P, G, fi, ci, first,
                                                        val, cand, cg)
    keep = valid[pc]
    face, bary, xc = T.pull(cand)
    Xt = X[tri]
    Xt[np.arange(len(pc)), ci[inc]] = xc[pc]
    cosv = np.full(len(pc), -1.0)
    cosv[keep] = T.agreement_corners(Pt[keep], Xt[keep])
    movers, pick = choose_moves(cosv, T.cos[fi], pc, gid, cg, fi, valid,
                                min_angles(Xt), m, agree=AGREE)
    if len(movers) == 0:
        return 0
    k = pick[movers]
    T.move(verts[movers], cand[k], face[k], bary[k], xc[k])
    return len(movers)


def _inside_many(T, faces, cv):
    """Whether original vertex ``cv[i, j]`` lies strictly inside sphere face
    ``faces[i]``, ``(q, s)``."""
    Pt = T.P[T.G[faces]]
    Qv = T.S0[cv]                      # (q, s, 3)
    ok = np.ones(cv.shape, dtype=bool)
    for k in range(3):
        u, w = Pt[:, (k + 1) % 3], Pt[:, (k + 2) % 3]
        ok &= np.einsum("isj,ij->is", Qv, np.cross(u, w)) > MIN_DET
    return ok


def conforming_repair(V0, F0, P, G, X, face, bary, *, locator, S, orientation=1,
                      max_rounds=30, max_flip_rounds=10, relocate=True,
                      max_insert=0.25, conform=True, improve=True):
    """Repair backward faces of a pulled-back sphere triangulation.

    Parameters
    ----------
    V0 : (n, 3) numpy float64 array
    F0 : (m, 3) numpy int64 array
        The original mesh (validated).
    P : (k, 3) numpy float64 array
        Points on the unit sphere.
    G : (l, 3) numpy int64 array
        Their triangulation, wound outward on the sphere.  When it is not
        closed and manifold it is returned unchanged (the report says why
        under ``skipped``): the repair's local edits need every edge's twin.
    X : (k, 3) numpy float64 array
        ``P`` pulled back to the surface; ``face``, ``bary`` where it lies.
    face : (k,) numpy int64 array
    bary : (k, 3) numpy float64 array
    locator : spherical.sphere.locate.SphereLocator
        Built for ``(S, F0)``.
    S : (n, 3) numpy float64 array
        The original's bijective spherical map (unit vectors).
    orientation : {1, -1}, default: 1
        Winding of ``F0``.
    max_rounds : int, default: 30
        Refinement rounds (:func:`refine_faces`), each followed by flips and
        moves.
    max_flip_rounds : int, default: 10
        Rounds of :func:`repair_flips` and :func:`relocate` between two
        refinements.
    relocate : bool, default: True
        Move corners of backward faces (:func:`relocate`).
    max_insert : float, default: 0.25
        Stop refining once the inserted points exceed this fraction of ``P``.
    conform : bool, default: True
        Where faces are still backward after the refinement, insert the
        original vertices and recover the original edges under them
        (:func:`remesh.conform_original.conform_to_original`), one connected
        group of backward faces at a time; a group whose conforming does not
        finish within its budget or does not leave fewer backward faces is
        undone.
    improve : bool, default: True
        Finally flip edges in the repaired places where that raises the
        smallest 3D angle without adding a backward face (:func:`improve_flips`).

    Returns
    -------
    P, G, X, face, bary : numpy arrays
        The repaired triangulation: the input points first, unchanged.
    report : dict
        ``initial`` and ``remaining`` backward faces, ``flips``, ``moved``,
        ``inserted`` (new points), ``rounds`` (refinements), ``patched``
        (points added by conforming), ``given_up`` (groups whose conforming
        was undone); ``skipped`` (a reason) when the input was left alone.
        ``remaining`` is never more than ``initial``: a repair that would
        leave more is not applied.
    """
    reason = _not_closed(G)
    if reason is not None:
        return (np.array(P, dtype=np.float64), np.array(G, dtype=np.int64),
                np.array(X, dtype=np.float64), np.array(face, dtype=np.int64),
                np.array(bary, dtype=np.float64),
                {"skipped": reason, "initial": None, "remaining": None,
                 "inserted": 0})
    T = PulledTriangulation(V0, F0, P, G, X, face, bary, locator=locator,
                            orientation=orientation, S=S)
    start = T.snapshot()
    report = _repair(T, max_rounds=max_rounds, max_flip_rounds=max_flip_rounds,
                     relocate_=relocate, max_insert=max_insert, conform=conform,
                     improve=improve)
    if report["remaining"] > report["initial"]:
        # never worse than the input: the pulled-back grid as it was
        T.restore(start)
        report.update(remaining=report["initial"], inserted=0, undone=True)
    return (*T.arrays(), report)


def _not_closed(G):
    """Why triangulation ``G`` is not closed and manifold, or None."""
    G = np.asarray(G, dtype=np.int64)
    if len(G) == 0:
        return "the triangulation has no faces"
    n = int(G.max()) + 1
    a, b = G.ravel(), np.roll(G, -1, axis=1).ravel()
    key = np.sort(a * n + b)
    if (key[1:] == key[:-1]).any():
        return "the triangulation is not manifold: an edge is used twice in one direction"
    rev = b * n + a
    pos = np.minimum(np.searchsorted(key, rev), len(key) - 1)
    missing = int((key[pos] != rev).sum())
    if missing:
        return f"the triangulation is not closed: {missing} boundary edges"
    return None


def _region(T, faces, *, rings=1):
    """Original faces under new faces ``faces`` (sampled on the sphere), and
    ``rings`` rings of faces around them."""
    w = np.array([[1, 0, 0], [0, 1, 0], [0, 0, 1], [1, 1, 1], [2, 1, 1], [1, 2, 1],
                  [1, 1, 2], [1, 1, 0], [0, 1, 1], [1, 0, 1], [4, 1, 1], [1, 4, 1],
                  [1, 1, 4], [3, 3, 1], [1, 3, 3], [3, 1, 3]], dtype=np.float64)
    Q = np.einsum("sk,fkj->fsj", w, T.P[T.G[faces]]).reshape(-1, 3)
    under, _ = T.locator.locate(unit_rows(Q))
    region = np.unique(under)
    n = len(T.V0)
    for _ in range(rings):
        mark = np.zeros(n, dtype=bool)
        mark[T.F0[region].ravel()] = True
        region = np.flatnonzero(mark[T.F0].any(axis=1))
    return region


def _groups(T, faces):
    """Faces ``faces`` in groups connected through shared vertices."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    q = len(faces)
    verts, inv = np.unique(T.G[faces].ravel(), return_inverse=True)
    rows = np.repeat(np.arange(q), 3)
    A = coo_matrix((np.ones(3 * q), (rows, q + inv)), shape=(q + len(verts),) * 2)
    _, lab = connected_components(A, directed=False)
    lab = lab[:q]
    order = np.argsort(lab, kind="stable")
    cut = np.flatnonzero(np.diff(lab[order])) + 1
    return np.split(faces[order], cut)


def _conform(T, report, *, max_passes=8):
    """Conform the triangulation to the original under each group of backward
    faces; undo a group that does not finish or does not help."""
    known = np.full(len(T.V0), -1, dtype=np.int64)
    for _ in range(max_passes):
        bad = T.backward()
        if len(bad) == 0:
            break
        progress = False
        for group in _groups(T, bad):
            group = group[T.cos[group] <= AGREE]     # still backward
            if len(group) == 0:
                continue
            before = len(T.backward())
            state, kept = T.snapshot(), known.copy()
            added, finished = conform_to_original(T, _region(T, group, rings=0), known)
            if finished and len(T.backward()) < before:
                report["patched"] += added
                progress = True
            else:
                T.restore(state)
                known[:] = kept
                report["given_up"] += 1
        if not progress:
            break


def _repair(T, *, max_rounds, max_flip_rounds, relocate_, max_insert, conform,
            improve):
    n0 = T.n_input
    report = {"initial": int(len(T.backward())), "flips": 0, "moved": 0,
              "inserted": 0, "rounds": 0, "remaining": 0, "patched": 0,
              "given_up": 0}
    rounds = 0
    while True:
        for _ in range(max_flip_rounds):
            nf = repair_flips(T)
            nm = relocate(T) if relocate_ else 0
            report["flips"] += nf
            report["moved"] += nm
            if nf + nm == 0:
                break
        bad = T.backward()
        if (len(bad) == 0 or rounds >= max_rounds
                or len(T.P) - n0 > max_insert * n0):
            break
        rounds += 1
        if refine_faces(T, bad) == 0:
            break
    if conform and len(T.backward()):
        _conform(T, report)
    if improve:
        report["flips"] += improve_flips(T, np.flatnonzero(T.touched))
    report["rounds"] = rounds
    report["inserted"] = int(len(T.P) - n0)
    report["remaining"] = int(len(T.backward()))
    return report
