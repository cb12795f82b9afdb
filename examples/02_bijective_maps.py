"""Bijective sphere maps of a mesh that is not star-shaped.

Keenan Crane's Spot (horns, ears, legs) has no point that sees its whole
surface, so the kernel map does not apply.  This example maps it with every
other method of :func:`spherical.parameterize` (the single-triangle Tutte
map, the two-hemisphere map, the nearly conformal map, the coarse-to-fine
progressive map and ``auto``), prints flips and distortion of each, and writes
one picture per method (mesh and sphere coloured by conformal distortion) and
a grid of all the spheres with one colour range into ``output/``.  Without the
corpus, a dumbbell built with manifold3d is used instead.
"""

# %%
from pathlib import Path

import numpy as np

import spherical
from spherical.mesh.io import read_mesh
from spherical.mesh.render import offscreen_plotter
from spherical.sphere.metrics import distortion

out = Path("output")
out.mkdir(exist_ok=True)

spot = Path(__file__).resolve().parents[2] / "shared" / "meshes" / "good" / "spot.obj"
if spot.exists():
    name = "spot"
    V, F = read_mesh(spot)
else:
    import manifold3d as m3d

    name = "dumbbell"
    ball = m3d.Manifold.sphere(1.0, 48)
    bar = m3d.Manifold.cylinder(3.0, 0.3, 0.3, 24).rotate([0, 90, 0]).translate(
        [-1.5, 0, 0])
    mesh = (ball.translate([-2.0, 0, 0]) + ball.translate([2.0, 0, 0]) + bar).to_mesh()
    V = np.asarray(mesh.vert_properties[:, :3], dtype=np.float64)
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
print(f"{name}: {len(V)} vertices, {len(F)} faces")

# %% The kernel map does not apply
try:
    spherical.parameterize((V, F), method="kernel")
except spherical.mesh.errors.NotStarShaped as exc:
    print("kernel map:", exc)

# %% Every bijective method, checked
available = spherical.available_methods()
methods = [m for m in ("tutte", "hemispheres", "conformal", "progressive", "auto")
           if m in available]
results = {}
for method in methods:
    r = spherical.parameterize((V, F), method=method)
    results[method] = r
    d = r.report["distortion"]
    # conformal says which map it returned (its own, or a bijective fallback)
    used = r.report.get("conformal", {}).get("used", r.method)
    print(f"{method:12s} -> {used:12s} {r.report['seconds']:6.2f} s  "
          f"flipped {r.report['flips']}  collapsed {r.report['collapsed']}  "
          f"conformal mean {d['conformal']['mean']:.4f}  "
          f"mean |log area ratio| {d['mean_abs_log_area_ratio']:.3f}")
    if "reason" in r.report:
        print("   auto chose:", r.report["reason"])

# %% One picture per method: the mesh and its sphere
from spherical.maps.picture import render_map  # noqa: E402

for method, r in results.items():
    path = out / f"02_{name}_{method}.png"
    render_map(V, F, r.S, path, title=f"{method} ({r.method})", clim=(1.0, 1.5),
               window_size=(800, 700))
    print("wrote", path)

# %% All spheres side by side, one colour range
import pyvista as pv  # noqa: E402

plotter = offscreen_plotter(shape=(1, len(results)),
                     window_size=(300 * len(results), 340), border=False)
cells = np.hstack([np.full((len(F), 1), 3), F]).ravel()
for col, (method, r) in enumerate(results.items()):
    plotter.subplot(0, col)
    d = distortion(V, F, r.S)
    sphere = pv.PolyData(r.S, cells)
    sphere.cell_data["conformal distortion"] = np.where(d.collapsed, np.nan,
                                                        d.conformal)
    plotter.add_mesh(sphere, scalars="conformal distortion", cmap="viridis",
                     clim=(1.0, 1.5), nan_color="red", show_scalar_bar=(col == 0),
                     scalar_bar_args={"color": "black"})
    plotter.add_text(method, font_size=10, color="black")
    plotter.view_isometric()
grid = out / f"02_{name}_all_methods.png"
plotter.screenshot(str(grid))
plotter.close()
print("wrote", grid)
