"""Building blocks of the toolkit's pictures: a quiet off-screen plotter, a
camera that frames a shape by its principal axes, readable ticks for
log-scaled colour bars.

Every picture of the toolkit (``render_map``, the ``uv`` and ``remesh``
pictures, the morph GIF, the examples and the notebook) is drawn with
pyvista off screen.  On a machine without a display VTK's default render
window first tries the X server, prints a coloured ``bad X server
connection`` warning and then falls back to EGL or OSMesa; :func:`headless`
makes that first probe with VTK's logger muted, once per process, so nothing
is printed (the fallback itself is VTK's own: nothing is forced).  pyvista and
VTK are imported on first use, never when this module is.
"""

from __future__ import annotations

import os
import sys

import numpy as np

__all__ = ["headless", "offscreen_plotter", "principal_axes", "principal_camera",
           "log_ticks", "ratio_labels", "log_annotations", "add_log_scalars",
           "angle_range", "ratio_range"]

_PROBED = False


def headless():
    """Let VTK find its off-screen render window without a warning.

    On Linux without ``DISPLAY`` or ``WAYLAND_DISPLAY`` (and without a
    ``VTK_DEFAULT_OPENGL_WINDOW`` chosen by the user), make VTK's first
    render window with the logger's standard-error output muted: VTK probes
    the X server once per process, warns ``bad X server connection`` and
    falls back to EGL or OSMesa; later windows take the fallback silently.
    Elsewhere, or when called again, does nothing.

    Returns
    -------
    bool
        True when the probe was made by this call.
    """
    global _PROBED
    if _PROBED:
        return False
    _PROBED = True
    if (not sys.platform.startswith("linux") or os.environ.get("DISPLAY")
            or os.environ.get("WAYLAND_DISPLAY")
            or os.environ.get("VTK_DEFAULT_OPENGL_WINDOW")):
        return False
    import vtkmodules.vtkRenderingOpenGL2  # noqa: F401 (registers the windows)
    from vtkmodules.vtkCommonCore import vtkLogger
    from vtkmodules.vtkRenderingCore import vtkRenderWindow

    before = vtkLogger.GetCurrentVerbosityCutoff()
    vtkLogger.SetStderrVerbosity(vtkLogger.VERBOSITY_ERROR)
    try:
        vtkRenderWindow()  # the probe: X, then EGL / OSMesa
    finally:
        vtkLogger.SetStderrVerbosity(before)
    return True


def offscreen_plotter(**kwargs):
    """A ``pyvista.Plotter(off_screen=True)`` on a white background, quiet on
    a headless machine (:func:`headless`).

    Parameters
    ----------
    **kwargs
        Passed to ``pyvista.Plotter`` (``shape``, ``window_size``, ...).

    Returns
    -------
    pyvista.Plotter
    """
    headless()
    import pyvista as pv

    kwargs.setdefault("border", False)
    plotter = pv.Plotter(off_screen=True, **kwargs)
    plotter.set_background("white")
    return plotter


def principal_axes(points):
    """The centroid and the principal axes of a point set, signs fixed.

    Parameters
    ----------
    points : (n, 3) array_like of float

    Returns
    -------
    centre : (3,) numpy float64 array
    axes : (3, 3) numpy float64 array
        Rows: the axes of largest, middle and smallest extent, a
        right-handed frame.  Signs are made reproducible: the second axis
        points up as far as the data's own ``y`` (else ``z``) axis allows,
        the first towards ``+x`` (else ``+z``).
    """
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    centre = P.mean(axis=0)
    X = P - centre
    _, vecs = np.linalg.eigh(X.T @ X)
    e1, e2 = vecs[:, 2].copy(), vecs[:, 1].copy()
    up = 1 if abs(e2[1]) > 1e-6 else 2
    if e2[up] < 0:
        e2 = -e2
    right = 0 if abs(e1[0]) > 1e-6 else 2
    if e1[right] < 0:
        e1 = -e1
    return centre, np.stack([e1, e2, np.cross(e1, e2)])


def principal_camera(points, *, azimuth=25.0, elevation=20.0, distance=None):
    """A camera that frames a shape by its principal axes.

    The shape's longest axis runs across the picture and its second axis up
    it; the camera looks along the third (the axis of least extent, so the
    picture shows the largest silhouette), turned by ``azimuth`` about the
    up axis and raised by ``elevation`` for depth.

    Parameters
    ----------
    points : (n, 3) array_like of float
    azimuth, elevation : float, default: 25, 20
        Degrees.
    distance : float, optional
        From the centroid (default: three times the largest extent; call
        ``plotter.reset_camera()`` afterwards to fit the view).

    Returns
    -------
    list
        ``[position, focal point, view up]``, for ``plotter.camera_position``.

    Examples
    --------
    >>> import numpy as np
    >>> P = np.random.default_rng(0).normal(size=(500, 3)) * [1, 5, 0.2]
    >>> pos, focal, up = principal_camera(P, azimuth=0, elevation=0)
    >>> bool(abs(up[0]) > 0.99), bool(abs(np.asarray(pos)[2]) > 10)  # x up, seen along z
    (True, True)
    """
    centre, (e1, e2, e3) = principal_axes(points)
    a, b = np.radians(azimuth), np.radians(elevation)
    view = np.cos(b) * (np.cos(a) * e3 + np.sin(a) * e1) + np.sin(b) * e2
    up = e2 - (e2 @ view) * view
    up /= np.linalg.norm(up)
    P = np.asarray(points, dtype=np.float64).reshape(-1, 3)
    if distance is None:
        distance = 3.0 * float(np.ptp(P, axis=0).max() or 1.0)
    return [tuple(centre + distance * view), tuple(centre), tuple(up)]


# the mantissas of the ticks of a wide log range, finest first
_LADDERS = ((1.0, 1.5, 2.0, 3.0, 5.0, 7.0), (1.0, 2.0, 5.0), (1.0, 3.0), (1.0,))


def log_ticks(lo, hi, *, most=7):
    """Readable tick values for a colour bar drawn on a log scale.

    Parameters
    ----------
    lo, hi : float
        The range, ``0 < lo < hi``.
    most : int, default: 7
        At most this many ticks.

    Returns
    -------
    list of float
        Values in ``[lo, hi]``, increasing: over a wide range the multiples
        1, 1.5, 2, 3, 5, 7 (or 1, 2, 5; 1, 3; 1) of the decades, over a narrow
        one (``hi / lo < 3``) evenly stepped values (1.01, 1.02, ...), which
        are evenly spaced on the log scale too.

    Examples
    --------
    >>> log_ticks(1.0, 1.05)
    [1.0, 1.01, 1.02, 1.03, 1.04, 1.05]
    >>> log_ticks(1.0, 300.0)
    [1.0, 3.0, 10.0, 30.0, 100.0, 300.0]
    """
    lo, hi = float(lo), float(hi)
    if not (0 < lo < hi):
        return [lo] if lo > 0 else []
    if hi / lo < 3.0:  # narrow: linear steps are log steps too
        raw = (hi - lo) / (most - 1)
        p = 10.0 ** np.floor(np.log10(raw))
        step = min((m * p for m in (1, 2, 2.5, 5, 10) if m * p >= raw * (1 - 1e-9)),
                   default=10 * p)
        start = np.ceil(lo / step - 1e-9) * step
        ticks = np.arange(start, hi + 1e-9 * step, step)
        digits = max(0, -int(np.floor(np.log10(step))) + 1)
        return [float(round(t, digits)) for t in ticks]
    k0, k1 = int(np.floor(np.log10(lo))), int(np.ceil(np.log10(hi)))
    for ladder in _LADDERS:
        ticks = [m * 10.0 ** k for k in range(k0, k1 + 1) for m in ladder
                 if lo * (1 - 1e-9) <= m * 10.0 ** k <= hi * (1 + 1e-9)]
        if len(ticks) <= most:
            return ticks
    step = int(np.ceil(len(ticks) / most))
    return ticks[::step]


def ratio_labels(values):
    """Tick labels for ratios: the fewest digits that keep them apart and
    within 0.1% of their values.

    Parameters
    ----------
    values : sequence of float

    Returns
    -------
    list of str

    Examples
    --------
    >>> ratio_labels([1.0, 1.0005, 1.001])
    ['1', '1.0005', '1.001']
    >>> ratio_labels([0.5, 1 / 1.5, 1.0, 1.5, 100.0])
    ['0.5', '0.667', '1', '1.5', '100']
    """
    values = [float(v) for v in values]

    def label(v, digits):
        # whole numbers up to a million keep their digits ("100", not "1e+02")
        if 1 <= abs(v) < 1e6:
            digits = max(digits, len(str(int(abs(v)))))
        return f"{v:.{digits}g}"

    for digits in range(1, 10):
        labels = [label(v, digits) for v in values]
        if len(set(labels)) == len(labels) and all(
                abs(float(t) - v) <= 1e-3 * abs(v) for t, v in zip(labels, values)):
            return labels
    return [f"{v:.9g}" for v in values]


def angle_range(K):
    """The colour range of a conformal distortion: 1 to its 99th percentile.

    Parameters
    ----------
    K : array_like of float
        Per-face conformal distortion (at least 1; non-finite values, as on
        collapsed faces, are ignored).

    Returns
    -------
    (lo, hi) : tuple of float
        ``(1, p99)``, with ``hi`` a little above 1 when every face keeps
        its angles.
    """
    K = np.asarray(K, dtype=np.float64)
    finite = K[np.isfinite(K)]
    hi = float(np.percentile(finite, 99)) if len(finite) else 1.0
    return 1.0, max(hi, 1.0 + 1e-3)


def ratio_range(log10_ratio):
    """The colour range of a ratio that goes both ways (an area ratio).

    Parameters
    ----------
    log10_ratio : array_like of float
        Per-face ``log10`` of the ratio (non-finite values are ignored).

    Returns
    -------
    (lo, hi) : tuple of float
        ``(1 / t, t)`` with ``log10 t`` the 98th percentile of ``|log10
        ratio|``, ``t`` at least 1.02.
    """
    L = np.abs(np.asarray(log10_ratio, dtype=np.float64))
    finite = L[np.isfinite(L)]
    top = max(float(np.percentile(finite, 98)) if len(finite) else 0.0, np.log10(1.02))
    return 10.0 ** -top, 10.0 ** top


def log_annotations(lo, hi, *, symmetric=False):
    """The ticks of a log colour bar as pyvista annotations.

    Parameters
    ----------
    lo, hi : float
        The range of the ratio shown, ``0 < lo < hi``.
    symmetric : bool, default: False
        Ticks mirrored about 1 (``t`` and ``1 / t``), for a ratio that goes
        both ways (an area ratio).

    Returns
    -------
    dict of float -> str
        ``log10(tick) -> label``, for ``add_mesh(annotations=...)`` on
        scalars that are ``log10`` of the ratio.  Ticks too close to an end
        of the bar are left out (their labels would run into its border).
    """
    if symmetric:
        up = log_ticks(1.0, max(hi, 1.0 / lo), most=4)
        ticks = sorted({1.0 / t for t in up} | set(up))
    else:
        ticks = log_ticks(lo, hi, most=5)
    a, b = np.log10(lo), np.log10(hi)
    span = (b - a) or 1.0
    ticks = [t for t in ticks if t == 1.0 or min(np.log10(t) - a, b - np.log10(t))
             > 0.06 * span]
    return dict(zip(np.log10(ticks).tolist(), ratio_labels(ticks)))


def add_log_scalars(plotter, mesh, values, name, clim, cmap, *, bar=None,
                    lighting=True):
    """Draw ``mesh`` coloured by per-cell ``log10`` ratios on a log colour bar.

    Parameters
    ----------
    plotter : pyvista.Plotter
        Drawn into its current subplot.
    mesh : pyvista.PolyData
        Gets the cell array ``name``.
    values : (cells,) array_like of float
        ``log10`` of the ratio per cell (NaN: drawn grey).
    name : str
        The quantity ("angle distortion").
    clim : (float, float)
        The range of the *ratio* (not its log).
    cmap : str
    bar : dict, optional
        :func:`log_annotations`: draw a vertical colour bar at the right of
        the subplot with these ticks (default: no bar).
    lighting : bool, default: True
        Shade the surface (off for a flat chart: its colours exact).
    """
    mesh.cell_data[name] = np.asarray(values, dtype=np.float64)
    kw = {}
    if bar is not None:
        kw["scalar_bar_args"] = {
            "title": f"{name}\n(ratio, log scale)", "color": "black", "n_labels": 0,
            "vertical": True, "position_x": 0.86, "position_y": 0.12,
            "width": 0.07, "height": 0.72, "title_font_size": 14,
            "label_font_size": 13,
        }
        kw["annotations"] = bar
    plotter.add_mesh(mesh, scalars=name, cmap=cmap,
                     clim=(float(np.log10(clim[0])), float(np.log10(clim[1]))),
                     nan_color="#888888", show_scalar_bar=bar is not None,
                     lighting=lighting, **kw)
