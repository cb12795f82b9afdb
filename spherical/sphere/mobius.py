"""Möbius transformations of the unit sphere and stereographic projection.

:func:`mobius_normalize` centres a spherical map: it finds the Möbius
transformation (a conformal bijection of the sphere) that puts the
mass-weighted centre of the mapped vertices at the origin.  A bijection of the
sphere keeps a flip-free map flip-free and changes only how the area is spread
over the sphere, which removes most of the area distortion a single pole of a
stereographic lift leaves behind.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..mesh import errors
from ..mesh.geometry import vertex_masses
from ..mesh.validate import check_sphere_points

__all__ = [
    "stereographic",
    "inverse_stereographic",
    "mobius_transform",
    "mobius_normalize",
    "mobius_center",
    "stereographic_lift",
    "MobiusInfo",
]


def stereographic(S):
    """Stereographic projection of unit vectors from the north pole to the plane.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Unit vectors.

    Returns
    -------
    z : (n, 2) numpy float64 array
        ``z = (x, y) / (1 - s_z)``: the south pole goes to (0, 0), the
        equator to the unit circle, the north pole to infinity (``inf``).

    Raises
    ------
    ArrayShapeError, NonFiniteError, MeshError
        ``S`` is not an (n, 3) array of finite unit vectors.

    Notes
    -----
    Near the north pole ``1 - s_z`` is computed as ``(x^2 + y^2) / (1 + s_z)``
    to avoid cancellation.

    Examples
    --------
    >>> import numpy as np
    >>> stereographic(np.array([[1.0, 0, 0], [0, 0, -1]])).tolist()
    [[1.0, 0.0], [0.0, 0.0]]
    """
    S = check_sphere_points(S)
    x, y, s = S[:, 0], S[:, 1], S[:, 2]
    rho2 = x * x + y * y
    with np.errstate(divide="ignore", invalid="ignore"):
        den = np.where(s > 0, rho2 / (1.0 + s), 1.0 - s)
        z = np.stack([x / den, y / den], axis=1)
    pole = den <= 0
    z[pole] = np.inf
    return z


def inverse_stereographic(z):
    """Inverse stereographic projection from the plane onto the unit sphere.

    Parameters
    ----------
    z : (n, 2) array_like of float
        Points of the plane (``inf`` entries map to the north pole).

    Returns
    -------
    S : (n, 3) numpy float64 array
        ``S = (2 x, 2 y, |z|^2 - 1) / (|z|^2 + 1)``: unit vectors; the unit
        disc goes onto the southern hemisphere.

    Raises
    ------
    ArrayShapeError
        ``z`` is not an (n, 2) array.
    NonFiniteError
        ``z`` has NaN entries.

    Examples
    --------
    >>> import numpy as np
    >>> inverse_stereographic(np.array([[1.0, 0], [0, 0]])).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]
    """
    za = np.asarray(z)
    if za.dtype.kind not in "fiu" or za.ndim != 2 or za.shape[1] != 2:
        raise errors.ArrayShapeError(
            f"z must be an (n, 2) float array, found shape {za.shape} dtype {za.dtype}"
        )
    z = np.asarray(za, dtype=np.float64)
    if np.isnan(z).any():
        raise errors.NonFiniteError("z has NaN entries")
    inf = ~np.isfinite(z).all(axis=1)
    zf = np.where(inf[:, None], 0.0, z)
    S = np.empty((len(z), 3))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r2 = np.einsum("ij,ij->i", zf, zf)
        big = r2 > 1.0
        # |z| <= 1: the direct formula; |z| > 1: divide through by |z|^2
        d = 1.0 + r2
        S[:, 0] = 2.0 * zf[:, 0] / d
        S[:, 1] = 2.0 * zf[:, 1] / d
        inv = np.where(big, 1.0 / r2, 0.0)
        S[:, 2] = np.where(big, (1.0 - inv) / (1.0 + inv), (r2 - 1.0) / d)
    S[inf] = (0.0, 0.0, 1.0)
    return S / np.linalg.norm(S, axis=1)[:, None]


def mobius_transform(S, a):
    """Hyperbolic translation of the sphere that moves the ball's point ``a`` to 0.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Unit vectors.
    a : (3,) array_like of float
        A point inside the unit ball, ``|a| < 1``.

    Returns
    -------
    T : (n, 3) numpy float64 array
        ``T = (1 - |a|^2) (x - a) / |x - a|^2 - a``: unit vectors.  The map is
        a conformal bijection of the sphere; it spreads out the points near
        ``a / |a|`` and gathers those near ``-a / |a|``.  ``a = 0`` is the
        identity.

    Raises
    ------
    ArrayShapeError, NonFiniteError, MeshError
        ``S`` is not an array of unit vectors, or ``a`` is not a finite point
        with ``|a| < 1``.

    Notes
    -----
    The restriction to the sphere of the isometry of the Poincaré ball model
    of hyperbolic space that moves ``a`` to the origin, as used by Baden,
    Crane and Kazhdan, "Möbius registration", Computer Graphics Forum (SGP)
    2018.

    Examples
    --------
    >>> import numpy as np
    >>> T = mobius_transform(np.array([[0.0, 0, 1], [0, 0, -1]]), [0, 0, 0.5])
    >>> np.round(T, 12).tolist()
    [[0.0, 0.0, 1.0], [0.0, 0.0, -1.0]]
    """
    S = check_sphere_points(S)
    a = np.asarray(a, dtype=np.float64).ravel()
    if a.shape != (3,) or not np.isfinite(a).all():
        raise errors.ArrayShapeError(f"a must be a finite 3-vector, found {a}")
    a2 = float(a @ a)
    if a2 >= 1.0:
        raise errors.MeshError(
            f"a must lie inside the unit ball, found |a| = {np.sqrt(a2):.6g}"
        )
    return _mobius(S, a)


def _mobius(S, a):
    a2 = float(a @ a)
    u = S - a
    u2 = np.einsum("ij,ij->i", u, u)
    T = (1.0 - a2) * u / u2[:, None] - a
    return T / np.linalg.norm(T, axis=1)[:, None]


@dataclass
class MobiusInfo:
    """What :func:`mobius_normalize` did.

    Attributes
    ----------
    iterations : int
        Number of hyperbolic translations applied.
    center_norm : float
        ``|centre of mass|`` after the last one.
    initial_center_norm : float
        ``|centre of mass|`` of the input.
    """

    iterations: int
    center_norm: float
    initial_center_norm: float


def mobius_normalize(S, F, *, weights=None, tol=1e-12, max_iter=100):
    """Möbius-centre a spherical map: the centre of mass goes to the origin.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Unit vectors, one per vertex.
    F : (m, 3) array_like of int
        Faces (used to spread face masses to the vertices).
    weights : (m,) or (n,) array_like of float, optional
        Masses per face (e.g. the 3D areas of the mesh's triangles, which is
        what the sphere methods pass) or per vertex.  A face mass is shared
        equally by its three vertices; when ``m == n`` the entries are taken
        as face masses.  Default: every face has mass 1.
    tol : float, default: 1e-12
        Stop when ``|centre of mass| <= tol``.
    max_iter : int, default: 100
        At most this many hyperbolic translations.

    Returns
    -------
    S_new : (n, 3) numpy float64 array
        Unit vectors ``T(S)`` with ``sum_i m_i T(S_i) / sum_i m_i`` at the
        origin (to ``tol``), where ``T`` is a Möbius transformation of the
        sphere (a composition of :func:`mobius_transform` steps).

    Raises
    ------
    ArrayShapeError, NonFiniteError, MeshError
        Bad ``S``, ``F`` or ``weights``.
    MethodError
        The iteration did not reach ``tol`` (the mass sits on one point).

    Notes
    -----
    The masses are fixed vertex masses (the 3D area of the surface around
    each vertex when ``weights`` are 3D face areas), following Baden, Crane
    and Kazhdan, "Möbius registration", SGP 2018: each step linearises the
    centre of mass ``mu`` of the translated points in the translation point
    ``a`` (``d mu / d a = -2 (I - M)`` at ``a = 0``, ``M = sum m_i x_i x_i^T``)
    and takes the Newton step ``a = (I - M)^{-1} mu / 2``, halved until
    ``|mu|`` decreases and ``|a| <= 0.9``.  Convergence is quadratic near the
    solution, which exists and is unique up to rotation when no point holds
    half the mass.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(2)
    >>> S = mobius_transform(np.asarray(ico.vertices), [0.3, 0.0, 0.2])
    >>> T = mobius_normalize(S, np.asarray(ico.faces))
    >>> bool(np.linalg.norm(T.mean(axis=0)) < 1e-10)
    True
    """
    S = check_sphere_points(S)
    Fa = np.asarray(F)
    if Fa.dtype.kind not in "iu" or Fa.ndim != 2 or Fa.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"F must be an (m, 3) integer array, found shape {Fa.shape}"
        )
    F = Fa.astype(np.int64)
    if len(F) == 0 or F.min() < 0 or F.max() >= len(S):
        raise errors.FaceIndexError(
            f"F must index the {len(S)} points of S (0..{len(S) - 1})"
        )
    m = vertex_masses(F, len(S), weights)
    total = float(m.sum())
    if total <= 0:
        raise errors.MeshError("weights sum to zero: give positive masses")
    m = m / total
    T, info = mobius_center(S, m, tol=tol, max_iter=max_iter)
    if info.center_norm > max(tol, 1e-8):
        raise errors.MethodError(
            f"mobius_normalize: centre of mass still at distance "
            f"{info.center_norm:.3g} from the origin after {info.iterations} steps "
            "(a single point may carry half the mass)"
        )
    return T


def mobius_center(S, m, *, tol=1e-12, max_iter=100):
    """The Newton iteration of :func:`mobius_normalize`, on checked arrays.

    A building block (no input checks, no error when it stops short).

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        Unit vectors.
    m : (n,) numpy float64 array
        Vertex masses summing to 1.
    tol : float, default: 1e-12
    max_iter : int, default: 100

    Returns
    -------
    T : (n, 3) numpy float64 array
        The centred points.
    info : MobiusInfo
        Iterations and the centre's distance from the origin before and after.
    """
    T = S
    mu = m @ T
    mu_norm = float(np.linalg.norm(mu))
    mu0 = mu_norm
    it = 0
    while mu_norm > tol and it < max_iter:
        M = (T * m[:, None]).T @ T
        try:
            a = 0.5 * np.linalg.solve(np.eye(3) - M, mu)
        except np.linalg.LinAlgError:
            a = 0.5 * mu
        na = float(np.linalg.norm(a))
        if na > 0.9:
            a *= 0.9 / na
        improved = False
        for _ in range(40):
            Tn = _mobius(T, a)
            mun = m @ Tn
            nn = float(np.linalg.norm(mun))
            if nn < mu_norm:
                improved = True
                break
            a *= 0.5
        it += 1
        if not improved:
            break
        T, mu, mu_norm = Tn, mun, nn
    return T, MobiusInfo(iterations=it, center_norm=mu_norm, initial_center_norm=mu0)


def stereographic_lift(D, masses):
    """Lift a planar disc map onto the sphere, half of its mass on each side.

    The plane is scaled so that half of ``masses`` lies inside the unit
    circle (the two poles balanced, as Choi, Lam and Lui's FLASH rescales its
    big triangle), mirrored (the lift from the north pole reverses
    orientation) and lifted by :func:`inverse_stereographic`.

    Parameters
    ----------
    D : (n, 2) numpy float64 array
        Planar positions (finite).
    masses : (n,) numpy float64 array
        Vertex masses.

    Returns
    -------
    S : (n, 3) numpy float64 array
        Unit vectors; a counter-clockwise planar face is counter-clockwise
        seen from outside.
    """
    r = np.linalg.norm(D, axis=1)
    order = np.argsort(r)
    cm = np.cumsum(masses[order])
    med = r[order][np.searchsorted(cm, 0.5 * cm[-1])]
    if not np.isfinite(med) or med <= 0:
        med = float(r.max()) if r.max() > 0 else 1.0
    z = D / med
    z[:, 1] = -z[:, 1]  # the lift from the north pole reverses orientation
    return inverse_stereographic(z)
