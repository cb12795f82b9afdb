"""Flip-safe refinement of a bijective spherical map towards equal areas.

Start from a bijective map ``S0`` (kernel, Tutte, progressive ...) and move
the vertices over the sphere so that every face gets the share of the sphere
that it has of the surface.  With ``w_f`` the 3D area fraction of face ``f``,
the energy is

    E(S) = sum_f w_f (phi(rho_f) + phi(lambda_f)),   phi(l) = (1 + e^l) / 2 * l^2,

with two log area ratios per face: ``lambda_f`` of its *chordal* area
``|N_f| / 2`` (``N_f = (b - a) x (c - a)``; the area that
:func:`spherical.sphere.metrics.distortion_summary` measures) and ``rho_f`` of its
*oriented* area ``det[a, b, c] / 2`` (six times the volume of the tetrahedron
``0 a b c``), each normalised by its sum.  ``phi`` weights ``l^2`` by the mean
of the 3D and the sphere fractions, so a face pays for covering too much of
the sphere as much as for covering too little.

Why two areas.  For a small, well-shaped triangle both are the same to
``O(edge^2)``.  For a long thin one they are not: three points near a great
circle span a chordal triangle whose area stays about ``L^3 / 16`` (its
sagitta) however close to the great circle they get, and the spherical
triangle can pass through zero and flip while its chordal area barely
changes.  ``log |N|`` alone is then no barrier: on the progressive map of
a shape with many long thin legs, 12,508 faces had ``det / |N| < 0.5`` (long slivers
along great circles, edges up to 0.9 rad against a median of 0.03) and the
Newton steps of a chordal-only energy pushed them through zero at step
lengths down to 3e-5, so the flip-safe line search froze the refinement
(1.603 -> 1.601).  ``det`` vanishes exactly when a spherical triangle
degenerates and is linear in each vertex; ``phi(rho)`` is an exact barrier
against flips.  ``det`` alone, on the other hand, does not see the sagitta:
an energy of ``rho`` only equalised the oriented areas while the measured
chordal ratios stalled at 0.83.  The sum wants both areas right, which also
wants every face short and flat.

Each iteration solves one sparse symmetric positive definite system for the
tangential displacement of all vertices at once, ``(H + mu R) u = -g``:

* ``H`` is a projected Newton matrix (Teran, Sifakis, Irving and Fedkiw
  2005): per face, the Gauss-Newton term ``w phi'' J^T J`` of each area plus,
  for the oriented area, the second derivative of ``det`` itself (its
  vertex-pair blocks ``[c]_x`` ...) and the sphere's curvature term, the
  6 x 6 face block projected onto its positive eigenvalues.  The second
  derivative of ``det`` is what sees a step that keeps the linearised area of
  a sliver right but shears it through zero; without it the step length on
  the many-legged shape stayed at 1/64.
* a face whose linearised oriented area the step drives below
  ``1 - _STIFFEN`` of its value has its Gauss-Newton weight raised (by the
  square of the overshoot, remembered and halved on later steps), the
  reweighting of iteratively reweighted least squares: the linear model of
  ``log det`` does not know that ``det`` ends at zero.
* ``R`` is a graph Laplacian on displacements (smooth steps), scaled by the
  median ratio of the diagonals (the sum is dominated by a few slivers and
  would damp everything else); ``mu`` is adapted like a Levenberg-Marquardt
  damping: down after long steps, up after very short or failed ones.  The
  first step is solved with two dampings, the given one and 30 times more,
  and the smoother kept unless it lowers the energy less than 90% as much:
  round-faced maps (Tutte) gain from more smoothing, sliver-ridden ones
  (progressive) lose.
* ``g`` uses residuals clipped at ``|log r| <= 4``, so that faces compressed
  by orders of magnitude (the protrusions of a Tutte map) do not dominate
  the step; when that step does not go downhill for the true energy (a few
  far-off faces can outweigh the clip, as on the progressive map of the
  radially bumpy sphere, which then stalled at 0.48), the exact gradient is used.
* after a step of length at least 1/2 the factorisation serves the next
  step too (at most ``reuse`` steps): the model was good.

The step is then shortened (halved, at most ``_LINE_STEPS`` times) until no
face loses its orientation or shrinks by more than ``1 / _KAPPA`` and the
energy decreases.  Coloured Gauss-Seidel sweeps follow (a second one while
the first did at least a quarter of the global step's work): the vertices of
one independent set (no two in a face; about 7 sets) move at once, each by a
Newton step of the energy of its own star with backtracking.  Within a star
``det`` and ``N`` are affine in the moving vertex, so these moves are exact
where the global linearisation is poorest (around slivers); on the many-legged shape
the first sweep took 18% off the energy where the global step took 2%.
Every accepted state has every face positively oriented, so the result is
bijective by construction, and the energy decreases at every step.

The map is first Möbius-normalised (a bijection of the sphere, kept only if
it lowers the energy), because a map crowded to one side needs global motion
that local steps do badly.  The refinement stops at ``target``, or when five
steps in a row gained little (energy or measured distortion), or when no step
decreases the energy any more.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.geometry import cross, double_areas
from ..mesh.sparse import SPDSequence
from ..mesh.topology import vertex_colouring
from ..sphere.metrics import collapsed_mask, distortion_summary, triple_products
from ..sphere.mobius import mobius_normalize
from ..sphere.tangent import tangent_basis
from .refinement import check_iteration_options, check_start, start_map
from .result import Details, finish

__all__ = ["RefineDetails", "refine_area"]

_CLIP = 4.0  # a step aims to change no log area ratio by more than this
_KAPPA = 0.05  # no face shrinks by more than 1 / _KAPPA in one step
_MARGIN = 1e-12  # det[a, b, c] must stay above this times 8 pi / m
_LINE_STEPS = 8  # halvings of the step per damping value
_WINDOW = 5  # tol is judged on the mean decrease over this many steps
_METRIC_TOL = 1e-2  # also stop when the mean |log area ratio| gains less per step
_DAMPING_TRIES = 4  # damping increases (x10) per iteration before stopping
_DAMPING_TRIAL = 30.0  # the first step also tries this times the damping ...
_TRIAL_SHARE = 0.9  # ... and keeps it if it lowers the energy this share as much
_STIFFEN = 0.5  # a step driving det below (1 - this) of its value stiffens the face
_STIFF_MAX = 1e4  # largest stiffening factor per step
_PROJECT = 0.1  # faces with |phi'| > this * phi'' get the full det Hessian
_SWEEP_BACKTRACKS = 6  # halvings of a vertex's own step in a sweep
_REUSE_STEP = 0.5  # a factorisation serves again after a step at least this long
_SWEEP_SHARE = 0.25  # a further sweep when the last gained this share of the step's


@dataclass
class RefineDetails(Details):
    """What :func:`refine_area` did (``SphericalMap.details``, or
    ``SphericalMap.refinement`` after ``parameterize(..., refine="area")``).

    Attributes
    ----------
    iterations : int
        Accepted global steps.
    mean_abs_log_area_ratio_before, mean_abs_log_area_ratio_after : float
        Area-weighted mean ``|log area ratio|`` of the input and the output
        (:func:`spherical.sphere.metrics.distortion_summary`, which leaves out
        collapsed faces; the history counts every face).
    stopped : str
        Why it stopped: ``"iterations"``, ``"tolerance"``, ``"target"``,
        ``"uncollapsed"`` (with ``uncollapse``) or ``"stalled"`` (no step
        reduced the energy any more).
    seconds : float
        Time of the refinement.
    history : dict of str -> list
        Per accepted step (entry 0: the start): ``energy``,
        ``mean_abs_log_area_ratio`` (chordal areas, over all faces),
        ``step`` (the step length of the global step), ``stiffened`` (faces
        whose weight is raised) and ``seconds`` (since the start of the
        refinement); not in the report.
    """

    iterations: int
    mean_abs_log_area_ratio_before: float
    mean_abs_log_area_ratio_after: float
    stopped: str = "iterations"
    seconds: float = 0.0
    history: dict = field(default_factory=dict, metadata={"report": False})


# --------------------------------------------------------------------------
# geometry helpers (checked arrays, outward faces)
# --------------------------------------------------------------------------


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _phi(lr):
    """Per-face energy density: ``(1 + r) / 2 * log(r)^2`` with ``r = e^lr``."""
    with np.errstate(over="ignore", invalid="ignore"):
        return 0.5 * (1.0 + np.exp(lr)) * lr**2


def _phi_derivatives(lr):
    e = np.exp(np.minimum(lr, 50.0))
    d1 = 0.5 * ((1.0 + e) * 2.0 * lr + e * lr**2)
    d2 = 0.5 * (2.0 * (1.0 + e) + 4.0 * e * lr + e * lr**2)
    return d1, d2


@dataclass
class _State:
    """A map and its areas: ``det`` and ``|N|`` per face, both log ratios."""

    X: np.ndarray
    det: np.ndarray
    nrm: np.ndarray
    lr_d: np.ndarray
    lr_c: np.ndarray
    E: float
    metric: float  # area-weighted mean |log chordal area ratio|, all faces


def _state(X, F, w, log_w, det=None, nrm=None):
    if det is None:
        det, N = triple_products(X, F)  # the metrics' own flip determinant
        nrm = np.sqrt(_dot(N, N))
    with np.errstate(divide="ignore", invalid="ignore"):
        lr_d = np.log(np.maximum(det, 0.0)) - np.log(det.sum()) - log_w
        lr_c = np.log(nrm) - np.log(nrm.sum()) - log_w
        E = float(np.sum(w * (_phi(lr_d) + _phi(lr_c))))
    if not np.all(det > 0):
        E = np.inf
    metric = float(np.sum(w * np.abs(lr_c)))
    return _State(X, det, nrm, lr_d, lr_c, E, metric)


class _System:
    """Index patterns of the normal equations and the sweeps, built once per mesh."""

    def __init__(self, F, n, sweeps):
        m = len(F)
        self.n, self.F = n, F
        # one 6 x 6 block per face (3 corners x 2 tangent dofs)
        self.dof = np.stack([2 * F, 2 * F + 1], axis=2).reshape(m, 6)
        # graph Laplacian on tangent displacements: edges (i, j), both ways
        i, j = F.ravel(), F[:, [1, 2, 0]].ravel()
        e = np.unique(np.minimum(i, j) * n + np.maximum(i, j))
        self.ei = np.concatenate([e // n, e % n])
        self.ej = np.concatenate([e % n, e // n])
        self.deg = np.bincount(self.ei, minlength=n).astype(np.float64)
        self.r_diag = np.repeat(self.deg, 2)
        # One CSR pattern for the face blocks and R (both couple a vertex with
        # itself and its neighbours): vertex i, neighbour slot s of its row,
        # tangent dofs a, b sit at 4 vptr[i] + 2 a len_i + 2 (s - vptr[i]) + b.
        # Every term is summed into it with one bincount.
        ar = np.arange(n)
        vkeys = np.sort(np.concatenate([self.ei * n + self.ej, ar * n + ar]))
        vptr = np.searchsorted(vkeys // n, np.arange(n + 1))
        length = np.diff(vptr)

        def slot(i, a, j, b):
            s = np.searchsorted(vkeys, i * n + j)
            return 4 * vptr[i] + 2 * a * length[i] + 2 * (s - vptr[i]) + b

        self.nnz = 4 * len(vkeys)
        fk, fl = F[:, :, None], F[:, None, :]
        rank = (np.searchsorted(vkeys, fk * n + fl) - vptr[fk])[:, :, None, :, None]
        k3 = fk[:, :, None, :, None]
        a2 = np.arange(2)[None, None, :, None, None]
        b2 = np.arange(2)[None, None, None, None, :]
        # (m, 3, 2, 3, 2) = (m, 6, 6) in the order of ``dof``
        self.pos_h = (4 * vptr[k3] + 2 * a2 * length[k3] + 2 * rank + b2).reshape(-1)
        ab = np.array([[0, 0], [0, 1], [1, 0], [1, 1]])
        self.pos_r = np.concatenate([
            slot(self.ei[:, None], ab[:, 0], self.ej[:, None], ab[:, 1]).ravel(),
            slot(ar[:, None], np.arange(2), ar[:, None], np.arange(2)).ravel()])
        self.pos_diag = self.pos_r[-2 * n:]
        starts = np.stack([4 * vptr[:-1], 4 * vptr[:-1] + 2 * length], axis=1).ravel()
        self.indptr = np.append(starts, self.nnz).astype(np.int32)
        entry = np.arange(self.nnz)
        v = np.searchsorted(4 * vptr, entry, side="right") - 1
        rem = (entry - 4 * vptr[v]) % (2 * length[v])
        s = vptr[v] + rem // 2
        self.indices = (2 * (vkeys[s] % n) + rem % 2).astype(np.int32)
        self.classes = vertex_colouring(F, n, self.ei, self.ej) if sweeps else []
        self.factors = None

    def laplacian(self, t1, t2):
        """Entries of ``R``: sum over edges ``|d_i - d_j|^2``, ``d_i = T_i u_i``."""
        ei, ej = self.ei, self.ej
        T_i = np.stack([t1[ei], t2[ei]], axis=2)  # (E, 3, 2)
        T_j = np.stack([t1[ej], t2[ej]], axis=2)
        B = -np.einsum("kia,kib->kab", T_i, T_j)  # (E, 2, 2)
        vals = np.concatenate([B.reshape(-1), self.r_diag])
        return np.bincount(self.pos_r, weights=vals, minlength=self.nnz)

    def factor(self, data, slot=0):
        """A solver of ``H x = g`` for ``H`` with entries ``data`` in the pattern
        (PARDISO analyses the pattern once for all steps: see
        :class:`spherical.mesh.sparse.SPDSequence`; it stays valid until the next
        factorisation in its ``slot``)."""
        nd = 2 * self.n
        if self.factors is None:
            self.factors = SPDSequence(step="area refinement")
        H = sp.csr_matrix((data, self.indices, self.indptr), shape=(nd, nd))
        return self.factors.factor(H, slot)


def _face_terms(system, st, w, t1, t2, mult, gradient_only=False):
    """Gradient (3D, per vertex) and projected Newton blocks of every face.

    Returns ``(G, blocks, Jd)``: ``G`` (2, n, 3) the gradient with clipped
    residuals (for the step) and the exact gradient of the energy (to check
    that the step goes downhill), ``blocks`` (m, 6, 6) positive semidefinite
    face blocks in the tangent dofs, ``Jd`` (m, 6) the tangent gradients of
    ``log det`` (``None, None`` with ``gradient_only``).
    """
    F, n = system.F, system.n
    m = len(F)
    P = st.X[F]  # (m, 3 corners, 3)
    a, b, c = P[:, 0], P[:, 1], P[:, 2]
    N = cross(b - a, c - a)
    ln2 = _dot(N, N)
    det = st.det
    gd = np.stack([cross(b, c), cross(c, a), cross(a, b)], axis=1)  # d det
    gc = np.stack([cross(N, c - b), cross(N, a - c), cross(N, b - a)],
                  axis=1)  # d |N|^2 / 2
    res_d = np.clip(st.lr_d - np.sum(w * st.lr_d), -_CLIP, _CLIP)
    res_c = np.clip(st.lr_c - np.sum(w * st.lr_c), -_CLIP, _CLIP)
    d1d, d2d = _phi_derivatives(res_d)
    d1c, d2c = _phi_derivatives(res_c)
    # the step's gradient (clipped residuals) and the exact one of E (with the
    # normalisation by the sums), to check that the step goes downhill
    e1d, _ = _phi_derivatives(st.lr_d)
    e1c, _ = _phi_derivatives(st.lr_c)
    ed = w * e1d - (det / det.sum()) * np.sum(w * e1d)
    ec = w * e1c - (np.sqrt(ln2) / st.nrm.sum()) * np.sum(w * e1c)
    idx = ((3 * F)[:, :, None] + np.arange(3)).ravel()
    G = np.empty((2, n, 3))
    for k, (cd, cc) in enumerate(((w * d1d, w * d1c), (ed, ec))):
        g3 = (cd / det)[:, None, None] * gd + (cc / ln2)[:, None, None] * gc
        G[k] = np.bincount(idx, weights=g3.ravel(), minlength=3 * n).reshape(n, 3)
    if gradient_only:
        return G, None, None
    T = np.stack([t1, t2], axis=1)[F]  # (m, 3 corners, 2, 3)
    Jd = np.einsum("fkx,fkjx->fkj", gd, T).reshape(m, 6) / det[:, None]
    Jc = np.einsum("fkx,fkjx->fkj", gc, T).reshape(m, 6) / ln2[:, None]
    hd = w * d2d  # > 0: phi'' >= 1 - e^-2
    # Gauss-Newton terms of both areas, sum_k A_k^T A_k in one product
    A = np.stack([np.sqrt(hd * mult)[:, None] * Jd, np.sqrt(w * d2c)[:, None] * Jc],
                 axis=1)
    blocks = np.matmul(A.transpose(0, 2, 1), A)
    # faces far from their target area: add the second derivative of det
    # (vertex-pair blocks u . (v x c) ...) and the sphere's curvature term,
    # and keep the positive part of the oriented-area block
    sel = np.flatnonzero(np.abs(d1d) > _PROJECT * d2d)
    if len(sel):
        Js = Jd[sel]
        rank1 = hd[sel, None, None] * Js[:, :, None] * Js[:, None, :]
        Hs = rank1.copy()
        cH = w[sel] * d1d[sel] / det[sel]
        Ts, Ps = T[sel], P[sel]
        for i, j, o in ((0, 1, 2), (1, 2, 0), (2, 0, 1)):
            for kj in range(2):
                vc = cross(Ts[:, j, kj], Ps[:, o])  # u . (v x c) for u = T_i^ki
                for ki in range(2):
                    v = cH * _dot(Ts[:, i, ki], vc)
                    Hs[:, 2 * i + ki, 2 * j + kj] += v
                    Hs[:, 2 * j + kj, 2 * i + ki] += v
        dg = np.arange(6)
        Hs[:, dg, dg] -= (w[sel] * d1d[sel])[:, None]
        ev, vec = np.linalg.eigh(Hs)
        Hs = np.matmul(vec * np.maximum(ev, 0.0)[:, None, :], vec.transpose(0, 2, 1))
        blocks[sel] += Hs - rank1
    return G, blocks, Jd


# --------------------------------------------------------------------------
# the refinement
# --------------------------------------------------------------------------


def _metric(check, S):
    """``mean_abs_log_area_ratio`` of :func:`spherical.sphere.metrics.distortion_summary`."""
    summary = distortion_summary(check, S=S)
    return float(summary["mean_abs_log_area_ratio"])


def _floor(det, margin):
    """Smallest ``det`` a face may reach in one move.

    Faces must stay above the margin; faces already below it (deep inside a
    compressed protrusion of the start) only must not shrink much more.
    """
    return np.where(det > margin, np.maximum(_KAPPA * det, margin), _KAPPA * det)


def _any_collapsed(st, F):
    """Whether a face of the state is collapsed, as
    :func:`spherical.sphere.metrics.collapsed_faces` counts them (``st.nrm`` is
    the ``|(b - a) x (c - a)|`` that it measures)."""
    return bool(collapsed_mask(st.X, F, 1e-12, st.nrm).any())


def _line_search(st, D, F, w, log_w, margin):
    """Flip-safe backtracking along ``D``: ``(accepted, new state, t)``.

    The step ``t`` is halved (at most ``_LINE_STEPS`` times) until every face
    stays above its floor and the energy decreases.  All vertices take the
    same ``t``: holding back the vertices of the faces that would fall below
    their floor (the first version did) shears their neighbours, which then
    fall below theirs -- on the Tutte map of a scanned animal 65 such faces
    became 189 after the per-vertex halvings, on the progressive map of the
    many-legged shape
    they froze most of the mesh.
    """
    floor = _floor(st.det, margin)
    t = 1.0
    for _ in range(_LINE_STEPS):
        Y = st.X + t * D
        Y /= np.linalg.norm(Y, axis=1)[:, None]
        det, N = triple_products(Y, F)
        if np.all(det > floor):
            new = _state(Y, F, w, log_w, det, np.sqrt(_dot(N, N)))
            if new.E < st.E:
                return True, new, t
        t *= 0.5
    return False, st, 0.0


def _sweep(st, F, w, log_w, classes, margin):
    """One coloured Gauss-Seidel sweep of per-vertex Newton steps.

    The vertices of one class share no face, so each face has at most one
    moving vertex ``p`` and, with ``q, r`` the next corners,
    ``det = p . (q x r)`` and ``N = q x r + p x (q - r)`` are affine in
    ``p``: the energy of a star is evaluated exactly along the step.  Each
    vertex halves its own step until its faces stay above their floor and
    its star's energy (with the current sums) decreases, or stays put.
    Returns the new state (its energy is checked by the caller).
    """
    X = st.X.copy()
    det, nrm = st.det.copy(), st.nrm.copy()
    floor = _floor(det, margin)
    s_det, s_nrm = det.sum(), nrm.sum()
    for C, f, loc, iq, ir in classes:
        nc = len(C)
        q, r = X[iq], X[ir]
        nf = cross(q, r)
        qr = q - r
        wf = w[f]
        off_d = -np.log(s_det) - log_w[f]
        off_c = -np.log(s_nrm) - log_w[f]
        p = X[C][loc]
        dp = det[f]
        Np = nf + cross(p, qr)
        lr_d = np.log(dp) + off_d
        lr_c = np.log(nrm[f]) + off_c
        d1d, _ = _phi_derivatives(lr_d)
        d1c, d2c = _phi_derivatives(lr_c)
        e = np.exp(np.minimum(lr_d, 50.0))
        # log det is the log of a linear function of p: exact Hessian
        # (phi'' - phi') g g^T; Gauss-Newton for the chordal part
        c_d = wf * (1.0 + e + lr_d * (e - 1.0))
        c_c = wf * d2c
        g_d = nf / dp[:, None]
        g_c = cross(qr, Np) / (nrm[f] ** 2)[:, None]
        t1, t2 = tangent_basis(X[C])
        T1, T2 = t1[loc], t2[loc]
        gr = (wf * d1d)[:, None] * g_d + (wf * d1c)[:, None] * g_c
        g1 = np.bincount(loc, weights=_dot(gr, T1), minlength=nc)
        g2 = np.bincount(loc, weights=_dot(gr, T2), minlength=nc)
        a1, a2 = _dot(g_d, T1), _dot(g_d, T2)
        b1, b2 = _dot(g_c, T1), _dot(g_c, T2)
        H11 = np.bincount(loc, weights=c_d * a1 * a1 + c_c * b1 * b1, minlength=nc)
        H12 = np.bincount(loc, weights=c_d * a1 * a2 + c_c * b1 * b2, minlength=nc)
        H22 = np.bincount(loc, weights=c_d * a2 * a2 + c_c * b2 * b2, minlength=nc)
        # the sphere's curvature term of the oriented part, where it helps
        reg = np.maximum(-np.bincount(loc, weights=wf * d1d, minlength=nc), 0.0)
        reg += 1e-9 * (H11 + H22)
        H11 += reg
        H22 += reg
        dt = H11 * H22 - H12**2
        ok = dt > 0
        dt = np.where(ok, dt, 1.0)
        u1 = np.where(ok, -(H22 * g1 - H12 * g2) / dt, 0.0)
        u2 = np.where(ok, -(H11 * g2 - H12 * g1) / dt, 0.0)
        Dv = u1[:, None] * t1 + u2[:, None] * t2
        e0 = np.bincount(loc, weights=wf * (_phi(lr_d) + _phi(lr_c)), minlength=nc)
        P0 = X[C]
        step = np.ones(nc)
        todo = ok.copy()
        new_d, new_n = dp.copy(), nrm[f].copy()
        for _ in range(_SWEEP_BACKTRACKS):
            Pn = P0 + step[:, None] * Dv
            Pn /= np.linalg.norm(Pn, axis=1)[:, None]
            Pc = Pn[loc]
            dn = _dot(Pc, nf)
            Nn = nf + cross(Pc, qr)
            nn = np.sqrt(_dot(Nn, Nn))
            good = dn > floor[f]
            with np.errstate(divide="ignore", invalid="ignore"):
                en = wf * (_phi(np.log(np.maximum(dn, 0.0)) + off_d)
                           + _phi(np.log(nn) + off_c))
            en = np.bincount(loc, weights=np.where(good, en, np.inf), minlength=nc)
            valid = np.bincount(loc, weights=~good, minlength=nc) == 0
            acc = todo & valid & (en < e0)
            X[C[acc]] = Pn[acc]
            corner = acc[loc]
            new_d[corner], new_n[corner] = dn[corner], nn[corner]
            todo &= ~acc
            if not todo.any():
                break
            step[todo] *= 0.5
        s_det += np.sum(new_d - det[f])
        s_nrm += np.sum(new_n - nrm[f])
        det[f], nrm[f] = new_d, new_n
    # the determinants again with the metrics' own formula: on slivers of a
    # start with nearly collapsed faces (det ~ 1e-30) the affine update above
    # and _triple can round to different signs; a sweep that leaves one
    # face non-positive by _triple's count gets infinite energy (rejected)
    return _state(X, F, w, log_w)


def refine_area(V, F=None, S=None, *, iters=40, tol=2e-3, target=0.05,
                damping=1e-2, reuse=2, sweeps=2, progress=False, uncollapse=False):
    """Move the vertices of a bijective spherical map towards equal areas.

    Parameters
    ----------
    V : (n, 3) array_like of float, MeshCheck or SphericalMap
        Vertices of a closed genus-0 mesh; or a validated mesh (then ``F``
        is None and ``S`` is given); or a map, refined as it is (then ``F``
        and ``S`` are None).
    F : (m, 3) array_like of int
        Faces (outward or inward wound).
    S : (n, 3) array_like of float
        A bijective spherical map of the mesh: unit vectors, no flipped face
        (with the mesh's winding).
    iters : int, default: 40
        At most this many global steps (each at most one sparse Cholesky
        factorisation, a few when the damping has to grow).
    tol : float, default: 2e-3
        Stop when the last 5 steps lowered the energy by less than this
        fraction per step on average, or (unless ``tol`` is 0) the mean
        ``|log area ratio|`` by less than 1% per step.
    target : float, default: 0.05
        Stop when the mean ``|log area ratio|`` is at most this (0: never).
    damping : float, default: 1e-2
        Initial weight of the smoothness term (relative to the typical
        diagonal of the Newton matrix); the first step also tries 30 times
        this (see the module docstring), then it is adapted.
    reuse : int, default: 2
        One sparse Cholesky factorisation serves at most this many steps (a
        step shorter than 1/2 always gets a fresh one).
    sweeps : int, default: 2
        At most this many coloured Gauss-Seidel sweeps of exact per-vertex
        steps after each global step (a further one only while the last
        lowered the energy by a quarter of what the global step did; 0:
        none).
    progress : bool, default: False
        Show a tqdm bar.
    uncollapse : bool, default: False
        Also stop as soon as no face is collapsed (chordal area at most
        1e-12 of the mean, as :func:`spherical.sphere.metrics.collapsed_faces`
        counts them; ``stopped == "uncollapsed"``; a start without collapsed
        faces is returned as it is).  A map whose faces are all positive but
        some too small for float64 (a conformal or Tutte map of long
        protrusions) becomes bijective by that standard with the fewest
        steps, so it keeps as much of its conformality as it can.

    Returns
    -------
    SphericalMap
        The refined map (``method == "refine_area"``; no flipped face, by
        construction and by an independent count) and :class:`RefineDetails`:
        the area distortion before and after, the iterations, the history.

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
    The energy penalises the squared log of two normalised area ratios per
    face, of the chordal area (what :func:`spherical.sphere.metrics.distortion_summary`
    measures) and of the oriented area ``det[a, b, c] / 2`` (a barrier against
    flips even for long thin triangles), weighted by the mean of the 3D and
    the sphere area fractions (see the module docstring).  The global steps
    are projected Newton steps (Teran, Sifakis, Irving and Fedkiw, "Robust
    quasistatic finite elements and flesh simulation", SCA 2005: per-element
    Hessians clamped to their positive eigenvalues) with a Levenberg-Marquardt
    graph-Laplacian damping (Marquardt 1963) and iteratively reweighted faces;
    the flip-safe line search follows the locally injective maps literature
    (Smith and Schaefer, "Bijective parameterization with free boundaries",
    SIGGRAPH 2015, bound the step by the first time a triangle degenerates).
    The per-vertex sweeps are nonlinear Gauss-Seidel on a vertex colouring.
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
    >>> d = r.details
    >>> r.flipped, d.mean_abs_log_area_ratio_after < d.mean_abs_log_area_ratio_before / 2
    (0, True)
    """
    t_start = time.perf_counter()
    check, S = start_map(V, F, S)
    options = dict(iters=iters, tol=tol, target=target, damping=damping,
                   reuse=reuse, sweeps=sweeps, uncollapse=uncollapse)
    check_iteration_options(iters, tol, target, sweeps)
    if isinstance(reuse, bool) or not isinstance(reuse, (int, np.integer)) or reuse < 1:
        raise errors.MeshError(f"reuse must be a positive integer, got {reuse!r}")
    if not (isinstance(damping, (int, float)) and np.isfinite(damping) and damping > 0):
        raise errors.MeshError(f"damping must be a positive number, got {damping!r}")
    check_start(check, S, "area refinement")
    X = S
    F = check.F_outward
    V = check.V
    n, m = len(V), len(F)
    a3 = 0.5 * double_areas(V, F)
    w = a3 / a3.sum()
    with np.errstate(divide="ignore"):
        log_w = np.log(w)
    ok_face = w > 0
    w = np.where(ok_face, w, 0.0)
    log_w = np.where(ok_face, log_w, 0.0)
    margin = _MARGIN * 8.0 * np.pi / m

    st = _state(X, F, w, log_w)
    before = _metric(check, X)
    done = uncollapse and not _any_collapsed(st, F)
    if done:
        iters = 0
    if iters > 0:
        # a Moebius normalisation is a bijection of the sphere: keep it when
        # it lowers the energy (it removes the global, one-sided crowding
        # that the local steps below handle badly)
        try:
            Xm = mobius_normalize(X, F, weights=a3)
        except errors.MethodError:
            Xm = None
        if Xm is not None:
            st_m = _state(Xm, F, w, log_w)
            if np.all(st_m.det > 0) and st_m.E < st.E:
                st = st_m
    hist = {"energy": [st.E], "mean_abs_log_area_ratio": [st.metric],
            "step": [0.0], "stiffened": [0], "seconds": [time.perf_counter() - t_start]}
    system = _System(F, n, sweeps) if iters > 0 else None
    mult = np.ones(m)
    lam = float(damping)
    stopped = "uncollapsed" if done else "iterations"
    it = 0
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=int(iters), desc="refine area", unit="step", leave=False)
    try:
        solve, age = None, 0
        while it < iters:
            accepted = False
            for attempt in range(2 * _DAMPING_TRIES):
                fresh = solve is None or age >= reuse
                if fresh:
                    t1, t2 = tangent_basis(st.X)
                    G, blocks, Jd = _face_terms(system, st, w, t1, t2, mult)
                    base = np.bincount(system.pos_h, weights=blocks.ravel(),
                                       minlength=system.nnz)
                    rdata = system.laplacian(t1, t2)
                    dh = base[system.pos_diag]
                    scale = np.median(dh / system.r_diag)
                else:
                    G = _face_terms(system, st, w, t1, t2, mult, gradient_only=True)[0]
                g = np.empty((2, 2 * n))
                g[:, 0::2] = np.einsum("kij,ij->ki", G, t1)
                g[:, 1::2] = np.einsum("kij,ij->ki", G, t2)
                # the very first step also tries a stronger damping and keeps
                # the better: round-faced maps (Tutte) want more smoothing
                # than sliver-ridden ones (progressive)
                trial = fresh and it == 0 and attempt == 0
                tries = []
                for k, lam_try in enumerate((lam, _DAMPING_TRIAL * lam) if trial
                                            else (lam,)):
                    if fresh:
                        data = base + (lam_try * scale) * rdata
                        data[system.pos_diag] += 1e-12 * dh.mean()
                        # both trial factorisations stay alive (either may be
                        # kept and reused): one slot each
                        solver = system.factor(data, slot=k)
                    else:
                        solver = solve
                    u = -solver(g[0])
                    if not g[1] @ u < 0:
                        # the clipped residuals point uphill for the true
                        # energy (a few far-off faces dominate it)
                        u = -solver(g[1])
                    if not np.all(np.isfinite(u)):
                        raise errors.MethodError(
                            "refine_area: the Newton solve returned non-finite "
                            "values (the normal matrix is singular)")
                    D = u[0::2, None] * t1 + u[1::2, None] * t2
                    D -= _dot(D, st.X)[:, None] * st.X
                    ok, new, t = _line_search(st, D, F, w, log_w, margin)
                    tries.append((st.E - new.E if ok else -np.inf, ok, new, t,
                                  lam_try, solver, u))
                # the smoother step when it does nearly as well (it pays
                # later), else the one that lowers the energy most
                pick = tries[0]
                if len(tries) > 1 and tries[1][0] >= _TRIAL_SHARE * max(pick[0], 0.0):
                    pick = tries[1]
                _, accepted, new, t, lam, solve, u = pick
                if fresh:
                    age = 0
                    # reweighting: faces the linear model drives towards zero
                    x = np.sum(Jd * u[system.dof], axis=1)
                    over = x < -_STIFFEN
                    mult[over] *= np.minimum((x[over] / _STIFFEN) ** 2, _STIFF_MAX)
                    mult[~over] = np.maximum(1.0, 0.5 * mult[~over])
                if accepted:
                    break
                if fresh:
                    lam *= 10.0
                solve = None  # refactor: at the current map, then more damped
            age += 1
            if not accepted:
                stopped = "stalled"
                break
            if fresh and t >= 0.5:
                lam = max(lam / 3.0, 1e-8)
            elif t <= 1.0 / 32.0:
                lam *= 4.0
            if t < _REUSE_STEP:
                solve = None  # a poor model: the next step gets a fresh one
            gain = st.E - new.E  # of the global step
            st = new
            for _ in range(sweeps):
                new = _sweep(st, F, w, log_w, system.classes, margin)
                if not new.E < st.E:
                    break
                # another sweep only while they still do a good part of the work
                more = st.E - new.E >= _SWEEP_SHARE * gain
                st = new
                if not more:
                    break
            it += 1
            hist["energy"].append(st.E)
            hist["mean_abs_log_area_ratio"].append(st.metric)
            hist["step"].append(float(t))
            hist["stiffened"].append(int(np.sum(mult > 1.0)))
            hist["seconds"].append(time.perf_counter() - t_start)
            if bar is not None:
                bar.update(1)
                bar.set_postfix(area=f"{st.metric:.4f}")
            e0 = hist["energy"][max(it - _WINDOW, 0)]
            a0 = hist["mean_abs_log_area_ratio"][max(it - _WINDOW, 0)]
            if it >= _WINDOW and (
                    e0 - st.E <= tol * _WINDOW * e0
                    or tol > 0 and a0 - st.metric <= _METRIC_TOL * _WINDOW * a0):
                stopped = "tolerance"
                break
            if st.metric <= target:
                stopped = "target"
                break
            if uncollapse and not _any_collapsed(st, F):
                stopped = "uncollapsed"
                break
    finally:
        if bar is not None:
            bar.close()
    X = st.X / np.linalg.norm(st.X, axis=1)[:, None]
    det, _ = triple_products(X, F)
    flips = int(np.sum(~(det > 0)))
    if flips:  # cannot happen: every accepted state was checked
        raise errors.MethodError(
            f"refine_area: {flips} faces flipped after normalisation; please "
            "report this mesh")
    after = _metric(check, X)
    details = RefineDetails(
        iterations=it, mean_abs_log_area_ratio_before=before,
        mean_abs_log_area_ratio_after=after, stopped=stopped,
        seconds=time.perf_counter() - t_start, history=hist)
    return finish(check, X, method="refine_area", details=details,
                  started=t_start, options=options)
