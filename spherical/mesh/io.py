"""Reading and writing meshes and spherical maps.

OBJ, PLY, OFF and STL are read by the strict readers of
:mod:`spherical.mesh.readers`, GLB and glTF by trimesh with ``process=False``
after their container is checked, so that the vertex order and the faces are
exactly those of the file (no merging, no re-ordering, OBJ texture
coordinates do not split vertices).  Every problem of a file is a
:class:`~spherical.mesh.errors.MeshReadError` naming the file and saying what
is wrong where.
"""

from __future__ import annotations

import itertools
import os
import threading
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from . import formats
from .errors import MeshReadError
from .geometry import distinct_rows
from .readers import check_gltf, read_obj, read_off, read_ply, read_stl

__all__ = ["read_mesh", "write_mesh", "read_map", "bundled_mesh", "jsonable",
           "atomic_output", "output_transaction", "OutputTransaction",
           "temporary_name", "remove_pending", "write_image", "IMAGE_FORMATS",
           "MESH_SUFFIXES", "WRITE_SUFFIXES"]

MESH_SUFFIXES = (".obj", ".ply", ".off", ".stl", ".glb", ".gltf")
_OWN_SUFFIXES = MESH_SUFFIXES
# the formats read through nibabel, pyvista and meshio (spherical.mesh.formats)
MESH_SUFFIXES += formats.READ_SUFFIXES

_READERS = {".obj": read_obj, ".ply": read_ply, ".off": read_off}

#: The suffixes :func:`write_mesh` writes.
WRITE_SUFFIXES = (".ply", ".obj", ".npz")
_OWN_WRITE = WRITE_SUFFIXES
WRITE_SUFFIXES += formats.WRITE_SUFFIXES


# the temporary files this process is writing, for a signal handler that
# must remove them before the process ends (remove_pending)
_PENDING = set()
_LOCAL = threading.local()
_COUNTER = itertools.count()


def temporary_name(path):
    """The temporary file :func:`atomic_output` writes ``path`` under.

    ``NAME.PID-K.part`` in the same folder (so the final rename stays on one
    file system): unique to this process and this write, so two processes,
    or two writes of one process, writing the same output never share a
    temporary file.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    pathlib.Path
    """
    path = Path(os.fspath(path))
    return path.with_name(f"{path.name}.{os.getpid()}-{next(_COUNTER)}.part")


def _named(exc, path):
    """``exc`` (an OSError) as one naming ``path`` rather than a temporary."""
    if exc.filename == os.fspath(path):
        return exc
    if exc.errno is None:
        return type(exc)(f"cannot write {path}: {exc}")
    return type(exc)(exc.errno, exc.strerror, os.fspath(path))


def _discard(tmp):
    try:
        os.remove(tmp)
    except OSError:  # never created, or already gone
        pass
    _PENDING.discard(tmp)


@contextmanager
def atomic_output(path):
    """Write a file under a temporary name and give it its name when complete.

    The context yields a temporary name in the same folder
    (:func:`temporary_name`).  When the block ends normally the temporary
    file is renamed onto ``path`` (:func:`os.replace`, atomic on POSIX and
    Windows), so ``path`` is never seen half written and an older file of
    that name stays whole until the new one is complete; inside an
    :func:`output_transaction` the rename waits for the transaction to
    succeed.  When the block raises (any exception, ``KeyboardInterrupt``
    included) the temporary file is removed and the exception propagates; an
    ``OSError`` (a full disk, a file size limit, a folder in the way) is
    raised again naming ``path`` rather than the temporary file.  A symbolic
    link is written through: its target gets the content.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write.

    Yields
    ------
    tmp : pathlib.Path
        Where to write (its suffix is ``.part``: writers that pick the format
        from the suffix must be told the format).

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
    if path.is_symlink():
        path = Path(os.path.realpath(path))
    tmp = temporary_name(path)
    _PENDING.add(tmp)
    transaction = _current_transaction()
    try:
        yield tmp
        if transaction is not None:
            transaction.add(tmp, path)
        else:
            os.replace(tmp, path)
            _PENDING.discard(tmp)
    except BaseException as exc:
        _discard(tmp)
        if isinstance(exc, OSError):
            named = _named(exc, path)
            if named is not exc:
                raise named from exc
        raise


class OutputTransaction:
    """Outputs written together: all of them get their names, or none does.

    Made by :func:`output_transaction`; every :func:`atomic_output` inside
    it registers its complete temporary file here instead of renaming it.
    """

    def __init__(self):
        self.files = []  # (temporary, path, path existed before)

    def add(self, tmp, path):
        """Register a complete temporary file ``tmp`` for ``path``."""
        self.files.append((tmp, path, os.path.lexists(path)))

    def commit(self):
        """Rename every temporary file onto its path, in the order written.

        Raises
        ------
        OSError
            A rename failed (naming the output): the temporary files left
            are removed, and so are the outputs this transaction created.
        """
        done = []
        try:
            for tmp, path, existed in self.files:
                try:
                    os.replace(tmp, path)
                except OSError as exc:
                    raise _named(exc, path) from exc
                _PENDING.discard(tmp)
                done.append((path, existed))
        except BaseException:
            for path, existed in done:
                if not existed:
                    _discard(path)
            self.rollback()
            raise
        self.files = []

    def rollback(self):
        """Remove every temporary file not yet renamed."""
        for tmp, _, _ in self.files:
            _discard(tmp)
        self.files = []


def _current_transaction():
    stack = getattr(_LOCAL, "transactions", None)
    return stack[-1] if stack else None


@contextmanager
def output_transaction():
    """Make the outputs written inside the block appear together, or not at all.

    Every :func:`atomic_output` inside the block (whoever calls it:
    :func:`write_mesh`, a JSON report, a picture) writes its temporary file
    and waits; when the block ends normally every file is renamed onto its
    name in the order written, and when it raises (any exception, Ctrl-C
    included) every temporary file is removed, so a command that fails half
    way (its report folder is read-only, the disk fills up, a signal stops
    it) leaves no output behind and overwrites none.  Transactions nest: an
    inner one commits into the outer one.

    Yields
    ------
    OutputTransaction

    Examples
    --------
    >>> import pathlib, tempfile
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> try:
    ...     with output_transaction():
    ...         with atomic_output(d / "a.txt") as tmp:
    ...             _ = tmp.write_text("first")
    ...         raise RuntimeError("the second output failed")
    ... except RuntimeError:
    ...     pass
    >>> sorted(p.name for p in d.iterdir())
    []
    """
    outer = _current_transaction()
    t = OutputTransaction()
    stack = getattr(_LOCAL, "transactions", None)
    if stack is None:
        stack = _LOCAL.transactions = []
    stack.append(t)
    try:
        yield t
    except BaseException:
        stack.pop()
        t.rollback()
        raise
    stack.pop()
    if outer is not None:
        outer.files.extend(t.files)
        t.files = []
    else:
        t.commit()


def remove_pending():
    """Remove the temporary files this process is writing; returns how many.

    For a signal handler or a watchdog that ends the process at once
    (``os._exit``) and must leave no partial output behind.
    """
    count = 0
    for tmp in list(_PENDING):
        try:
            os.remove(tmp)
            count += 1
        except OSError:
            pass
        _PENDING.discard(tmp)
    return count


#: The picture formats :func:`write_image` writes, by suffix (Pillow names).
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG", ".bmp": "BMP",
                 ".tif": "TIFF", ".tiff": "TIFF", ".gif": "GIF"}


def write_image(path, image, **options):
    """Write a picture atomically, its format from the suffix.

    Parameters
    ----------
    path : str or os.PathLike
        A suffix of :data:`IMAGE_FORMATS`.
    image : (h, w, 3) or (h, w, 4) numpy uint8 array or PIL.Image.Image
    **options
        Passed to ``PIL.Image.Image.save``.

    Raises
    ------
    ValueError
        Unknown suffix.
    """
    from PIL import Image

    path = Path(os.fspath(path))
    fmt = IMAGE_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ValueError(f"cannot write {path}: unknown picture format "
                         f"{path.suffix!r}; use " + ", ".join(IMAGE_FORMATS))
    img = image if isinstance(image, Image.Image) else Image.fromarray(
        np.asarray(image))
    if fmt == "JPEG" and img.mode == "RGBA":
        img = img.convert("RGB")
    with atomic_output(path) as tmp:
        img.save(tmp, format=fmt, **options)
    return path


def _load_trimesh(path):
    """A GLB or glTF file through trimesh (its container already checked)."""
    import trimesh

    try:
        loaded = trimesh.load(str(path), process=False, force="mesh")
    except Exception as exc:  # the loaders raise many kinds of exception
        raise MeshReadError(
            f"cannot read {path}: the {path.suffix.lower()[1:]} file is not a valid "
            f"triangle mesh (the glTF loader stopped with {type(exc).__name__}: "
            f"{str(exc)[:200]})"
        ) from exc
    if not isinstance(loaded, trimesh.Trimesh):
        raise MeshReadError(
            f"cannot read {path}: it holds a {type(loaded).__name__}, "
            "not a triangle mesh"
        )
    return (np.asarray(loaded.vertices, dtype=np.float64),
            np.asarray(loaded.faces, dtype=np.int64))


def _merge_exact(V, F):
    """Merge bit-identical positions, keeping first-occurrence order.

    STL stores three corners per triangle and no vertex list; the only
    faithful vertex list is that of the distinct positions, in file order.
    """
    first, number = distinct_rows(V)
    return V[first], number[F]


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
    try:
        if suffix in _READERS:
            V, F = _READERS[suffix](path)
        elif suffix == ".stl":
            P = read_stl(path)
            V, F = _merge_exact(P, np.arange(len(P), dtype=np.int64).reshape(-1, 3))
        else:
            check_gltf(path)
            V, F = _load_trimesh(path)
    except MeshReadError:
        raise
    except OSError as exc:
        raise MeshReadError(f"cannot read {path}: {exc.strerror or exc}") from exc
    except MemoryError as exc:
        raise MemoryError(f"out of memory reading {path} "
                          f"({path.stat().st_size:,} bytes)") from exc
    if V.ndim != 2 or V.shape[1] != 3 or F.ndim != 2 or F.shape[1] != 3:
        raise MeshReadError(
            f"cannot read {path} as a triangle mesh: its positions have shape "
            f"{V.shape} and its faces {F.shape}, expected (n, 3) and (m, 3)"
        )
    V, F = formats.check_read(path, V, F)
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

    Parameters
    ----------
    path : str or os.PathLike
        An ``.npz`` file with arrays ``V`` (n, 3), ``F`` (m, 3) of integers
        and, optionally, ``S`` (n, 3).

    Returns
    -------
    V, F, S : numpy arrays
        float64, int64, float64; ``S`` is None when the file holds no map.

    Raises
    ------
    MeshReadError
        The file is missing, a folder, not an NPZ archive (or a damaged one),
        lacks ``V`` or ``F``, holds objects rather than numbers, or holds
        arrays of the wrong shape or type.
    """
    import zipfile

    path = Path(os.fspath(path))
    if not path.exists():
        raise MeshReadError(f"cannot read {path}: no such file")
    if path.is_dir():
        raise MeshReadError(f"cannot read {path}: it is a folder, not a map file")
    what = f"cannot read {path} as a spherical map"
    try:
        with np.load(path, allow_pickle=False) as data:
            if not hasattr(data, "files"):
                raise MeshReadError(f"{what}: it is a single .npy array, not an "
                                    "NPZ archive of V, F and S")
            missing = [k for k in ("V", "F") if k not in data.files]
            if missing:
                raise MeshReadError(
                    f"{what}: it has no array {' or '.join(missing)} (it holds "
                    f"{', '.join(data.files) or 'nothing'}); write maps with "
                    "`spherical map -o OUT.npz`")
            arrays = {k: data[k] for k in ("V", "F", "S") if k in data.files}
    except MeshReadError:
        raise
    except (OSError, ValueError, EOFError, zipfile.BadZipFile) as exc:
        raise MeshReadError(f"{what}: not a complete NPZ archive "
                            f"({type(exc).__name__}: {exc})") from exc
    for k, a in arrays.items():
        kind = "iu" if k == "F" else "fiu"
        if a.ndim != 2 or a.shape[1] != 3 or a.dtype.kind not in kind:
            raise MeshReadError(
                f"{what}: array {k} has shape {a.shape} and dtype {a.dtype}, "
                f"expected (n, 3) {'integers' if k == 'F' else 'numbers'}")
    V = np.asarray(arrays["V"], dtype=np.float64)
    F = np.asarray(arrays["F"], dtype=np.int64)
    S = arrays.get("S")
    if S is not None:
        if len(S) != len(V):
            raise MeshReadError(f"{what}: S has {len(S)} rows and V {len(V)}; the "
                                "map needs one point per vertex")
        S = np.asarray(S, dtype=np.float64)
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
