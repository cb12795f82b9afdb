"""Pictures: both distortion panels of the map picture (read from the PNG's
pixels), the uv picture coloured with its seams, the sphere drawn as a sphere,
readable log ticks, and no VTK warning on a headless machine."""

import doctest
import os
import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

import spherical
from spherical.maps.picture import ANGLE_CMAP, AREA_CMAP, PANELS, render_map
from spherical.mesh import render as render_module
from spherical.mesh.render import (
    angle_range,
    log_annotations,
    log_ticks,
    principal_axes,
    ratio_labels,
    ratio_range,
)
from spherical.sphere import subdivide as subdivide_module
from spherical.sphere.subdivide import (
    arcs_on_sphere,
    subdivide_on_sphere,
    subdivisions_for,
)


def _chroma(X):
    X = np.asarray(X, dtype=np.float64)
    return (X / np.maximum(X.sum(axis=-1, keepdims=True), 1.0))[..., :2]


def _shares(pixels, cmaps=(ANGLE_CMAP, AREA_CMAP)):
    """For the coloured pixels (grey and white left out), the share nearest
    in chromaticity (which shading does not change) to each colour map, and
    the pixels."""
    from matplotlib import colormaps

    P = pixels.reshape(-1, 3)[::3].astype(np.float64)  # every third is plenty
    P = P[P.max(axis=1) - P.min(axis=1) > 40]
    dist = []
    for name in cmaps:
        lut = colormaps[name](np.linspace(0, 1, 256))[:, :3] * 255
        lut = lut[lut.max(axis=1) - lut.min(axis=1) > 40]
        dist.append(np.min(np.linalg.norm(_chroma(P)[:, None] - _chroma(lut)[None],
                                          axis=2), axis=1))
    nearest = np.argmin(dist, axis=0)
    return [float(np.mean(nearest == i)) for i in range(len(cmaps))], P


@pytest.fixture(scope="module")
def blob_map():
    return spherical.parameterize(spherical.bundled_mesh(), method="kernel")


def test_map_picture_has_an_angle_and_an_area_panel(tmp_path, blob_map):
    r = blob_map
    path = render_map(r.V, r.F, r.S, tmp_path / "m.png", title="blob: kernel",
                      seconds=r.seconds)
    img = np.asarray(Image.open(path).convert("RGB"))
    h, w, _ = img.shape
    assert (w, h) == (1200, 1000)
    assert set(PANELS.values()) == {"angle distortion on the mesh",
                                    "angle distortion on the sphere",
                                    "area distortion on the mesh",
                                    "area distortion on the sphere"}
    # the mesh panels (left half, clear of the colour bars): the top one is
    # coloured with the angle map, the bottom one with the diverging area map
    (angle_top, area_top), P_top = _shares(img[h // 10: h // 2 - h // 10, : w // 2])
    (angle_bottom, area_bottom), P = _shares(img[h // 2 + h // 10: h - h // 10, : w // 2])
    assert len(P_top) > 7000 and len(P) > 7000
    assert angle_top > 0.9 and area_bottom > 0.9
    # the area panel shows both ways: faces larger (red) and smaller (blue)
    red = np.mean((P[:, 0] > P[:, 1] + 40) & (P[:, 0] > P[:, 2] + 20))
    blue = np.mean(P[:, 2] > P[:, 0] + 40)
    assert red > 0.05 and blue > 0.05
    # and so does the sphere: its panels are coloured too
    assert len(_shares(img[h // 10: h // 2 - h // 10, w // 2: w - w // 6])[1]) > 7000


def test_scalars_picture_is_one_row(tmp_path, blob_map):
    r = blob_map
    d = spherical.distortion(r.V, r.F, r.S)
    path = render_map(r.V, r.F, r.S, tmp_path / "s.png", scalars=d.log_area_ratio,
                      label="log area ratio", clim=(-1, 1))
    assert Image.open(path).size == (1200, 600)


def test_no_vtk_warning_on_a_headless_machine(tmp_path):
    env = {k: v for k, v in os.environ.items()
           if k not in ("DISPLAY", "WAYLAND_DISPLAY", "VTK_DEFAULT_OPENGL_WINDOW")}
    proc = subprocess.run([sys.executable, "-m", "spherical.cli", "map", "-q",
                           "--picture", "p.png"], cwd=tmp_path, env=env,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert (tmp_path / "p.png").stat().st_size > 10000
    assert "X server" not in proc.stderr and "WARN" not in proc.stderr, proc.stderr
    assert proc.stderr == ""


def test_uv_picture_shows_the_chart_coloured_with_its_seam(tmp_path, blob_map):
    from cutting import latlong_atlas
    from cutting.picture import UV_PANELS, uv_picture

    r = blob_map
    atlas = latlong_atlas(r.V, r.F, r.S)
    path = uv_picture(atlas, tmp_path / "uv.png", size=300, title="blob")
    img = np.asarray(Image.open(path).convert("RGB"))
    assert img.shape[:2] == (300, 900) and len(UV_PANELS) == 2
    (angle, _), P = _shares(img[40:260, 60:390])
    (_, area), Q = _shares(img[40:260, 510:840])
    assert angle > 0.9 and area > 0.9 and len(P) > 3000 and len(Q) > 3000
    # the seam (the chart's boundary) is drawn in black
    assert np.count_nonzero(img.max(axis=2) < 40) > 200


def test_subdivided_faces_lie_on_the_sphere_and_keep_their_winding():
    S, F = spherical.icosphere(1)
    for k in (1, 3, np.arange(len(F)) % 4 + 1):
        P, T, parent = subdivide_on_sphere(S, F, k)
        assert np.allclose(np.linalg.norm(P, axis=1), 1.0)
        ks = np.broadcast_to(k, (len(F),))
        assert len(T) == int((ks ** 2).sum())
        assert np.array_equal(np.bincount(parent, minlength=len(F)), ks ** 2)
        a, b, c = P[T[:, 0]], P[T[:, 1]], P[T[:, 2]]
        assert (np.einsum("ij,ij->i", a, np.cross(b, c)) > 0).all()
        # the pieces of a face stay near it (inside its spherical triangle)
        centre = spherical.icosphere(1)[0][F].mean(axis=1)
        centre /= np.linalg.norm(centre, axis=1, keepdims=True)
        assert (np.einsum("ij,ij->i", (a + b + c) / 3, centre[parent]) > 0.9).all()
    with pytest.raises(ValueError, match="at least 1"):
        subdivide_on_sphere(S, F, 0)


def test_long_chords_get_more_subdivisions_and_arcs_follow_the_sphere():
    S = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1], [0.99, 0.1, 0.1]])
    S /= np.linalg.norm(S, axis=1, keepdims=True)
    F = np.array([[0, 1, 2], [0, 3, 1]])
    k = subdivisions_for(S, F, degrees=3.0)
    assert k[0] == 30 and 1 <= k[1] <= 30
    assert subdivisions_for(S, F, max_triangles=200).max() ** 2 * 2 <= 200
    P, lines = arcs_on_sphere(S, [[0, 1]], degrees=10)
    assert lines[0] == 10 and np.allclose(np.linalg.norm(P, axis=1), 1.0)


def test_log_ticks_are_readable():
    assert ratio_labels(log_ticks(1.0, 1.01)) == ["1", "1.002", "1.004", "1.006",
                                                  "1.008", "1.01"]
    for lo, hi in [(1, 1.003), (1, 1.5), (1, 4), (1, 60), (1, 1e5), (1, 1e12)]:
        ticks = log_ticks(lo, hi)
        labels = ratio_labels(ticks)
        assert 2 <= len(ticks) <= 7 and len(set(labels)) == len(labels)
        assert all(lo <= t <= hi * (1 + 1e-9) for t in ticks)
    bar = log_annotations(0.01, 100.0, symmetric=True)
    assert "1" in bar.values() and "0.1" in bar.values() and "10" in bar.values()
    assert all(abs(k) < 2 for k in bar)  # none at the very ends of the bar


def test_colour_ranges_of_both_pictures():
    # the map picture and the uv picture share these: angle distortion from 1
    # to its 99th percentile, area ratio symmetric about 1 at the 98th
    # percentile of |log|, collapsed faces (nan, inf) ignored
    K = np.concatenate([np.linspace(1.0, 3.0, 1001), [np.inf, np.nan]])
    lo, hi = angle_range(K)
    assert lo == 1.0 and hi == pytest.approx(np.percentile(K[:1001], 99))
    assert angle_range(np.ones(10))[1] > 1.0  # a bar that is not empty
    L = np.concatenate([np.linspace(-2.0, 1.0, 1001), [np.nan, -np.inf]])
    lo, hi = ratio_range(L)
    assert lo * hi == pytest.approx(1.0)
    assert np.log10(hi) == pytest.approx(np.percentile(np.abs(L[:1001]), 98))
    assert ratio_range(np.zeros(5))[1] == pytest.approx(1.02)


def test_principal_axes_are_reproducible():
    rng = np.random.default_rng(1)
    P = rng.normal(size=(400, 3)) * [0.3, 4.0, 1.0]
    c, axes = principal_axes(P)
    c2, axes2 = principal_axes(P[::-1] * 1.0)
    assert np.allclose(axes, axes2)
    assert abs(axes[0][1]) > 0.99 and axes[1][2] > 0.9  # y longest, z next, up
    assert np.allclose(axes @ axes.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(axes) > 0


@pytest.mark.parametrize("module", [render_module, subdivide_module])
def test_doctests(module):
    assert doctest.testmod(module).failed == 0
