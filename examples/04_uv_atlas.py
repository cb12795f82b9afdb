"""(u, v) atlases: a closed mesh cut open and textured with a checkerboard.

A spherical map is continuous, but textures want flat (u, v) coordinates, so
the closed mesh is cut open along a seam first.  Two layouts:

- ``latlong``: u = longitude / 2 pi and v = latitude of the spherical map,
  the seam along a meridian path of mesh edges;
- ``disk``: a seam tree through high-curvature vertices (short and hidden),
  then LSCM and SLIM for a low-distortion free-boundary chart.

Both are written as OBJ (positions shared, ``vt`` per corner) and rendered
with the checkerboard (``output/04_uv_atlas.png``).  It uses the corpus mesh
``spot.obj`` (not star-shaped) when the corpus is beside the project, else a
non-star-shaped dumbbell built with manifold3d.
"""

# %%
from pathlib import Path

import manifold3d as m3d
import numpy as np
import pyvista as pv

import spherical
from cutting import checkerboard, disk_atlas, latlong_atlas, write_obj_with_uv
from spherical.mesh.io import read_mesh
from spherical.mesh.render import offscreen_plotter

out = Path("output")
out.mkdir(exist_ok=True)

corpus = Path(__file__).resolve().parents[2] / "shared" / "meshes" / "good" / "spot.obj"
if corpus.exists():
    V, F = read_mesh(corpus)
    name = corpus.name
else:
    ball = m3d.Manifold.sphere(1.0, 48)
    bar = m3d.Manifold.cylinder(4.0, 0.4, 0.4, 32).rotate((0, 90, 0)).translate((-2, 0, 0))
    solid = ball.translate((-2, 0, 0)) + ball.translate((2, 0, 0)) + bar
    mesh = solid.to_mesh()
    V = np.asarray(mesh.vert_properties)[:, :3].astype(np.float64)
    F = np.asarray(mesh.tri_verts).astype(np.int64)
    name = "dumbbell"

result = spherical.parameterize((V, F))
print(f"{name}: {len(V)} vertices, sphere map by {result.method}, "
      f"{result.flipped} flipped faces")

# %% The two atlases
atlases = {
    "latlong": latlong_atlas(V, F, result.S, rotate=True),
    "disk": disk_atlas(V, F, iterations=10),
}
for layout, atlas in atlases.items():
    rep = atlas.report
    uv = atlas.uv
    print(f"{layout:8s} u in [{uv[..., 0].min():.3f}, {uv[..., 0].max():.3f}], "
          f"v in [{uv[..., 1].min():.3f}, {uv[..., 1].max():.3f}], "
          f"flipped (u, v) faces {rep['flipped']}, "
          f"seam {rep['relative_seam_length']:.4f} of the edge-length sum")
    write_obj_with_uv(out / f"04_{layout}.obj", V, F, uv)

# %% Render both with a checkerboard texture, one fixed camera
image = checkerboard(512, 16)
texture = pv.Texture(image)
p = offscreen_plotter(shape=(1, 2), window_size=(1200, 600))
for col, (layout, atlas) in enumerate(atlases.items()):
    p.subplot(0, col)
    cells = np.hstack([np.full((len(atlas.F_cut), 1), 3), atlas.F_cut]).ravel()
    mesh = pv.PolyData(atlas.V_cut, cells)
    mesh.active_texture_coordinates = atlas.UV_cut
    p.add_mesh(mesh, texture=texture)
    p.add_text(f"{name}: {layout}", font_size=10, color="black")
    p.view_isometric()
    p.reset_camera()
p.screenshot(str(out / "04_uv_atlas.png"))
p.close()
print("wrote", out / "04_uv_atlas.png")
