"""The picture of a (u, v) atlas: the chart coloured by its distortion, with
its seams.

Two panels side by side, the chart in the unit square: angle distortion (the
conformal distortion of each face, 3D triangle to (u, v) triangle) and area
distortion (each face's share of the chart's area over its share of the
mesh's), each on a log-scaled colour bar with readable ticks.  The chart's
boundary, which is the seam the mesh was cut along, is drawn in black;
flipped faces are magenta.  Rendered off screen with pyvista, like the
toolkit's other pictures.
"""

from __future__ import annotations

import numpy as np

from spherical.maps.picture import ANGLE_CMAP, AREA_CMAP
from spherical.mesh.io import write_image
from spherical.mesh.objects import to_polydata
from spherical.mesh.render import (
    add_log_scalars,
    angle_range,
    log_annotations,
    offscreen_plotter,
    ratio_range,
)
from spherical.mesh.topology import unique_edges

from .atlas import uv_face_distortion

__all__ = ["uv_picture", "UV_PANELS"]

#: The panels of :func:`uv_picture`, left to right.
UV_PANELS = ("angle distortion of the chart", "area distortion of the chart")


def _seam_lines(atlas):
    """The chart's boundary edges (the seam, seen from both sides) as lines."""
    E, count, _ = unique_edges(atlas.F_cut, n_vertices=len(atlas.UV_cut))
    B = E[count == 1]
    lines = np.hstack([np.full((len(B), 1), 2, dtype=np.int64), B]).ravel()
    return B, lines


def uv_picture(atlas, path, *, size=700, title=None):
    """Write a PNG of an atlas's chart, coloured by angle and area distortion.

    Parameters
    ----------
    atlas : Atlas
        From :func:`cutting.latlong_atlas` or :func:`cutting.disk_atlas`.
    path : str or os.PathLike
        Output ``.png`` (or another suffix of
        :data:`spherical.mesh.io.IMAGE_FORMATS`), written atomically.
    size : int, default: 700
        Height of the picture in pixels (each of its two panels is 1.5 times
        as wide, the colour bar beside the chart).
    title : str, optional
        A first line of text (e.g. the mesh's name).

    Returns
    -------
    path
        As given.

    Notes
    -----
    The panels are :data:`UV_PANELS`.  The figures written in the picture
    are the atlas's own report: layout, flipped faces, the area-weighted
    conformal mean and the seam's share of the edge length.
    """
    import pyvista as pv

    K, L, flipped = uv_face_distortion(atlas.V_cut, atlas.F_cut, atlas.uv)
    angle = np.log10(K)
    area = L / np.log(10.0)
    aclim, rclim = angle_range(K), ratio_range(area)
    UV = np.column_stack([atlas.UV_cut, np.zeros(len(atlas.UV_cut))])
    B, lines = _seam_lines(atlas)
    r = atlas.report
    figures = (f"{atlas.layout} atlas: {int(r.get('flipped', int(flipped.sum())))} "
               f"flipped faces")
    if "distortion" in r and "conformal" in r["distortion"]:
        figures += f"   conformal mean {r['distortion']['conformal']:.4g}"
    if "relative_seam_length" in r:
        figures += f"   seam {100 * r['relative_seam_length']:.2f}% of the edge length"
    plotter = offscreen_plotter(shape=(1, 2), window_size=[3 * int(size), int(size)])
    try:
        for col, (name, values, lim, cmap, bar) in enumerate((
                ("angle distortion", angle, aclim, ANGLE_CMAP, log_annotations(*aclim)),
                ("area distortion", area, rclim, AREA_CMAP,
                 log_annotations(*rclim, symmetric=True)))):
            plotter.subplot(0, col)
            add_log_scalars(plotter, to_polydata(UV, atlas.F_cut), values, name,
                            lim, cmap, bar=bar, lighting=False)
            if flipped.any():
                plotter.add_mesh(to_polydata(UV + [0, 0, 1e-4], atlas.F_cut[flipped]),
                                 color="magenta")
            if len(B):
                plotter.add_mesh(pv.PolyData(UV + [0, 0, 2e-4], lines=lines),
                                 color="black", line_width=2)
            plotter.add_text(UV_PANELS[col] + ("; black: the seam" if col == 0 else ""),
                             position="lower_left", font_size=10, color="black")
            plotter.view_xy()
            plotter.enable_parallel_projection()
            plotter.reset_camera()
            plotter.camera.zoom(0.95)
        plotter.subplot(0, 0)
        plotter.add_text(figures if title is None else f"{title}\n{figures}",
                         position="upper_left", font_size=11, color="black")
        image = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    write_image(path, image)
    return path
