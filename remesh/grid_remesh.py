"""Remeshing with the connectivity of a sphere grid, pulled back to the surface."""

from __future__ import annotations

import numpy as np

from spherical.icosphere import icosphere
from spherical.uv_sphere import uv_sphere

from ._common import Remesh, check_map
from .pull_back import pull_back
from .quality import remesh_quality

__all__ = ["grid_remesh", "sphere_triangulation_remesh", "normal_flips"]


def normal_flips(V, F, S, Vn, Fn, Sn, *, orientation=1, locator=None):
    """Count new faces whose normal opposes the original surface where they lie.

    The centroid of each new face on the sphere is located in the original
    map; the original face there gives the reference normal (wound as the
    original: ``orientation``).
    """
    from spherical.locate import SphereLocator

    if locator is None:
        locator = SphereLocator(S, F, orientation=orientation)
    c = Sn[Fn].mean(axis=1)
    face, _ = locator.locate(c / np.linalg.norm(c, axis=1)[:, None])
    a, b, cc = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    n0 = np.cross(b - a, cc - a)[face] * orientation
    a, b, cc = Vn[Fn[:, 0]], Vn[Fn[:, 1]], Vn[Fn[:, 2]]
    n1 = np.cross(b - a, cc - a) * orientation
    return int(np.sum(np.einsum("ij,ij->i", n0, n1) <= 0))


def sphere_triangulation_remesh(V, F, S, P, G, *, quality=True, samples=20000,
                                _check=None):
    """Pull a triangulation ``(P, G)`` of the unit sphere back to the surface.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
        A closed genus-0 mesh.
    S : (n, 3) array_like of float
        A bijective spherical map of it.
    P : (k, 3) array_like of float
        Points on the unit sphere.
    G : (l, 3) array_like of int
        Their triangulation, wound outward on the sphere.
    quality : bool, default: True
        Compute the quality report (distances need a few hundred ms).
    samples : int, default: 20000
        Area samples for the distance measures.

    Returns
    -------
    Remesh
        The new mesh is wound like the original (reversed if the original
        is wound inward).
    """
    from spherical.locate import SphereLocator

    check, S = (_check if _check is not None else check_map(V, F, S))
    V0, F0 = check.V, check.F
    P = np.asarray(P, dtype=np.float64)
    G = np.asarray(G, dtype=np.int64)
    loc = SphereLocator(S, F0, orientation=check.orientation)
    pb = pull_back(V0, F0, S, P, locator=loc, orientation=check.orientation)
    Gn = G if check.orientation > 0 else G[:, ::-1].copy()
    report = {}
    if quality:
        flips = normal_flips(V0, F0, S, pb.points, Gn, P,
                             orientation=check.orientation, locator=loc)
        report = remesh_quality(V0, F0, pb.points, Gn, normal_flips=flips,
                                samples=samples)
    return Remesh(V=pb.points, F=Gn, sphere=P, face=pb.face, bary=pb.bary,
                  report=report)


def grid_remesh(V, F, S, *, grid="icosphere", level=5, rows=32, cols=64,
                quality=True, samples=20000):
    """Remesh a surface with icosphere or UV-sphere connectivity.

    The grid's vertices on the unit sphere are located in the spherical map
    and pulled back with their barycentric coordinates (semi-regular
    remeshing, Praun and Hoppe 2003).  The result has the grid's connectivity,
    so it is closed, manifold and genus 0 by construction.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int
        A closed genus-0 mesh.
    S : (n, 3) array_like of float
        A bijective spherical map of it.
    grid : {"icosphere", "uv"}, default: "icosphere"
    level : int, default: 5
        Icosphere subdivisions (``10 * 4**level + 2`` vertices).
    rows, cols : int, default: 32, 64
        UV sphere latitude bands and longitude segments.
    quality : bool, default: True
        Compute the quality report.
    samples : int, default: 20000
        Area samples for the distance measures.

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
    return sphere_triangulation_remesh(V, F, S, P, G, quality=quality,
                                       samples=samples)
