"""Pictures of a mesh and its spherical map, rendered off screen with pyvista."""

from __future__ import annotations

import numpy as np

from ..mesh.convert import to_polydata
from ..mesh.io import write_image

__all__ = ["render_map"]

# examples/05 and 06 still import the old private name
_polydata = to_polydata


def render_map(V, F, S, path, *, scalars=None, orientation=1, title=None,
               window_size=(1200, 600), clim=None):
    """Write a PNG of the mesh and its sphere side by side.

    Both are coloured per face by ``scalars`` (default: the conformal
    distortion of :func:`spherical.sphere.metrics.distortion`), with one colour bar;
    flipped faces are drawn in magenta.  The camera is fixed (isometric view
    of each bounding box) so pictures are reproducible.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Mesh vertices.
    F : (m, 3) array_like of int
        Faces.
    S : (n, 3) array_like of float
        The spherical map.
    path : str or os.PathLike
        Output picture (``.png``, ``.jpg``, ...: a suffix of
        :data:`spherical.mesh.io.IMAGE_FORMATS`), written atomically.
    scalars : (m,) array_like of float, optional
        Per-face values to colour by.
    orientation : int, default: 1
        +1 for outward faces, -1 for inward (used for the default scalars).
    title : str, optional
        Text drawn above the pictures.
    window_size : (int, int), default: (1200, 600)
        Picture size in pixels.
    clim : (float, float), optional
        Colour range (default: 1 to the 99th percentile of the values).
    """
    import pyvista as pv

    from ..sphere.metrics import distortion

    label = "value"
    flipped = None
    if scalars is None:
        d = distortion(V, F, S, orientation=orientation)
        scalars = np.where(d.collapsed, np.nan, d.conformal)
        flipped = d.flipped
        label = "conformal distortion"
    scalars = np.asarray(scalars, dtype=np.float64)
    finite = scalars[np.isfinite(scalars)]
    if clim is None:
        hi = float(np.percentile(finite, 99)) if len(finite) else 1.0
        lo = float(finite.min()) if len(finite) else 0.0
        clim = (lo, max(hi, lo + 1e-6))
    plotter = pv.Plotter(off_screen=True, shape=(1, 2), window_size=window_size,
                         border=False)
    plotter.set_background("white")
    for col, pts in enumerate((V, S)):
        plotter.subplot(0, col)
        mesh = to_polydata(pts, F)
        mesh.cell_data[label] = scalars
        plotter.add_mesh(mesh, scalars=label, cmap="viridis", clim=clim,
                         show_edges=len(F) < 20000, edge_color="#444444",
                         line_width=0.3, nan_color="red",
                         scalar_bar_args={"title": label, "color": "black"},
                         show_scalar_bar=(col == 1))
        if flipped is not None and flipped.any():
            bad = to_polydata(pts, np.asarray(F)[flipped])
            plotter.add_mesh(bad, color="magenta")
        plotter.add_text(("mesh" if col == 0 else "sphere")
                         + (f"  ({title})" if title and col == 0 else ""),
                         font_size=10, color="black")
        plotter.view_isometric()
        plotter.reset_camera()
    image = plotter.screenshot(return_img=True)
    plotter.close()
    write_image(path, image)
    return path
