"""Delaunay remeshing: sample the sphere, triangulate by the hull, pull back."""

from __future__ import annotations

import numpy as np

from .fit_surface import TOLERANCE
from .grid_remesh import sphere_triangulation_remesh
from .result import check_map
from .sample_sphere import SAMPLINGS, area_samples, fibonacci_sphere, random_sphere
from .spherical_delaunay import spherical_delaunay

__all__ = ["delaunay_remesh"]


def _curvature_density(V, F, strength):
    """Per-face weight 1 + strength * |angle defect| / mean |angle defect|."""
    import igl

    k = np.abs(igl.gaussian_curvature(V, F))
    kf = k[F].mean(axis=1)
    scale = kf.mean() if kf.mean() > 0 else 1.0
    return 1.0 + strength * kf / scale


def delaunay_remesh(V, F, S, n=10000, *, sampling="fibonacci", seed=0,
                    curvature_strength=4.0, uniform_fraction=0.05,
                    fix_normals=True, max_rounds=30, quality=True, samples=20000,
                    tolerance=TOLERANCE):
    """Remesh a surface by a Delaunay triangulation of points on the sphere.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
    F : (m, 3) array_like of int, or None
        A closed genus-0 mesh, or ``V`` the mesh already validated
        (:func:`spherical.mesh.validate.prepare`) and ``F`` None.
    S : (n, 3) array_like of float
        A bijective spherical map of it.
    n : int, default: 10000
        Number of new vertices.
    sampling : {"fibonacci", "random", "area", "curvature"}, default: "fibonacci"
        ``fibonacci``: a Fibonacci spiral, uniform on the sphere;
        ``random``: uniform random on the sphere; ``area``: uniform by area on
        the original surface, pushed to the sphere (compensates the map's
        area distortion); ``curvature``: by area times
        ``1 + curvature_strength * |K| / mean |K|``.
    seed : int, default: 0
        Seed of the random samplings.
    curvature_strength : float, default: 4.0
    uniform_fraction : float, default: 0.05
        For ``area`` and ``curvature``: this fraction of the points is a
        Fibonacci spiral, uniform on the sphere, so that regions the map
        expands (little surface, much sphere) still get points and the
        samples surround the origin (otherwise their hull is not closed).
    fix_normals : bool, default: True
        Repair new faces that face backwards (their normal opposes the
        original surface where they lie) by edge flips and local refinement
        on the sphere, see :func:`remesh.sphere_triangulation_remesh`; the
        triangulation is then Delaunay except near the repaired places.
    max_rounds : int, default: 30
        Refinement rounds of the repair.
    quality : bool, default: True
    samples : int, default: 20000
    tolerance : float or None, default: 0.005
        Largest distance from the surface, as a fraction of the bounding-box
        diagonal: points are inserted where the samples are too sparse for a
        part the map shrinks (the tip of a long thin protrusion), so the
        result can have more than ``n`` vertices
        (``report["surface_fit"]``); None takes the ``n`` points as they are.

    Returns
    -------
    Remesh

    Notes
    -----
    The convex hull of points on the sphere is their spherical Delaunay
    triangulation; pulled back through a bijective map it is a closed,
    manifold, genus-0 mesh.  Random samples may leave two points very close,
    which gives small angles; ``fibonacci`` and ``area`` are the usual choices.
    """
    if sampling not in SAMPLINGS:
        raise ValueError(
            f"unknown sampling {sampling!r}; use one of {', '.join(SAMPLINGS)}"
        )
    check, S = check_map(V, F, S)
    if sampling == "fibonacci":
        P = fibonacci_sphere(n)
    elif sampling == "random":
        P = random_sphere(n, seed=seed)
    else:
        if not 0.0 <= uniform_fraction < 1.0:
            raise ValueError(
                f"uniform_fraction must be in [0, 1), got {uniform_fraction}"
            )
        k = int(round(uniform_fraction * n))
        dens = None
        if sampling == "curvature":
            dens = _curvature_density(check.V, check.F, curvature_strength)
        P = area_samples(check.V, check.F, S, n - k, density=dens, seed=seed)
        if k >= 4:
            P = np.vstack([P, fibonacci_sphere(k)])
    # drop coincident samples (random draws can repeat a point)
    _, keep = np.unique(np.round(P, 12), axis=0, return_index=True)
    P = P[np.sort(keep)]
    G = spherical_delaunay(P)
    return sphere_triangulation_remesh(check, None, S, P, G,
                                       fix_normals=fix_normals,
                                       max_rounds=max_rounds, quality=quality,
                                       samples=samples, tolerance=tolerance,
                                       delaunay=True)
