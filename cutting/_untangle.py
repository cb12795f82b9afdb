"""Untangling a few flipped (u, v) faces by local convex-combination solves."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from .atlas import uv_signed_area

__all__ = ["mean_value_weights", "untangle"]


def mean_value_weights(X, F, n):
    """Row-wise mean-value weights (Floater 2003) of the triangles ``X[F]``."""
    rows, cols, vals = [], [], []
    for c in range(3):  # the three corners, vectorised over faces
        i, j, k = F[:, c], F[:, (c + 1) % 3], F[:, (c + 2) % 3]
        a, b = X[j] - X[i], X[k] - X[i]
        la, lb = np.linalg.norm(a, axis=1), np.linalg.norm(b, axis=1)
        cos = np.einsum("ij,ij->i", a, b) / np.maximum(la * lb, 1e-300)
        ang = np.arccos(np.clip(cos, -1.0, 1.0))
        t = np.tan(0.5 * ang)
        rows += [i, i]
        cols += [j, k]
        vals += [t / np.maximum(la, 1e-300), t / np.maximum(lb, 1e-300)]
    W = sp.coo_matrix(
        (np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
        shape=(n, n),
    ).tocsr()
    return W


def untangle(UV, F, fixed, X=None, *, rounds=6):
    """Re-solve the neighbourhoods of flipped (u, v) faces.

    The free vertices (``r`` rings around the flipped faces, ``r`` growing each
    round, never the ``fixed`` ones) move to the convex combination of their
    neighbours with mean-value weights of the triangles ``X[F]``, every other
    vertex held (a local Tutte / Floater solve).  By default ``X`` is the
    layout ``UV`` itself: its mean-value weights (from unsigned angles, so
    positive even where it is tangled) reproduce every vertex that lies inside
    its own untangled star, so the solve changes little but the tangles.
    """
    n = len(UV)
    W = mean_value_weights(UV if X is None else X, F, n)
    A = ((W + W.T) > 0).astype(np.float64).tocsr()
    Lap = (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()
    UV = UV.copy()
    moved = np.zeros(n, dtype=bool)
    for r in range(rounds):  # a few rounds, each one sparse solve
        bad = uv_signed_area(UV, F) <= 0
        if not bad.any():
            break
        mask = np.zeros(n, dtype=bool)
        mask[F[bad].ravel()] = True
        for _ in range(r):
            mask |= (A @ mask.astype(np.float64)) > 0
        free = np.flatnonzero(mask & ~fixed)
        if not len(free):
            break
        held = np.flatnonzero(~(mask & ~fixed))
        Lff = Lap[free][:, free].tocsc()
        trial = UV.copy()
        trial[free] = spsolve(Lff, -(Lap[free][:, held] @ UV[held])).reshape(-1, 2)
        if (uv_signed_area(trial, F) <= 0).sum() <= bad.sum():
            UV = trial
            moved[free] = True
    return UV, moved
