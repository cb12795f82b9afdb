"""Local repair of a spherical map's flipped and collapsed faces.

A convex-combination map is an embedding in exact arithmetic, but in float64
its faces can flip or collapse where a long thin protrusion is packed densely
or next to the few very large faces around a removed triangle.
:func:`repair_map` re-solves a small disc around each group of bad faces as
convex combinations in the gnomonic chart at the disc's centre, where the
orientation of a chordal triangle is exactly that of its image, and keeps a
re-solve only where it removes bad faces: it never makes a map worse.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..sphere.metrics import face_orientation

__all__ = ["COLLAPSE_TOL", "bad_faces", "repair_map", "resolve_cap"]

#: Smallest height (twice the area over the longest edge) of a chordal face at
#: or below which its orientation is at the float64 resolution of unit vectors
#: (about 100 units in the last place: rounding its vertices, e.g. by a
#: rotation or a file write, could flip it).  Such faces, and flipped ones, are
#: what the repair re-solves.  The *reported* collapsed count uses the
#: toolkit's definition, :func:`spherical.sphere.metrics.collapsed_faces` (chordal
#: area at most 1e-12 of the mean face area).
COLLAPSE_TOL = 1e-14


def bad_faces(S, F):
    """Faces a repair re-solves: flipped, or thinner than :data:`COLLAPSE_TOL`.

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        Unit vectors.
    F : (m, 3) numpy int64 array
        Faces wound outward.

    Returns
    -------
    mask : (m,) numpy bool array
    """
    det, h, _ = face_orientation(S, F)
    return (det <= 0) | (h <= COLLAPSE_TOL)


def repair_map(S, F, W, *, max_rings=8, max_rounds=8, max_regions=500):
    """Re-solve small discs around bad faces of a map in a gnomonic chart.

    Each connected group of flipped or collapsed faces is grown by k rings; the
    vertices inside (all neighbours in the disc) are re-solved as convex
    combinations (weights ``W``) of their neighbours in the gnomonic
    (central) projection onto the tangent plane at the disc's centre, where
    the orientation of a chordal triangle is exactly the orientation of its
    image.  A re-solve is kept only if it leaves no bad face in the disc; a
    disc that fails grows by one ring in the next round.

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        A map of the faces ``F`` (wound outward), unit vectors.
    F : (m, 3) numpy int64 array
    W : (n, n) scipy.sparse matrix
        Positive edge weights.
    max_rings, max_rounds, max_regions : int
        How far a disc grows, how many rounds, how many discs per round.

    Returns
    -------
    S : (n, 3) numpy float64 array
        The repaired map (a copy; the input is not modified).
    repaired : int
        The number of bad faces (:func:`bad_faces`) removed.
    """
    from scipy.sparse.csgraph import connected_components

    n = len(S)
    bad = bad_faces(S, F)
    n_bad0 = int(bad.sum())
    if n_bad0 == 0:
        return S, 0
    S = S.copy()
    A = sp.csr_matrix((np.ones(W.nnz), W.indices, W.indptr), shape=W.shape)
    A = ((A + A.T) > 0).astype(np.float64).tocsr()
    Wc = sp.csr_matrix(W)
    m = len(F)
    VF = sp.csr_matrix(
        (np.ones(3 * m), (F.ravel(), np.repeat(np.arange(m), 3))), shape=(n, m)
    )
    rings = 1
    for _ in range(max_rounds):
        if not bad.any():
            break
        inreg = np.zeros(n, dtype=bool)
        inreg[F[bad].ravel()] = True
        for _ in range(rings):
            inreg = inreg | (A @ inreg.astype(np.float64) > 0)
        idx = np.flatnonzero(inreg)
        k, lab = connected_components(A[idx][:, idx], directed=False)
        # a vertex is free when all its neighbours are in the region
        n_out = A @ (~inreg).astype(np.float64)
        free_all = inreg & (n_out == 0)
        order = np.argsort(lab, kind="stable")
        starts = np.searchsorted(lab[order], np.arange(k + 1))
        for g in range(min(k, max_regions)):
            C = idx[order[starts[g]:starts[g + 1]]]
            fr = C[free_all[C]]
            if len(fr) == 0:
                continue
            cen = S[C].mean(axis=0)
            nc = np.linalg.norm(cen)
            if nc == 0:
                continue
            cen = cen / nc
            if np.min(S[C] @ cen) <= 0.05:
                continue  # too large for one chart
            e1 = np.cross(cen, [1.0, 0.0, 0.0])
            if np.linalg.norm(e1) < 0.5:
                e1 = np.cross(cen, [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(cen, e1)
            P = S[C]
            hgt = P @ cen
            G = np.stack([P @ e1, P @ e2], axis=1) / hgt[:, None]
            pos = np.full(n, -1, dtype=np.int64)
            pos[C] = np.arange(len(C))
            fixed = C[~free_all[C]]
            Wff = Wc[fr][:, fr]
            Wfb = Wc[fr][:, fixed]
            d = np.asarray(Wc[fr].sum(axis=1)).ravel()
            Amat = sp.csc_matrix(sp.diags(d) - Wff)
            try:
                sol = spla.splu(Amat).solve(Wfb @ G[pos[fixed]])
            except RuntimeError:
                continue
            if not np.isfinite(sol).all():
                continue
            new = cen[None, :] + sol[:, :1] * e1[None, :] + sol[:, 1:] * e2[None, :]
            new /= np.linalg.norm(new, axis=1)[:, None]
            faces = np.unique(VF[C].indices)
            old = S[fr].copy()
            before = int(bad[faces].sum())
            S[fr] = new
            after = bad_faces(S, F[faces])
            if after.any() and int(after.sum()) >= before:
                S[fr] = old
            else:
                bad[faces] = after
        rings += 1
        if rings > max_rings:
            break
        bad = bad_faces(S, F)
    n_bad = int(bad_faces(S, F).sum())
    return S, n_bad0 - n_bad


def resolve_cap(S, W, A, p, theta, seeds):
    """Re-solve a spherical cap of a map in the stereographic chart at its centre.

    The vertices of the cap of angle ``theta`` around ``p`` (the connected
    part of ``S . p > cos theta`` that holds ``seeds[0]``) are placed again
    by the harmonic map of weights ``W`` (convex combinations when ``W`` is
    positive) in the stereographic chart from ``-p``, where the cap is well
    resolved, with the vertices around the cap fixed, and lifted back.  The
    few very large faces a disc map leaves around a removed face, or a
    cotangent map around its poles, get sizes like their neighbours' there.

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        The map (unit vectors); not modified.
    W : (n, n) scipy.sparse matrix
        Edge weights.
    A : (n, n) scipy.sparse.csr_matrix
        The symmetric vertex adjacency.
    p : (3,) numpy float64 array
        The cap's centre (a unit vector).
    theta : float
        The cap's angle (radians).
    seeds : sequence of int
        Vertices that must lie in the cap; the first picks its component.

    Returns
    -------
    (S2, R) or None
        The new map and the re-solved vertices, or None when the cap is not
        usable (fewer than 4 vertices, a seed outside it, fewer than 3
        vertices around it, nearly the whole sphere, or a singular system).
    """
    from scipy.sparse.csgraph import connected_components

    n = len(S)
    seeds = np.asarray(seeds, dtype=np.int64)
    e1 = np.cross(p, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.5:
        e1 = np.cross(p, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(p, e1)
    cap = np.flatnonzero(S @ p > np.cos(theta))
    if len(cap) < 4 or not np.all(np.isin(seeds, cap)):
        return None
    _, lab = connected_components(A[cap][:, cap], directed=False)
    inreg = np.zeros(n, dtype=bool)
    inreg[cap[lab == lab[np.flatnonzero(cap == seeds[0])[0]]]] = True
    R = np.flatnonzero(inreg)
    bnd = np.flatnonzero((A @ inreg.astype(np.float64) > 0) & ~inreg)
    if len(bnd) < 3 or len(R) >= n - 3:
        return None
    den = 1.0 + S[bnd] @ p
    if np.any(den <= 1e-12):
        return None
    zb = np.stack([S[bnd] @ e1, S[bnd] @ e2], axis=1) / den[:, None]
    Wr = sp.csr_matrix(W)[R]
    d = np.asarray(Wr.sum(axis=1)).ravel()
    M = sp.csc_matrix(sp.diags(d) - Wr[:, R])
    try:
        z = spla.splu(M).solve(Wr[:, bnd] @ zb)
    except RuntimeError:  # a singular cap system: this cap is not usable
        return None
    if not np.isfinite(z).all():
        return None
    r2 = np.einsum("ij,ij->i", z, z)
    X = (2.0 * z[:, :1] * e1 + 2.0 * z[:, 1:] * e2
         + (1.0 - r2)[:, None] * p) / (1.0 + r2)[:, None]
    S2 = S.copy()
    S2[R] = X / np.linalg.norm(X, axis=1)[:, None]
    return S2, R
