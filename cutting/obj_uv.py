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
from spherical.mesh.validate import check_arrays, check_values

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
    uv = check_values(uv_corners, (len(F), 3, 2), name="uv_corners", what="face")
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
    if path.is_dir():
        raise errors.MeshReadError(f"cannot read {path}: it is a folder, not a file")
    verts, tex, fv, ft = [], [], [], []
    with open(path, "rb") as fh:
        for lineno, raw in enumerate(fh, 1):
            words = raw.split(b"#", 1)[0].split()
            if not words or words[0] not in (b"v", b"vt", b"f"):
                continue
            key, rest = words[0], words[1:]
            if key in (b"v", b"vt"):
                k = 3 if key == b"v" else 2
                if len(rest) < k:
                    raise errors.MeshReadError(
                        f"cannot read {path}: line {lineno} has a {key.decode()} "
                        f"with {len(rest)} values, expected {k}")
                try:
                    (verts if key == b"v" else tex).append(
                        [float(x) for x in rest[:k]])
                except ValueError:
                    raise errors.MeshReadError(
                        f"cannot read {path}: line {lineno} holds a value that is "
                        f"not a number ({raw.strip()[:60]!r})") from None
                continue
            if len(rest) != 3:
                raise errors.MeshReadError(
                    f"cannot read {path}: line {lineno} has a face with "
                    f"{len(rest)} corners, expected a triangle"
                )
            try:
                pv = [p.split(b"/") for p in rest]
                corner = [(_obj_index(p[0], len(verts)), _obj_index(p[1], len(tex)))
                          for p in pv]
            except (ValueError, IndexError):
                raise errors.MeshReadError(
                    f"cannot read {path}: line {lineno} is not a face with "
                    f"texture indices v/vt, counted from 1 "
                    f"({raw.strip()[:60]!r})") from None
            fv.append([c[0] for c in corner])
            ft.append([c[1] for c in corner])
    V = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    T = np.asarray(tex, dtype=np.float64).reshape(-1, 2)
    try:
        Fv = np.asarray(fv, dtype=np.int64).reshape(-1, 3)
        Ft = np.asarray(ft, dtype=np.int64).reshape(-1, 3)
    except OverflowError:  # an index beyond int64: past any list
        Fv = Ft = None
    # indices are >= 0 (_obj_index): only the end of the lists can be passed
    if Fv is None or (Fv.size and (Fv.max() >= len(V) or Ft.max() >= len(T))):
        raise errors.MeshReadError(
            f"cannot read {path}: a face index is past the v or vt list "
            f"({len(V)} positions, {len(T)} texture coordinates)"
        )
    return V, Fv, T[Ft]


def _obj_index(token, n_before):
    """A 0-based index from an OBJ index token (1-based, negative: counted
    back from the last of the ``n_before`` items read); ValueError if it is
    not one."""
    if not token or not (token.isdigit() or (token[:1] == b"-" and token[1:].isdigit())):
        raise ValueError(token)
    i = int(token)
    if i == 0 or n_before + i < 0 <= -i:
        raise ValueError(token)
    return i - 1 if i > 0 else n_before + i
