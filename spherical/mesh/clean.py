"""Cleaning on request: drop the vertices no face uses, merge coincident ones.

Files often carry vertices that belong to no face (an exporter's leftovers,
the control points of a scan) and vertices that are exactly at the same place
(a seam where a texture or a cylinder's side was closed, each piece of a
model saved with its own copy of the shared rim).  Neither changes the
surface, yet the first makes a map impossible (a vertex no face holds has no
place on the sphere) and the second splits the surface into pieces or opens
it along a seam.  :func:`clean_mesh` does exactly those two things and
nothing else, and says what it did: it never moves a vertex, never merges
vertices that are merely close, never removes or re-orients a face.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .geometry import distinct_rows
from .validate import MeshCheck, check_arrays, prepare

__all__ = ["clean_mesh", "CleanResult", "prepare_clean"]


@dataclass
class CleanResult:
    """A mesh after :func:`clean_mesh`, and what was done to it.

    Attributes
    ----------
    V : (k, 3) numpy float64 array
        The vertices kept, in their input order (of each group of coincident
        vertices, the first).
    F : (m, 3) numpy int64 array
        The faces, every face kept, in order, re-indexed into ``V``.
    index : (n,) numpy int64 array
        For each input vertex, its vertex in ``V``, or -1 when it was dropped
        (it belongs to no face).  ``V[index[i]]`` equals the input's ``V[i]``
        for every kept ``i``; a per-vertex array ``a`` of the input becomes
        ``a[kept]`` with ``kept = np.flatnonzero(index >= 0)`` (for merged
        vertices, the first one's value).
    dropped : int
        Input vertices that belonged to no face.
    merged : int
        Input vertices (used by faces) that had exactly the position of an
        earlier used vertex and became that vertex.
    """

    V: np.ndarray
    F: np.ndarray
    index: np.ndarray
    dropped: int
    merged: int

    @property
    def changed(self):
        """True when a vertex was dropped or merged."""
        return bool(self.dropped or self.merged)

    def summary(self):
        """One sentence for a report: what was dropped and merged."""
        return (f"cleaned: dropped {self.dropped} vertices that belong to no "
                f"face and merged {self.merged} vertices into an exactly "
                f"coincident one ({len(self.index)} -> {len(self.V)} vertices)")

    def as_dict(self):
        """The JSON-ready form: ``dropped``, ``merged``, ``vertices_in``,
        ``vertices_out`` and ``index`` (a list)."""
        return {"dropped": int(self.dropped), "merged": int(self.merged),
                "vertices_in": int(len(self.index)), "vertices_out": int(len(self.V)),
                "index": self.index.tolist()}


def clean_mesh(V, F):
    """Drop the vertices no face uses and merge exactly coincident vertices.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions (not modified).
    F : (m, 3) array_like of int
        Faces (not modified).

    Returns
    -------
    CleanResult
        The cleaned ``V`` and ``F``, the index map from input to output
        vertices and the counts.

    Raises
    ------
    MeshError
        The arrays themselves are wrong (see
        :func:`spherical.mesh.validate.check_arrays`).

    Notes
    -----
    Coincident means bitwise the same coordinates (``0.0`` and ``-0.0`` are
    the same); two vertices a rounding error apart stay two vertices.  A face
    whose corners become one vertex by a merge is kept as it is (it was
    already degenerate in 3D); validation then names it.

    Examples
    --------
    A tetrahedron with a stray vertex and one corner stored twice:

    >>> import numpy as np
    >>> V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1], [9, 9, 9],
    ...               [0, 0, 1.0]])
    >>> F = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 5], [2, 0, 5]])
    >>> r = clean_mesh(V, F)
    >>> r.dropped, r.merged, r.index.tolist()
    (1, 1, [0, 1, 2, 3, -1, 3])
    >>> r.F.tolist()
    [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]
    """
    V, F = check_arrays(V, F)
    n = len(V)
    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    kept = np.flatnonzero(used)
    # + 0.0 turns -0.0 into 0.0, so the two zeros compare as one position
    # the distinct positions, numbered in the order of their first vertex
    first, number = distinct_rows(np.ascontiguousarray(V[kept] + 0.0))
    index = np.full(n, -1, dtype=np.int64)
    index[kept] = number
    V_out = V[kept[first]]
    return CleanResult(V=V_out, F=index[F], index=index,
                       dropped=int(n - len(kept)), merged=int(len(kept) - len(first)))


def prepare_clean(mesh, F=None):
    """Clean a mesh given in any form, then validate it.

    What ``parameterize(..., clean=True)`` does before mapping.

    Parameters
    ----------
    mesh : MeshCheck, (n, 3) array_like, path, mesh object or (V, F) pair
        As :func:`spherical.mesh.validate.prepare` takes it.
    F : (m, 3) array_like of int, optional
        Faces, when ``mesh`` is the vertex array.

    Returns
    -------
    check : MeshCheck
        The validated cleaned mesh (``mesh`` itself when it is a MeshCheck
        that cleaning does not change).
    cleaning : CleanResult

    Raises
    ------
    MeshError
        The cleaned mesh is still not valid (the error names what is left).
    """
    if isinstance(mesh, MeshCheck):
        if F is not None:
            return prepare(mesh, F)  # raises: a MeshCheck holds its faces
        V, F = mesh.V, mesh.F
    elif F is None:
        from .convert import mesh_arrays

        V, F = mesh_arrays(mesh)
    else:
        V = mesh
    cleaning = clean_mesh(V, F)
    if isinstance(mesh, MeshCheck) and not cleaning.changed:
        return mesh, cleaning
    return prepare(cleaning.V, cleaning.F), cleaning
