"""Relaxation and flip-safe refinements: what they do, sweep by sweep.

Three ways to improve a spherical map, with the truth about each:

1. ``relax``: project every vertex from the centroid onto the sphere, then
   repeatedly move each vertex to the mean of its neighbours and re-centre
   the map by a Möbius normalisation.  On a mesh that is not star-shaped the
   projection folds.  Explicit (Jacobi) sweeps remove the folds slowly, one
   ring of neighbours per sweep; the default implicit schedule (one sparse
   factorisation, one solve per step) acts on the whole map at once: the plot
   shows the flipped faces of both against the sweeps.  Neither guarantees
   anything, and on meshes with long protrusions neither gets to zero.
2. ``refine_area``: start from a *bijective* map (here the single-triangle
   Tutte map) and move the vertices towards equal areas with flip-safe
   Gauss-Newton steps: zero flips at every step, the area distortion falls.
3. ``refine_isometric``: from the same map, lower the symmetric Dirichlet
   energy (angles and areas together) with flip-safe SLIM-like steps: the
   areas come out bounded rather than equal, the angles stay nearly right.

The example uses Keenan Crane's Spot from the corpus (``../shared/meshes``)
when it is there, else the mesh bundled with the package.  It writes
``output/03_relaxation_plot.png`` (flips and mean |log area ratio| against
the sweeps / steps) and pictures of the maps before and after
(``output/03_relax.png``, ``output/03_refine_before.png``,
``output/03_refine_after.png``, ``output/03_isometric_after.png``),
coloured by log area ratio.
"""

# %%
from pathlib import Path

import numpy as np
import pyvista as pv

import spherical
from spherical.maps.picture import render_map
from spherical.maps.refine_area import refine_area
from spherical.maps.refine_isometric import refine_isometric
from spherical.maps.relax import relax_map
from spherical.maps.tutte import tutte_map
from spherical.mesh.io import read_mesh
from spherical.mesh.render import offscreen_plotter
from spherical.sphere.metrics import distortion, distortion_summary

out = Path("output")
out.mkdir(exist_ok=True)

corpus = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes" / "good"
path = corpus / "spot.obj"
if not path.exists():
    path = spherical.bundled_mesh()
V, F = read_mesh(path)
print(f"{path.name}: {len(V)} vertices, {len(F)} faces")

# %% 1. Centroid projection + relaxation (no guarantee)
rj = relax_map(V, F, schedule="jacobi", max_sweeps=400, check_every=10)
r = relax_map(V, F, check_every=1)  # the default: implicit steps
for name, res in (("jacobi", rj), ("implicit", r)):
    d = res.details
    print(f"relax ({name}): {d.sweeps} sweeps, flips {d.flips_first} -> "
          f"{res.flipped}, first sweep with zero flips: {d.first_zero_sweep}, "
          f"{res.seconds:.2f} s")

# %% 2. Flip-safe area refinement of a bijective map
S0 = tutte_map(V, F).S
s0 = distortion_summary(V, F, S0)
ref = refine_area(V, F, S0, iters=25)
d = ref.details
print(f"refine_area: {d.iterations} steps, mean |log area ratio| "
      f"{d.mean_abs_log_area_ratio_before:.3f} -> "
      f"{d.mean_abs_log_area_ratio_after:.4f}, flips {s0['flipped']} -> {ref.flipped}")

# %% 3. Flip-safe isometric refinement of the same map
iso = refine_isometric(V, F, S0)
for name, S in (("Tutte map", S0), ("refine_area", ref.S), ("refine_isometric", iso.S)):
    s = distortion_summary(V, F, S)
    print(f"{name:17s} flips {s['flipped']}, conformal {s['conformal']['mean']:.3f}, "
          f"mean |log area ratio| {s['mean_abs_log_area_ratio']:.3f}, "
          f"largest area ratio {s['max_area_ratio']:.3g}")
d = iso.details
print(f"refine_isometric: {d.iterations} steps ({d.stopped}), energy "
      f"{d.energy_before:.4g} -> {d.energy_after:.4g}, {iso.seconds:.2f} s")

# %% The plot: flips and area distortion against sweeps / steps
plotter = offscreen_plotter(shape=(1, 2), window_size=(1400, 600))

plotter.subplot(0, 0)
chart = pv.Chart2D(x_label="relaxation sweep", y_label="count / value")
for res, name, color, area_color in ((rj, "jacobi", "tab:red", "tab:blue"),
                                     (r, "implicit", "tab:orange", "tab:cyan")):
    sweeps = np.asarray(res.details.history["sweep"], dtype=float)
    flips = np.asarray(res.details.history["flips"], dtype=float)
    chart.line(sweeps, flips / max(flips.max(), 1.0), color=color, width=3.0,
               label=f"{name}: flipped faces / {int(flips.max())}")
    chart.line(sweeps, np.asarray(res.details.history["area"]), color=area_color,
               width=3.0, label=f"{name}: mean abs log area ratio")
chart.title = "relax: Jacobi sweeps and implicit steps"
plotter.add_chart(chart)

plotter.subplot(0, 1)
chart2 = pv.Chart2D(x_label="refinement step", y_label="mean abs log area ratio")
steps = np.arange(len(ref.details.history["mean_abs_log_area_ratio"]), dtype=float)
chart2.line(steps, np.asarray(ref.details.history["mean_abs_log_area_ratio"]),
            color="tab:blue", width=3.0, label="mean abs log area ratio")
chart2.line(steps, np.zeros_like(steps), color="tab:red", width=3.0,
            label="flipped faces (always 0)")
chart2.title = "refine_area from the Tutte map (flip-safe)"
plotter.add_chart(chart2)
plotter.screenshot(str(out / "03_relaxation_plot.png"))
plotter.close()
print("wrote", out / "03_relaxation_plot.png")

# %% Pictures before and after, coloured by log area ratio
def log_area(S):
    return np.clip(distortion(V, F, S).log_area_ratio, -3, 3)


render_map(V, F, r.S, out / "03_relax.png", title=f"relax: {r.flips} flipped faces")
render_map(V, F, S0, out / "03_refine_before.png", scalars=log_area(S0),
           clim=(-3, 3), title="Tutte map: log area ratio")
render_map(V, F, ref.S, out / "03_refine_after.png", scalars=log_area(ref.S),
           clim=(-3, 3), title="after refine_area: log area ratio")
render_map(V, F, iso.S, out / "03_isometric_after.png", scalars=log_area(iso.S),
           clim=(-3, 3), title="after refine_isometric: log area ratio")
print("wrote", out / "03_relax.png", out / "03_refine_before.png",
      out / "03_refine_after.png", out / "03_isometric_after.png")
