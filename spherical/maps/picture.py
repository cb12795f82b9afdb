"""Pictures of a mesh and its spherical map, rendered off screen with pyvista.

:func:`render_map` draws the map's two defects side by side: **angle
distortion** (the conformal distortion ``0.5 (s1/s2 + s2/s1)``, 1 where a
face keeps its angles) in the top row and **area distortion** (the
normalised area ratio, sphere over surface, 1 where a face keeps its share
of the area) in the bottom row, each on the mesh (left) and on the sphere
(right), with a log-scaled colour bar per row whose ticks are readable
ratios.  The sphere is drawn as a sphere (each chordal triangle subdivided
and projected, its edges as great-circle arcs), the camera frames each shape
by its principal axes, and the figures of the report (flipped faces, the
area-weighted conformal mean, the mean ``|log area ratio|``, method, seconds)
are written in the picture.
"""

from __future__ import annotations

import numpy as np

from ..mesh.io import write_image
from ..mesh.objects import to_polydata
from ..mesh.render import (
    add_log_scalars,
    angle_range,
    log_annotations,
    offscreen_plotter,
    principal_camera,
    ratio_range,
)
from ..mesh.topology import unique_edges
from ..sphere.subdivide import arcs_on_sphere, subdivide_on_sphere, subdivisions_for

__all__ = ["render_map", "PANELS"]

#: The panels of the default picture, rows first: (row, column) -> name.
PANELS = {
    (0, 0): "angle distortion on the mesh",
    (0, 1): "angle distortion on the sphere",
    (1, 0): "area distortion on the mesh",
    (1, 1): "area distortion on the sphere",
}

#: The colour maps: angle distortion from 1 (dark) up, area ratio diverging
#: around 1 (blue: smaller on the sphere than on the mesh, red: larger).
ANGLE_CMAP = "viridis"
AREA_CMAP = "RdBu_r"

_EDGES_UP_TO = 20000  # draw the edges of meshes with fewer faces


def _measures(V, F, S, orientation):
    from ..sphere.metrics import distortion_and_summary

    return distortion_and_summary(V, F, S, orientation=orientation)


def _angle_values(d, clim):
    """log10 of the conformal distortion (nan on collapsed faces), its range."""
    K = np.where(~d.valid, np.nan, d.conformal)
    if clim is None:
        clim = angle_range(K)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.log10(K), clim


def _area_values(d, clim):
    """log10 of the area ratio (nan on collapsed faces), a symmetric range."""
    L = np.where(~d.valid, np.nan, d.log_area_ratio / np.log(10.0))
    return L, ratio_range(L) if clim is None else clim


def render_map(V, F, S, path, *, orientation=1, title=None, seconds=None,
               scalars=None, label="value", clim=None, window_size=None):
    """Write a PNG of a mesh and its sphere, coloured by angle and area distortion.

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
    orientation : int, default: 1
        +1 for outward faces, -1 for inward (as the map's report says).
    title : str, optional
        The first line of text (e.g. ``"bunny.obj: tutte"``).
    seconds : float, optional
        The map's time, written beside the figures.
    scalars : (m,) array_like of float, optional
        Instead of the two distortion rows, one row coloured by these
        per-face values (linear colour bar named ``label``).
    label : str, default: "value"
        The colour bar's title for ``scalars``.
    clim : (float, float), optional
        Colour range: of ``scalars`` when given, else of the angle row's
        conformal distortion (default: 1 to its 99th percentile; the area row
        is symmetric about 1 on the log scale, to the 98th percentile of
        ``|log area ratio|``).
    window_size : (int, int), optional
        Picture size in pixels (default: 1200 x 1000, or 1200 x 600 with
        ``scalars``).

    Returns
    -------
    path
        As given.

    Notes
    -----
    Flipped faces are drawn in magenta, collapsed ones in grey.  The panels
    of the default picture are :data:`PANELS`.
    """
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    S = np.asarray(S, dtype=np.float64)
    d, summary = _measures(V, F, S, orientation)
    if scalars is not None:
        values = np.asarray(scalars, dtype=np.float64)
        finite = values[np.isfinite(values)]
        if clim is None:
            hi = float(np.percentile(finite, 99)) if len(finite) else 1.0
            lo = float(finite.min()) if len(finite) else 0.0
            clim = (lo, max(hi, lo + 1e-6))
        rows = [(label, values, clim, ANGLE_CMAP, None)]
    else:
        angle, aclim = _angle_values(d, clim)
        area, rclim = _area_values(d, None)
        rows = [("angle distortion", angle, aclim, ANGLE_CMAP,
                 log_annotations(*aclim)),
                ("area distortion", area, rclim, AREA_CMAP,
                 log_annotations(*rclim, symmetric=True))]
    if window_size is None:
        window_size = (1200, 500 * len(rows) if scalars is None else 600)
    k = subdivisions_for(S, F)
    P, T, parent = subdivide_on_sphere(S, F, k)
    E = unique_edges(F)[0] if len(F) < _EDGES_UP_TO else None
    arcs = arcs_on_sphere(S, E) if E is not None else None  # the same in every row
    flipped = np.flatnonzero(d.flipped)
    flipped_pieces = T[np.isin(parent, flipped)] if len(flipped) else None
    cameras = (principal_camera(V), principal_camera(S))
    plotter = offscreen_plotter(shape=(len(rows), 2), window_size=list(window_size))
    try:
        for row, (name, values, lim, cmap, bar) in enumerate(rows):
            for col in range(2):
                plotter.subplot(row, col)
                if col == 0:
                    mesh = to_polydata(V, F)
                    cell_values = values
                else:
                    mesh = to_polydata(P, T)
                    cell_values = values[parent]
                if bar is None:  # the scalars row: a linear bar
                    mesh.cell_data[name] = cell_values
                    plotter.add_mesh(mesh, scalars=name, cmap=cmap, clim=lim,
                                     nan_color="#888888", show_scalar_bar=col == 1,
                                     scalar_bar_args={"title": name, "color": "black"})
                else:
                    add_log_scalars(plotter, mesh, cell_values, name, lim, cmap,
                                    bar=bar if col == 1 else None)
                if E is not None:
                    if col == 0:
                        plotter.add_mesh(to_polydata(V, F), style="wireframe",
                                         color="#333333", line_width=0.4, opacity=0.25)
                    else:
                        import pyvista as pv

                        Q, lines = arcs
                        plotter.add_mesh(pv.PolyData(1.001 * Q, lines=lines),
                                         color="#333333", line_width=0.4, opacity=0.25)
                if flipped_pieces is not None:
                    if col == 0:
                        plotter.add_mesh(to_polydata(V, F[flipped]), color="magenta")
                    else:
                        plotter.add_mesh(to_polydata(1.002 * P, flipped_pieces),
                                         color="magenta")
                panel = (f"{name} on the {'mesh' if col == 0 else 'sphere'}"
                         if bar is not None else
                         f"{'mesh' if col == 0 else 'sphere'}: {name}")
                plotter.add_text(panel, position="lower_left", font_size=10,
                                 color="black")
                plotter.camera_position = cameras[col]
                plotter.reset_camera()
                plotter.camera.zoom(1.15 if col == 0 else 1.25)
        plotter.subplot(0, 0)
        plotter.add_text(_figures(title, summary, seconds), position="upper_left",
                         font_size=11, color="black")
        image = plotter.screenshot(return_img=True)
    finally:
        plotter.close()
    write_image(path, image)
    return path


def _figures(title, summary, seconds):
    """The text of the picture: title, then the report's figures."""
    line = (f"{summary['flipped']} flipped faces   conformal mean "
            f"{summary['conformal']['mean']:.4g}   mean abs log area ratio "
            f"{summary['mean_abs_log_area_ratio']:.4g}")
    if seconds is not None:
        line += f"   {seconds:.2f} s"
    return line if not title else f"{title}\n{line}"
