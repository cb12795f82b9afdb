"""Reading and writing meshes and spherical maps.

Meshes are read through trimesh with ``process=False`` so that the vertex order
and the faces are exactly those of the file (no merging, no re-ordering, OBJ
texture coordinates do not split vertices).  Every error of the loader is
turned into a :class:`~spherical.mesh.errors.MeshReadError` naming the file.
"""

from __future__ import annotations

import os
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import formats
from .errors import MeshReadError

__all__ = ["read_mesh", "write_mesh", "read_map", "bundled_mesh", "jsonable",
           "atomic_output", "MESH_SUFFIXES", "WRITE_SUFFIXES"]

MESH_SUFFIXES = (".obj", ".ply", ".off", ".stl", ".glb", ".gltf")
_OWN_SUFFIXES = MESH_SUFFIXES
# the formats read through nibabel, pyvista and meshio (spherical.mesh.formats)
MESH_SUFFIXES += formats.READ_SUFFIXES

#: The suffixes :func:`write_mesh` writes.
WRITE_SUFFIXES = (".ply", ".obj", ".npz")
_OWN_WRITE = WRITE_SUFFIXES
WRITE_SUFFIXES += formats.WRITE_SUFFIXES


@contextmanager
def atomic_output(path):
    """Write a file under a temporary name and give it its name when complete.

    The context yields ``path`` with ``.part`` appended, in the same folder
    (so the final rename stays on one file system).  When the block ends
    normally the temporary file is renamed onto ``path`` (:func:`os.replace`,
    atomic on POSIX and Windows), so ``path`` is never seen half written and
    an older file of that name stays whole until the new one is complete.
    When the block raises (any exception, ``KeyboardInterrupt`` included)
    the temporary file is removed and the exception propagates; an
    ``OSError`` is raised again naming ``path`` rather than the temporary
    file.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.

    Yields
    ------
    tmp : pathlib.Path
        Where to write: ``path`` with ``.part`` appended.  Writers that pick
        the format from the suffix must be told the format.

    Raises
    ------
    OSError
        The file could not be written or renamed (the message names ``path``).

    Examples
    --------
    >>> import pathlib, tempfile
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "notes.txt"
    >>> with atomic_output(out) as tmp:
    ...     _ = tmp.write_text("complete")
    >>> out.read_text(), tmp.exists()
    ('complete', False)
    """
    path = Path(os.fspath(path))
    tmp = path.with_name(path.name + ".part")
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException as exc:
        try:
            os.remove(tmp)
        except OSError:  # never created, or already gone
            pass
        if isinstance(exc, OSError) and exc.filename != os.fspath(path):
            if exc.errno is None:
                raise type(exc)(f"cannot write {path}: {exc}") from exc
            raise type(exc)(exc.errno, exc.strerror, os.fspath(path)) from exc
        raise


def _load_obj_positions(path):
    """Read ``v`` and ``f`` lines of an OBJ file, keeping position indices.

    trimesh's OBJ loader, even with ``process=False``, splits vertices where
    texture coordinates differ; this reader keeps the file's own vertex list.
    Polygons are fan-triangulated.
    """
    verts = []
    faces = []
    with open(path, "r", errors="replace") as fh:
        for lineno, line in enumerate(fh, 1):
            if line.startswith("v "):
                parts = line.split()
                if len(parts) < 4:
                    raise MeshReadError(
                        f"cannot read {path}: line {lineno} has a vertex with "
                        f"{len(parts) - 1} coordinates, expected 3"
                    )
                try:
                    verts.append([float(parts[1]), float(parts[2]), float(parts[3])])
                except ValueError as exc:
                    raise MeshReadError(
                        f"cannot read {path}: line {lineno} is not a vertex "
                        f"({line.strip()[:60]!r})"
                    ) from exc
            elif line.startswith("f "):
                parts = line.split()[1:]
                try:
                    idx = [int(p.split("/")[0]) for p in parts]
                except ValueError as exc:
                    raise MeshReadError(
                        f"cannot read {path}: line {lineno} is not a face "
                        f"({line.strip()[:60]!r})"
                    ) from exc
                if len(idx) < 3:
                    raise MeshReadError(
                        f"cannot read {path}: line {lineno} has a face with "
                        f"{len(idx)} vertices"
                    )
                # OBJ indices are 1-based; negative ones count from the end
                idx = [i - 1 if i > 0 else len(verts) + i for i in idx]
                for k in range(1, len(idx) - 1):
                    faces.append((idx[0], idx[k], idx[k + 1]))
    V = np.asarray(verts, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
    return V, F


def _merge_exact(V, F):
    """Merge bit-identical positions, keeping first-occurrence order.

    STL stores three corners per triangle and no vertex list; the only
    faithful vertex list is that of the distinct positions, in file order.
    """
    _, first, inverse = np.unique(V, axis=0, return_index=True, return_inverse=True)
    order = np.argsort(first)
    rank = np.empty_like(order)
    rank[order] = np.arange(len(order))
    return V[first[order]], rank[inverse.ravel()][F]


def read_mesh(path):
    """Read a triangle mesh from a file, keeping the file's vertex order.

    Parameters
    ----------
    path : str or os.PathLike
        An OBJ, PLY, OFF, STL, GLB or glTF file.  A scene (GLB) is flattened
        into one mesh; polygons are triangulated.  OBJ files are read by
        position index, so texture coordinates never split a vertex; STL
        files, which have no vertex list, get one vertex per distinct
        position, in file order.  GIfTI (``.gii``, ``.gii.gz``), FreeSurfer
        surfaces (by their magic number, whatever the name), VTK (``.vtk``,
        ``.vtp``, ``.vtu``) and, with meshio installed, its formats are read
        by :mod:`spherical.mesh.formats`.

    Returns
    -------
    V : (n, 3) numpy float64 array
        Vertex positions, in file order.
    F : (m, 3) numpy int64 array
        Triangles, 0-based.

    Raises
    ------
    MeshReadError
        The file is missing, empty, truncated, not a mesh, has no triangles,
        or has a face index past its vertex list.
    """
    path = Path(os.fspath(path))
    if not path.exists():
        raise MeshReadError(f"cannot read {path}: no such file")
    if path.is_dir():
        raise MeshReadError(f"cannot read {path}: it is a folder, not a mesh file")
    fmt = formats.input_format(path, builtin=_OWN_SUFFIXES)
    if fmt is not None:  # GIfTI, FreeSurfer, VTK, meshio: spherical.mesh.formats
        return formats.read_format(path, fmt)
    suffix = path.suffix.lower()
    if suffix not in MESH_SUFFIXES:
        raise MeshReadError(
            f"cannot read {path}: unknown mesh format {suffix!r}; use one of "
            + ", ".join(MESH_SUFFIXES)
        )
    if path.stat().st_size == 0:
        raise MeshReadError(f"cannot read {path}: the file is empty")
    if suffix == ".obj":
        try:
            V, F = _load_obj_positions(path)
        except MeshReadError:
            raise
        except (OSError, UnicodeDecodeError) as exc:
            raise MeshReadError(f"cannot read {path}: {exc}") from exc
    else:
        import trimesh

        try:
            loaded = trimesh.load(str(path), process=False, force="mesh")
        except Exception as exc:  # the loaders raise many kinds of exception
            raise MeshReadError(
                f"cannot read {path} as a triangle mesh: "
                f"{type(exc).__name__}: {exc}"
            ) from exc
        if not isinstance(loaded, trimesh.Trimesh):
            raise MeshReadError(
                f"cannot read {path}: it holds a {type(loaded).__name__}, "
                "not a triangle mesh"
            )
        V = np.asarray(loaded.vertices, dtype=np.float64)
        F = np.asarray(loaded.faces, dtype=np.int64)
        if suffix == ".stl" and len(V):
            V, F = _merge_exact(V, F)
    if len(V) == 0 or len(F) == 0:
        raise MeshReadError(
            f"cannot read {path} as a triangle mesh: it has {len(V)} vertices "
            f"and {len(F)} faces"
        )
    if F.min() < 0 or F.max() >= len(V):
        bad = np.flatnonzero(((F < 0) | (F >= len(V))).any(axis=1))
        raise MeshReadError(
            f"cannot read {path}: {len(bad)} faces refer to vertices past the "
            f"vertex list ({len(V)} vertices), first at face {int(bad[0])}; "
            "the file is truncated or corrupt"
        )
    return np.ascontiguousarray(V), np.ascontiguousarray(F)


def _write_ply(path, V, F):
    """Binary little-endian PLY with float64 coordinates and int32 faces."""
    V = np.ascontiguousarray(V, dtype="<f8")
    F = np.asarray(F)
    header = (
        "ply\nformat binary_little_endian 1.0\n"
        "comment written by the spherical toolkit\n"
        f"element vertex {len(V)}\n"
        "property double x\nproperty double y\nproperty double z\n"
        f"element face {len(F)}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    rec = np.empty(len(F), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rec["n"] = 3
    rec["i"] = F
    with open(path, "wb") as fh:
        fh.write(header.encode("ascii"))
        fh.write(V.tobytes())
        fh.write(rec.tobytes())


def _write_obj(path, V, F):
    with open(path, "w") as fh:
        fh.write("# written by the spherical toolkit\n")
        np.savetxt(fh, V, fmt="v %.17g %.17g %.17g")
        np.savetxt(fh, np.asarray(F) + 1, fmt="f %d %d %d")


def write_mesh(path, V, F, S=None, *, overwrite=True, format=None):
    """Write a mesh, or a spherical map, to PLY, OBJ, NPZ or another format.

    Parameters
    ----------
    path : str or os.PathLike
        Output file; the suffix picks the format: ``.ply`` (binary, float64
        coordinates), ``.obj`` (17 significant digits) or ``.npz`` (arrays
        ``V``, ``F`` and, when given, ``S``); also GIfTI (``.gii``,
        ``.gii.gz``), VTK (``.vtk``, ``.vtp``, ``.vtu``), FreeSurfer for a
        name ``lh.NAME`` / ``rh.NAME`` and, with meshio installed, its
        formats (:mod:`spherical.mesh.formats`).
    V : (n, 3) array_like of float
        Vertices.  For PLY and OBJ this is what is written as positions (pass
        the sphere ``S`` as ``V`` to write the map as a mesh).
    F : (m, 3) array_like of int
        Faces.
    S : (n, 3) array_like of float, optional
        A spherical map, stored in NPZ files only.
    overwrite : bool, default: True
        When False, an existing file is an error.
    format : {None, "gifti", "freesurfer", "vtk", "meshio"}, default: None
        Write this format whatever the name says (``"freesurfer"`` for a
        file not named ``lh.NAME`` / ``rh.NAME``).

    Raises
    ------
    ValueError
        Unknown suffix or format, or the file exists and ``overwrite`` is
        False.
    MissingDependencyError
        The format needs nibabel or meshio, which is not installed.
    """
    path = Path(os.fspath(path))
    suffix = path.suffix.lower()
    fmt = formats.output_format(path, format, builtin=_OWN_WRITE)
    if fmt is not None:  # GIfTI, FreeSurfer, VTK, meshio: spherical.mesh.formats
        if not overwrite and path.exists():
            raise ValueError(f"will not overwrite {path}: the file exists")
        with atomic_output(path) as tmp:
            formats.write_format(tmp, V, F, fmt, name=path)
        return
    if suffix not in WRITE_SUFFIXES:
        raise ValueError(
            f"cannot write {path}: unknown output format {suffix!r}; "
            "use " + ", ".join(WRITE_SUFFIXES[:-1]) + " or " + WRITE_SUFFIXES[-1]
        )
    if not overwrite and path.exists():
        raise ValueError(f"will not overwrite {path}: the file exists")
    V = np.asarray(V, dtype=np.float64)
    F = np.asarray(F, dtype=np.int64)
    with atomic_output(path) as tmp:
        if suffix == ".ply":
            _write_ply(tmp, V, F)
        elif suffix == ".obj":
            _write_obj(tmp, V, F)
        else:
            arrays = {"V": V, "F": F}
            if S is not None:
                arrays["S"] = np.asarray(S, dtype=np.float64)
            with open(tmp, "wb") as fh:
                np.savez(fh, **arrays)


def read_map(path):
    """Read a spherical map written by :func:`write_mesh` as NPZ.

    Returns
    -------
    V, F, S : numpy arrays
        ``S`` is None when the file holds no map.
    """
    path = Path(os.fspath(path))
    try:
        with np.load(path) as data:
            V = np.asarray(data["V"], dtype=np.float64)
            F = np.asarray(data["F"], dtype=np.int64)
            S = np.asarray(data["S"], dtype=np.float64) if "S" in data else None
    except (OSError, KeyError, ValueError) as exc:
        raise MeshReadError(f"cannot read {path} as a spherical map: {exc}") from exc
    return V, F, S


_DATA = Path(__file__).resolve().parent.parent / "data"


def bundled_mesh():
    """Path of the small mesh shipped with the package.

    A non-convex but star-shaped genus-0 blob (2,562 vertices, 5,120 faces),
    generated by this project from a perturbed icosphere, used by the
    ``spherical map`` command when it is given no mesh.
    """
    return _DATA / "blob.ply"


def jsonable(x):
    """``x`` with numpy values turned into plain Python ones, for JSON.

    Dicts (keys made strings), lists and tuples are converted recursively,
    numpy scalars become Python numbers and arrays become nested lists.
    """
    if isinstance(x, dict):
        return {str(k): jsonable(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [jsonable(v) for v in x]
    if isinstance(x, np.ndarray):
        return jsonable(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x
