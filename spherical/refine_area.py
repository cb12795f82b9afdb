"""Flip-safe refinement of a bijective spherical map towards equal areas.

Start from a bijective map ``S0`` (kernel, Tutte, progressive ...) and move
the vertices over the sphere so that every face gets the share of the sphere
that it has of the surface.  The refinement is a damped Gauss-Newton
(Levenberg-Marquardt) iteration on the energy

    E(S) = sum_f (w_f + s_f) / 2 * (log r_f)^2,   r_f = s_f / w_f,

with ``w_f`` the 3D area fraction of face ``f`` and ``s_f = A_f(S) / sum
A(S)`` its fraction of the total chordal area on the sphere.  Weighting
``log(r)^2`` by the mean of the two fractions matters: with the 3D fraction
alone, a few faces of small 3D area can grow over a large part of the sphere
at little cost (on Spot, a third of the sphere ended up covered by faces ten
times too big, and the iteration stalled); with both, a face pays for
covering too much of the sphere as much as for covering too little.  Each
iteration solves one sparse symmetric positive definite system for the
tangential displacement of all vertices at once (Newton in the log areas,
``J^T diag(w phi'') J + lambda R``, ``J`` the Jacobian of the log areas,
``R`` a graph Laplacian acting on displacements, which keeps the step
smooth), then does a
flip-safe line search: a vertex whose move makes an incident face lose its
orientation (or shrink by more than a factor ``1 / kappa``) halves its own
step, and after a few halvings stays put; the whole step is halved until the
energy decreases.  Every accepted state has every face positively oriented,
so the result is bijective by construction, and ``log r`` is a barrier: a
face cannot collapse without the energy going to infinity.

Three details matter in practice: the map is first Möbius-normalised (a
bijection of the sphere, kept only if it lowers the energy), because a map
crowded to one side needs global motion that local steps do badly; the
residuals of a step are clipped at ``|log r| <= 4``, so that faces compressed
by orders of magnitude (the protrusions of a Tutte map) do not dominate the
linearisation; and one factorisation serves up to ``reuse`` steps
(refactored at once when a stale step is rejected).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from . import errors
from .metrics import _triple
from .validate import MeshCheck, check_sphere_points, validate_mesh

__all__ = ["RefineResult", "refine_area"]

_CLIP = 4.0  # a step aims to change no log area ratio by more than this
_KAPPA = 0.05  # no face shrinks by more than 1 / _KAPPA in one step
_MARGIN = 1e-12  # det[a, b, c] must stay above this times 8 pi / m
_BACKTRACKS = 6  # per-vertex halvings before a vertex is frozen for the step
_LINE_STEPS = 5  # global halvings of the step per damping value
_WINDOW = 5  # tol is judged on the mean decrease over this many steps
_DAMPING_TRIES = 4  # damping increases (x10) per iteration before stopping


@dataclass
class RefineResult:
    """Result of :func:`refine_area`.

    Attributes
    ----------
    S : (n, 3) numpy float64 array
        The refined map: unit vectors, no flipped face.
    iterations : int
        Accepted Gauss-Newton steps.
    mean_abs_log_area_ratio_before, mean_abs_log_area_ratio_after : float
        Area-weighted mean ``|log area ratio|`` of the input and the output
        (:func:`spherical.metrics.distortion_summary`, which leaves out
        collapsed faces; the history counts every face).
    flips : int
        Flipped faces of the output, counted independently (always 0).
    seconds : float
        Time of the refinement.
    stopped : str
        Why it stopped: ``"iterations"``, ``"tolerance"``, ``"target"`` or
        ``"stalled"``
        (no step reduced the energy any more).
    history : dict of str -> list
        Per accepted step (entry 0: the start): ``energy``,
        ``mean_abs_log_area_ratio`` (over all faces), ``step`` (the global
        step length), ``frozen`` (vertices held back by the flip-safe line
        search) and ``seconds`` (since the start of the refinement).
    """

    S: np.ndarray
    iterations: int
    mean_abs_log_area_ratio_before: float
    mean_abs_log_area_ratio_after: float
    flips: int
    seconds: float = 0.0
    stopped: str = "iterations"
    history: dict = field(default_factory=dict)

    def report(self):
        """JSON-ready entries for a method report."""
        return {
            "refine": "area",
            "refine_iterations": int(self.iterations),
            "refine_seconds": float(self.seconds),
            "refine_stopped": self.stopped,
            "refine_mean_abs_log_area_ratio_before": float(
                self.mean_abs_log_area_ratio_before),
            "refine_mean_abs_log_area_ratio_after": float(
                self.mean_abs_log_area_ratio_after),
        }


# --------------------------------------------------------------------------
# geometry helpers (checked arrays, outward faces)
# --------------------------------------------------------------------------


def _cross_det(X, F):
    """Per face: the cross product ``(b - a) x (c - a)`` and ``a . that``
    (:func:`spherical.metrics._triple`, the flip test of the metrics)."""
    det, N = _triple(X, F)
    return N, det


def _log_ratio(X, F, log_w):
    """Signed log area ratio of every face (``det <= 0`` gives +inf energy)."""
    N, det = _cross_det(X, F)
    area = 0.5 * np.sqrt(np.einsum("ij,ij->i", N, N))
    with np.errstate(divide="ignore"):
        lr = np.log(area) - np.log(area.sum()) - log_w
    return lr, det


def _phi(lr):
    """Per-face energy density: ``(1 + r) / 2 * log(r)^2`` with ``r = e^lr``.

    The mean of the 3D area fraction ``w`` and the sphere area fraction
    ``w r`` weights ``log(r)^2``, so a face is penalised for covering too
    much of the sphere as well as for covering too little.
    """
    with np.errstate(over="ignore", invalid="ignore"):
        return 0.5 * (1.0 + np.exp(lr)) * lr**2


def _phi_derivatives(lr):
    e = np.exp(np.minimum(lr, 50.0))
    d1 = 0.5 * ((1.0 + e) * 2.0 * lr + e * lr**2)
    d2 = 0.5 * (2.0 * (1.0 + e) + 4.0 * e * lr + e * lr**2)
    return d1, d2


def _tangent_basis(X):
    helper = np.zeros_like(X)
    use_x = np.abs(X[:, 0]) < 0.9
    helper[use_x, 0] = 1.0
    helper[~use_x, 1] = 1.0
    t1 = np.cross(X, helper)
    t1 /= np.linalg.norm(t1, axis=1)[:, None]
    return t1, np.cross(X, t1)


class _System:
    """Index patterns of the normal equations, built once per mesh."""

    def __init__(self, F, n):
        m = len(F)
        self.n = n
        self.F = F
        # H0 = J^T W J: one 6 x 6 block per face (3 corners x 2 tangent dofs)
        dof = np.stack([2 * F, 2 * F + 1], axis=2).reshape(m, 6)  # (m, 6)
        self.h_rows = np.repeat(dof, 6, axis=1).ravel()
        self.h_cols = np.tile(dof, (1, 6)).ravel()
        # graph Laplacian on tangent displacements: edges (i, j), both ways
        e = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
        e = np.unique(np.sort(e, axis=1), axis=0)
        self.ei = np.concatenate([e[:, 0], e[:, 1]])
        self.ej = np.concatenate([e[:, 1], e[:, 0]])
        self.deg = np.bincount(self.ei, minlength=n).astype(np.float64)
        # vertex -> incident faces, to re-check only the faces that moved
        self.VF = sp.csr_matrix(
            (np.ones(3 * m), (F.ravel(), np.repeat(np.arange(m), 3))), shape=(n, m))

    def gradient3(self, X, w, res):
        """3D gradient of ``0.5 sum_f w_f res_f^2`` treating ``res`` as ``log A``."""
        F, n = self.F, self.n
        a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
        N = np.cross(b - a, c - a)
        coef = (w * res) / np.einsum("ij,ij->i", N, N)
        G = np.zeros((n, 3))
        for k, e in enumerate((c - b, a - c, b - a)):
            g = np.cross(N, e) * coef[:, None]
            for d in range(3):
                G[:, d] += np.bincount(F[:, k], weights=g[:, d], minlength=n)
        return G

    def normal_matrix(self, X, w):
        """``H0 = J^T W J`` and the regulariser ``R`` in the tangent bases of ``X``."""
        F, n = self.F, self.n
        a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
        N = np.cross(b - a, c - a)
        ln2 = np.einsum("ij,ij->i", N, N)
        t1, t2 = _tangent_basis(X)
        # d log A_f / d x_k = (N x e_k) / |N|^2, e_k the edge opposite corner k
        Jf = np.empty((len(F), 6))
        for k, e in enumerate((c - b, a - c, b - a)):
            g = np.cross(N, e) / ln2[:, None]
            vk = F[:, k]
            Jf[:, 2 * k] = np.einsum("ij,ij->i", g, t1[vk])
            Jf[:, 2 * k + 1] = np.einsum("ij,ij->i", g, t2[vk])
        blocks = (w[:, None, None] * Jf[:, :, None] * Jf[:, None, :]).ravel()
        H0 = sp.csr_matrix((blocks, (self.h_rows, self.h_cols)), shape=(2 * n, 2 * n))
        # R: sum over edges |d_i - d_j|^2 with d_i = T_i u_i (T_i = [t1 t2])
        ei, ej = self.ei, self.ej
        T = np.stack([t1, t2], axis=2)  # (n, 3, 2)
        B = -np.einsum("kia,kib->kab", T[ei], T[ej])  # (E, 2, 2)
        ra = np.array([0, 0, 1, 1])
        ca = np.array([0, 1, 0, 1])
        rows = np.concatenate([(2 * ei[:, None] + ra).ravel(), np.arange(2 * n)])
        cols = np.concatenate([(2 * ej[:, None] + ca).ravel(), np.arange(2 * n)])
        vals = np.concatenate([B.reshape(-1), np.repeat(self.deg, 2)])
        R = sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
        return H0, R, t1, t2


def _factor(H):
    """A solver of ``H x = g``, ``H`` sparse SPD (CHOLMOD via cholespy, else LU)."""
    try:
        from cholespy import CholeskySolverD, MatrixType
    except ImportError:  # pragma: no cover - cholespy is optional
        CholeskySolverD = None
    if CholeskySolverD is not None:
        Hc = H.tocoo()
        solver = CholeskySolverD(H.shape[0], Hc.row.astype(np.int32),
                                 Hc.col.astype(np.int32), Hc.data.astype(np.float64),
                                 MatrixType.COO)

        def solve(g):
            x = np.zeros_like(g)
            solver.solve(np.ascontiguousarray(g), x)
            return x

        return solve
    from scipy.sparse.linalg import splu

    return splu(H.tocsc()).solve


# --------------------------------------------------------------------------
# input checks
# --------------------------------------------------------------------------


def _check_S(check: MeshCheck, S):
    S = check_sphere_points(S, n=len(check.V))
    _, det = _cross_det(S, check.F)
    flipped = np.flatnonzero(~(check.orientation * det > 0))
    if len(flipped):
        raise errors.MeshError(
            f"the starting map is not bijective: {len(flipped)} faces are flipped "
            f"or collapsed, first at faces {', '.join(map(str, flipped[:5]))}; "
            "area refinement needs a bijective start (use the kernel, tutte or "
            "progressive method)", indices=flipped[:5])
    return S


def _check_options(iters, tol, target=0.0):
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not (
            np.isfinite(target) and target >= 0):
        raise errors.MeshError(f"target must be a non-negative number, got {target!r}")
    if isinstance(iters, bool) or not isinstance(iters, (int, np.integer)) or iters < 0:
        raise errors.MeshError(f"iters must be a non-negative integer, got {iters!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (
            np.isfinite(tol) and tol >= 0):
        raise errors.MeshError(f"tol must be a non-negative number, got {tol!r}")


# --------------------------------------------------------------------------
# the refinement
# --------------------------------------------------------------------------


def _metric(check, S):
    """``mean_abs_log_area_ratio`` of :func:`spherical.metrics.distortion_summary`."""
    from .metrics import distortion_summary

    summary = distortion_summary(check.V, check.F, S, orientation=check.orientation)
    return float(summary["mean_abs_log_area_ratio"])


def _refine_area_checked(check: MeshCheck, S, *, iters=40, tol=2e-3, target=0.05,
                         damping=1e-2, reuse=1, progress=False):
    """:func:`refine_area` on a validated mesh (``check`` from validate_mesh)."""
    _check_options(iters, tol, target)
    if isinstance(reuse, bool) or not isinstance(reuse, (int, np.integer)) or reuse < 1:
        raise errors.MeshError(f"reuse must be a positive integer, got {reuse!r}")
    if not (isinstance(damping, (int, float)) and np.isfinite(damping) and damping > 0):
        raise errors.MeshError(f"damping must be a positive number, got {damping!r}")
    t_start = time.perf_counter()
    X = _check_S(check, S)
    F = check.F_outward
    V = check.V
    n, m = len(V), len(F)
    a3 = 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1)
    w = a3 / a3.sum()
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    ok_face = w > 0
    w = np.where(ok_face, w, 0.0)
    log_w = np.where(ok_face, log_w, 0.0)
    margin = _MARGIN * 8.0 * np.pi / m

    lr, det = _log_ratio(X, F, log_w)
    E = float(np.sum(w * _phi(lr)))
    before = _metric(check, X)
    if iters > 0:
        # a Moebius normalisation is a bijection of the sphere: keep it when
        # it lowers the energy (it removes the global, one-sided crowding
        # that the local steps below handle badly)
        from .mobius import mobius_normalize

        try:
            Xm = mobius_normalize(X, F, weights=a3)
        except errors.MethodError:
            Xm = None
        if Xm is not None:
            lr_m, det_m = _log_ratio(Xm, F, log_w)
            E_m = float(np.sum(w * _phi(lr_m)))
            if np.all(det_m > 0) and E_m < E:
                X, lr, det, E = Xm, lr_m, det_m, E_m
    hist = {"energy": [E], "mean_abs_log_area_ratio": [float(np.sum(w * np.abs(lr)))],
            "step": [0.0], "frozen": [0], "seconds": [time.perf_counter() - t_start]}
    system = _System(F, n) if iters > 0 else None
    lam = float(damping)
    stopped = "iterations"
    it = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(iters), desc="refine area", unit="step", leave=False)
    try:
        solve, age = None, 0
        while it < iters:
            res = np.clip(lr - np.sum(w * lr), -_CLIP, _CLIP)
            d1, d2 = _phi_derivatives(res)
            G = system.gradient3(X, w, 0.5 * d1)
            w_h = 0.5 * w * d2
            accepted = False
            for _ in range(2 * _DAMPING_TRIES):
                fresh = solve is None or age >= reuse
                if fresh:
                    H0, R, t1, t2 = system.normal_matrix(X, w_h)
                    scale = H0.diagonal().sum() / R.diagonal().sum()
                    ridge = 1e-12 * H0.diagonal().mean()
                    H = H0 + (lam * scale) * R + ridge * sp.eye(2 * n, format="csr")
                    solve, age = _factor(H), 0
                g = np.empty(2 * n)
                g[0::2] = np.einsum("ij,ij->i", G, t1)
                g[1::2] = np.einsum("ij,ij->i", G, t2)
                u = -solve(g)
                if not np.all(np.isfinite(u)):
                    raise errors.MethodError(
                        "refine_area: the Gauss-Newton solve returned non-finite "
                        "values (the normal matrix is singular)")
                D = u[0::2, None] * t1 + u[1::2, None] * t2
                D -= np.einsum("ij,ij->i", D, X)[:, None] * X
                accepted, Y, lr_new, det_new, E_new, t, frozen = _line_search(
                    X, D, det, F, log_w, w, E, margin, system.VF)
                if accepted:
                    break
                if fresh:
                    lam *= 10.0
                solve = None  # refactor: at the current map, then more damped
            age += 1
            if not accepted:
                stopped = "stalled"
                break
            if fresh and t == 1.0:
                lam = max(lam / 3.0, 1e-8)
            X, lr, det, E = Y, lr_new, det_new, E_new
            it += 1
            hist["energy"].append(E)
            hist["mean_abs_log_area_ratio"].append(float(np.sum(w * np.abs(lr))))
            hist["step"].append(float(t))
            hist["frozen"].append(int(frozen))
            hist["seconds"].append(time.perf_counter() - t_start)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(area=f"{hist['mean_abs_log_area_ratio'][-1]:.4f}")
            e_hist = hist["energy"]
            if len(e_hist) > _WINDOW and (
                    e_hist[-_WINDOW - 1] - E) <= tol * _WINDOW * e_hist[-_WINDOW - 1]:
                stopped = "tolerance"
                break
            if hist["mean_abs_log_area_ratio"][-1] <= target:
                stopped = "target"
                break
    finally:
        if bar is not None:
            bar.close()
    X = X / np.linalg.norm(X, axis=1)[:, None]
    _, det = _cross_det(X, F)
    flips = int(np.sum(~(det > 0)))
    if flips:  # cannot happen: every accepted state was checked
        raise errors.MethodError(
            f"refine_area: {flips} faces flipped after normalisation; please "
            "report this mesh")
    after = _metric(check, X)
    return RefineResult(S=X, iterations=it, mean_abs_log_area_ratio_before=before,
                        mean_abs_log_area_ratio_after=after, flips=flips,
                        seconds=time.perf_counter() - t_start, stopped=stopped,
                        history=hist)


def _line_search(X, D, det, F, log_w, w, E, margin, VF):
    """Flip-safe backtracking along ``D`` with per-vertex step halving.

    Returns ``(accepted, Y, lr, det, E, t, frozen)``.  A vertex of a face
    that would fall below its floor halves its own step (only the faces
    around the vertices that moved are re-checked), and after
    ``_BACKTRACKS`` halvings stays where it is; the global step ``t`` is
    halved until the energy decreases, at most ``_LINE_STEPS`` times.
    """
    n = len(X)
    # faces must stay above the margin; faces already below it (deep inside
    # a compressed protrusion of the start) only must not shrink much more
    floor = np.where(det > margin, np.maximum(_KAPPA * det, margin), _KAPPA * det)
    t = 1.0
    for _ in range(_LINE_STEPS):
        step = np.full(n, t)
        Y = X + t * D
        Y /= np.linalg.norm(Y, axis=1)[:, None]
        _, dn = _cross_det(Y, F)
        bad = np.flatnonzero(~(dn > floor))
        k = 0
        while len(bad) and k <= _BACKTRACKS:
            verts = np.unique(F[bad].ravel())
            step[verts] = 0.0 if k >= _BACKTRACKS - 1 else 0.5 * step[verts]
            Y[verts] = X[verts] + step[verts, None] * D[verts]
            Y[verts] /= np.linalg.norm(Y[verts], axis=1)[:, None]
            near = np.unique(VF[verts].indices)
            dn[near] = _cross_det(Y, F[near])[1]
            bad = near[~(dn[near] > floor[near])]
            k += 1
        if len(bad) == 0:
            lr, dn = _log_ratio(Y, F, log_w)
            E_new = float(np.sum(w * _phi(lr)))
            if E_new < E and np.all(dn > floor):
                return True, Y, lr, dn, E_new, t, int(np.sum(step < t))
        t *= 0.5
    return False, X, None, None, E, 0.0, 0


def refine_area(V, F, S, *, iters=40, tol=2e-3, target=0.05, damping=1e-2,
                reuse=1, progress=False):
    """Move the vertices of a bijective spherical map towards equal areas.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertices of a closed genus-0 mesh.
    F : (m, 3) array_like of int
        Faces (outward or inward wound).
    S : (n, 3) array_like of float
        A bijective spherical map of the mesh: unit vectors, no flipped face
        (with the mesh's winding).
    iters : int, default: 40
        At most this many Gauss-Newton steps (each one sparse Cholesky
        factorisation, sometimes a few when the damping has to grow).
    tol : float, default: 2e-3
        Stop when the last 5 steps lowered the energy by less than this
        fraction per step on average.
    target : float, default: 0.05
        Stop when the mean ``|log area ratio|`` is at most this (0: never).
    damping : float, default: 1e-2
        Initial weight of the smoothness term (relative to the area term);
        adapted during the iteration.
    reuse : int, default: 1
        One sparse Cholesky factorisation serves at most this many steps.
    progress : bool, default: False
        Show a tqdm bar.

    Returns
    -------
    RefineResult
        The refined map (no flipped face, by construction and by an
        independent count), the area distortion before and after, the
        iterations and the history.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh; ``S`` has the wrong
        shape, is not finite or not unit (subclasses say which); ``S`` has
        flipped faces (the refinement needs a bijective start); an option is
        out of range.
    MethodError
        The linear solve failed.

    Notes
    -----
    The energy is the squared log of the normalised area ratio weighted by
    the mean of the 3D and the sphere area fractions (see the module
    docstring); the mean absolute log ratio is what
    :func:`spherical.metrics.distortion_summary` reports.  The steps are Levenberg-Marquardt steps (Marquardt 1963) with a
    graph-Laplacian damping in the spirit of the Sobolev-preconditioned
    descents of geometry processing; the flip-safe line search with
    per-vertex backtracking follows the locally injective maps literature
    (Smith and Schaefer, "Bijective parameterization with free boundaries",
    SIGGRAPH 2015, bound the step by the first time a triangle degenerates).
    The goal is that of density-equalising maps (Gastner and Newman 2004;
    Lyu, Lui and Choi, "Spherical density-equalizing map", SIAM J. Imaging
    Sci. 2024), reached here by direct minimisation instead of a diffusion
    flow.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical import icosphere
    >>> V, F = icosphere(2)
    >>> S = V / np.linalg.norm(V, axis=1)[:, None]
    >>> r = refine_area(V * [1.6, 1.0, 0.8], F, S)
    >>> r.flips, r.mean_abs_log_area_ratio_after < r.mean_abs_log_area_ratio_before / 2
    (0, True)
    """
    check = validate_mesh(V, F)
    return _refine_area_checked(check, S, iters=iters, tol=tol, target=target,
                                damping=damping, reuse=reuse, progress=progress)
