"""Remeshing with the connectivity of a sphere grid, pulled back to the surface."""

from __future__ import annotations

import numpy as np

from spherical.mesh.geometry import bbox_diagonal
from spherical.mesh.icosphere import icosphere
from spherical.mesh.uv_sphere import uv_sphere
from spherical.sphere.pull_back import pull_back

from .cavity import retriangulate_backward
from .conform_repair import conforming_repair
from .fit_surface import (
    REPAIR_SLACK,
    TOLERANCE,
    check_tolerance,
    fit_to_surface,
    split_far_faces,
)
from .fix_normals import fix_normals as repair_normals
from .quality import remesh_quality
from .result import Remesh, check_map

__all__ = ["grid_remesh", "sphere_triangulation_remesh", "normal_flips"]


def normal_flips(V, F, S, Vn, Fn, Sn, *, orientation=1, locator=None,
                 return_faces=False):
    """Count new faces whose normal opposes the original surface where they lie.

    The centroid of each new face on the sphere is located in the original
    map; the original face there gives the reference normal (wound as the
    original: ``orientation``).  With ``return_faces``, the indices of those
    faces of ``Fn`` (ascending) are returned instead of their number.

    Raises
    ------
    MeshError
        Bad arrays (:func:`spherical.mesh.validate.check_arrays`) for either
        mesh, or maps that are not one unit vector per vertex.
    """
    from spherical.mesh.validate import check_arrays, check_sphere_points
    from spherical.sphere.locate import SphereLocator

    V, F = check_arrays(V, F)
    S = check_sphere_points(S, n=len(V))
    Vn, Fn = check_arrays(Vn, Fn)
    Sn = check_sphere_points(Sn, n=len(Vn), name="Sn")

    if locator is None:
        locator = SphereLocator(S, F, orientation=orientation)
    c = Sn[Fn].mean(axis=1)
    face, _ = locator.locate(c / np.linalg.norm(c, axis=1)[:, None])
    a, b, cc = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n0 = np.cross(b - a, cc - a)[face] * orientation
    a, b, cc = Vn[Fn[:, 0]], Vn[Fn[:, 1]], Vn[Fn[:, 2]]
    n1 = np.cross(b - a, cc - a) * orientation
    back = np.einsum("ij,ij->i", n0, n1) <= 0
    return np.flatnonzero(back) if return_faces else int(np.sum(back))


def sphere_triangulation_remesh(V, F, S, P, G, *, fix_normals=True, quality=True,
                                samples=20000, max_rounds=30,
                                tolerance=TOLERANCE, delaunay=False):
    """Pull a triangulation ``(P, G)`` of the unit sphere back to the surface.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
    F : (m, 3) array_like of int, or None
        A closed genus-0 mesh, or ``V`` the mesh already validated
        (:func:`spherical.mesh.validate.prepare`, not checked again) and
        ``F`` None.
    S : (n, 3) array_like of float
        A bijective spherical map of it.
    P : (k, 3) array_like of float
        Points on the unit sphere.
    G : (l, 3) array_like of int
        Their triangulation, wound outward on the sphere.
    fix_normals : bool, default: True
        Repair new faces that face backwards (normal opposing the original
        surface where they lie, see :func:`normal_flips`) by edge flips and
        local refinement on the sphere
        (:func:`remesh.fix_normals.fix_normals`); the result then has more
        vertices than ``P`` (appended at the end) and faces other than ``G``
        near the repaired places.  ``False`` keeps
        ``(P, G)`` as given and reports the backward faces as they are.
    quality : bool, default: True
        Compute the quality report (distances need a few hundred ms).
    samples : int, default: 20000
        Area samples for the distance measures.
    max_rounds : int, default: 30
        Refinement rounds of the repair (each one splits the longest edge of
        every backward face that no edge flip could repair).
    tolerance : float or None, default: 0.005
        Follow the surface to within this fraction of the original's
        bounding-box diagonal (with ``fix_normals``): where ``(P, G)`` is too
        coarse for a part the map shrinks (the tip of a long thin
        protrusion), sphere points are inserted
        (:func:`remesh.fit_surface.fit_to_surface`, when ``delaunay``) and
        the repair also splits faces lying more than
        ``REPAIR_SLACK * tolerance`` from the surface.  None (or 0) keeps
        to the repair of backward faces.
    delaunay : bool, default: False
        ``G`` is the spherical Delaunay triangulation of ``P`` (their convex
        hull: an icosphere, Fibonacci or area samples), so that points can
        be inserted by triangulating the hull again without changing ``G``
        away from them.  Otherwise only the repair's local splits refine.

    Returns
    -------
    Remesh
        The new mesh is wound like the original (reversed if the original
        is wound inward).  With ``fix_normals`` the report has
        ``normal_fix``, the repair's own report (``initial`` backward faces,
        ``remaining`` ones, ``inserted`` vertices, ... see
        :func:`remesh.fix_normals.fix_normals`); with a ``tolerance`` and
        ``delaunay`` it has ``surface_fit`` (``inserted`` points, ``rounds``,
        ``initial_deviation`` and ``deviation``, see
        :func:`remesh.fit_surface.fit_to_surface`); ``normal_flips`` counts the
        remaining ones again, independently, on the final mesh, and
        ``backward_faces`` lists them (indices into the new ``F``), so that
        they can be inspected or drawn (``spherical remesh --picture`` draws
        them red).
    """
    from spherical.sphere.locate import SphereLocator

    check, S = check_map(V, F, S)
    V0, F0 = check.V, check.F
    P = np.asarray(P, dtype=np.float64)
    G = np.asarray(G, dtype=np.int64)
    loc = SphereLocator(S, F0, orientation=check.orientation)
    pb = pull_back(V0, F0, S, P, locator=loc, orientation=check.orientation)
    X, face, bary = pb.points, pb.face, pb.bary
    tolerance = check_tolerance(tolerance)
    fit = fix = None
    if fix_normals:
        P, G, X, face, bary, fit, fix = _fit_and_repair(
            check, S, loc, (P, G, X, face, bary), tolerance=tolerance,
            insert=delaunay, max_rounds=max_rounds)
    Gn = G if check.orientation > 0 else G[:, ::-1].copy()
    report = {}
    if quality:
        back = normal_flips(V0, F0, S, X, Gn, P, orientation=check.orientation,
                            locator=loc, return_faces=True)
        report = remesh_quality(V0, F0, X, Gn, normal_flips=len(back),
                                samples=samples)
        report["backward_faces"] = back.tolist()
    if fit is not None:
        report["surface_fit"] = fit
    if fix is not None:
        report["normal_fix"] = fix
    return Remesh(V=X, F=Gn, sphere=P, face=face, bary=bary, report=report)


#: Refinement rounds of the conforming repair: its bisections around faces the
#: first repair could not mend mostly add backward faces after a few rounds
#: (a bent-limbed creature's Delaunay remesh: 3 left with 3 rounds, 6 with 30).
CONFORM_ROUNDS = 3


def _fit_and_repair(check, S, loc, arrays, *, tolerance, insert, max_rounds):
    """Insert points where the remesh misses the surface, then repair.

    ``arrays`` is ``(P, G, X, face, bary)``.  Points are inserted with
    :func:`remesh.fit_surface.fit_to_surface` (when ``insert`` and a
    ``tolerance``), then backward and far faces are repaired
    (:func:`remesh.fix_normals.fix_normals`), and backward faces still left
    by conforming to the original
    (:func:`remesh.conform_repair.conforming_repair`, which never leaves
    more than it was given) and by re-triangulating their neighbourhoods
    (:func:`remesh.cavity.retriangulate_backward`); after an insertion,
    faces still more than twice the tolerance away are split
    (:func:`remesh.fit_surface.split_far_faces`).  Returns ``P, G, X, face,
    bary, fit, fix`` (the two reports; ``fit`` None without insertion).
    """
    V0, F0, o = check.V, check.F, check.orientation
    P, G, X, face, bary = arrays
    fit = None
    if tolerance is not None and insert:
        P, G, X, face, bary, fit = fit_to_surface(
            V0, F0, S, P, G, X, face, bary, locator=loc, orientation=o,
            tolerance=tolerance)
    limit = None if tolerance is None else REPAIR_SLACK * tolerance * bbox_diagonal(V0)
    P, G, X, face, bary, fix = repair_normals(
        V0, F0, P, G, X, face, bary, locator=loc, orientation=o,
        max_rounds=max_rounds, limit=limit)
    if fix["remaining"]:
        # backward faces left: repair those alone, down to conforming to
        # the original's vertices and edges under them (a face facing
        # backwards is worse than one a little too far away)
        P, G, X, face, bary, again = conforming_repair(
            V0, F0, P, G, X, face, bary, locator=loc, S=S, orientation=o,
            max_rounds=min(max_rounds, CONFORM_ROUNDS))
        fix = dict(fix, backward_pass=again, remaining=again["remaining"],
                   inserted=fix["inserted"] + again["inserted"])
    if fix["remaining"]:
        # still some: triangulate their neighbourhoods again without the
        # vertices inside (remesh.cavity)
        P, G, X, face, bary, cav = retriangulate_backward(
            V0, F0, S, P, G, X, face, bary, locator=loc, orientation=o)
        fix = dict(fix, cavities=cav, remaining=cav["remaining"])
    if fit is not None:
        # slivers the repairs left bridging over a neck: split them
        P, G, X, face, bary, far = split_far_faces(
            V0, F0, P, G, X, face, bary, locator=loc, orientation=o, limit=limit)
        fit = dict(fit, far_splits=far)
    return P, G, X, face, bary, fit, fix

def grid_remesh(V, F, S, *, grid="icosphere", level=5, rows=32, cols=64,
                fix_normals=True, max_rounds=30, quality=True, samples=20000,
                tolerance=TOLERANCE):
    """Remesh a surface with icosphere or UV-sphere connectivity.

    The grid's vertices on the unit sphere are located in the spherical map
    and pulled back with their barycentric coordinates (semi-regular
    remeshing, Praun and Hoppe 2003).  The result has the grid's connectivity,
    so it is closed, manifold and genus 0 by construction.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
    F : (m, 3) array_like of int, or None
        A closed genus-0 mesh, or ``V`` the mesh already validated
        (:func:`spherical.mesh.validate.prepare`) and ``F`` None.
    S : (n, 3) array_like of float
        A bijective spherical map of it.
    grid : {"icosphere", "uv"}, default: "icosphere"
    level : int, default: 5
        Icosphere subdivisions (``10 * 4**level + 2`` vertices).
    rows, cols : int, default: 32, 64
        UV sphere latitude bands and longitude segments.
    fix_normals : bool, default: True
        Repair faces that face backwards or lie too far from the surface
        (see :func:`sphere_triangulation_remesh`); False keeps the grid's
        connectivity exactly.
    max_rounds : int, default: 30
        Refinement rounds of the repair.
    quality : bool, default: True
        Compute the quality report.
    samples : int, default: 20000
        Area samples for the distance measures.
    tolerance : float or None, default: 0.005
        Largest distance from the surface, as a fraction of the bounding-box
        diagonal: an icosphere gets vertices inserted where it is too coarse
        for a part the map shrinks, so the result can have more vertices
        than the grid (``report["surface_fit"]``); a UV grid, which is not
        a Delaunay triangulation, is only refined by the repair's splits.
        None keeps the grid's vertices except where faces face backwards.

    Returns
    -------
    Remesh

    Examples
    --------
    >>> from spherical import icosphere
    >>> V, F = icosphere(3)
    >>> r = grid_remesh(2.0 * V, F, V, level=2, quality=False)
    >>> r.V.shape, r.F.shape
    ((162, 3), (320, 3))
    """
    if grid == "icosphere":
        P, G = icosphere(level)
    elif grid == "uv":
        P, G = uv_sphere(rows, cols)
    else:
        raise ValueError(f"unknown grid {grid!r}; use 'icosphere' or 'uv'")
    return sphere_triangulation_remesh(V, F, S, P, G, fix_normals=fix_normals,
                                       max_rounds=max_rounds, quality=quality,
                                       samples=samples, tolerance=tolerance,
                                       delaunay=grid == "icosphere")
