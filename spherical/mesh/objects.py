"""Between arrays and the mesh objects of other libraries: pyvista and meshio.

:func:`polydata_arrays` reads a ``pyvista.PolyData`` (its flat face array
``[3, a, b, c, 3, ...]``) or a ``pyvista.UnstructuredGrid`` of triangle cells;
:func:`meshio_arrays` reads the triangle cell blocks of a ``meshio.Mesh``.
Both keep the object's points, in their order, as the vertices, and refuse
with a message that says what was found (a quad, a tetrahedron, a triangle
strip) and how to get triangles, rather than guess.  Neither imports pyvista
or meshio: they are called with objects of those libraries.
:func:`spherical.mesh.convert.mesh_arrays` dispatches to them, and the file
readers of :mod:`spherical.mesh.formats` use them on what pyvista and meshio
read.  :func:`to_polydata` goes the other way, for pictures and VTK files.
"""

from __future__ import annotations

import numpy as np

from . import errors

__all__ = ["polydata_arrays", "meshio_arrays", "cell_sizes", "to_polydata"]

#: VTK's cell type number of a triangle (``pyvista.CellType.TRIANGLE``).
VTK_TRIANGLE = 5


def cell_sizes(faces):
    """The sizes and the start offsets of the cells of a flat cell array.

    Parameters
    ----------
    faces : (k,) array_like of int
        A VTK-style flat cell array: each cell is its vertex count followed
        by its vertex indices (``[3, a, b, c, 4, p, q, r, s, ...]``).

    Returns
    -------
    sizes : (c,) numpy int64 array
        The vertex count of each cell.
    starts : (c,) numpy int64 array
        Where each cell's indices begin in ``faces``.

    Raises
    ------
    ArrayShapeError
        The array does not split into whole cells (a count runs past its end).

    Examples
    --------
    >>> sizes, starts = cell_sizes([3, 0, 1, 2, 4, 0, 2, 3, 4])
    >>> sizes.tolist(), starts.tolist()
    ([3, 4], [1, 5])
    """
    flat = np.asarray(faces, dtype=np.int64).ravel()
    if len(flat) and len(flat) % 4 == 0 and np.all(flat[::4] == 3):
        c = len(flat) // 4  # every cell a triangle: the common case
        return np.full(c, 3, dtype=np.int64), np.arange(c, dtype=np.int64) * 4 + 1
    sizes, starts = [], []
    i = 0
    while i < len(flat):  # a walk over the cells (only mixed arrays get here)
        k = int(flat[i])
        if k < 0 or i + 1 + k > len(flat):
            raise errors.ArrayShapeError(
                f"the flat face array is malformed: cell {len(sizes)} at position "
                f"{i} says {k} vertices but {len(flat) - i - 1} entries follow")
        sizes.append(k)
        starts.append(i + 1)
        i += 1 + k
    return np.asarray(sizes, dtype=np.int64), np.asarray(starts, dtype=np.int64)


def _not_triangles(sizes, what):
    bad = np.flatnonzero(sizes != 3)
    counts = ", ".join(f"{int(c)} with {int(s)} vertices" for s, c in
                       zip(*np.unique(sizes[bad], return_counts=True)))
    return (f"{what}: face {int(bad[0])} has {int(sizes[bad[0]])} vertices "
            f"({len(bad)} faces are not triangles: {counts}); triangulate "
            "first (PolyData.triangulate())")


def _grid_triangles(mesh, kind):
    """The triangles of an UnstructuredGrid made of triangle cells only."""
    types = np.asarray(mesh.celltypes)
    other = np.flatnonzero(types != VTK_TRIANGLE)
    if len(other) or not len(types):
        found = ", ".join(f"{int(c)} of VTK type {int(t)}" for t, c in
                          zip(*np.unique(types[other], return_counts=True)))
        raise errors.ArrayShapeError(
            f"the {kind} holds {len(types)} cells, {len(other)} of them not "
            f"triangles ({found or 'no cells at all'}), first at cell "
            f"{int(other[0]) if len(other) else 0}; take its surface first "
            "(grid.extract_surface().triangulate())")
    flat = np.asarray(mesh.cells, dtype=np.int64)
    _, starts = cell_sizes(flat)
    return flat[starts[:, None] + np.arange(3)]


def polydata_arrays(mesh):
    """``(V, F)`` of a triangulated ``pyvista.PolyData`` or triangle grid.

    Parameters
    ----------
    mesh : pyvista.PolyData or pyvista.UnstructuredGrid
        A PolyData whose polygons are all triangles (vertex and line cells
        are ignored: they hold no surface), or an UnstructuredGrid whose
        cells are all triangles.  The points are the vertices, in order;
        face ``i`` is the ``i``-th polygon of the flat face array.

    Returns
    -------
    V : (n, 3) numpy float64 array
        A copy of the points.
    F : (m, 3) numpy int64 array

    Raises
    ------
    ArrayShapeError
        A polygon that is not a triangle (the message names the first and
        says what to call), triangle strips, no faces at all, cells that are
        not triangles in a grid, or another kind of dataset.

    Examples
    --------
    >>> import pyvista as pv
    >>> V, F = polydata_arrays(pv.Sphere(theta_resolution=8, phi_resolution=6))
    >>> V.shape, F.shape
    ((34, 3), (64, 3))
    """
    kind = type(mesh).__name__
    points = np.array(mesh.points, dtype=np.float64).reshape(-1, 3)
    if not hasattr(mesh, "faces"):
        if hasattr(mesh, "celltypes") and hasattr(mesh, "cells"):
            return points, _grid_triangles(mesh, kind)
        raise errors.ArrayShapeError(
            f"a pyvista {kind} is not a surface mesh; take its surface first "
            "(mesh.extract_surface().triangulate())")
    if getattr(mesh, "n_strips", 0):
        raise errors.ArrayShapeError(
            f"the {kind} holds {mesh.n_strips} triangle strips; turn them into "
            "triangles first (PolyData.triangulate())")
    flat = np.asarray(mesh.faces, dtype=np.int64)
    if not len(flat):
        raise errors.EmptyMeshError(
            f"the {kind} has no faces ({mesh.n_points} points, {mesh.n_cells} "
            "cells that are points or lines); a surface needs triangles")
    sizes, starts = cell_sizes(flat)
    if np.any(sizes != 3):
        raise errors.ArrayShapeError(_not_triangles(sizes, f"the {kind}"))
    return points, flat[starts[:, None] + np.arange(3)]


#: meshio cell types that hold no surface (ignored) and the 2D ones that are
#: surfaces but not triangles (refused).
_MESHIO_IGNORED = ("vertex", "line", "line3", "polyline")
_MESHIO_SURFACE = ("quad", "quad8", "quad9", "polygon", "triangle6", "triangle7")


def meshio_arrays(mesh):
    """``(V, F)`` of the triangle cells of a ``meshio.Mesh``.

    Parameters
    ----------
    mesh : meshio.Mesh
        Its points are the vertices, in order; its ``"triangle"`` cell blocks,
        in order, the faces.  Vertex and line blocks are ignored.

    Returns
    -------
    V : (n, 3) numpy float64 array
        A copy of the points (2D points get ``z = 0``).
    F : (m, 3) numpy int64 array

    Raises
    ------
    ArrayShapeError
        Surface cells that are not triangles (quads, polygons), volume cells
        (tetrahedra: take the boundary surface first), or no triangles.

    Examples
    --------
    >>> import meshio
    >>> m = meshio.Mesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [("triangle", [[0, 1, 2]])])
    >>> V, F = meshio_arrays(m)
    >>> V.shape, F.tolist()
    ((3, 3), [[0, 1, 2]])
    """
    P = np.array(mesh.points, dtype=np.float64)
    if P.ndim == 2 and P.shape[1] == 2:
        P = np.column_stack([P, np.zeros(len(P))])
    blocks, other = [], {}
    for block in mesh.cells:
        if block.type == "triangle":
            blocks.append(np.asarray(block.data, dtype=np.int64).reshape(-1, 3))
        elif block.type not in _MESHIO_IGNORED:
            other[block.type] = other.get(block.type, 0) + len(block.data)
    if other:
        found = ", ".join(f"{n} {t}" for t, n in other.items())
        surface = [t for t in other if t in _MESHIO_SURFACE]
        advice = ("triangulate the surface first" if surface else
                  "take the boundary surface of the volume mesh first")
        raise errors.ArrayShapeError(
            f"the meshio.Mesh holds cells that are not triangles ({found}); "
            f"{advice}")
    if not blocks:
        raise errors.EmptyMeshError(
            f"the meshio.Mesh has no triangle cells ({len(P)} points, cell "
            f"blocks: {', '.join(b.type for b in mesh.cells) or 'none'})")
    return P, np.concatenate(blocks)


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
