"""The file formats read and written through other libraries.

- **GIfTI** (``.gii``, gzip-compressed ``.gii.gz``), the surface format of
  nilearn, Connectome Workbench and FreeSurfer's ``mris_convert``: through
  nibabel (the ``neuro`` extra: ``pip install 'spherical[neuro]'``).
- **FreeSurfer triangle surfaces** (``lh.white``, ``rh.pial``,
  ``lh.sphere``: no suffix): through nibabel too.  On input they are
  recognised by their magic number, whatever the file is called; on output
  by a name of FreeSurfer's form ``lh.NAME`` / ``rh.NAME`` (whose suffix is
  no other format's), or by ``format="freesurfer"``.
- **VTK** (``.vtk`` legacy, ``.vtp`` XML PolyData, ``.vtu`` XML
  UnstructuredGrid of triangles): through pyvista, a dependency.
- **Any other format meshio knows** (``.msh``, ``.mesh``, ``.xdmf``, ...),
  when meshio is installed (the ``meshio`` extra).

Every reader keeps the file's vertex order and faces as they are (no
merging, no re-ordering), so a sphere written for ``lh.white`` lines up, vertex
for vertex, with FreeSurfer's and nilearn's per-vertex data.  GIfTI and
FreeSurfer store coordinates as float32 (what both formats define): a map
written there keeps about 7 significant digits.  A missing optional package
is a :class:`~spherical.mesh.errors.MissingDependencyError` naming the extra.

:func:`spherical.mesh.io.read_mesh` and :func:`spherical.mesh.io.write_mesh`
dispatch here (:func:`input_format`, :func:`output_format`); the writers
write the file they are given, which ``write_mesh`` makes a temporary file
of :func:`~spherical.mesh.io.atomic_output`.
"""

from __future__ import annotations

import gzip
import importlib
import os
import re
from pathlib import Path

import numpy as np

from . import errors

__all__ = ["FORMATS", "READ_SUFFIXES", "WRITE_SUFFIXES", "FREESURFER_MAGIC",
           "input_format", "output_format", "read_format", "write_format",
           "is_freesurfer_name", "meshio_suffixes", "check_read"]

#: The formats of this module, by the name ``format=`` takes.
FORMATS = ("gifti", "freesurfer", "vtk", "meshio")

#: The suffixes of the formats of this module that are always known (meshio
#: adds its own when installed: :func:`meshio_suffixes`).
READ_SUFFIXES = (".gii", ".gii.gz", ".vtk", ".vtp", ".vtu")

#: The suffixes :func:`write_format` writes (FreeSurfer files have none:
#: their names are ``lh.NAME`` / ``rh.NAME``).
WRITE_SUFFIXES = READ_SUFFIXES

#: The first three bytes of FreeSurfer's surface files: triangles, quads
#: and "new" quads (nibabel reads all three; quads are split in two).
FREESURFER_MAGIC = (b"\xff\xff\xfe", b"\xff\xff\xff", b"\xff\xff\xfd")

_VTK = (".vtk", ".vtp", ".vtu")
_FREESURFER_NAME = re.compile(r"^[lr]h\.[^./\\][^/\\]*$")

# the optional packages: import name -> the pip extra that brings it
_EXTRAS = {"nibabel": "neuro", "meshio": "meshio"}


def _require(module, what, path):
    """The module ``module``, or a MissingDependencyError naming its extra."""
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        extra = _EXTRAS[module]
        raise errors.MissingDependencyError(
            f"{path}: {what} needs the package {module}, which is not "
            f"installed; install it with pip install 'spherical[{extra}]' "
            f"(or pip install {module})") from exc


def _suffix(path):
    """The lower-case suffix of ``path``, ``.gii.gz`` as one."""
    name = Path(os.fspath(path)).name.lower()
    if name.endswith(".gii.gz"):
        return ".gii.gz"
    return Path(name).suffix


def meshio_suffixes():
    """The suffixes meshio reads and writes, or ``()`` when it is not installed.

    Returns
    -------
    tuple of str
        Lower case, with the dot (``".msh"``, ``".vol.gz"``, ...).
    """
    try:
        import meshio
    except ImportError:
        return ()
    return tuple(sorted(meshio.extension_to_filetypes))


def _meshio_format(name):
    """meshio's format name for the file name ``name``, or None."""
    try:
        import meshio
    except ImportError:
        return None
    name = name.lower()
    for ext in sorted(meshio.extension_to_filetypes, key=len, reverse=True):
        if name.endswith(ext):
            return meshio.extension_to_filetypes[ext][0]
    return None


def is_freesurfer_name(path):
    """True when ``path`` is named like a FreeSurfer surface: ``lh.NAME`` or
    ``rh.NAME``.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    bool

    Examples
    --------
    >>> is_freesurfer_name("subjects/bert/surf/lh.sphere")
    True
    >>> is_freesurfer_name("lh.sphere.reg"), is_freesurfer_name("left.sphere")
    (True, False)
    """
    return bool(_FREESURFER_NAME.match(Path(os.fspath(path)).name))


def _magic(path):
    try:
        with open(path, "rb") as fh:
            return fh.read(3)
    except OSError:
        return b""


def input_format(path, *, builtin=()):
    """The format of this module that reads ``path``, or None.

    Parameters
    ----------
    path : str or os.PathLike
        An existing file.
    builtin : sequence of str, default: ()
        Suffixes the caller reads itself: meshio is not asked for them.

    Returns
    -------
    str or None
        ``"freesurfer"`` for a file that starts with a FreeSurfer magic
        number (whatever its name), else ``"gifti"``, ``"vtk"`` or
        ``"meshio"`` by the suffix, else None.
    """
    if _magic(path) in FREESURFER_MAGIC:
        return "freesurfer"
    suffix = _suffix(path)
    if suffix in (".gii", ".gii.gz"):
        return "gifti"
    if suffix in _VTK:
        return "vtk"
    if suffix not in builtin and _meshio_format(Path(os.fspath(path)).name):
        return "meshio"
    return None


def output_format(path, format=None, *, builtin=()):
    """The format of this module that writes ``path``, or None.

    Parameters
    ----------
    path : str or os.PathLike
        The output file.
    format : str, optional
        One of :data:`FORMATS`, to write whatever the name says.
    builtin : sequence of str, default: ()
        Suffixes the caller writes itself (they win over FreeSurfer names and
        meshio: ``lh.sphere.ply`` is a PLY file).

    Returns
    -------
    str or None
        ``format`` when given; else ``"gifti"`` or ``"vtk"`` by the suffix,
        ``"freesurfer"`` for a name ``lh.NAME`` / ``rh.NAME``, ``"meshio"``
        for another suffix meshio writes, or None.

    Raises
    ------
    ValueError
        ``format`` is not one of :data:`FORMATS`.

    Examples
    --------
    >>> output_format("lh.sphere"), output_format("sphere_left.gii")
    ('freesurfer', 'gifti')
    >>> output_format("lh.sphere.ply", builtin=(".ply",)) is None
    True
    """
    if format is not None:
        if format not in FORMATS:
            raise ValueError(f"unknown format {format!r}; use one of "
                             + ", ".join(FORMATS))
        return format
    suffix = _suffix(path)
    if suffix in (".gii", ".gii.gz"):
        return "gifti"
    if suffix in _VTK:
        return "vtk"
    if suffix in builtin:
        return None
    if is_freesurfer_name(path):
        return "freesurfer"
    if _meshio_format(Path(os.fspath(path)).name):
        return "meshio"
    return None


def _checked(path, V, F):
    """``(V, F)`` as float64 / int64, or a MeshReadError naming ``path``."""
    V = np.ascontiguousarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.ascontiguousarray(F, dtype=np.int64).reshape(-1, 3)
    return check_read(path, V, F)


def check_read(path, V, F):
    """``(V, F)`` as read from ``path`` if it has vertices and faces and every
    face index is in range, else a MeshReadError naming ``path``: the last
    check of every reader."""
    if len(V) == 0 or len(F) == 0:
        raise errors.MeshReadError(
            f"cannot read {path} as a triangle mesh: it has {len(V)} vertices "
            f"and {len(F)} faces")
    if F.min() < 0 or F.max() >= len(V):
        bad = np.flatnonzero(((F < 0) | (F >= len(V))).any(axis=1))
        raise errors.MeshReadError(
            f"cannot read {path}: {len(bad)} faces refer to vertices past the "
            f"vertex list ({len(V)} vertices), first at face {int(bad[0])}; "
            "the file is truncated or corrupt")
    return V, F


def read_format(path, format):
    """Read a triangle mesh in one of :data:`FORMATS`.

    Parameters
    ----------
    path : str or os.PathLike
        An existing file.
    format : str
        As :func:`input_format` gives it.

    Returns
    -------
    V : (n, 3) numpy float64 array
        The vertices, in the file's order.
    F : (m, 3) numpy int64 array

    Raises
    ------
    MissingDependencyError
        nibabel (GIfTI, FreeSurfer) or meshio is not installed.
    MeshReadError
        The file is not a surface of that format (a GIfTI file of data
        arrays only, a volume mesh, a damaged file).
    """
    path = Path(os.fspath(path))
    if path.stat().st_size == 0:
        raise errors.MeshReadError(f"cannot read {path}: the file is empty")
    reader = {"gifti": _read_gifti, "freesurfer": _read_freesurfer,
              "vtk": _read_vtk, "meshio": _read_meshio}[format]
    return _checked(path, *reader(path))


def _read_freesurfer(path):
    nib = _require("nibabel", "reading FreeSurfer surfaces", path)
    try:
        coords, faces = nib.freesurfer.read_geometry(os.fspath(path))
    except (ValueError, OSError, EOFError) as exc:
        raise errors.MeshReadError(
            f"cannot read {path} as a FreeSurfer surface: {exc}") from exc
    return coords, faces


def _read_gifti(path):
    nib = _require("nibabel", "reading GIfTI files", path)
    try:
        img = nib.load(os.fspath(path))
    except Exception as exc:  # nibabel's parsers raise many kinds of exception
        raise errors.MeshReadError(
            f"cannot read {path} as GIfTI: {type(exc).__name__}: {exc}") from exc
    darrays = getattr(img, "darrays", None)
    if darrays is None:
        raise errors.MeshReadError(
            f"cannot read {path}: nibabel reads it as a {type(img).__name__}, "
            "not a GIfTI image")
    kinds = [nib.nifti1.intent_codes.label[d.intent] for d in darrays]
    points = [d for d in darrays if d.intent == nib.nifti1.intent_codes["pointset"]]
    tris = [d for d in darrays if d.intent == nib.nifti1.intent_codes["triangle"]]
    if len(points) != 1 or len(tris) != 1:
        raise errors.MeshReadError(
            f"cannot read {path} as a surface: a GIfTI surface holds one "
            "NIFTI_INTENT_POINTSET and one NIFTI_INTENT_TRIANGLE array; this "
            f"file holds {len(darrays)} arrays ({', '.join(kinds) or 'none'}): "
            "it may be per-vertex data (a .func, .shape or .label file) for a "
            "surface stored elsewhere")
    return points[0].data, tris[0].data


def _read_vtk(path):
    import pyvista as pv

    from .objects import polydata_arrays

    try:
        data = pv.read(os.fspath(path))
    except Exception as exc:  # VTK's readers raise many kinds of exception
        raise errors.MeshReadError(
            f"cannot read {path} as a VTK file: {type(exc).__name__}: {exc}"
        ) from exc
    return _arrays_of(path, data, polydata_arrays)


def _arrays_of(path, obj, convert):
    """``convert(obj)``, its MeshError as a MeshReadError naming ``path``."""
    try:
        return convert(obj)
    except errors.MeshError as exc:
        raise errors.MeshReadError(f"cannot read {path}: {exc}") from exc


def _read_meshio(path):
    meshio = _require("meshio", "reading this format", path)

    from .objects import meshio_arrays

    try:
        mesh = meshio.read(os.fspath(path))
    except ImportError as exc:  # a reader's own dependency (h5py, netCDF4)
        raise _missing_for_meshio(exc, path) from exc
    except Exception as exc:  # meshio's readers raise many kinds of exception
        raise errors.MeshReadError(
            f"cannot read {path} with meshio: {type(exc).__name__}: {exc}"
        ) from exc
    return _arrays_of(path, mesh, meshio_arrays)


def write_format(path, V, F, format, *, name=None):
    """Write a triangle mesh in one of :data:`FORMATS`.

    Parameters
    ----------
    path : str or os.PathLike
        The file to write, whatever its name (a temporary file of
        :func:`~spherical.mesh.io.atomic_output`).
    V : (n, 3) array_like of float
        Vertices, written in this order.
    F : (m, 3) array_like of int
        Faces.
    format : str
        One of :data:`FORMATS`.
    name : str or os.PathLike, optional
        The final name of the file, which picks the variant: ``.gii.gz`` is
        compressed, ``.vtk`` / ``.vtp`` / ``.vtu`` pick the VTK writer, the
        suffix picks meshio's format (default: ``path``).

    Raises
    ------
    MissingDependencyError
        nibabel or meshio is not installed.
    ValueError
        meshio does not know the suffix of ``name``.
    OSError
        The file could not be written.
    """
    name = Path(os.fspath(path if name is None else name))
    V = np.asarray(V, dtype=np.float64).reshape(-1, 3)
    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    writer = {"gifti": _write_gifti, "freesurfer": _write_freesurfer,
              "vtk": _write_vtk, "meshio": _write_meshio}[format]
    writer(Path(os.fspath(path)), V, F, name)


def _write_freesurfer(path, V, F, name):
    nib = _require("nibabel", "writing FreeSurfer surfaces", name)
    nib.freesurfer.write_geometry(os.fspath(path), V, F.astype(np.int32),
                                  create_stamp="created by the spherical toolkit")


def _write_gifti(path, V, F, name):
    nib = _require("nibabel", "writing GIfTI files", name)
    gifti = nib.gifti
    points = gifti.GiftiDataArray(V.astype(np.float32),
                                  intent="NIFTI_INTENT_POINTSET",
                                  datatype="NIFTI_TYPE_FLOAT32")
    tris = gifti.GiftiDataArray(F.astype(np.int32), intent="NIFTI_INTENT_TRIANGLE",
                                datatype="NIFTI_TYPE_INT32")
    data = gifti.GiftiImage(darrays=[points, tris]).to_bytes()
    if _suffix(name) == ".gii.gz":
        data = gzip.compress(data, mtime=0)
    with open(path, "wb") as fh:
        fh.write(data)


def _write_vtk(path, V, F, name):
    from vtkmodules.vtkIOLegacy import vtkPolyDataWriter
    from vtkmodules.vtkIOXML import vtkXMLPolyDataWriter, vtkXMLUnstructuredGridWriter

    from .objects import to_polydata

    suffix = _suffix(name)
    mesh = to_polydata(V, F)
    if suffix == ".vtu":
        mesh = mesh.cast_to_unstructured_grid()
        writer = vtkXMLUnstructuredGridWriter()
    elif suffix == ".vtk":
        writer = vtkPolyDataWriter()
        writer.SetFileTypeToBinary()
    else:
        writer = vtkXMLPolyDataWriter()
    if suffix != ".vtk":
        writer.SetDataModeToBinary()
    writer.SetFileName(os.fspath(path))
    writer.SetInputData(mesh)
    if writer.Write() != 1:
        raise OSError(f"cannot write {name}: the VTK writer failed")


def _write_meshio(path, V, F, name):
    meshio = _require("meshio", "writing this format", name)
    fmt = _meshio_format(name.name)
    if fmt is None:
        raise ValueError(f"cannot write {name}: meshio knows no format for its "
                         "suffix")
    try:
        meshio.write(os.fspath(path), meshio.Mesh(V, [("triangle", F)]),
                     file_format=fmt)
    except ImportError as exc:  # a writer's own dependency (h5py, netCDF4)
        raise _missing_for_meshio(exc, name) from exc


def _missing_for_meshio(exc, path):
    module = getattr(exc, "name", None) or str(exc)
    return errors.MissingDependencyError(
        f"{path}: meshio's reader and writer of this format need the package "
        f"{module}, which is not installed (pip install {module})")
