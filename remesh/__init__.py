"""Remeshing by pull-back from the sphere or from a (u, v) chart.

Points on the unit sphere are located in a bijective spherical map and pulled
back to the surface with their barycentric coordinates; a triangulation of
the sphere (an icosphere, a UV sphere, the Delaunay triangulation of samples)
becomes a new mesh of the surface, closed and genus 0 by construction.  A
disc chart (from :mod:`cutting`) can be triangulated the same way, with its
seam welded so the result closes up again.
"""

from spherical.sphere.pull_back import PullBack, interpolate, pull_back

from .chart_remesh import CHART_SAMPLINGS, ChartRemesh, chart_remesh
from .constrained_delaunay import along_polygon, constrained_delaunay
from .delaunay_remesh import delaunay_remesh
from .fix_normals import fix_normals
from .grid_remesh import grid_remesh, normal_flips, sphere_triangulation_remesh
from .quality import remesh_quality, surface_distances, triangle_angles
from .remeshing_map import remeshing_map
from .result import Remesh, check_map
from .sample_sphere import SAMPLINGS, area_samples, fibonacci_sphere, random_sphere
from .spherical_delaunay import spherical_delaunay

__all__ = [
    "Remesh",
    "ChartRemesh",
    "chart_remesh",
    "CHART_SAMPLINGS",
    "PullBack",
    "pull_back",
    "interpolate",
    "grid_remesh",
    "sphere_triangulation_remesh",
    "delaunay_remesh",
    "normal_flips",
    "remesh_quality",
    "remeshing_map",
    "surface_distances",
    "triangle_angles",
    "spherical_delaunay",
    "fibonacci_sphere",
    "random_sphere",
    "area_samples",
    "SAMPLINGS",
    "check_map",
    "constrained_delaunay",
    "along_polygon",
    "fix_normals",
]
