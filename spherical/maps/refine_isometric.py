"""Flip-safe refinement of a bijective spherical map towards an isometry.

Conformal maps (``tutte``, ``conformal``, ``hemispheres``) keep angles and
crush areas: on a scanned animal with long ears a fifth of the faces cover
less than a tenth of their share of the sphere, and the largest area ratio is
10^6.
Equal-area refinement (:mod:`spherical.maps.refine_area`) fixes the areas at the
price of the angles.  This module moves the vertices over the sphere to
lower both at once, with the symmetric Dirichlet energy (Smith and Schaefer,
"Bijective parameterization with free boundaries", SIGGRAPH 2015): per face,
with ``J`` the Jacobian of the linear map from the 3D triangle (scaled so the
surface has the sphere's area ``4 pi``) to the chordal triangle,

    e_f = |J|^2 + |J^-1|^2 = |J|^2 (1 + 1 / det(J)^2),

which is 4 for an isometry and grows without bound as a face degenerates
or as its area ratio goes to 0 or infinity.  The energy is the area-weighted
mean of ``e_f / 4`` (1 for an isometry).  Both terms are exact and cheap:

* ``|J|^2 = sum_k cot_k |e_k|^2 / (2 A)``, with ``A`` and ``cot_k`` the 3D
  triangle's area and cotangents and ``e_k`` the chordal edges (the
  cotangent formula of the Dirichlet energy of a linear map);
* ``det(J) = det[a, b, c] / (2 A)``, with the oriented volume ``det[a, b,
  c]`` of the tetrahedron ``0 a b c`` (the same quantity as
  :func:`spherical.sphere.metrics.flipped_faces` tests: positive exactly when the
  face keeps its orientation, linear in each vertex).  Using it rather than
  the chordal area makes the energy an exact barrier: it is infinite on any
  flipped or degenerate face, also on long slivers along great circles,
  whose chordal area stays large while they flip.

Each iteration solves one sparse symmetric positive definite system for the
tangential displacement of all vertices, ``H d = -g``: ``g`` is the exact
gradient of the energy, ``H`` the proxy matrix of Rabinovich, Poranne,
Panozzo and Sorkine-Hornung ("Scalable locally injective mappings", ACM TOG
2017) in each face's tangent frame (at its unit centroid): the weighted
Dirichlet term ``|W (J - R)|^2`` with ``J = U S V^T``, ``R = U V^T`` and
``W = U diag(w) U^T``, ``w^2 = (s + 1)(s^2 + 1) / s^3`` (so that its
gradient is the energy's), positive definite by construction.  The step
is then shortened (halved) until no face is flipped or collapsed (as
:func:`spherical.sphere.metrics.collapsed_faces` counts them) and the energy
decreases by Armijo's rule; each accepted state has every face positively
oriented, so the result is bijective by construction, and the energy
decreases at every step.  The first trial step of an iteration is four
times the last accepted one (at most 1).

The proxy's steps are long on round-faced starts (a Tutte map of a
scanned animal: 13 steps) and short on anisotropic ones (the area-refined map
of a shape with many long thin legs: steps of 2e-4 to 0.03, energy 15.6 after
40).  Once a proxy step is shorter than 1/16
and lowers the energy by less than a fifth, the refinement switches to
projected Newton steps (Teran, Sifakis, Irving and Fedkiw 2005): per face,
the exact 9 x 9 Hessian of the energy in the corner positions (through
``|J|^2``, linear in the squared edges, and ``det``, trilinear), restricted
to the corners' tangent planes with the sphere's curvature term
``-(g . x) I``, projected onto its positive eigenvalues.  A Newton step costs
about three proxy steps (the batched 6 x 6 eigendecompositions) and goes
much further there: on that many-legged shape energy 5.75 after 40.  Far
from the minimum the proxy is better (from the scanned animal's Tutte map it
divides the energy by 1,000 in one step, Newton by 5), hence the switch.

Starts with long slivers (the progressive map of the many-legged shape:
12,508 faces with ``det / |N| < 0.5``) leave the tangent-plane model poor:
its first steps there were about 1e-8 long.  (Extreme area ratios alone do
not: on the Tutte map of a four-legged animal, area ratios up to 10^11, the
steps grow from 2e-4 to 0.06 in five iterations.)  When each of the first
five steps is shorter than ``1e-3`` the map is first refined towards equal
area (:func:`spherical.maps.refine_area.refine_area`, which handles slivers with
exact per-vertex steps) and the refinement starts again from that map (the
report says so).  A Möbius normalisation of the start (a bijection) is kept
when it lowers the energy.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.geometry import cross
from ..mesh.sparse import SPDSequence
from ..sphere.metrics import collapsed_mask, triple_products
from ..sphere.mobius import mobius_normalize
from ..sphere.tangent import tangent_basis
from .dirichlet import SymmetricDirichlet, energy_partials
from .refine_area import refine_area
from .refinement import check_iteration_options, check_start, start_map
from .result import Details, finish

__all__ = ["IsometricDetails", "proxy_descent", "refine_isometric"]

_ARMIJO = 1e-4  # sufficient decrease, times the step and the slope
_LINE_STEPS = 40  # halvings of the step per iteration
_WINDOW = 5  # tol is judged on the mean relative decrease over this many steps
_REGULARISE = 1e-8  # times the mean diagonal, added to the proxy matrix
_SHORT_STEP = 1e-3  # every one of the first _PROBE steps shorter: areas first
_PROBE = 5
_NEWTON_STEP = 1.0 / 16.0  # a proxy step shorter than this ...
_NEWTON_GAIN = 0.2  # ... that lowers the energy by less than this share: Newton


@dataclass
class IsometricDetails(Details):
    """What :func:`refine_isometric` did (``SphericalMap.details``, or
    ``SphericalMap.refinement`` after ``parameterize(..., refine="isometric")``).

    Attributes
    ----------
    iterations : int
        Accepted steps.
    energy_before, energy_after : float
        Area-weighted mean of ``(|J|^2 + |J^-1|^2) / 4`` of the start and
        the result (1 for an isometry; see the module docstring).  When the
        areas were refined first, ``energy_before`` is the given start's.
    area_first : bool
        Whether the map was first refined towards equal area (each of the
        first five steps from the given start was shorter than ``1e-3``).
    newton_steps : int
        Steps that were projected Newton steps rather than proxy steps.
    stopped : str
        Why it stopped: ``"iterations"``, ``"tolerance"`` or ``"stalled"``
        (no step lowered the energy any more).
    seconds : float
        Time of the refinement.
    history : dict of str -> list
        Per accepted step (entry 0: the start of the iterations): ``energy``,
        ``step`` (the accepted step length; 0 for the start), ``newton``
        (whether it was a projected Newton step rather than a proxy step)
        and ``seconds`` (since the start of the refinement); not in the
        report.
    """

    iterations: int
    energy_before: float
    energy_after: float
    area_first: bool = False
    newton_steps: int = 0
    stopped: str = "iterations"
    seconds: float = 0.0
    history: dict = field(default_factory=dict, metadata={"report": False})


def _svd2(J):
    """Closed-form SVD of 2 x 2 matrices with positive determinant:
    ``J = U diag(s1, s2) Vt`` with rotations ``U`` and ``Vt``."""
    E = 0.5 * (J[:, 0, 0] + J[:, 1, 1])
    Fm = 0.5 * (J[:, 0, 0] - J[:, 1, 1])
    G = 0.5 * (J[:, 1, 0] + J[:, 0, 1])
    H = 0.5 * (J[:, 1, 0] - J[:, 0, 1])
    Q, R = np.hypot(E, H), np.hypot(Fm, G)
    a1, a2 = np.arctan2(G, Fm), np.arctan2(H, E)

    def rot(t):
        c, s = np.cos(t), np.sin(t)
        return np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)

    return rot(0.5 * (a2 + a1)), Q + R, Q - R, rot(0.5 * (a2 - a1))


class _Proxy:
    """The proxy matrix's index pattern (built once), its assembly and its
    factorisations (one symbolic analysis for all: the pattern is fixed)."""

    def __init__(self, F, n):
        dof = np.stack([2 * F[:, k] + j for k in range(3) for j in range(2)], axis=1)
        rows = np.repeat(dof, 6, axis=1).ravel()
        cols = np.tile(dof, (1, 6)).ravel()
        keep = rows >= cols  # the lower triangle is what the solver reads
        key = rows[keep] * (2 * n) + cols[keep]
        uniq, self.inv = np.unique(key, return_inverse=True)
        self.keep = keep
        self.rows, self.cols = uniq // (2 * n), uniq % (2 * n)
        self.diag = np.flatnonzero(self.rows == self.cols)
        self.n2 = 2 * n
        self.factors = SPDSequence(step="isometric refinement")

    def matrix(self, H):
        data = np.bincount(self.inv, weights=H.reshape(-1)[self.keep],
                           minlength=len(self.rows))
        data[self.diag] += _REGULARISE * data[self.diag].mean()
        return sp.csr_matrix((data, (self.rows, self.cols)), shape=(self.n2, self.n2))


def _direction(en, proxy, X, G):
    """The proxy Newton step ``-H^-1 g`` as 3D tangent displacements, and
    the slope ``g . d``."""
    F, A = en.F, en.A
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    u = a + b + c
    u /= np.linalg.norm(u, axis=1)[:, None]
    q1, q2 = b - a, c - a
    g1 = q1 - np.einsum("ij,ij->i", q1, u)[:, None] * u
    g1 /= np.linalg.norm(g1, axis=1)[:, None]
    P = np.stack([g1, cross(u, g1)], axis=1)  # (m, 2, 3): the face's frame
    Eimg = np.stack([np.einsum("mij,mj->mi", P, q1), np.einsum("mij,mj->mi", P, q2)],
                    axis=2)
    J = Eimg @ en.Binv
    U, s1, s2, _ = _svd2(J)
    s2 = np.maximum(s2, 1e-300)
    w = np.sqrt(np.stack([(s1 + 1) * (s1 * s1 + 1) / s1**3,
                          (s2 + 1) * (s2 * s2 + 1) / s2**3], axis=1))
    W = U @ (w[:, :, None] * np.swapaxes(U, 1, 2))
    T1, T2 = tangent_basis(X)
    T = np.stack([T1, T2], axis=2)  # (n, 3, 2)
    Binv = en.Binv
    coef = (-(Binv[:, 0, :] + Binv[:, 1, :]), Binv[:, 0, :], Binv[:, 1, :])
    # M[f, r, c, 2k + j]: d J[r, c] / d (tangent coordinate j of corner k)
    M = np.empty((len(F), 2, 2, 6))
    for k in range(3):
        PT = P @ T[F[:, k]]  # (m, 2, 2)
        M[:, :, :, 2 * k:2 * k + 2] = coef[k][:, None, :, None] * PT[:, :, None, :]
    # K = (W x I) M and H = 2 w A K^T K, as batched matmuls (einsum is 2-4x slower)
    K = (W @ M.reshape(len(F), 2, 12)).reshape(len(F), 4, 6)
    H = np.swapaxes(K, 1, 2) @ K
    H *= (2.0 * en.weight * A)[:, None, None]
    return _tangent_step(proxy, H, G, T1, T2)


def _tangent_step(proxy, H, G, T1, T2):
    """``d = -H^-1 g`` for the per-face tangent blocks ``H`` (m, 6, 6) and
    the gradient ``G`` in the tangent bases: the 3D displacements and the
    slope ``g . d``."""
    g = np.empty(2 * len(G))
    g[0::2] = np.einsum("ij,ij->i", G, T1)
    g[1::2] = np.einsum("ij,ij->i", G, T2)
    d = -proxy.factors.factor(proxy.matrix(H))(g)
    return T1 * d[0::2, None] + T2 * d[1::2, None], float(g @ d)


def _skew(v):
    """``[v]_x`` per row: ``[v]_x w = v x w``."""
    S = np.zeros((len(v), 3, 3))
    S[:, 0, 1], S[:, 0, 2], S[:, 1, 2] = -v[:, 2], v[:, 1], -v[:, 0]
    S[:, 1, 0], S[:, 2, 0], S[:, 2, 1] = v[:, 2], -v[:, 1], v[:, 0]
    return S


def _face_hessians(en, X):
    """Per face, the exact 9 x 9 Hessian of the energy in its corner
    positions (corner-major: a_xyz, b_xyz, c_xyz) and the face's 9-vector
    gradient."""
    F, A, C, wt = en.F, en.A, en.C, en.weight
    a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
    e0, e1, e2 = c - b, a - c, b - a
    D = (C[:, 0] * np.einsum("ij,ij->i", e0, e0) + C[:, 1] * np.einsum("ij,ij->i", e1, e1)
         + C[:, 2] * np.einsum("ij,ij->i", e2, e2)) / (2.0 * A)
    bc, ca, ab = cross(b, c), cross(c, a), cross(a, b)
    det = 0.5 * np.einsum("ij,ij->i", a, bc)
    # energy A D (1 + alpha A^2 / det^2) as f(D, det): its partial derivatives ...
    _, fD, fdet, fDdet, fdd = energy_partials(A, D, det, wt, en.area_weight)
    # ... and those of D and det in the 9 corner coordinates
    gD = np.concatenate([C[:, 1, None] * e1 - C[:, 2, None] * e2,
                         C[:, 2, None] * e2 - C[:, 0, None] * e0,
                         C[:, 0, None] * e0 - C[:, 1, None] * e1], axis=1) / A[:, None]
    gdet = 0.5 * np.concatenate([bc, ca, ab], axis=1)
    H = (fDdet[:, None, None] * (gD[:, :, None] * gdet[:, None, :]
                                 + gdet[:, :, None] * gD[:, None, :])
         + fdd[:, None, None] * (gdet[:, :, None] * gdet[:, None, :]))
    eye = np.eye(3)
    for k, (i, j) in enumerate(((1, 2), (2, 0), (0, 1))):  # D's edge terms
        s = (fD * C[:, k] / A)[:, None, None] * eye
        H[:, 3 * i:3 * i + 3, 3 * i:3 * i + 3] += s
        H[:, 3 * j:3 * j + 3, 3 * j:3 * j + 3] += s
        H[:, 3 * i:3 * i + 3, 3 * j:3 * j + 3] -= s
        H[:, 3 * j:3 * j + 3, 3 * i:3 * i + 3] -= s
    for i, j, v, sign in ((0, 1, c, -1.0), (0, 2, b, 1.0), (1, 2, a, -1.0)):
        B = (0.5 * sign * fdet)[:, None, None] * _skew(v)  # det's second derivative
        H[:, 3 * i:3 * i + 3, 3 * j:3 * j + 3] += B
        H[:, 3 * j:3 * j + 3, 3 * i:3 * i + 3] += np.swapaxes(B, 1, 2)
    return H, fD[:, None] * gD + fdet[:, None] * gdet


def _newton_direction(en, proxy, X, G):
    """The projected Newton step: per face, the exact Hessian of the energy
    (:func:`_face_hessians`) restricted to the corners' tangent planes, with
    the sphere's curvature term ``-(g . x) I`` of each corner, projected onto
    its positive eigenvalues (Teran et al. 2005)."""
    F = en.F
    m = len(F)
    H, gf = _face_hessians(en, X)
    T1, T2 = tangent_basis(X)
    T = np.stack([T1, T2], axis=2)  # (n, 3, 2)
    Tf = np.zeros((m, 9, 6))
    for k in range(3):
        Tf[:, 3 * k:3 * k + 3, 2 * k:2 * k + 2] = T[F[:, k]]
    H6 = np.swapaxes(Tf, 1, 2) @ H @ Tf
    for k in range(3):  # moving along the sphere bends by -(g . x) |u|^2 / 2
        curv = -np.einsum("ij,ij->i", gf[:, 3 * k:3 * k + 3], X[F[:, k]])
        H6[:, 2 * k, 2 * k] += curv
        H6[:, 2 * k + 1, 2 * k + 1] += curv
    lam, Q = np.linalg.eigh(H6)
    lam = np.maximum(lam, 1e-8 * np.maximum(lam[:, -1:], 0.0))
    H6 = (Q * lam[:, None, :]) @ np.swapaxes(Q, 1, 2)
    return _tangent_step(proxy, H6, G, T1, T2)


def _acceptable(en, Y):
    """No face flipped (``det > 0``, checked by the energy) and none
    collapsed by the metrics' standard."""
    return not collapsed_mask(Y, en.F, 1e-12).any()


def _line_search(en, X, D, E, slope, t):
    """Halve the step ``t`` along the tangent displacements ``D`` until the
    energy decreases by Armijo's rule with no face flipped or collapsed:
    ``(Y, t)``, or ``(None, t)`` after ``_LINE_STEPS`` halvings."""
    for _ in range(_LINE_STEPS):
        Y = X + t * D
        Y /= np.linalg.norm(Y, axis=1)[:, None]
        E2, _ = en(Y)
        if E2 <= E + _ARMIJO * t * slope and _acceptable(en, Y):
            return Y, t
        t *= 0.5
    return None, t


def proxy_descent(energy, X, *, steps=8, min_gain=1e-3):
    """Whole-mesh proxy steps on a bijective map, until they gain little.

    A vertex-by-vertex relaxation (:class:`spherical.maps.dirichlet.LocalSweeps`)
    stalls on errors that span a whole part of the surface, such as a limb
    whose image must at once stretch around its base and shrink along its
    length: each sweep moves them by about one ring.  One sparse solve of the
    proxy system (see the module docstring) moves every vertex together.

    Parameters
    ----------
    energy : SymmetricDirichlet
        The energy (any ``area_weight``; the proxy matrix is the one of
        ``area_weight=1``, positive definite, so each step still descends).
    X : (n, 3) numpy float64 array
        A map with every face positively oriented; not modified.
    steps : int, default: 8
        At most this many steps.
    min_gain : float, default: 1e-3
        Stop after a step that lowered the energy by less than this share.

    Returns
    -------
    X : (n, 3) numpy float64 array
        The map after the steps (every face positively oriented, none
        collapsed: each accepted state is checked).
    energies : list of float
        The energy before and after each step.
    """
    proxy = _Proxy(energy.F, len(X))
    E, _, G = energy(X, grad=True)
    energies = [E]
    t = 1.0
    for k in range(int(steps)):
        D, slope = _direction(energy, proxy, X, G)
        if not slope < 0:
            break
        Y, t = _line_search(energy, X, D, E, slope, min(1.0, 4.0 * t) if k else 1.0)
        if Y is None:
            break
        X = Y
        E_before = E
        E, _, G = energy(X, grad=True)
        energies.append(E)
        if E_before - E < min_gain * E_before:
            break
    return X, energies


def _iterate(en, proxy, X, iters, tol, bar=None, t_start=None, probe=False):
    """The refinement loop from the bijective map ``X``; ``probe``: stop
    with ``"short"`` when each of the first ``_PROBE`` steps is shorter than
    ``_SHORT_STEP`` (or fails)."""
    E, _, G = en(X, grad=True)
    history = {"energy": [E], "step": [0.0], "seconds": [time.perf_counter() - t_start],
               "newton": [False]}
    stopped = "iterations"
    t_prev = 1.0
    it = 0
    newton = False
    for it in range(1, int(iters) + 1):
        D, slope = (_newton_direction if newton else _direction)(en, proxy, X, G)
        if not slope < 0:
            stopped = "stalled"
            it -= 1
            break
        t = min(1.0, 4.0 * t_prev) if it > 1 else 1.0
        Y, t = _line_search(en, X, D, E, slope, t)
        if Y is None:
            short = probe and it <= _PROBE and max(history["step"]) < _SHORT_STEP
            stopped = "short" if short else "stalled"
            it -= 1
            break
        if probe and it == _PROBE and max(history["step"][1:] + [t]) < _SHORT_STEP:
            return X, 0, "short", history
        X, t_prev = Y, t
        E_before = E
        E, _, G = en(X, grad=True)
        history["energy"].append(E)
        history["step"].append(t)
        history["seconds"].append(time.perf_counter() - t_start)
        history["newton"].append(newton)
        if (not newton and not (probe and it <= _PROBE) and t < _NEWTON_STEP
                and E_before - E < _NEWTON_GAIN * E_before):
            newton = True  # the proxy's steps got short and gain little
        if bar is not None:
            bar.update(1)
            bar.set_postfix(energy=f"{E:.4g}")
        h = history["energy"]
        if tol > 0 and len(h) > _WINDOW and (h[-1 - _WINDOW] - h[-1]) < (
                tol * _WINDOW * h[-1]):
            stopped = "tolerance"
            break
    return X, it, stopped, history


def refine_isometric(V, F=None, S=None, *, iters=100, tol=1e-3, progress=False):
    """Move the vertices of a bijective spherical map towards an isometry.

    Lowers the symmetric Dirichlet energy (conformal and area distortion
    together) with steps that keep every face's orientation, so the result
    is bijective.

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
    iters : int, default: 100
        At most this many steps (one sparse factorisation each).
    tol : float, default: 1e-3
        Stop when the last 5 steps lowered the energy by less than this
        fraction per step on average (0: never).
    progress : bool, default: False
        Show a tqdm bar.

    Returns
    -------
    SphericalMap
        The refined map (``method == "refine_isometric"``; no flipped face by
        construction and by an independent count, no collapsed face) and
        :class:`IsometricDetails`: the energy before and after, the
        iterations, the history.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh; ``S`` has the wrong
        shape, is not finite or not unit (subclasses say which); ``S`` has
        flipped or collapsed faces (too small for float64; grow them with
        ``refine_area(..., uncollapse=True)``); an option is out of range.
    MethodError
        The linear solve failed.

    Notes
    -----
    The energy per face is ``|J|^2 + |J^-1|^2`` of the linear map from the
    3D triangle (the surface scaled to area ``4 pi``) to the chordal
    triangle, with the oriented volume ``det[a, b, c]`` as its area, so it
    is infinite on any flipped face; the steps are proxy Newton steps
    (Rabinovich et al., "Scalable locally injective mappings", 2017) with
    the exact gradient and a flip-safe backtracking line search (see the
    module docstring).  On the Tutte map of a scanned animal with long ears
    (mean ``|log area ratio|`` 1.74, conformal distortion 1.002) it gives
    0.30 and 1.30 in about ten steps.  Compared with :func:`spherical.maps.refine_area.refine_area`
    it keeps more of the angles and less of the areas.

    Examples
    --------
    >>> from spherical import bundled_mesh, parameterize
    >>> from spherical.mesh.io import read_mesh
    >>> from spherical.maps.refine_isometric import refine_isometric
    >>> V, F = read_mesh(bundled_mesh())
    >>> m = parameterize((V, F), method="tutte")
    >>> r = refine_isometric(m)
    >>> r.flipped, r.details.energy_after < r.details.energy_before
    (0, True)
    """
    t_start = time.perf_counter()
    check, S = start_map(V, F, S)
    check_iteration_options(iters, tol)
    check_start(check, S, "isometric refinement")
    X = S
    F = check.F_outward
    en = SymmetricDirichlet(check.V, F, check.double_areas)
    E0, det0 = en(X)
    # check_start rejects flipped faces; faces too small for float64 remain: a
    # collapsed one (as collapsed_faces counts them) would make every step
    # unacceptable, and one that rounds to det <= 0 here, or whose area ratio
    # overflows, gives infinite energy
    with np.errstate(divide="ignore", over="ignore"):
        tiny = ~(det0 > 0) | ~np.isfinite((en.A / det0) ** 2)
    bad = np.flatnonzero(tiny | collapsed_mask(X, F, 1e-12))
    if len(bad):
        raise errors.MeshError(
            f"the starting map has {len(bad)} collapsed faces (too small for "
            f"float64), first at faces {', '.join(map(str, bad[:5]))}; "
            "isometric refinement needs a bijective start without them: grow "
            "them first with refine_area(..., uncollapse=True)", indices=bad[:5])
    area_first = False
    bar = None
    if iters > 0:
        try:
            Xm = mobius_normalize(X, F, weights=en.A)
        except errors.MethodError:
            Xm = None
        if Xm is not None:
            Em, _ = en(Xm)
            if Em < E0 and _acceptable(en, Xm):
                X = Xm
        if progress:
            from tqdm import tqdm

            bar = tqdm(total=int(iters), desc="refine isometric", unit="step",
                       leave=False)
    proxy = _Proxy(F, len(X))
    try:
        X1, it, stopped, history = _iterate(en, proxy, X, iters, tol, bar, t_start,
                                            probe=True)
        if stopped == "short":
            # a poor model (slivers): equal areas first, then again
            Xa = refine_area(check, S=X, progress=bar is not None).S
            area_first = True
            if bar is not None:
                bar.reset()
            X1, it, stopped, history = _iterate(en, proxy, Xa, iters, tol, bar,
                                                t_start)
    finally:
        if bar is not None:
            bar.close()
    det, _ = triple_products(X1, check.F)
    flips = int(np.count_nonzero(~(check.orientation * det > 0)))
    if flips:  # pragma: no cover - every accepted state is checked
        raise errors.MethodError(
            f"isometric refinement: {flips} faces flipped; please report this mesh")
    details = IsometricDetails(
        iterations=int(it), energy_before=float(E0),
        energy_after=float(history["energy"][-1]), area_first=area_first,
        newton_steps=int(sum(history.get("newton", []))), stopped=stopped,
        seconds=time.perf_counter() - t_start, history=history)
    return finish(check, X1, method="refine_isometric", details=details,
                  started=t_start, options=dict(iters=iters, tol=tol))
