"""Texture transfer through an atlas: look an image up at (u, v), export GLB."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from spherical import errors
from spherical.mesh.io import atomic_output
from spherical.mesh.validate import check_values

from .atlas import Atlas

__all__ = ["checkerboard", "sample_image", "corner_colors", "write_glb", "check_image"]


def checkerboard(size=512, squares=16, *, colors=((235, 235, 235), (40, 90, 200))):
    """A square RGB checkerboard image.

    Parameters
    ----------
    size : int, default: 512
        Width and height in pixels.
    squares : int, default: 16
        Squares per side.
    colors : pair of RGB triples, default: light grey and blue

    Returns
    -------
    image : (size, size, 3) numpy uint8 array
        Row 0 is the top of the image (``v = 1``).
    """
    i = (np.arange(size) * squares) // size
    mask = (i[:, None] + i[None, :]) % 2 == 1
    img = np.empty((size, size, 3), dtype=np.uint8)
    img[~mask] = colors[0]
    img[mask] = colors[1]
    return img


def sample_image(image, uv, *, mode="bilinear"):
    """Colours of an image at texture coordinates.

    Parameters
    ----------
    image : (h, w) or (h, w, c) array_like
        The texture; row 0 is the top (``v = 1``), column 0 the left
        (``u = 0``), as images are stored.
    uv : (..., 2) array_like of float
        Texture coordinates, in ``[0, 1]^2`` (values outside are clamped to
        the border).
    mode : {"bilinear", "nearest"}, default: "bilinear"
        ``"nearest"``: the texel whose centre is nearest; ``"bilinear"``: the
        average of the four nearest texels weighted by distance.

    Returns
    -------
    colors : (..., c) numpy float64 array
        In the units of ``image`` (e.g. 0..255 for uint8).

    Raises
    ------
    MeshError
        Unknown ``mode``, ``image`` that is not a non-empty (h, w) or (h, w, c)
        array of numbers, or ``uv`` that is not finite numbers with a last
        axis of length 2.

    Notes
    -----
    The texel of ``(u, v)`` is at ``(i, j) = (u w, v h)`` measured from the
    bottom-left corner, fractional in general; texel centres sit at half
    integers.
    """
    img = check_image(image)
    if img.ndim == 2:
        img = img[:, :, None]
    uv = check_values(uv, (..., 2), name="uv")
    h, w = img.shape[:2]
    x = np.clip(uv[..., 0], 0.0, 1.0) * w - 0.5
    y = (1.0 - np.clip(uv[..., 1], 0.0, 1.0)) * h - 0.5
    data = img.astype(np.float64)
    if mode == "nearest":
        c = np.clip(np.rint(x).astype(np.int64), 0, w - 1)
        r = np.clip(np.rint(y).astype(np.int64), 0, h - 1)
        return data[r, c]
    if mode != "bilinear":
        raise errors.MeshError(
            f"unknown sampling mode {mode!r}; use 'bilinear' or 'nearest'"
        )
    x0 = np.floor(x)
    y0 = np.floor(y)
    fx = (x - x0)[..., None]
    fy = (y - y0)[..., None]
    c0 = np.clip(x0.astype(np.int64), 0, w - 1)
    c1 = np.clip(x0.astype(np.int64) + 1, 0, w - 1)
    r0 = np.clip(y0.astype(np.int64), 0, h - 1)
    r1 = np.clip(y0.astype(np.int64) + 1, 0, h - 1)
    top = data[r0, c0] * (1 - fx) + data[r0, c1] * fx
    bot = data[r1, c0] * (1 - fx) + data[r1, c1] * fx
    return top * (1 - fy) + bot * fy


def check_image(image, *, name="image"):
    """``image`` as an array, or a MeshError saying why it is not a picture.

    Parameters
    ----------
    image : (h, w) or (h, w, c) array_like of numbers
        ``c`` is 1 to 4 channels; ``h`` and ``w`` at least 1.

    Returns
    -------
    numpy array
        The image (not copied when it already is an array).

    Raises
    ------
    ArrayShapeError
        Not numbers, not 2 or 3 dimensions, empty, or more than 4 channels.
    NonFiniteError
        NaN or infinite values.
    """
    img = np.asarray(image)
    if img.dtype.kind not in "fiub":
        raise errors.ArrayShapeError(
            f"{name} must hold numbers (e.g. uint8), found dtype {img.dtype}")
    if img.ndim not in (2, 3) or 0 in img.shape or (
            img.ndim == 3 and img.shape[2] > 4):
        raise errors.ArrayShapeError(
            f"{name} must have shape (h, w) or (h, w, c) with 1 to 4 channels "
            f"and at least one pixel, found {img.shape}")
    if img.dtype.kind == "f" and not np.isfinite(img).all():
        raise errors.NonFiniteError(f"{name} has NaN or infinite values")
    return img


def corner_colors(atlas, image, *, mode="bilinear"):
    """Paint an image on a mesh through its atlas: one colour per face corner.

    Parameters
    ----------
    atlas : Atlas
        From :func:`cutting.latlong_atlas` or :func:`cutting.disk_atlas`.
    image : (h, w, c) array_like
        The texture (e.g. :func:`checkerboard`, an equirectangular world map
        for a ``latlong`` atlas).
    mode : {"bilinear", "nearest"}, default: "bilinear"

    Returns
    -------
    colors : (m, 3, c) numpy float64 array
        Colour at each corner's (u, v).  Per-vertex colours of the cut mesh
        are ``sample_image(image, atlas.UV_cut)``.
    """
    if not isinstance(atlas, Atlas):
        raise errors.MeshError(
            f"corner_colors needs an Atlas, got {type(atlas).__name__}"
        )
    return sample_image(image, atlas.uv, mode=mode)


def write_glb(path, atlas, image, *, overwrite=True):
    """Write the cut mesh of an atlas with a texture image as binary glTF.

    Parameters
    ----------
    path : str or os.PathLike
        Output ``.glb`` file.
    atlas : Atlas
        The vertex-duplicated mesh (``V_cut``, ``F_cut``, ``UV_cut``) is
        written, since glTF stores one (u, v) per vertex.
    image : (h, w, 3) or (h, w, 4) array_like of uint8
        The texture.
    overwrite : bool, default: True

    Raises
    ------
    ValueError
        The suffix is not ``.glb`` or the file exists and ``overwrite`` is
        False.
    MeshError
        ``atlas`` is not an :class:`Atlas`, or ``image`` not a picture
        (:func:`check_image`) with 3 or 4 channels.
    """
    import trimesh
    from PIL import Image

    path = Path(os.fspath(path))
    if path.suffix.lower() != ".glb":
        raise ValueError(f"cannot write {path}: expected a .glb file name")
    if not overwrite and path.exists():
        raise ValueError(f"will not overwrite {path}: the file exists")
    if not isinstance(atlas, Atlas):
        raise errors.MeshError(f"write_glb needs an Atlas, got {type(atlas).__name__}")
    image = check_image(image)
    if image.ndim != 3 or image.shape[2] not in (3, 4):
        raise errors.ArrayShapeError(
            f"image must be (h, w, 3) RGB or (h, w, 4) RGBA, found {image.shape}")
    img = Image.fromarray(np.ascontiguousarray(np.asarray(image, dtype=np.uint8)))
    visual = trimesh.visual.TextureVisuals(uv=atlas.UV_cut, image=img)
    mesh = trimesh.Trimesh(
        atlas.V_cut, atlas.F_cut, visual=visual, process=False, validate=False
    )
    with atomic_output(path) as tmp:
        mesh.export(tmp, file_type="glb")
