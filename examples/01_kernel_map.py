"""Kernel map: radial projection of a star-shaped mesh onto the sphere.

A mesh is star-shaped when some point sees every face from inside.  The set
of such points, the kernel, is the intersection of the inner halfspaces of all
face planes; projecting every vertex radially from a point well inside it
gives a bijective spherical map.  This example maps the mesh bundled with the
package, prints the kernel and the report, and writes a picture of the mesh
and its sphere coloured by conformal distortion (``output/01_kernel_map.png``).
"""

# %%
from pathlib import Path

import numpy as np

import spherical
from spherical.mesh.io import read_mesh

out = Path("output")
out.mkdir(exist_ok=True)

V, F = read_mesh(spherical.bundled_mesh())
print(f"bundled mesh: {len(V)} vertices, {len(F)} faces")

# %% The kernel polyhedron and its centre
k = spherical.kernel(V, F)
print(f"kernel: {len(k.vertices)} vertices, volume {k.volume:.4f} "
      f"(mesh volume {spherical.validate_mesh(V, F).signed_volume:.4f}), "
      f"inradius {k.relative_inradius:.3f} of the bounding-box diagonal")
print("centre:", np.round(k.center, 4))

# %% The map, checked: unit vectors and no flipped face
result = spherical.parameterize((V, F), method="kernel")
S = result.S
print("max | |s| - 1 |:", float(np.abs(np.linalg.norm(S, axis=1) - 1).max()))
print("flipped faces:", result.report["flips"])
d = result.report["distortion"]
print(f"conformal distortion: mean {d['conformal']['mean']:.4f}, "
      f"max {d['conformal']['max']:.3f}")
print(f"mean |log area ratio|: {d['mean_abs_log_area_ratio']:.4f}")

# %% A picture of the mesh and its sphere
from spherical.maps.picture import render_map  # noqa: E402

render_map(V, F, S, out / "01_kernel_map.png", title="kernel map")
print("wrote", out / "01_kernel_map.png")
