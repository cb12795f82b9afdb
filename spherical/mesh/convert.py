"""Meshes from the objects users hold: files, ``(V, F)`` pairs, trimesh meshes.

The outer layer of the toolkit (:func:`spherical.parameterize`, the other entry
points users call, the command line) accepts a mesh in any of these forms;
everything below it works on the two arrays.
"""

from __future__ import annotations

import os
import sys

import numpy as np

from . import errors

__all__ = ["mesh_arrays", "to_polydata"]


def mesh_arrays(mesh):
    """``(V, F)`` of a mesh given as a path, a ``trimesh.Trimesh`` or a pair.

    Parameters
    ----------
    mesh : str, os.PathLike, trimesh.Trimesh or (V, F) pair
        The mesh.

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
        ``mesh`` is none of the accepted forms.
    """
    if isinstance(mesh, (str, os.PathLike)):
        from .io import read_mesh

        return read_mesh(mesh)
    if isinstance(mesh, (tuple, list)) and len(mesh) == 2:
        return mesh[0], mesh[1]
    # a Trimesh exists only once trimesh is imported (importing it costs 0.2 s)
    trimesh = sys.modules.get("trimesh")
    if trimesh is not None and isinstance(mesh, trimesh.Trimesh):
        return np.asarray(mesh.vertices), np.asarray(mesh.faces)
    raise errors.ArrayShapeError(
        "mesh must be a file path, a trimesh.Trimesh or a (V, F) pair, "
        f"found {type(mesh).__name__}"
    )


def to_polydata(V, F):
    """A ``pyvista.PolyData`` of a triangle mesh, for pictures.

    pyvista is imported here, on first use, never when this module is.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions (copied as float64; the caller's array is not kept).
    F : (m, 3) array_like of int
        Triangles.

    Returns
    -------
    pyvista.PolyData
        ``n`` points and ``m`` triangle cells.

    Examples
    --------
    >>> from spherical.mesh.icosphere import icosphere
    >>> V, F = icosphere(1)
    >>> mesh = to_polydata(V, F)
    >>> mesh.n_points, mesh.n_cells
    (42, 80)
    """
    import pyvista as pv

    F = np.asarray(F, dtype=np.int64).reshape(-1, 3)
    cells = np.hstack([np.full((len(F), 1), 3, dtype=np.int64), F]).ravel()
    return pv.PolyData(np.array(V, dtype=np.float64), cells)
