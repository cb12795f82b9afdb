"""Landmark alignment of one spherical map to another.

Given landmark vertex pairs ``(la[i], lb[i])`` (vertex ``la[i]`` of mesh A
corresponds to vertex ``lb[i]`` of mesh B), move A's spherical map ``SA`` so
that its landmarks land on B's, ``SB[lb]``:

- :func:`align_rotation`: the best rotation (Wahba's problem, no centring);
- :func:`align_mobius`: a Möbius transformation of the sphere, exact through
  3 pairs and a least-squares fit for more (:class:`MobiusMap`);
- :func:`align_warp`: a landmark-matching deformation of the sphere for many
  landmarks, built from small flip-checked steps, that keeps the map
  bijective (:class:`Warp`);
- :func:`align_principal`: without landmarks, Möbius centring of both maps
  and a rotation fitted to the shapes' principal axes (a fallback: landmarks
  give a better result).

:func:`align_maps` runs one of them by name and returns an :class:`Alignment`.
Residuals are the angles (radians) between each aligned landmark of A and its
target on B, i.e. geodesic distances on the unit sphere.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..mesh import errors

__all__ = [
    "Alignment",
    "MobiusMap",
    "Warp",
    "align_maps",
    "align_mobius",
    "align_principal",
    "align_rotation",
    "align_warp",
    "landmark_residuals",
]

ALIGN_METHODS = ("none", "rotation", "mobius", "warp")

#: What :func:`align_principal` says, as a warning, each time it is used.
PRINCIPAL_WARNING = (
    "no landmarks: A's map is aligned to B's by Moebius centring and a rotation "
    "fitted to the shapes' principal axes, which is only as good as the shapes' "
    "principal axes are distinct; landmark pairs give a better result (give "
    "landmarks=(la, lb))")
_RIDGE = 0.1  # ridge of the wide-kernel fits (smooth, not interpolating)
_BACKTRACKS = 6
_LEVEL_STEPS = 10  # at most this many steps on each wide kernel
_LEVEL_FACTOR = 4.0  # ratio of successive kernel widths, coarse to fine
_SHRINK = 0.05  # a face may lose at most 95% of its area in one step
_SIGMA_MAX = 0.5


# --- input checks ---------------------------------------------------------------


def _sphere(S, name):
    """(n, 3) float64 unit vectors (normalised copy) or an error."""
    Sa = np.asarray(S)
    if Sa.dtype.kind not in "fiu" or Sa.ndim != 2 or Sa.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"{name} must be an (n, 3) array of sphere points, found shape "
            f"{Sa.shape} and dtype {Sa.dtype}"
        )
    if len(Sa) == 0:
        raise errors.EmptyMeshError(f"{name} has no points")
    S = np.array(Sa, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(S).all(axis=1))
    if len(bad):
        raise errors.NonFiniteError(
            f"{name} has {len(bad)} non-finite rows, first at vertex {int(bad[0])}",
            indices=bad[:5],
        )
    r = np.linalg.norm(S, axis=1)
    zero = np.flatnonzero(r == 0)
    if len(zero):
        raise errors.MeshError(
            f"{name} has {len(zero)} zero rows (no direction), first at vertex "
            f"{int(zero[0])}; a spherical map needs unit vectors",
            indices=zero[:5],
        )
    return S / r[:, None]


def _landmarks(l, n, name, mesh):
    """A 1-d int64 array of distinct vertex indices in 0..n-1."""
    la = np.asarray(l)
    if la.ndim != 1 or (la.size and la.dtype.kind not in "iu"):
        if la.ndim == 1 and la.dtype.kind == "f" and np.all(la == np.round(la)):
            la = la.astype(np.int64)
        else:
            raise errors.ArrayShapeError(
                f"{name} must be a 1-d array of vertex indices of mesh {mesh}, "
                f"found shape {la.shape} and dtype {la.dtype}"
            )
    la = la.astype(np.int64)
    bad = np.flatnonzero((la < 0) | (la >= n))
    if len(bad):
        raise errors.FaceIndexError(
            f"{name}: {len(bad)} landmark indices are outside 0..{n - 1} (mesh "
            f"{mesh} has {n} vertices), first {int(la[bad[0]])} at position "
            f"{int(bad[0])}",
            indices=bad[:5],
        )
    u, counts = np.unique(la, return_counts=True)
    if np.any(counts > 1):
        dup = u[counts > 1]
        raise errors.MeshError(
            f"{name}: {len(dup)} vertices are listed twice as landmarks of mesh "
            f"{mesh}, first vertex {int(dup[0])}; give each landmark once",
            indices=dup[:5],
        )
    return la


def _pairs(SA, SB, la, lb, *, minimum, method):
    SA = _sphere(SA, "SA")
    SB = _sphere(SB, "SB")
    la = _landmarks(la, len(SA), "la", "A")
    lb = _landmarks(lb, len(SB), "lb", "B")
    if len(la) != len(lb):
        raise errors.ArrayShapeError(
            f"landmark lists differ in length: {len(la)} on A and {len(lb)} on "
            "B; give one vertex of B for every vertex of A"
        )
    if len(la) < minimum:
        raise errors.MeshError(
            f"{method} alignment needs at least {minimum} landmark pairs, found "
            f"{len(la)}"
        )
    return SA, SB, la, lb


def _angles(P, Q):
    """Angle in radians between the rows of P and Q (unit vectors)."""
    cross = np.linalg.norm(np.cross(P, Q), axis=1)
    dot = np.einsum("ij,ij->i", P, Q)
    return np.arctan2(cross, dot)


def landmark_residuals(SA, SB, la, lb):
    """Angles between A's landmarks and their targets on B, in radians.

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's (aligned) spherical map.
    SB : (nB, 3) array_like of float
        B's spherical map.
    la, lb : (k,) array_like of int
        Landmark vertex indices on A and B, pair by pair.

    Returns
    -------
    residuals : (k,) numpy float64 array
        ``angle(SA[la[i]], SB[lb[i]])`` in ``[0, pi]``, the geodesic distance on
        the unit sphere.

    Raises
    ------
    ArrayShapeError, FaceIndexError, MeshError
        Bad points or landmark lists.

    Examples
    --------
    >>> import numpy as np
    >>> landmark_residuals(np.eye(3), np.eye(3)[[1, 0, 2]], [0, 2], [1, 2])
    array([0., 0.])
    """
    SA, SB, la, lb = _pairs(SA, SB, la, lb, minimum=1, method="residual")
    return _angles(SA[la], SB[lb])


# --- rotation -------------------------------------------------------------------


def align_rotation(SA, SB, la, lb, *, weights=None):
    """Rotation that best carries A's landmarks onto B's (Wahba's problem).

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's spherical map (unit vectors; rows are normalised on a copy).
    SB : (nB, 3) array_like of float
        B's spherical map.
    la, lb : (k,) array_like of int
        Landmark vertex indices, ``k >= 2``: vertex ``la[i]`` of A corresponds
        to vertex ``lb[i]`` of B.
    weights : (k,) array_like of float, optional
        Non-negative weight of each pair (default: all 1).

    Returns
    -------
    R : (3, 3) numpy float64 array
        A proper rotation (``det R = 1``) minimising
        ``sum_i w_i |R SA[la[i]] - SB[lb[i]]|^2``; apply it as ``SA @ R.T``.
    residuals : (k,) numpy float64 array
        Angles (radians) between ``R SA[la[i]]`` and ``SB[lb[i]]``.

    Raises
    ------
    ArrayShapeError, FaceIndexError, NonFiniteError, MeshError
        Bad points, landmark lists of different lengths, out-of-range or
        repeated indices, fewer than 2 pairs, bad weights.

    Notes
    -----
    The points lie on spheres centred at the origin, so the problem is
    Wahba's (no translation, no centring), solved by Kabsch's SVD method in
    :meth:`scipy.spatial.transform.Rotation.align_vectors`.  G. Wahba, "A
    least squares estimate of satellite attitude", SIAM Review 7(3), 1965;
    W. Kabsch, Acta Cryst. A32, 1976.

    Examples
    --------
    >>> import numpy as np
    >>> from scipy.spatial.transform import Rotation
    >>> S = np.eye(3)
    >>> Q = Rotation.from_rotvec([0.3, -0.2, 1.0]).as_matrix()
    >>> R, res = align_rotation(S, S @ Q.T, [0, 1, 2], [0, 1, 2])
    >>> bool(np.allclose(R, Q)) and bool(res.max() < 1e-12)
    True
    """
    from scipy.spatial.transform import Rotation

    SA, SB, la, lb = _pairs(SA, SB, la, lb, minimum=2, method="rotation")
    if weights is not None:
        w = np.asarray(weights, dtype=np.float64).ravel()
        if w.shape != (len(la),) or not np.isfinite(w).all() or np.any(w < 0):
            raise errors.MeshError(
                f"weights must be {len(la)} finite non-negative numbers (one per "
                f"landmark pair), found shape {w.shape}"
            )
        if np.count_nonzero(w) < 2:
            raise errors.MeshError(
                "weights: at least 2 landmark pairs need a positive weight to "
                "fix a rotation"
            )
    else:
        w = None
    P, Q = SA[la], SB[lb]
    rot, _ = Rotation.align_vectors(Q, P, weights=w)
    R = rot.as_matrix()
    return R, _angles(P @ R.T, Q)


# --- Möbius ---------------------------------------------------------------------


def _homogeneous(S):
    """Homogeneous coordinates ``(w1, w2)`` of ``z = (x + i y) / (1 - s)``.

    Two equivalent pairs represent each point: ``(x + i y, 1 - s)`` and
    ``(1 + s, x - i y)`` (their ratios agree because ``x^2 + y^2 = 1 - s^2``).
    The first is used on the southern half, the second on the northern half,
    so that neither entry pair is ever close to ``(0, 0)``: no point is near
    a projection pole and no rotation is needed first.
    """
    x, y, s = S[:, 0], S[:, 1], S[:, 2]
    south = s < 0
    w1 = np.where(south, x + 1j * y, 1.0 + s)
    w2 = np.where(south, 1.0 - s, x - 1j * y)
    return w1, w2


def _from_homogeneous(w1, w2):
    """Unit vectors of the points ``z = w1 / w2`` of the Riemann sphere."""
    p = w1 * np.conj(w2)
    a, b = np.abs(w1) ** 2, np.abs(w2) ** 2
    out = np.stack([2.0 * p.real, 2.0 * p.imag, a - b], axis=1) / (a + b)[:, None]
    return out / np.linalg.norm(out, axis=1)[:, None]


def _to_zero_one_inf(P):
    """Matrix taking the 3 points (rows of P) to 0, 1 and infinity."""
    w1, w2 = _homogeneous(P)

    def d(i, j):  # det [p_i, p_j]
        return w1[i] * w2[j] - w2[i] * w1[j]

    lam, mu = d(1, 2), d(1, 0)
    # row 0 . p = lam * det[p, p0] vanishes at p0, row 1 . p vanishes at p2,
    # and the ratio is 1 at p1
    return np.array([[lam * w2[0], -lam * w1[0]], [mu * w2[2], -mu * w1[2]]])


def _unit_det(M):
    det = np.linalg.det(M)
    if not np.isfinite(det) or abs(det) == 0.0:
        raise errors.MethodError("Möbius fit: the transformation is singular")
    return M / np.sqrt(det)


def _through_three(P, Q):
    """The Möbius matrix taking the rows of P to the rows of Q (3 each)."""
    TA = _to_zero_one_inf(P)
    TB = _to_zero_one_inf(Q)
    return _unit_det(np.linalg.solve(TB, TA))


@dataclass
class MobiusMap:
    """A Möbius transformation of the unit sphere (an element of PSL(2, C)).

    Attributes
    ----------
    matrix : (2, 2) numpy complex128 array
        ``[[a, b], [c, d]]`` with ``ad - bc = 1``, acting on the stereographic
        coordinate ``z = (x + i y) / (1 - s_z)`` (projection from the north
        pole, as :func:`spherical.sphere.mobius.stereographic`) by
        ``z -> (a z + b) / (c z + d)``.

    Notes
    -----
    Points are carried in homogeneous coordinates ``[w1 : w2]`` of the
    Riemann sphere, choosing for each point the pair that is well away from
    ``(0, 0)``, so the north pole and infinity need no special case.
    """

    matrix: np.ndarray

    def apply(self, S):
        """Transform sphere points.

        Parameters
        ----------
        S : (n, 3) array_like of float
            Unit vectors (normalised on a copy).

        Returns
        -------
        T : (n, 3) numpy float64 array
            The transformed unit vectors.
        """
        S = _sphere(S, "S")
        w1, w2 = _homogeneous(S)
        (a, b), (c, d) = self.matrix
        return _from_homogeneous(a * w1 + b * w2, c * w1 + d * w2)

    def inverse(self):
        """The inverse transformation."""
        (a, b), (c, d) = self.matrix
        return MobiusMap(np.array([[d, -b], [-c, a]]))

    def __matmul__(self, other):
        """Composition: ``(f @ g).apply(S) == f.apply(g.apply(S))``."""
        return MobiusMap(_unit_det(self.matrix @ other.matrix))

    @classmethod
    def from_rotation(cls, R):
        """The Möbius transformation of a rotation matrix ``R`` (3, 3)."""
        E = np.eye(3)
        return cls(_through_three(E, E @ np.asarray(R, dtype=np.float64).T))


def _chordal_residual(M, H, Q):
    """Chordal differences of the Möbius images of ``H = _homogeneous(P)``."""
    w1, w2 = H
    (a, b), (c, d) = M
    return (_from_homogeneous(a * w1 + b * w2, c * w1 + d * w2) - Q).ravel()


def align_mobius(SA, SB, la, lb, *, n_starts=20, seed=0):
    """Möbius transformation of the sphere carrying A's landmarks onto B's.

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's spherical map.
    SB : (nB, 3) array_like of float
        B's spherical map.
    la, lb : (k,) array_like of int
        Landmark vertex indices, ``k >= 3``.
    n_starts : int, default: 20
        For ``k > 3``: how many landmark triples are tried (besides the
        rotation) as starting points of the least-squares fit.
    seed : int, default: 0
        Seed of the random choice of those triples (the result is
        deterministic for a given seed).

    Returns
    -------
    mobius : MobiusMap
        ``mobius.apply(SA)`` is A's aligned map.  For 3 pairs it is the
        unique Möbius transformation through them (exact to rounding); for
        more, it minimises the sum of squared chordal distances
        ``sum_i |T(SA[la[i]]) - SB[lb[i]]|^2``.
    residuals : (k,) numpy float64 array
        Angles (radians) between the transformed landmarks and their targets.

    Raises
    ------
    ArrayShapeError, FaceIndexError, NonFiniteError, MeshError
        Bad points or landmark lists, fewer than 3 pairs, or 3 pairs with two
        landmarks on the same point of the sphere.
    MethodError
        The least-squares fit failed.

    Notes
    -----
    Möbius transformations are the conformal automorphisms of the sphere;
    in the stereographic coordinate they are the fractional linear maps
    ``z -> (a z + b) / (c z + d)``, determined by the images of 3 distinct
    points (the map to ``0, 1, inf`` is the cross-ratio
    ``(z - z1)(z2 - z3) / ((z - z3)(z2 - z1))``).  With more landmarks the
    6 real parameters of PSL(2, C) are fitted by
    :func:`scipy.optimize.least_squares`, parametrising ``M0 (I + X)`` with
    ``X`` traceless around the best start.  The Möbius group as the
    alignment group of genus-0 maps: Gu, Wang, Chan, Thompson and Yau,
    "Genus zero surface conformal mapping and its application to brain
    surface mapping", IEEE TMI 23(8), 2004.

    A Möbius map that expands strongly may flip tiny chordal triangles of a
    fine triangulation (it is conformal on the sphere, not on the chords):
    count flips with :func:`spherical.sphere.metrics.flipped_faces` after applying
    it.

    Examples
    --------
    >>> import numpy as np
    >>> S = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1], [0, 0, -1]])
    >>> T = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0], [0.6, 0, 0.8]])
    >>> m, res = align_mobius(S, T, [0, 1, 2], [0, 1, 2])
    >>> bool(res.max() < 1e-12)
    True
    """
    SA, SB, la, lb = _pairs(SA, SB, la, lb, minimum=3, method="mobius")
    P, Q = SA[la], SB[lb]
    k = len(la)
    if k == 3:
        for X, side in ((P, "A"), (Q, "B")):
            chord = np.linalg.norm(X[[0, 0, 1]] - X[[1, 2, 2]], axis=1)
            if chord.min() < 1e-12:
                raise errors.MeshError(
                    f"mobius alignment: two of the 3 landmarks of {side} are on "
                    "the same point of its spherical map; pick distinct landmarks"
                )
        M = _through_three(P, Q)
        mob = MobiusMap(M)
        return mob, _angles(mob.apply(P), Q)
    from scipy.optimize import least_squares

    R, _ = align_rotation(SA, SB, la, lb)
    starts = [MobiusMap.from_rotation(R).matrix]
    rng = np.random.default_rng(seed)
    for _ in range(int(n_starts)):
        tri = rng.choice(k, size=3, replace=False)
        Pt, Qt = P[tri], Q[tri]
        cp = np.linalg.norm(Pt[[0, 0, 1]] - Pt[[1, 2, 2]], axis=1).min()
        cq = np.linalg.norm(Qt[[0, 0, 1]] - Qt[[1, 2, 2]], axis=1).min()
        if min(cp, cq) > 1e-6:
            try:
                starts.append(_through_three(Pt, Qt))
            except errors.MethodError:
                continue
    H = _homogeneous(P)
    costs = [float(np.sum(_chordal_residual(M, H, Q) ** 2)) for M in starts]
    M0 = starts[int(np.argmin(costs))]

    def fun(x, M0):
        X = np.array([[x[0] + 1j * x[1], x[2] + 1j * x[3]],
                      [x[4] + 1j * x[5], -x[0] - 1j * x[1]]])
        return _chordal_residual(M0 @ (np.eye(2) + X), H, Q)

    for _ in range(3):  # re-centre the parametrisation at the current fit
        sol = least_squares(fun, np.zeros(6), args=(M0,), method="lm",
                            xtol=1e-14, ftol=1e-14, gtol=1e-14, max_nfev=300)
        if not np.isfinite(sol.x).all():
            raise errors.MethodError("Möbius least squares returned non-finite values")
        x = sol.x
        X = np.array([[x[0] + 1j * x[1], x[2] + 1j * x[3]],
                      [x[4] + 1j * x[5], -x[0] - 1j * x[1]]])
        M0 = _unit_det(M0 @ (np.eye(2) + X))
        if np.abs(x).max() < 1e-12:
            break
    mob = MobiusMap(M0)
    return mob, _angles(mob.apply(P), Q)


# --- warp -----------------------------------------------------------------------


@dataclass
class Warp:
    """Result of :func:`align_warp`.

    Attributes
    ----------
    S : (n, 3) numpy float64 array
        A's warped spherical map (unit vectors).
    residuals : (k,) numpy float64 array
        Final landmark angles (radians).
    initial_residuals : (k,) numpy float64 array
        Landmark angles after the initial (rotation or Möbius) alignment.
    flips : int
        Flipped faces of the warped map, counted by
        :func:`spherical.sphere.metrics.flipped_faces` (0 unless the start had some).
    steps : int
        Accepted deformation steps.
    rejected : int
        Steps rejected because they would have flipped a face.
    sigma : float
        Width of the Gaussian kernel (chordal distance on the unit sphere).
    history : list of float
        Largest landmark residual after each accepted step.
    initial : numpy.ndarray or MobiusMap
        The initial alignment (rotation matrix or Möbius map).
    init : str
        Which initial alignment was used (``"rotation"`` or ``"mobius"``).
    """

    S: np.ndarray
    residuals: np.ndarray
    initial_residuals: np.ndarray
    flips: int
    steps: int
    rejected: int
    sigma: float
    history: list = field(default_factory=list)
    initial: object = None
    init: str = "rotation"


def _log(P, T):
    """Tangent vectors at P (unit rows) pointing to T, of length angle(P, T)."""
    dot = np.einsum("ij,ij->i", P, T)
    perp = T - dot[:, None] * P
    sin = np.linalg.norm(perp, axis=1)
    theta = np.arctan2(sin, dot)
    scale = np.divide(theta, sin, out=np.zeros_like(theta), where=sin > 1e-300)
    return perp * scale[:, None]


def _exp(X, U):
    """Move the unit rows X along tangent vectors U (geodesics)."""
    U = U - np.einsum("ij,ij->i", U, X)[:, None] * X
    t = np.linalg.norm(U, axis=1)
    sinc = np.divide(np.sin(t), t, out=np.ones_like(t), where=t > 1e-300)
    Y = np.cos(t)[:, None] * X + sinc[:, None] * U
    return Y / np.linalg.norm(Y, axis=1)[:, None]


def _safe_move(S, U, F, orientation, d_old, *, backtracks=_BACKTRACKS):
    """Move the unit rows S along U, vertex by vertex never flipping a face.

    Every vertex tries its full step; the vertices of a face that would turn
    over (or shrink below ``_SHRINK`` of its chordal area in one move) halve
    their steps, up to ``backtracks`` times, and then stay where they were.
    Since ``S`` has no flipped face, the result has none either.  This is the
    per-vertex backtracking of flip-safe sphere relaxation (Praun and Hoppe,
    "Spherical parametrization and remeshing", SIGGRAPH 2003).
    Returns the new positions and the number of vertices held back.
    """
    step = np.ones(len(S))
    moving = np.linalg.norm(U, axis=1) > 0
    P = _exp(S, U)
    floor = _SHRINK * d_old
    it = 0
    while True:
        d = orientation * _signed(P, F)
        bad = (d <= 0) | (d < floor)
        if not bad.any():
            break
        flag = np.zeros(len(S), dtype=bool)
        flag[F[bad].ravel()] = True
        bv = np.flatnonzero(flag & moving)
        if len(bv) == 0:  # pragma: no cover - S itself is valid
            raise errors.MethodError(
                "warp: a face turned over with none of its vertices moved"
            )
        if it < backtracks:
            step[bv] *= 0.5
            P[bv] = _exp(S[bv], step[bv, None] * U[bv])
        else:
            P[bv] = S[bv]
            moving[bv] = False
        it += 1
    return P, int(np.count_nonzero(step < 1.0))


def _signed(S, F):
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c))


def align_warp(SA, F, SB, la, lb, *, orientation=1, init="auto", sigma=None,
               tol=1e-10, max_steps=100, min_fraction=1.0 / 1024):
    """Landmark-matching deformation of A's spherical map that stays bijective.

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's spherical map, bijective (no flipped faces).
    F : (m, 3) array_like of int
        A's faces, wound as ``orientation`` says.
    SB : (nB, 3) array_like of float
        B's spherical map.
    la, lb : (k,) array_like of int
        Landmark vertex indices, ``k >= 2`` (``>= 3`` with ``init="mobius"``).
    orientation : {1, -1}, default: 1
        Winding of ``F`` (1: counter-clockwise seen from outside).
    init : {"auto", "rotation", "mobius"}, default: "auto"
        First alignment, before the deformation.  ``"auto"``: the Möbius fit
        (:func:`align_mobius`) when it flips no face of A's map (and there
        are at least 3 pairs), else the rotation.
    sigma : float, optional
        Width of the Gaussian kernel that spreads the landmark displacements,
        as a chordal distance on the unit sphere.  Default: half the median
        distance from a landmark of A to its nearest other landmark (after
        the initial alignment), at most 1.
    tol : float, default: 1e-10
        Stop when every residual is below ``tol`` radians.
    max_steps : int, default: 100
        At most this many accepted steps.
    min_fraction : float, default: 1/1024
        A step is halved when it would flip a face; the warp stops when even
        this fraction of the remaining displacement flips one.

    Returns
    -------
    Warp
        The warped map (``S``), the residuals before and after, the flip
        count (0 for a bijective start), the number of steps.

    Raises
    ------
    ArrayShapeError, FaceIndexError, NonFiniteError, MeshError
        Bad inputs (see :func:`align_rotation`), ``init`` unknown, fewer
        than 3 pairs for ``init="mobius"``, or the start (after the initial
        alignment) has flipped faces, so no bijective warp can be promised
        (with ``init="mobius"``, a Möbius fit that flips faces; ``"auto"``
        then falls back to the rotation).

    Notes
    -----
    Each step moves A's landmarks a fraction ``alpha`` of the way along the
    geodesics to their targets and spreads these tangent displacements over
    the sphere by Gaussian radial-basis interpolation, ``u(x) = sum_j
    w_j exp(-|x - p_j|^2 / (2 s^2))`` with ``u(p_i) = log_{p_i}(t_i)``,
    projected on each vertex's tangent plane and applied by the exponential
    map.  The kernel width ``s`` goes coarse to fine: from about 0.5 down to
    ``sigma`` by factors of 4, the wide kernels as a ridge-regularised fit (a
    smooth, nearly rigid field, at most 10 steps each), the last one
    interpolating exactly.  Within a step, the vertices of a face that would
    turn over (or lose more than 95% of its area) halve their own step, up
    to 6 times, and then stay put (per-vertex backtracking as in Praun and
    Hoppe's flip-safe relaxation, SIGGRAPH 2003), so the map never has a
    flipped face; a step that does not reduce the landmark residuals halves
    ``alpha`` (doubled again after a success).  The warp stops at ``tol``,
    after ``max_steps``, or when ``alpha`` falls below ``min_fraction``;
    the residuals left are reported, not hidden.

    Composing small smooth displacements is the greedy form of landmark
    matching by large deformation diffeomorphisms (Joshi and Miller,
    "Landmark matching via large deformation diffeomorphisms", IEEE TIP
    9(8), 2000; on the sphere: Glaunès, Vaillant and Miller, J. Math.
    Imaging Vision 20, 2004); the explicit flip check, which keeps the
    discrete map bijective, replaces their continuous argument.  Large
    chordal triangles (coarse or very uneven maps) and landmarks that must
    cross each other limit how far the residuals go down.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical.mesh.icosphere import icosphere
    >>> S, F = icosphere(3)
    >>> la = np.arange(0, 120, 10)
    >>> P = S[la] + 0.1 * S[la + 1]
    >>> T = S.copy(); T[la] = P / np.linalg.norm(P, axis=1)[:, None]
    >>> w = align_warp(S, F, T, la, la)
    >>> w.flips, bool(w.residuals.max() < 1e-9)
    (0, True)
    """
    from ..mesh.validate import check_orientation

    orientation = check_orientation(orientation)
    SA, SB, la, lb = _pairs(SA, SB, la, lb, minimum=2, method="warp")
    from ..mesh.validate import check_arrays

    _, F = check_arrays(SA, F)
    if init not in ("rotation", "mobius", "auto"):
        raise errors.MeshError(
            f"init must be 'rotation', 'mobius' or 'auto', found {init!r}"
        )
    targets = SB[lb]
    used = init
    if init in ("mobius", "auto") and len(la) >= 3:
        initial, _ = align_mobius(SA, SB, la, lb)
        S = initial.apply(SA)
        flips0 = int(np.count_nonzero(~(orientation * _signed(S, F) > 0)))
        if flips0 and init == "auto":
            used = "rotation"
        elif flips0:
            raise errors.MeshError(
                f"warp needs a bijective start: A's map has {flips0} flipped "
                "faces after the mobius alignment; use init='auto' (Möbius if "
                "it flips nothing, else rotation) or init='rotation'"
            )
        else:
            used = "mobius"
    elif init == "mobius":
        raise errors.MeshError(
            f"init='mobius' needs at least 3 landmark pairs, found {len(la)}"
        )
    else:
        used = "rotation"
    if used == "rotation":
        R, _ = align_rotation(SA, SB, la, lb)
        S = SA @ R.T
        initial = R
    t0 = orientation * _signed(S, F)
    flips0 = int(np.count_nonzero(~(t0 > 0)))
    if flips0:
        raise errors.MeshError(
            f"warp needs a bijective start: A's map has {flips0} flipped faces "
            f"after the {used} alignment; map A bijectively "
            "(spherical.parameterize)"
        )
    P = S[la]
    res0 = _angles(P, targets)
    if sigma is None:
        if len(la) > 1:
            D = np.linalg.norm(P[:, None, :] - P[None, :, :], axis=2)
            np.fill_diagonal(D, np.inf)
            sigma = float(min(1.0, 0.5 * np.median(D.min(axis=1))))
        else:
            sigma = 1.0
    if not (np.isfinite(sigma) and sigma > 0):
        raise errors.MeshError(f"sigma must be a positive number, found {sigma!r}")
    sigma = float(sigma)

    res = res0.copy()
    d_old = t0
    history = []
    steps = rejected = 0
    # coarse to fine: wide kernels first (smooth, nearly rigid displacements
    # that carry the landmarks most of the way without compressing the map),
    # then narrower ones down to ``sigma`` for the local corrections
    levels = [sigma]
    while levels[-1] < _SIGMA_MAX:
        levels.append(levels[-1] * _LEVEL_FACTOR)
    levels = levels[::-1]
    for level, sig in enumerate(levels):
        last = level == len(levels) - 1
        inv2s2 = 1.0 / (2.0 * sig * sig)
        ridge = 1e-12 if last else _RIDGE
        alpha = 1.0
        need = 1e-3 if last else 0.05  # relative progress a step must make
        budget = max_steps if last else steps + _LEVEL_STEPS
        while res.max() > tol and steps < min(max_steps, budget):
            P = S[la]
            Dk = _log(P, targets)
            G = np.exp(-inv2s2 * np.sum((P[:, None, :] - P[None, :, :]) ** 2, axis=2))
            try:
                W0 = np.linalg.solve(G + ridge * np.eye(len(la)), Dk)
            except np.linalg.LinAlgError as exc:
                raise errors.MethodError(
                    f"warp: the landmark kernel system is singular ({exc}); two "
                    "landmarks of A have met"
                ) from exc
            K = np.exp(-inv2s2 * np.maximum(2.0 - 2.0 * (S @ P.T), 0.0))  # |x - p|^2
            U = K @ W0  # (n, 3); at the landmarks ~ Dk (exactly on the last level)
            accepted = False
            while alpha >= min_fraction:
                Sn, held = _safe_move(S, alpha * U, F, orientation, d_old)
                resn = _angles(Sn[la], targets)
                if resn.sum() < res.sum() * (1.0 - need * alpha):
                    accepted = True
                    break
                rejected += 1
                alpha *= 0.5
            if not accepted:
                break  # this kernel width makes no more progress
            d_old = orientation * _signed(Sn, F)
            S, res = Sn, resn
            steps += 1
            history.append(float(res.max()))
            alpha = min(1.0, 2.0 * alpha)
    flips = int(np.count_nonzero(~(orientation * _signed(S, F) > 0)))
    return Warp(S=S, residuals=res, initial_residuals=res0, flips=flips,
                steps=steps, rejected=rejected, sigma=sigma, history=history,
                initial=initial, init=used)


# --- by name --------------------------------------------------------------------


@dataclass
class Alignment:
    """A's spherical map aligned to B's by landmarks.

    Attributes
    ----------
    method : str
        ``"none"``, ``"rotation"``, ``"mobius"`` or ``"warp"``.
    S : (nA, 3) numpy float64 array
        A's aligned spherical map.
    residuals : (k,) numpy float64 array
        Landmark angles (radians) after alignment (empty without landmarks).
    flips : int
        Flipped faces of ``(S, F_A)``, counted after the alignment.
    transform : numpy.ndarray, MobiusMap, Warp or None
        The rotation matrix, the Möbius map, the warp result, or None.
    report : dict
        JSON-serialisable summary: method, landmarks, residual statistics
        (max, mean, in radians), flips, and the warp's step counts.
    """

    method: str
    S: np.ndarray
    residuals: np.ndarray
    flips: int
    transform: object = None
    report: dict = field(default_factory=dict)


def align_maps(SA, F, SB, la=None, lb=None, *, method="rotation", orientation=1,
               **options):
    """Align A's spherical map to B's by landmarks, with the method named.

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's spherical map.
    F : (m, 3) array_like of int
        A's faces (for the flip count and the warp).
    SB : (nB, 3) array_like of float
        B's spherical map.
    la, lb : (k,) array_like of int, optional
        Landmark vertex indices on A and B.  Without them only
        ``method="none"`` applies.
    method : {"rotation", "mobius", "warp", "none"}, default: "rotation"
        The alignment (see :func:`align_rotation`, :func:`align_mobius`,
        :func:`align_warp`); ``"none"`` keeps ``SA``.
    orientation : {1, -1}, default: 1
        Winding of ``F``.
    **options
        Passed to the chosen function.

    Returns
    -------
    Alignment

    Raises
    ------
    MeshError
        Unknown method, landmarks missing for a method that needs them, or
        the errors of the chosen function.
    """
    from ..mesh.validate import check_orientation

    orientation = check_orientation(orientation)
    if method not in ALIGN_METHODS:
        raise errors.MeshError(
            f"unknown alignment {method!r}; choose one of " + ", ".join(ALIGN_METHODS)
        )
    if (la is None) != (lb is None):
        raise errors.MeshError("give landmarks for both meshes (la and lb) or neither")
    if la is None and method != "none":
        raise errors.MeshError(
            f"alignment {method!r} needs landmark pairs; give landmarks or use "
            "method='none'"
        )
    from ..mesh.validate import check_arrays

    SA0 = _sphere(SA, "SA")
    _, F = check_arrays(SA0, F)
    if method == "none":
        S, transform = SA0, None
        res = (landmark_residuals(SA0, SB, la, lb) if la is not None
               else np.zeros(0))
    elif method == "rotation":
        transform, res = align_rotation(SA0, SB, la, lb, **options)
        S = SA0 @ transform.T
    elif method == "mobius":
        transform, res = align_mobius(SA0, SB, la, lb, **options)
        S = transform.apply(SA0)
    else:
        transform = align_warp(SA0, F, SB, la, lb, orientation=orientation, **options)
        S, res = transform.S, transform.residuals
    flips = int(np.count_nonzero(~(orientation * _signed(S, F) > 0)))
    report = {
        "method": method,
        "landmarks": 0 if la is None else int(len(np.asarray(la))),
        "residual_max": float(res.max()) if len(res) else 0.0,
        "residual_mean": float(res.mean()) if len(res) else 0.0,
        "flips": flips,
    }
    if method == "warp":
        report.update(
            warp_steps=transform.steps, warp_rejected=transform.rejected,
            warp_sigma=transform.sigma, warp_init=transform.init,
            initial_residual_max=float(transform.initial_residuals.max()),
        )
    return Alignment(method=method, S=S, residuals=res, flips=flips,
                     transform=transform, report=report)


# --- without landmarks ----------------------------------------------------------


def _frame(V, F, dA):
    """Vertex masses (3D area, summing to 1), the centred positions, their
    RMS radius and the principal axes (columns, right-handed, largest
    variance first) of a surface with doubled face areas ``dA``."""
    from ..mesh.geometry import vertex_masses

    m = vertex_masses(F, len(V), dA)
    m = m / m.sum()
    X = V - m @ V
    scale = float(np.sqrt(m @ np.einsum("ij,ij->i", X, X)))
    w, E = np.linalg.eigh((X * m[:, None]).T @ X)
    E = E[:, ::-1]
    if np.linalg.det(E) < 0:
        E[:, 2] = -E[:, 2]
    return m, X, max(scale, np.finfo(float).tiny), E, w[::-1]


def _proper_rotation(M):
    """The rotation nearest to ``M`` (orthogonal Procrustes, det +1)."""
    U, _, Vt = np.linalg.svd(M)
    d = np.sign(np.linalg.det(U @ Vt)) or 1.0
    return U @ np.diag([1.0, 1.0, d]) @ Vt


def align_principal(SA, FA, VA, SB, FB, VB, *, orientation=1):
    """Align A's spherical map to B's without landmarks.

    Both maps are Möbius-centred (:func:`spherical.sphere.mobius.mobius_normalize`,
    3D face areas as masses), which takes out everything but a rotation when
    the two shapes are alike; the rotation is then fitted to the shapes'
    principal axes, carried to the sphere.  Principal axes have a sign each:
    of the four proper sign choices the one whose aligned maps match the
    shapes best (nearest-neighbour mismatch of the centred, scale-normalised
    positions) is kept.

    Parameters
    ----------
    SA : (nA, 3) array_like of float
        A's spherical map (unit vectors).
    FA : (mA, 3) array_like of int
        A's faces.
    VA : (nA, 3) array_like of float
        A's surface.
    SB, FB, VB
        The same for B.
    orientation : {1, -1}, default: 1
        Winding of ``FA`` (for the flip count).

    Returns
    -------
    alignment : Alignment
        ``method`` is ``"principal"``; ``S`` is A's centred and rotated map;
        ``transform`` the rotation matrix applied after the centring;
        ``report`` has the signs chosen, the mismatch of each choice
        (relative to the shapes' RMS radius) and the warning.
    SB : (nB, 3) numpy float64 array
        B's centred map (a spherical map of B as good as the one given: a
        Möbius map keeps every triangle's orientation).

    Raises
    ------
    MeshError
        Bad arrays (as :func:`spherical.sphere.mobius.mobius_normalize`).

    Notes
    -----
    A fallback, and said to be one: two shapes whose principal axes are
    nearly equal in length (a near-sphere, a cube) leave the rotation
    ill-determined.  Möbius centring as in Baden, Crane and Kazhdan, "Möbius
    registration", SGP 2018; the rotation is the orthogonal Procrustes fit of
    the correlations between each map and the 3D principal coordinates of
    its shape.

    Examples
    --------
    A shape without symmetries, and a rotated copy: the aligned maps
    coincide, vertex for vertex.

    >>> import numpy as np
    >>> from scipy.spatial.transform import Rotation
    >>> from spherical.mesh.icosphere import icosphere
    >>> S, F = icosphere(2)
    >>> x, y, z = S.T
    >>> V = np.c_[3 * x + 0.4 * y * y, 2 * y + 0.3 * z * z, z + 0.2 * x * x]
    >>> R = Rotation.from_euler("xyz", [0.3, 1.0, -0.5]).as_matrix()
    >>> al, SB = align_principal(S, F, V, S @ R.T, F, V @ R.T)
    >>> bool(np.abs(al.S - SB).max() < 1e-8), al.flips
    (True, 0)
    """
    from itertools import product

    from scipy.spatial import cKDTree

    from ..mesh.geometry import double_areas
    from ..sphere.mobius import mobius_normalize

    VA = np.asarray(VA, dtype=np.float64)
    VB = np.asarray(VB, dtype=np.float64)
    FA = np.asarray(FA, dtype=np.int64)
    FB = np.asarray(FB, dtype=np.int64)
    dA, dB = double_areas(VA, FA), double_areas(VB, FB)
    SA = mobius_normalize(_sphere(SA, "SA"), FA, weights=dA)
    SB = mobius_normalize(_sphere(SB, "SB"), FB, weights=dB)
    mA, XA, sA, EA, wA = _frame(VA, FA, dA)
    mB, XB, sB, EB, wB = _frame(VB, FB, dB)
    PA = (SA * mA[:, None]).T @ XA @ EA  # sphere vectors of A's axes
    PB = (SB * mB[:, None]).T @ XB @ EB
    tree = cKDTree(SB)
    best, tried = None, []
    for signs in product((1.0, -1.0), repeat=2):
        D = np.diag([signs[0], signs[1], signs[0] * signs[1]])
        Q = _proper_rotation(PB @ (PA @ D).T)
        R3 = EB @ D @ EA.T  # the 3D rotation of A's frame onto B's
        _, idx = tree.query(SA @ Q.T)
        gap = np.linalg.norm(XA @ R3.T / sA - XB[idx] / sB, axis=1)
        mismatch = float(mA @ gap)
        tried.append({"signs": [int(x) for x in np.diag(D)], "mismatch": mismatch})
        if best is None or mismatch < best[0]:
            best = (mismatch, Q, tried[-1]["signs"])
    mismatch, Q, signs = best
    S = SA @ Q.T
    flips = int(np.count_nonzero(~(orientation * _signed(S, FA) > 0)))

    def lengths(w):  # the principal axes' lengths, relative to the longest
        r = np.sqrt(np.maximum(w, 0.0))
        return [float(x) for x in r / max(float(r[0]), np.finfo(float).tiny)]

    report = {
        "method": "principal",
        "landmarks": 0,
        "residual_max": 0.0,
        "residual_mean": 0.0,
        "flips": flips,
        "mobius_centred": True,
        "rotation": Q.tolist(),
        "signs": signs,
        "mismatch": mismatch,
        "tried": tried,
        "axis_lengths_a": lengths(wA),
        "axis_lengths_b": lengths(wB),
        "warning": PRINCIPAL_WARNING,
    }
    return Alignment(method="principal", S=S, residuals=np.zeros(0), flips=flips,
                     transform=Q, report=report), SB
