"""Meshes from the objects users hold: files, ``(V, F)`` pairs, trimesh,
pyvista and meshio meshes.

The outer layer of the toolkit (:func:`spherical.parameterize`, the other entry
points users call, the command line) accepts a mesh in any of these forms;
everything below it works on the two arrays.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from . import errors
from .objects import meshio_arrays, polydata_arrays, to_polydata

__all__ = ["mesh_arrays", "to_polydata"]


def mesh_arrays(mesh):
    """``(V, F)`` of a mesh given as a path, a mesh object or a pair.

    Parameters
    ----------
    mesh : str, os.PathLike, trimesh.Trimesh, pyvista.PolyData, meshio.Mesh or (V, F) pair
        The mesh.  A file is read by :func:`spherical.mesh.io.read_mesh`; a
        ``pyvista.PolyData`` must hold triangles (its flat face array is
        read by :func:`spherical.mesh.objects.polydata_arrays`; an
        ``UnstructuredGrid`` of triangle cells is accepted too); of a
        ``meshio.Mesh`` the triangle cell blocks are taken
        (:func:`spherical.mesh.objects.meshio_arrays`).  Every object keeps
        its vertex order.

    Returns
    -------
    V, F : numpy arrays
        As read or held (not yet checked: see
        :func:`spherical.mesh.validate.check_arrays`).

    Raises
    ------
    MeshReadError
        A file that cannot be read as a mesh.
    ArrayShapeError
        ``mesh`` is none of the accepted forms, or an object whose faces are
        not triangles (the message says what was found).

    Examples
    --------
    >>> import pyvista as pv
    >>> V, F = mesh_arrays(pv.Icosphere(nsub=1))
    >>> V.shape, F.shape
    ((42, 3), (80, 3))
    """
    if isinstance(mesh, (str, os.PathLike)):
        from .io import read_mesh

        return read_mesh(mesh)
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return mesh[0], mesh[1]
    # an object of a library exists only once that library is imported (so
    # nothing is imported here: trimesh alone costs 0.2 s)
    trimesh = sys.modules.get("trimesh")
    if trimesh is not None and isinstance(mesh, trimesh.Trimesh):
        return np.asarray(mesh.vertices), np.asarray(mesh.faces)
    pyvista = sys.modules.get("pyvista")
    if pyvista is not None and isinstance(mesh, pyvista.DataSet):
        return polydata_arrays(mesh)
    meshio = sys.modules.get("meshio")
    if meshio is not None and isinstance(mesh, meshio.Mesh):
        return meshio_arrays(mesh)
    raise errors.ArrayShapeError(
        "mesh must be a file path, a trimesh.Trimesh, a pyvista.PolyData, a "
        f"meshio.Mesh or a (V, F) pair, found {type(mesh).__name__}"
    )
