"""OBJ files with texture coordinates: shared positions, per-corner (u, v).

Faces are written as ``f v/vt v/vt v/vt``: the positions stay one per original
vertex and only the (u, v) are duplicated across seams.  Distinct (u, v) pairs
are written once (exact float64 values, 17 significant digits, so they read
back bit for bit).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from spherical import errors
from spherical.mesh.io import atomic_output
from spherical.mesh.validate import check_arrays

__all__ = ["write_obj_with_uv", "read_obj_with_uv"]


def write_obj_with_uv(path, V, F, uv_corners, *, overwrite=True):
    """Write a mesh and per-corner (u, v) to an OBJ file (``v``, ``vt``, ``f v/vt``).

    Parameters
    ----------
    path : str or os.PathLike
        Output file (``.obj``).
    V : (n, 3) array_like of float
        Vertex positions (the uncut mesh).
    F : (m, 3) array_like of int
        Triangles.
    uv_corners : (m, 3, 2) array_like of float
        (u, v) of each face corner, e.g. :attr:`cutting.Atlas.uv`.
    overwrite : bool, default: True
        When False, an existing file is an error.

    Raises
    ------
    MeshError
        Bad mesh arrays, or ``uv_corners`` not of shape (m, 3, 2) or not
        finite.
    ValueError
        The suffix is not ``.obj``, or the file exists and ``overwrite`` is
        False.

    Examples
    --------
    >>> import tempfile, os, numpy as np, trimesh
    >>> from cutting import latlong_atlas
    >>> m = trimesh.creation.icosphere(1)
    >>> a = latlong_atlas(m.vertices, m.faces, m.vertices)
    >>> p = os.path.join(tempfile.mkdtemp(), "ico.obj")
    >>> write_obj_with_uv(p, m.vertices, m.faces, a.uv)
    >>> V, F, uv = read_obj_with_uv(p)
    >>> bool((uv == a.uv).all() and (F == m.faces).all())
    True
    """
    path = Path(os.fspath(path))
    if path.suffix.lower() != ".obj":
        raise ValueError(f"cannot write {path}: expected a .obj file name")
    if not overwrite and path.exists():
        raise ValueError(f"will not overwrite {path}: the file exists")
    V, F = check_arrays(V, F)
    uv = np.asarray(uv_corners, dtype=np.float64)
    if uv.shape != (len(F), 3, 2):
        raise errors.ArrayShapeError(
            f"uv_corners must have shape ({len(F)}, 3, 2), one (u, v) per face "
            f"corner, found {uv.shape}"
        )
    if not np.isfinite(uv).all():
        bad = np.flatnonzero(~np.isfinite(uv).all(axis=(1, 2)))
        raise errors.NonFiniteError(
            f"uv_corners has non-finite values in {len(bad)} faces, first at "
            f"face {int(bad[0])}",
            indices=bad[:5],
        )
    flat = uv.reshape(-1, 2)
    VT, vt_index = np.unique(flat, axis=0, return_inverse=True)
    vt_index = vt_index.reshape(len(F), 3)
    idx = np.empty((len(F), 6), dtype=np.int64)
    idx[:, 0::2] = F + 1
    idx[:, 1::2] = vt_index + 1
    with atomic_output(path) as tmp, open(tmp, "w") as fh:
        fh.write("# written by the spherical toolkit (cutting.write_obj_with_uv)\n")
        np.savetxt(fh, V, fmt="v %.17g %.17g %.17g")
        np.savetxt(fh, VT, fmt="vt %.17g %.17g")
        np.savetxt(fh, idx, fmt="f %d/%d %d/%d %d/%d")


def read_obj_with_uv(path):
    """Read a triangle OBJ with texture coordinates, keeping the file's indices.

    Parameters
    ----------
    path : str or os.PathLike
        An OBJ file whose faces are triangles ``f v/vt ...`` (``v/vt/vn`` is
        accepted; the normal index is ignored).

    Returns
    -------
    V : (n, 3) numpy float64 array
        Positions in file order.
    F : (m, 3) numpy int64 array
        Position indices, 0-based.
    uv : (m, 3, 2) numpy float64 array
        (u, v) of each face corner.

    Raises
    ------
    MeshReadError
        Missing file, a face that is not a triangle or has no texture index,
        or an index past the ``v`` / ``vt`` lists.
    """
    path = Path(os.fspath(path))
    if not path.exists():
        raise errors.MeshReadError(f"cannot read {path}: no such file")
    verts, tex, fv, ft = [], [], [], []
    with open(path, "r", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            if line.startswith("v "):
                verts.append([float(x) for x in line.split()[1:4]])
            elif line.startswith("vt "):
                tex.append([float(x) for x in line.split()[1:3]])
            elif line.startswith("f "):
                parts = line.split()[1:]
                if len(parts) != 3:
                    raise errors.MeshReadError(
                        f"cannot read {path}: line {lineno} has a face with "
                        f"{len(parts)} corners, expected a triangle"
                    )
                try:
                    pv = [p.split("/") for p in parts]
                    fv.append([int(p[0]) for p in pv])
                    ft.append([int(p[1]) for p in pv])
                except (ValueError, IndexError) as exc:
                    raise errors.MeshReadError(
                        f"cannot read {path}: line {lineno} is not a face with "
                        f"texture indices ({line.strip()[:60]!r})"
                    ) from exc
    V = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    T = np.asarray(tex, dtype=np.float64).reshape(-1, 2)
    Fv = np.asarray(fv, dtype=np.int64).reshape(-1, 3)
    Ft = np.asarray(ft, dtype=np.int64).reshape(-1, 3)
    Fv = np.where(Fv > 0, Fv - 1, len(V) + Fv)
    Ft = np.where(Ft > 0, Ft - 1, len(T) + Ft)
    if Fv.size and (Fv.min() < 0 or Fv.max() >= len(V) or Ft.min() < 0
                    or Ft.max() >= len(T)):
        raise errors.MeshReadError(
            f"cannot read {path}: a face index is past the v or vt list "
            f"({len(V)} positions, {len(T)} texture coordinates)"
        )
    return V, Fv, T[Ft]
