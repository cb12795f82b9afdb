"""Remeshing by pull-back: icosphere, UV and Delaunay connectivity.

A bijective spherical map lets us triangulate the sphere however we like and
pull the triangulation back to the surface: each new vertex is located in the
map's spherical triangles and placed on the surface with the same barycentric
coordinates.  This example remeshes a mesh with icosphere connectivity
(semi-regular), UV-sphere connectivity and the Delaunay triangulation of
Fibonacci and area-weighted samples, prints the quality report of each, and
writes a picture with wireframes (``output/06_remesh.png``).

It uses the corpus mesh ``bumpy.off`` when the corpus is beside the project
(``../shared/meshes``), else the mesh bundled with the package.
"""

# %%
from pathlib import Path

import pyvista as pv

import spherical
from remesh import delaunay_remesh, grid_remesh, remeshing_map
from spherical.mesh.convert import to_polydata
from spherical.mesh.io import read_mesh
from spherical.mesh.render import offscreen_plotter

out = Path("output")
out.mkdir(exist_ok=True)

corpus = Path(__file__).resolve().parents[2] / "shared" / "meshes" / "good" / "bumpy.off"
path = corpus if corpus.exists() else spherical.bundled_mesh()
V, F = read_mesh(path)
# the map `spherical remesh` uses: parameterize's auto, except that a
# progressive map (long thin protrusions) gives way to a more conformal one
result = remeshing_map((V, F))
print(f"{path.name}: {len(V)} vertices, mapped by {result.method}, "
      f"{result.flipped} flipped faces")

# %% Four schemes
schemes = {
    "icosphere:4": grid_remesh(V, F, result.S, grid="icosphere", level=4),
    "uv:24x48": grid_remesh(V, F, result.S, grid="uv", rows=24, cols=48),
    "delaunay 3000 fibonacci": delaunay_remesh(V, F, result.S, 3000),
    "delaunay 3000 area": delaunay_remesh(V, F, result.S, 3000, sampling="area"),
}
for name, r in schemes.items():
    q = r.report
    print(f"{name:24s} {q['vertices']:6d} vertices  Hausdorff {q['hausdorff']:.4f}  "
          f"mean {q['mean_distance']:.5f}  min angle {q['min_angle']:5.1f}  "
          f"genus {q['genus']}  normal flips {q['normal_flips']}")

# %% Pictures with wireframes, one fixed camera
p = offscreen_plotter(shape=(1, 5), window_size=(2000, 420))
panels = [("original", V, F)] + [(k, r.V, r.F) for k, r in schemes.items()]
for col, (name, P, G) in enumerate(panels):
    p.subplot(0, col)
    p.add_mesh(to_polydata(P, G), color="#d9c7a0", show_edges=True,
               edge_color="#333333", line_width=0.4)
    p.add_text(name, font_size=9, color="black")
    p.view_isometric()
    p.reset_camera()
p.screenshot(str(out / "06_remesh.png"))
p.close()
print("wrote", out / "06_remesh.png")

# %% Remeshing a (u, v) chart: a disc chart triangulated, its seam welded
# cutting.disk_atlas cuts the mesh open to a disc along a seam and flattens
# it (no spherical map needed).  chart_remesh lays a triangular lattice over
# the chart (or spreads points by surface area), triangulates it keeping the
# chart boundary, pulls it back, and samples both sides of the seam at the
# same 3D points, so the seam closes up again: a closed genus-0 mesh.
import numpy as np

from cutting import disk_atlas
from remesh import chart_remesh

atlas = disk_atlas(V, F)
charts = {
    "chart grid 40": chart_remesh(V, F, atlas, resolution=40),
    "chart area 40": chart_remesh(V, F, atlas, resolution=40, sampling="area"),
}
for name, r in charts.items():
    q = r.report
    print(f"{name:24s} {q['vertices']:6d} vertices  Hausdorff {q['hausdorff']:.4f}  "
          f"mean {q['mean_distance']:.5f}  min angle {q['min_angle']:5.1f}  "
          f"closed {q['closed']}  genus {q['genus']}  normal flips {q['normal_flips']}")

# %% Pictures: the chart triangulation (seam in red) and the welded remesh
p = offscreen_plotter(shape=(1, 4), window_size=(1800, 460))
for col, (name, r) in enumerate(charts.items()):
    # the chart lives on corners: one point per face corner
    uv = np.column_stack([r.uv.reshape(-1, 2), np.zeros(3 * len(r.F))])
    p.subplot(0, 2 * col)
    p.add_mesh(to_polydata(uv, np.arange(3 * len(r.F)).reshape(-1, 3)),
               color="#f4f1ea", show_edges=True, edge_color="#555555",
               line_width=0.3)
    p.add_text(f"{name}: the chart", font_size=9, color="black")
    p.view_xy()
    p.reset_camera()
    p.subplot(0, 2 * col + 1)
    p.add_mesh(to_polydata(r.V, r.F), color="#d9c7a0", show_edges=True,
               edge_color="#333333", line_width=0.4)
    seam = pv.PolyData(r.V, lines=np.hstack([np.full((len(r.seam), 1), 2),
                                             r.seam]).ravel())
    p.add_mesh(seam, color="red", line_width=3)
    p.add_text(f"{name}: welded, seam in red", font_size=9, color="black")
    p.view_isometric()
    p.reset_camera()
p.screenshot(str(out / "06_chart_remesh.png"))
p.close()
print("wrote", out / "06_chart_remesh.png")
