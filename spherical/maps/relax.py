"""Centroid projection with iterative Laplacian relaxation on the sphere.

The heuristic of the source slides for meshes that are not star-shaped: send a
ray from the centroid through every vertex and put the vertex on the unit
sphere; where the shape is not star-shaped this folds, so repeatedly move every
vertex to the weighted mean of its neighbours and project it back to the
sphere.  Left alone the iteration drifts and collapses towards a point (Saba et
al.; Gotsman, Gu and Sheffer 2003 explain it by the missing re-centring), so
every few sweeps the map is re-centred by a Möbius normalisation, which is a
bijection of the sphere and cannot add folds.

Three schedules: ``"implicit"`` (the default) takes backward-Euler steps of
the heat flow, with one sparse factorisation and one solve per step, so each
step moves the whole map instead of one ring of neighbours per sweep;
``"jacobi"`` takes explicit sweeps (one sparse product each); ``"multires"``
starts from a coarse-to-fine relaxation of a collapse hierarchy instead of
the centroid projection.  On the test meshes the implicit schedule reaches zero
flips on more meshes, and sooner, than the other two (see
``benchmarks/bench_relax.py``).

There is no guarantee of a bijection: the result reports how many faces are
still flipped when it stops.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.geometry import cross, norms, vertex_masses
from ..mesh.sparse import lu_solver, spd_solver
from ..mesh.validate import prepare
from ..mesh.weights import cotangent_weights, mean_value_weights, uniform_weights
from ..sphere.metrics import triple_products
from ..sphere.mobius import mobius_center
from .hierarchy import build_hierarchy
from .result import Details, finish

__all__ = ["RelaxDetails", "relax_map", "WEIGHTS", "SCHEDULES"]

WEIGHTS = ("uniform", "cotangent", "mean_value")
SCHEDULES = ("jacobi", "implicit", "multires")
_PATIENCE = 50  # implicit steps without fewer flips before it gives up


@dataclass
class RelaxDetails(Details):
    """What :func:`relax_map` did (``SphericalMap.details``).

    Attributes
    ----------
    sweeps : int
        Sweeps done.
    flips_first : int
        Flipped faces of the start map (the centroid projection), before any
        sweep.
    converged : bool
        True when it stopped with no flipped face and the change below ``tol``.
    first_zero_sweep : int or None
        The first checked sweep with no flipped face (None if there was none;
        the implicit schedule checks every step).
    first_zero_seconds : float or None
        Seconds from the start (including the centroid projection) to that
        sweep.
    schedule : str
        ``"implicit"``, ``"jacobi"`` or ``"multires"``.
    coarse_sweeps : int
        Sweeps on the coarse levels (multires only; not in ``sweeps``).
    stopped : str
        Why it stopped: ``"converged"``, ``"max_sweeps"``, and for the
        implicit schedule also ``"stationary"`` (flips remain but the map no
        longer moves more than ``tol`` per step, so more steps cannot help),
        ``"left_zero_flips"`` (a flip-free map was reached and the next
        step folded it again) or ``"no_progress"`` (50 steps without fewer
        flips than the best so far).
    returned_sweep : int
        The sweep whose map is returned: the last sweep, except for the
        implicit schedule, which returns the map with the fewest flips (the
        latest of equals; flips are counted after every implicit step).
    history : dict of str -> list
        Per checked sweep: ``sweep``, ``flips``, ``change`` (largest move of a
        vertex in that sweep), ``center`` (distance of the vertex centre of
        mass from the origin, before re-centring) and ``area`` (the
        area-weighted mean ``|log area ratio|``); not in the report.
    """

    sweeps: int
    flips_first: int
    converged: bool
    first_zero_sweep: int | None = None
    first_zero_seconds: float | None = None
    schedule: str = "implicit"
    coarse_sweeps: int = 0
    stopped: str = "max_sweeps"
    returned_sweep: int = 0
    history: dict = field(default_factory=dict, metadata={"report": False})


def _weight_matrix(V, F, kind):
    """Row-normalised weights: the neighbour mean ``P = D^-1 W``."""
    W = _weight_matrix_raw(V, F, kind)
    rows = np.asarray(W.sum(axis=1)).ravel()
    return sp.diags(1.0 / rows) @ W


def _weight_matrix_raw(V, F, kind):
    """Edge weights ``W`` (sparse, non-negative, no empty row)."""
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
    return sp.csr_matrix(W, dtype=np.float64)


def _implicit_step(V, F, P, weights, tau, area, *, center):
    """Backward-Euler step of the heat flow: factor once, solve per step.

    Solves ``(I + tau (I - P)) X = S`` (for symmetric weights in the
    equivalent symmetric form ``(D + tau L) X = D S`` with one sparse
    Cholesky factorisation; mean-value weights are not symmetric and get one
    sparse LU factorisation).  Large ``tau`` damps the short wavelengths at
    once, so one step moves information across the whole mesh instead of one
    ring per Jacobi sweep.  With ``center`` the area-weighted mean of ``X``
    (the part of ``S`` that a heat step keeps, and where the map would
    collapse to) is subtracted.
    """
    n = len(V)
    m = vertex_masses(F, n, area)
    m = m / m.sum()
    if weights == "mean_value":
        A = sp.identity(n, format="csc") + tau * (sp.identity(n) - P)
        solve = lu_solver(A, step="relax (implicit step)")
        d = np.ones(n)
    else:
        # P = D^-1 W with W symmetric: rebuild W as the symmetric part
        W = _weight_matrix_raw(V, F, weights)
        W = 0.5 * (W + W.T)
        d = np.asarray(W.sum(axis=1)).ravel()
        A = sp.diags(d * (1.0 + tau)) - tau * W
        solve = spd_solver(A, step="relax (implicit step)")

    def step(S):
        X = solve(d[:, None] * S)
        if center:
            X -= m @ X
        return X

    return step


def _best_rotation(A, B):
    """Rotation ``R`` (3, 3) minimising ``||A R - B||`` (Kabsch)."""
    U, _, Vt = np.linalg.svd(A.T @ B)
    if np.linalg.det(U @ Vt) < 0:
        U[:, -1] = -U[:, -1]
    return U @ Vt


def _flip_count(S, F, orientation):
    """Flipped faces, by the flip test of :func:`spherical.sphere.metrics.flipped_faces`
    (NaN counts as flipped), without re-validating the arrays every sweep."""
    with np.errstate(invalid="ignore"):
        return int(np.sum(~(orientation * triple_products(S, F)[0] > 0)))


def _level_operator(V, F_level, n):
    """Uniform neighbour mean and vertex masses of one coarse level.

    Returns the rows of the row-normalised adjacency for the vertices the
    level uses (``act``) and their normalised area masses.
    """
    E = np.concatenate([F_level[:, [0, 1]], F_level[:, [1, 2]], F_level[:, [2, 0]]])
    W = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    W = W + W.T
    W.data[:] = 1.0
    deg = np.asarray(W.sum(axis=1)).ravel()
    act = np.flatnonzero(deg > 0)
    P = (sp.diags(1.0 / np.where(deg > 0, deg, 1.0)) @ W).tocsr()[act]
    a, b, c = V[F_level[:, 0]], V[F_level[:, 1]], V[F_level[:, 2]]
    ar = 0.5 * norms(cross(b - a, c - a))
    m = vertex_masses(F_level, n, ar)[act]
    return P, act, m / m.sum()


def _multires_start(check, *, level_sweeps, recenter):
    """Coarse-to-fine start: relax every level of the collapse hierarchy.

    The mesh is coarsened to a tetrahedron by batches of half-edge collapses
    (:func:`spherical.maps.hierarchy.build_hierarchy`); the
    tetrahedron is centroid-projected, then level by level the removed
    vertices are put back at the normalised mean of their one-ring and the
    level gets ``level_sweeps`` damped uniform Jacobi sweeps (with
    re-centring).
    Returns the start map of the full mesh and the coarse sweeps done.
    """
    V, F = check.V, check.F
    n = len(V)
    H, Fc, alive = build_hierarchy(V, F)
    Fc, alive = Fc.copy(), alive.copy()
    S = np.zeros((n, 3))
    cv = H.coarse_vertices
    D = V[cv] - V[cv].mean(axis=0)
    S[cv] = D / np.linalg.norm(D, axis=1)[:, None]
    # the coarse tetrahedron of original positions may be inside out: its
    # projection is then a mirror image, which every finer level would keep
    if np.sum(check.orientation * triple_products(S, H.F_coarse)[0]) < 0:
        S[:, 0] = -S[:, 0]
    done = 0
    for k, lev in enumerate(reversed(H.levels)):
        Fc[lev.slots, lev.corners] = lev.owner
        alive[lev.dead] = True
        P, act, m = _level_operator(V, Fc[alive], n)
        T = P[np.searchsorted(act, lev.removed)] @ S
        S[lev.removed] = T / np.linalg.norm(T, axis=1)[:, None]
        if k == len(H.levels) - 1:
            break  # the full mesh: the main loop relaxes it
        for _ in range(level_sweeps):
            # damped (lazy) sweep: on the few vertices of the coarsest levels
            # a plain sweep sends a tetrahedron to its antipode (a mirror)
            T = 0.5 * (S[act] + P @ S)
            T /= np.linalg.norm(T, axis=1)[:, None]
            if recenter:
                T = mobius_center(T, m)[0]
            S[act] = T
            done += 1
    # damped sweeps on the coarsest levels can still turn the map inside out
    # as a whole; a reflection (a bijection of the sphere) undoes that
    if 2 * _flip_count(S, F, check.orientation) > len(F):
        S[:, 0] = -S[:, 0]
    return S, done


def relax_map(V, F=None, *, weights="uniform", max_sweeps=2000, tol=1e-6,
              recenter_every=1, check_every=5, progress=False,
              schedule="implicit", tau=1000.0, level_sweeps=5, S0=None):
    """Centroid projection followed by Laplacian relaxation on the sphere.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertices of a closed genus-0 mesh, or a validated mesh (then ``F`` is
        None).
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
    schedule : {"implicit", "jacobi", "multires"}, default: "implicit"
        ``"jacobi"``: every sweep moves each vertex to the mean of its
        neighbours (one sparse product; information travels one ring per
        sweep).  ``"implicit"``: every sweep is a backward-Euler step of the
        heat flow, ``(I + tau (I - P)) X = S``, with the matrix factored once
        (sparse Cholesky for uniform and cotangent weights, LU for mean-value
        weights) and one solve per step, so each step acts on the whole mesh;
        the area-weighted mean is removed before the projection and the
        rotation between steps is undone before measuring the change.  Its
        fixed points are those of the Jacobi sweeps, and on meshes with long
        protrusions they are folded (the protrusions are crushed below
        float64 resolution), so it counts flips every step, stops when the
        map is stationary, when a flip-free map folds again or after 50
        steps without fewer flips, and returns the map with the fewest
        flips.
        ``"multires"``: instead of the centroid projection, start from a
        coarse-to-fine relaxation: collapse the mesh to a tetrahedron, project
        it, and put the vertices back level by level at the normalised mean
        of their one-ring, with ``level_sweeps`` damped uniform sweeps per
        level; then Jacobi sweeps on the full mesh.
    tau : float, default: 1000.0
        Time step of the implicit schedule (in units of one Jacobi sweep).
    level_sweeps : int, default: 5
        Sweeps per coarse level of the multires schedule.
    S0 : (n, 3) array_like of float, optional
        Start from this map instead of the centroid projection (not with the
        multires schedule).

    Returns
    -------
    SphericalMap
        The map, its flip counts and :class:`RelaxDetails` (the sweeps and
        the history).  The map may have flipped faces: this method
        guarantees nothing, and says so.

    Notes
    -----
    Alexa, "Merging polyhedral shapes with scattered features", 2000;
    Gotsman, Gu and Sheffer, "Fundamentals of spherical parameterization for
    3D meshes", SIGGRAPH 2003; Saba, Yavneh, Gotsman and Sheffer, "Practical
    spherical embedding of manifold triangle meshes", SMI 2005.  The implicit
    schedule is the backward-Euler step of the heat flow used for mesh
    fairing (Desbrun, Meyer, Schröder and Barr, "Implicit fairing of
    irregular meshes using diffusion and curvature flow", SIGGRAPH 1999),
    followed by projection to the sphere; the multires start follows the
    coarse-to-fine idea of Praun and Hoppe ("Spherical parametrization and
    remeshing", SIGGRAPH 2003) without their flip-safe insertion, so it
    guarantees nothing either.

    Examples
    --------
    >>> from spherical import icosphere
    >>> V, F = icosphere(2)
    >>> r = relax_map(V * [1.5, 1.0, 0.7], F)
    >>> r.flipped, r.details.converged
    (0, True)
    """
    t_start = time.perf_counter()
    check = prepare(V, F)
    options = dict(weights=weights, max_sweeps=max_sweeps, tol=tol,
                   recenter_every=recenter_every, check_every=check_every,
                   schedule=schedule, tau=tau, level_sweeps=level_sweeps)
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
    if schedule not in SCHEDULES:
        raise errors.MeshError(
            f"unknown schedule {schedule!r}; use one of {', '.join(SCHEDULES)}")
    if not (isinstance(tau, (int, float)) and np.isfinite(tau) and tau > 0):
        raise errors.MeshError(f"tau must be a positive number, got {tau!r}")
    if (isinstance(level_sweeps, bool) or int(level_sweeps) != level_sweeps
            or level_sweeps < 0):
        raise errors.MeshError(
            f"level_sweeps must be a non-negative integer, got {level_sweeps!r}")
    if schedule == "multires" and S0 is not None:
        raise errors.MeshError(
            "schedule='multires' builds its own start map: do not pass S0")
    recenter_every = int(recenter_every)
    check_every = max(1, int(check_every))
    V, F, o = check.V, check.F, check.orientation
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * norms(cross(b - a, c - a))
    coarse_sweeps = 0
    if schedule == "multires":
        S, coarse_sweeps = _multires_start(check, level_sweeps=int(level_sweeps),
                                           recenter=recenter_every > 0)
    elif S0 is None:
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
    masses = vertex_masses(F, len(V), area)
    masses = masses / masses.sum()
    if schedule == "implicit":
        step = _implicit_step(V, F, P, weights, tau, area,
                              center=recenter_every > 0)
    else:
        def step(S):
            return P @ S

    def _area(S):
        p, q, r = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
        a_s = np.linalg.norm(np.cross(q - p, r - p), axis=1)
        with np.errstate(divide="ignore", invalid="ignore"):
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
    stopped = "max_sweeps"
    sweep = 0
    best_S, best_flips, best_sweep = S, flips_first, 0
    flips = flips_first
    first_zero = 0 if flips_first == 0 else None
    first_zero_t = time.perf_counter() - t_start if flips_first == 0 else None
    try:
        for sweep in range(1, int(max_sweeps) + 1):
            T = step(S)
            tnorm = np.linalg.norm(T, axis=1)
            if np.any(tnorm < 1e-300):
                raise errors.MethodError(
                    f"relax: a vertex's neighbours cancel out at sweep {sweep}"
                )
            T /= tnorm[:, None]
            center = float(np.linalg.norm(T.mean(axis=0)))
            if recenter_every > 0 and sweep % recenter_every == 0:
                T, info = mobius_center(T, masses)
                mu = info.center_norm
                if mu > 1e-8:
                    raise errors.MethodError(
                        f"relax: Möbius re-centring at sweep {sweep} left the "
                        f"centre of mass at {mu:.3g} from the origin (the map "
                        "has collapsed onto a point)")
            if schedule == "implicit":
                # a heat step followed by re-centring can turn the whole map
                # a little each step; undo that rotation (an isometry of
                # the sphere: no flip changes) so ``change`` measures shape
                T = T @ _best_rotation(T, S)
            change = float(np.max(np.linalg.norm(T - S, axis=1)))
            S = T
            if bar is not None:
                bar.update(1)
            record = sweep % check_every == 0 or sweep == max_sweeps
            # the implicit schedule counts flips every step (a step is a
            # solve, the count is cheap beside it) and records every
            # check_every steps
            if record or schedule == "implicit":
                flips = _flip_count(S, F, o)
                if record:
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
                if schedule == "implicit" and flips <= best_flips:
                    best_S, best_flips, best_sweep = S, flips, sweep
                if flips == 0 and change < tol:
                    converged = True
                    stopped = "converged"
                    break
                if schedule == "implicit":
                    if flips > best_flips == 0:
                        # the flow is leaving the bijective maps (on meshes
                        # whose fixed point is folded): keep the last
                        # flip-free map
                        stopped = "left_zero_flips"
                        break
                    if change < tol:
                        # a stationary map of the implicit step: more steps
                        # of the same factorisation cannot remove its folds
                        stopped = "stationary"
                        break
                    if sweep - best_sweep >= _PATIENCE:
                        # near its (folded) fixed point the flow only creeps:
                        # on the test meshes the fewest flips never came later
                        stopped = "no_progress"
                        break
    finally:
        if bar is not None:
            bar.close()
    if schedule == "implicit" and best_sweep != sweep:
        S = best_S  # the map with the fewest flips (see returned_sweep)
    details = RelaxDetails(
        sweeps=sweep if max_sweeps else 0, flips_first=flips_first,
        converged=converged, history=hist, first_zero_sweep=first_zero,
        first_zero_seconds=first_zero_t, schedule=schedule,
        coarse_sweeps=coarse_sweeps, stopped=stopped,
        returned_sweep=best_sweep if schedule == "implicit"
        else (sweep if max_sweeps else 0))
    return finish(check, S / np.linalg.norm(S, axis=1)[:, None], method="relax",
                  details=details, started=t_start, options=options)
