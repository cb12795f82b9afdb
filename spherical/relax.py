"""Centroid projection with iterative Laplacian relaxation on the sphere.

The heuristic of the source slides for meshes that are not star-shaped: send a
ray from the centroid through every vertex and put the vertex on the unit
sphere; where the shape is not star-shaped this folds, so repeatedly move every
vertex to the weighted mean of its neighbours and project it back to the
sphere.  Left alone the iteration drifts and collapses towards a point (Saba et
al.; Gotsman, Gu and Sheffer 2003 explain it by the missing re-centring), so
every few sweeps the map is re-centred by a Möbius normalisation, which is a
bijection of the sphere and cannot add folds.

There is no guarantee of a bijection: the result reports how many faces are
still flipped when it stops.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import errors
from .metrics import _triple
from .validate import validate_mesh

__all__ = ["RelaxResult", "relax_map", "WEIGHTS"]

WEIGHTS = ("uniform", "cotangent", "mean_value")


@dataclass
class RelaxResult:
    """Result of :func:`relax_map`.

    Attributes
    ----------
    S : (n, 3) numpy float64 array
        Unit vectors.
    sweeps : int
        Sweeps done.
    flips : int
        Flipped faces of the final map (relative to the mesh's winding).
    flips_first : int
        Flipped faces of the centroid projection, before any sweep.
    history : dict of str -> list
        Per checked sweep: ``sweep``, ``flips``, ``change`` (largest move of a
        vertex in that sweep) and ``center`` (distance of the vertex centre of
        mass from the origin, before re-centring) and ``area`` (the
        area-weighted mean ``|log area ratio|`` of
        :func:`spherical.metrics.distortion_summary`).
    converged : bool
        True when it stopped with no flipped face and the change below ``tol``.
    first_zero_sweep : int or None
        The first checked sweep with no flipped face (None if there was none).
    first_zero_seconds : float or None
        Seconds from the start (including the centroid projection) to that
        sweep.
    seconds : float
        Seconds of the whole run.
    """

    S: np.ndarray
    sweeps: int
    flips: int
    flips_first: int
    converged: bool
    history: dict = field(default_factory=dict)
    first_zero_sweep: int | None = None
    first_zero_seconds: float | None = None
    seconds: float = 0.0

    def report(self):
        """JSON-ready entries for a method report."""
        return {
            "sweeps": int(self.sweeps),
            "flips_first": int(self.flips_first),
            "flips_last": int(self.flips),
            "converged": bool(self.converged),
            "first_zero_sweep": self.first_zero_sweep,
            "first_zero_seconds": self.first_zero_seconds,
        }


def _weight_matrix(V, F, kind):
    from .weights import cotangent_weights, mean_value_weights, uniform_weights

    n = len(V)
    if kind == "uniform":
        W = uniform_weights(F, n)
    elif kind == "cotangent":
        W = cotangent_weights(V, F)
        W = W.maximum(0.0)  # clamp negative weights: keep a convex combination
        W.eliminate_zeros()
        # a vertex whose weights were all clamped away keeps uniform weights
        empty = np.flatnonzero(np.asarray(W.sum(axis=1)).ravel() <= 0)
        if len(empty):
            U = uniform_weights(F, n).tocsr()
            W = W.tolil()
            for i in empty:  # rare: only vertices with only obtuse rings
                W[i] = U[i]
            W = W.tocsr()
    elif kind == "mean_value":
        W = mean_value_weights(V, F)
    else:
        raise errors.MeshError(
            f"unknown weights {kind!r}; use one of {', '.join(WEIGHTS)}")
    W = sp.csr_matrix(W)
    rows = np.asarray(W.sum(axis=1)).ravel()
    return sp.diags(1.0 / rows) @ W


def _flip_count(S, F, orientation):
    """Flipped faces, by the flip test of :func:`spherical.metrics.flipped_faces`
    (NaN counts as flipped), without re-validating the arrays every sweep."""
    with np.errstate(invalid="ignore"):
        return int(np.sum(~(orientation * _triple(S, F)[0] > 0)))


def _relax_checked(check, *, weights="uniform", max_sweeps=2000, tol=1e-6,
                   recenter_every=1, check_every=5, S0=None, progress=False):
    from .mobius import mobius_normalize

    t_start = time.perf_counter()
    if weights not in WEIGHTS:
        raise errors.MeshError(
            f"unknown weights {weights!r}; use one of {', '.join(WEIGHTS)}")
    if isinstance(max_sweeps, bool) or int(max_sweeps) != max_sweeps or max_sweeps < 0:
        raise errors.MeshError(
            f"max_sweeps must be a non-negative integer, got {max_sweeps!r}")
    if not (isinstance(tol, (int, float)) and np.isfinite(tol) and tol > 0):
        raise errors.MeshError(f"tol must be a positive number, got {tol!r}")
    if int(recenter_every) < 0:
        raise errors.MeshError(
            "recenter_every must be >= 0 (0 disables re-centring), got "
            f"{recenter_every!r}")
    recenter_every = int(recenter_every)
    check_every = max(1, int(check_every))
    V, F, o = check.V, check.F, check.orientation
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    if S0 is None:
        centroid = (area[:, None] * (a + b + c) / 3.0).sum(axis=0) / area.sum()
        D = V - centroid
        r = np.linalg.norm(D, axis=1)
        if np.any(r <= 1e-14 * check.bbox_diagonal):
            # a vertex at the centroid has no direction: nudge it along its normal
            D = D + 1e-9 * check.bbox_diagonal * np.random.default_rng(0).normal(
                size=D.shape)
            r = np.linalg.norm(D, axis=1)
        S = D / r[:, None]
    else:
        S = np.array(S0, dtype=np.float64)
        if S.shape != V.shape or not np.isfinite(S).all():
            raise errors.ArrayShapeError(
                f"S0 must be a finite (n, 3) array with one row per vertex "
                f"({V.shape}), found shape {S.shape}")
        S /= np.linalg.norm(S, axis=1)[:, None]
    P = _weight_matrix(V, F, weights)
    flips_first = _flip_count(S, F, o)
    w = area / area.sum()

    def _area(S):
        p, q, r = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
        a_s = np.linalg.norm(np.cross(q - p, r - p), axis=1)
        with np.errstate(divide="ignore"):
            lr = np.abs(np.log(a_s / a_s.sum()) - np.log(w))
        ok = np.isfinite(lr)
        return float(np.dot(w[ok], lr[ok]) / w[ok].sum()) if ok.any() else float("nan")

    hist = {"sweep": [0], "flips": [flips_first], "change": [float("nan")],
            "center": [float(np.linalg.norm(S.mean(axis=0)))], "area": [_area(S)]}
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(max_sweeps), desc="relax", unit="sweep", leave=False)
    converged = False
    sweep = 0
    flips = flips_first
    first_zero = 0 if flips_first == 0 else None
    first_zero_t = time.perf_counter() - t_start if flips_first == 0 else None
    try:
        for sweep in range(1, int(max_sweeps) + 1):
            T = P @ S
            norms = np.linalg.norm(T, axis=1)
            if np.any(norms < 1e-300):
                raise errors.MethodError(
                    f"relax: a vertex's neighbours cancel out at sweep {sweep}"
                )
            T /= norms[:, None]
            center = float(np.linalg.norm(T.mean(axis=0)))
            if recenter_every > 0 and sweep % recenter_every == 0:
                T = mobius_normalize(T, F, weights=area)
            change = float(np.max(np.linalg.norm(T - S, axis=1)))
            S = T
            if bar is not None:
                bar.update(1)
            if sweep % check_every == 0 or sweep == max_sweeps:
                flips = _flip_count(S, F, o)
                hist["sweep"].append(sweep)
                hist["flips"].append(flips)
                hist["change"].append(change)
                hist["center"].append(center)
                hist["area"].append(_area(S))
                if bar is not None:
                    bar.set_postfix(flips=flips)
                if flips == 0 and first_zero is None:
                    first_zero = sweep
                    first_zero_t = time.perf_counter() - t_start
                if flips == 0 and change < tol:
                    converged = True
                    break
    finally:
        if bar is not None:
            bar.close()
    flips = _flip_count(S, F, o)
    return RelaxResult(S=S, sweeps=sweep if max_sweeps else 0, flips=flips,
                       flips_first=flips_first, converged=converged, history=hist,
                       first_zero_sweep=first_zero, first_zero_seconds=first_zero_t,
                       seconds=time.perf_counter() - t_start)


def relax_map(V, F, *, weights="uniform", max_sweeps=2000, tol=1e-6,
              recenter_every=1, check_every=5, progress=False):
    """Centroid projection followed by Laplacian relaxation on the sphere.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertices of a closed genus-0 mesh.
    F : (m, 3) array_like of int
        Faces.
    weights : {"uniform", "cotangent", "mean_value"}, default: "uniform"
        Edge weights of the neighbour mean; cotangent weights are clamped at
        zero so every step is a convex combination.
    max_sweeps : int, default: 2000
        At most this many sweeps.  Each sweep is one sparse matrix product
        (all vertices move at once) and a projection to the sphere.
    tol : float, default: 1e-6
        Stop when no face is flipped and no vertex moved more than ``tol`` in
        the last sweep.
    recenter_every : int, default: 1
        Möbius re-centring every this many sweeps (the area-weighted centre
        of mass goes to the origin); 0 disables it, and then the map drifts
        towards a point.
    check_every : int, default: 5
        Count flips every this many sweeps.
    progress : bool, default: False
        Show a tqdm bar.

    Returns
    -------
    RelaxResult
        The map, the sweeps, the flip counts and the history.  The map may
        have flipped faces: this method guarantees nothing, and says so.

    Notes
    -----
    Alexa, "Merging polyhedral shapes with scattered features", 2000;
    Gotsman, Gu and Sheffer, "Fundamentals of spherical parameterization for
    3D meshes", SIGGRAPH 2003; Saba, Yavneh, Gotsman and Sheffer, "Practical
    spherical embedding of manifold triangle meshes", SMI 2005.

    Examples
    --------
    >>> from spherical import icosphere
    >>> V, F = icosphere(2)
    >>> r = relax_map(V * [1.5, 1.0, 0.7], F)
    >>> r.flips, r.converged
    (0, True)
    """
    check = validate_mesh(V, F)
    return _relax_checked(check, weights=weights, max_sweeps=max_sweeps, tol=tol,
                          recenter_every=recenter_every, check_every=check_every,
                          progress=progress)
