"""Remeshing by pull-back from the sphere or from a (u, v) chart.

Points on the unit sphere are located in a bijective spherical map and pulled
back to the surface with their barycentric coordinates; a triangulation of
the sphere (an icosphere, a UV sphere, the Delaunay triangulation of samples)
becomes a new mesh of the surface, closed and genus 0 by construction.  A
disc chart (from :mod:`cutting`) can be triangulated the same way, with its
seam welded so the result closes up again.

Names are imported on first use (PEP 562, :func:`spherical.mesh.lazy.exports`),
so ``import remesh`` (and the ``spherical remesh`` sub-parser) costs nothing.
"""

from spherical.mesh.lazy import exports as _exports

_EXPORTS = {
    "Remesh": ".result",
    "check_map": ".result",
    "fix_normals": ".fix_normals",
    "constrained_delaunay": ".constrained_delaunay",
    "along_polygon": ".constrained_delaunay",
    "ChartRemesh": ".chart_remesh",
    "chart_remesh": ".chart_remesh",
    "CHART_SAMPLINGS": ".chart_remesh",
    "PullBack": "spherical.sphere.pull_back",
    "pull_back": "spherical.sphere.pull_back",
    "interpolate": "spherical.sphere.pull_back",
    "grid_remesh": ".grid_remesh",
    "sphere_triangulation_remesh": ".grid_remesh",
    "delaunay_remesh": ".delaunay_remesh",
    "normal_flips": ".grid_remesh",
    "remesh_quality": ".quality",
    "remeshing_map": ".remeshing_map",
    "surface_distances": ".quality",
    "triangle_angles": ".quality",
    "spherical_delaunay": ".spherical_delaunay",
    "fibonacci_sphere": ".sample_sphere",
    "random_sphere": ".sample_sphere",
    "area_samples": ".sample_sphere",
    "SAMPLINGS": ".sample_sphere",
}

__all__ = list(_EXPORTS)
__getattr__, __dir__ = _exports(__name__, _EXPORTS, bind=True)
