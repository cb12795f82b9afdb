"""What the two refinements of a bijective map share: their start and options.

:func:`spherical.refine_area` and :func:`spherical.refine_isometric` move the
vertices of a bijective spherical map with steps that keep every face's
orientation.  Both accept the start map in three forms (arrays ``V, F, S``; a
validated mesh and ``S``; a :class:`~spherical.maps.result.SphericalMap`),
need it bijective, and take the same iteration options.
"""

from __future__ import annotations

import numpy as np

from ..mesh import errors
from ..mesh.validate import MeshCheck, check_sphere_points, prepare
from ..sphere.metrics import triple_products
from .result import SphericalMap

__all__ = ["start_map", "check_start", "check_iteration_options"]


def start_map(V, F=None, S=None):
    """The validated mesh and the start map of a refinement call.

    Parameters
    ----------
    V : (n, 3) array_like of float, MeshCheck or SphericalMap
        Vertices (then ``F`` and ``S`` are given), a validated mesh (then
        ``S`` is given and ``F`` is None) or a map (then both are None, and
        its mesh and ``S`` are used).
    F : (m, 3) array_like of int, optional
    S : (n, 3) array_like of float, optional

    Returns
    -------
    check : MeshCheck
    S : (n, 3) numpy float64 array
        A unit-normalised copy (see
        :func:`spherical.mesh.validate.check_sphere_points`).

    Raises
    ------
    MeshError
        A bad mesh or map, or a missing argument.
    """
    if isinstance(V, SphericalMap):
        if F is not None or S is not None:
            raise errors.ArrayShapeError(
                "a SphericalMap holds its mesh and map: pass it alone")
        check = V.mesh if V.mesh is not None else prepare(V.V, V.F)
        S = V.S
    elif isinstance(V, MeshCheck):
        check = prepare(V, F)
    else:
        if F is None:
            raise errors.ArrayShapeError("F is missing: pass V, F and S")
        check = prepare(V, F)
    if S is None:
        raise errors.ArrayShapeError("S is missing: pass the start map S")
    return check, check_sphere_points(S, n=len(check.V))


def check_start(check, S, what):
    """Refuse a start map with a flipped face (``what`` names the refinement).

    Parameters
    ----------
    check : MeshCheck
    S : (n, 3) numpy float64 array
        Unit vectors.
    what : str
        Named in the message.

    Raises
    ------
    MeshError
        A face is flipped (its first indices are in the message).
    """
    det, _ = triple_products(S, check.F)
    flipped = np.flatnonzero(~(check.orientation * det > 0))
    if len(flipped):
        raise errors.MeshError(
            f"the starting map is not bijective: {len(flipped)} faces are flipped "
            f"or collapsed, first at faces {errors.first_indices(flipped)}; "
            f"{what} needs a bijective start (use the kernel, tutte or "
            "progressive method)", indices=flipped[:errors.SHOW])


def _is_count(x):
    return not isinstance(x, bool) and isinstance(x, (int, np.integer))


def check_iteration_options(iters, tol, target=0.0, sweeps=0):
    """Refuse an iteration count, tolerance, target or sweep count out of range.

    Raises
    ------
    MeshError
        Naming the option and the value found.
    """
    if isinstance(target, bool) or not isinstance(target, (int, float)) or not (
            np.isfinite(target) and target >= 0):
        raise errors.MeshError(f"target must be a non-negative number, got {target!r}")
    if not _is_count(iters) or iters < 0:
        raise errors.MeshError(f"iters must be a non-negative integer, got {iters!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not (
            np.isfinite(tol) and tol >= 0):
        raise errors.MeshError(f"tol must be a non-negative number, got {tol!r}")
    if not _is_count(sweeps) or sweeps < 0:
        raise errors.MeshError(f"sweeps must be a non-negative integer, got {sweeps!r}")
