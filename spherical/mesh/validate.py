"""Input checks, done once at the outer layer of every public entry point.

:func:`check_arrays` checks the array form (shape, dtype, index range, finite
values) and returns clean copies; :func:`mesh_info` measures every topological
fact without raising; :func:`validate_mesh` raises the first problem that stops
a closed genus-0 method.  ``cutting`` and ``remesh`` reuse these functions.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import errors
from .errors import SHOW, first_indices
from .geometry import bbox_diagonal, distinct_rows, face_normals, norms
from .topology import (
    directed_edges,
    edge_loops,
    face_components,
    unique_edges,
    vertex_fans,
)

__all__ = ["check_arrays", "check_sphere_points", "check_orientation", "mesh_info",
           "validate_mesh", "diagnose", "Diagnosis", "prepare", "MeshCheck",
           "HalfEdges", "COORDINATE_RANGE", "check_values", "check_indices"]

#: The coordinates float64 geometry handles: the largest absolute coordinate
#: must be at most ``COORDINATE_RANGE[1]`` and the extent of a mesh (its
#: largest bounding-box side), when not zero, at least
#: ``COORDINATE_RANGE[0]``.  Face areas are squares of lengths and their
#: norms pass through fourth powers, which leave float64's range (about
#: 1e-308 to 1e308) beyond these bounds.
COORDINATE_RANGE = (1e-75, 1e75)


def _check_range(V):
    """Raise :class:`~spherical.mesh.errors.CoordinateRangeError` when the
    coordinates of the finite array ``V`` leave :data:`COORDINATE_RANGE`
    (measured without forming any square)."""
    lo, hi = COORDINATE_RANGE
    big = np.abs(V).max(axis=1)
    top = float(big.max())
    if top > hi:
        bad = np.flatnonzero(big > hi)
        raise errors.CoordinateRangeError(
            f"coordinates too large for float64 geometry: {len(bad)} vertices "
            f"have a coordinate beyond {hi:.0e} (largest {top:.3g}), first at "
            f"vertices {first_indices(bad)}; areas would overflow: scale the "
            f"mesh down (e.g. V / {top:.0e}; every map is scale-invariant) and "
            "move it near the origin",
            indices=bad[:SHOW],
        )
    extent = float((V.max(axis=0) - V.min(axis=0)).max())
    if 0.0 < extent < lo:
        raise errors.CoordinateRangeError(
            f"coordinates too small for float64 geometry: the mesh spans "
            f"{extent:.3g}, below {lo:.0e}; areas would underflow to zero: scale "
            f"it up (e.g. V * {1.0 / extent:.0e}; every map is scale-invariant)",
        )


def _shape_text(shape):
    return "(" + ", ".join("..." if d is Ellipsis else "k" if d is None else str(d)
                           for d in shape) + ("," if len(shape) == 1 else "") + ")"


def _shape_ok(actual, shape):
    if shape and shape[0] is Ellipsis:
        tail = shape[1:]
        return len(actual) >= len(tail) and all(
            d is None or a == d for a, d in zip(actual[len(actual) - len(tail):],
                                                tail))
    return len(actual) == len(shape) and all(
        d is None or a == d for a, d in zip(actual, shape))


def _as_array(A, name):
    try:
        return np.asarray(A)
    except Exception as exc:  # ragged lists and the like
        raise errors.ArrayShapeError(
            f"{name} must be an array: could not convert it ({exc})") from exc


def check_values(A, shape, *, name, finite=True, what="row"):
    """Check an array of real numbers and return a float64 copy.

    Parameters
    ----------
    A : array_like
    shape : tuple of int, None or Ellipsis
        The shape required: an int fixes an axis, None lets it have any
        length, a leading Ellipsis allows any leading axes (``(..., 2)``).
    name : str
        How messages call the array.
    finite : bool, default: True
        Refuse NaN and infinite values.
    what : str, default: "row"
        What a row (first axis) is, for the message (``"face"``, ``"vertex"``).

    Returns
    -------
    numpy float64 array
        A C-contiguous copy (the caller's array is never modified).

    Raises
    ------
    ArrayShapeError
        Not real numbers (strings, objects, booleans) or not of ``shape``.
    NonFiniteError
        With ``finite``, a NaN or infinite value (the message gives the first
        row).

    Examples
    --------
    >>> check_values([[0, 1], [2, 3]], (None, 2), name="UV").dtype
    dtype('float64')
    """
    a = _as_array(A, name)
    if a.dtype.kind not in "fiu" or a.dtype == bool:
        raise errors.ArrayShapeError(
            f"{name} must hold real numbers, found dtype {a.dtype}; pass a "
            f"{_shape_text(shape)} float64 array")
    if not _shape_ok(a.shape, shape):
        tail = (f" (a last axis of length {shape[-1]})"
                if shape and shape[0] is Ellipsis else "")
        raise errors.ArrayShapeError(
            f"{name} must have shape {_shape_text(shape)}{tail}, found {a.shape}")
    out = np.array(a, dtype=np.float64, order="C", copy=True)
    if finite and out.size:
        rows = out.reshape(len(out), -1) if out.ndim > 1 else out[:, None]
        bad = np.flatnonzero(~np.isfinite(rows).all(axis=1))
        if len(bad):
            plural = "vertices" if what == "vertex" else what + "s"
            raise errors.NonFiniteError(
                f"{name} has NaN or infinite values in {len(bad)} "
                f"{what if len(bad) == 1 else plural}, first at {what} "
                f"{first_indices(bad)}; remove or repair them",
                indices=bad[:SHOW])
    return out


def check_indices(I, n, shape, *, name, what="vertices"):
    """Check an array of indices into ``n`` items and return an int64 copy.

    Parameters
    ----------
    I : array_like of int
    n : int or None
        The number of items indexed (None: any index >= 0).
    shape : tuple of int, None or Ellipsis
        As in :func:`check_values`.
    name : str
        How messages call the array.
    what : str, default: "vertices"
        What the indices count, for the message.

    Returns
    -------
    numpy int64 array

    Raises
    ------
    ArrayShapeError
        Not integers or not of ``shape``.
    FaceIndexError
        An index is negative or not less than ``n`` (the message gives the
        first offending rows).

    Examples
    --------
    >>> check_indices([[0, 1]], 3, (None, 2), name="edges").tolist()
    [[0, 1]]
    """
    a = _as_array(I, name)
    if a.size == 0 and a.dtype.kind == "f":
        a = a.astype(np.int64)  # an empty list is an empty index array
    if a.dtype.kind not in "iu" or a.dtype == bool:
        raise errors.ArrayShapeError(
            f"{name} must hold integers, found dtype {a.dtype}; pass a "
            f"{_shape_text(shape)} int64 array")
    if not _shape_ok(a.shape, shape):
        raise errors.ArrayShapeError(
            f"{name} must have shape {_shape_text(shape)}, found {a.shape}")
    out = np.array(a, dtype=np.int64, order="C", copy=True)
    if out.size:
        rows = out.reshape(len(out), -1) if out.ndim > 1 else out[:, None]
        wrong = (rows < 0) if n is None else ((rows < 0) | (rows >= n))
        bad = np.flatnonzero(wrong.any(axis=1))
        if len(bad):
            span = "below 0" if n is None else f"outside 0..{n - 1}"
            raise errors.FaceIndexError(
                f"index out of range: {len(bad)} rows of {name} refer to {what} "
                f"{span}, first at rows {first_indices(bad)} "
                f"({name}[{int(bad[0])}] = {out[bad[0]].tolist()}); check that "
                f"{name} is 0-based and matches its {what}",
                indices=bad[:SHOW])
    return out


def check_arrays(V, F):
    """Check the array form of a mesh and return float64 / int64 copies.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Triangles, indices into ``V``.

    Returns
    -------
    V : (n, 3) numpy float64 array
        A C-contiguous copy (the caller's array is never modified).
    F : (m, 3) numpy int64 array
        A C-contiguous copy.

    Raises
    ------
    ArrayShapeError
        ``V`` is not (n, 3) real numbers or ``F`` is not (m, 3) integers.
    EmptyMeshError
        No vertices or no faces.
    FaceIndexError
        A face index is negative or not less than ``n``.
    NonFiniteError
        A coordinate is NaN or infinite.
    CoordinateRangeError
        Coordinates beyond :data:`COORDINATE_RANGE` (a subclass of
        NonFiniteError: areas would not be finite).
    """
    try:
        Va = np.asarray(V)
        Fa = np.asarray(F)
    except Exception as exc:  # ragged lists and the like
        raise errors.ArrayShapeError(
            f"V and F must be arrays: could not convert them ({exc})"
        ) from exc
    if Va.dtype.kind not in "fiu" or Va.dtype == bool:
        raise errors.ArrayShapeError(
            f"V must hold real numbers, found dtype {Va.dtype}; "
            "pass an (n, 3) float64 array"
        )
    if Fa.dtype.kind not in "iu" or Fa.dtype == bool:
        raise errors.ArrayShapeError(
            f"F must hold integers, found dtype {Fa.dtype}; "
            "pass an (m, 3) int64 array (e.g. F.astype(np.int64))"
        )
    if Va.size == 0 or Fa.size == 0:
        raise errors.EmptyMeshError(
            f"mesh is empty: {len(Va) if Va.ndim else 0} vertices and "
            f"{len(Fa) if Fa.ndim else 0} faces; a closed surface needs at "
            "least 4 vertices and 4 triangles"
        )
    if Va.ndim != 2 or Va.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"V must have shape (n, 3), found {Va.shape}"
        )
    if Fa.ndim != 2 or Fa.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"F must have shape (m, 3) (triangles), found {Fa.shape}; "
            "triangulate polygons first"
        )
    n = len(Va)
    Vc = np.array(Va, dtype=np.float64, order="C", copy=True)
    Fc = np.array(Fa, dtype=np.int64, order="C", copy=True)
    bad = np.flatnonzero(((Fc < 0) | (Fc >= n)).any(axis=1))
    if len(bad):
        raise errors.FaceIndexError(
            f"face index out of range: {len(bad)} faces refer to vertices "
            f"outside 0..{n - 1}, first at faces {first_indices(bad)} "
            f"(face {int(bad[0])} = {Fc[bad[0]].tolist()}); "
            "check that F is 0-based and matches V",
            indices=bad[:SHOW],
        )
    badv = np.flatnonzero(~np.isfinite(Vc).all(axis=1))
    if len(badv):
        raise errors.NonFiniteError(
            f"non-finite coordinates: {len(badv)} vertices have NaN or "
            f"infinite coordinates, first at vertices {first_indices(badv)}; "
            "remove or repair them",
            indices=badv[:SHOW],
        )
    _check_range(Vc)
    return Vc, Fc


def check_orientation(orientation):
    """``orientation`` as the int +1 or -1, or a MeshError saying what it must be."""
    try:
        ok = not isinstance(orientation, (bool, np.bool_)) and orientation in (1, -1)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise errors.MeshError(
            f"orientation must be +1 (faces wound outward) or -1 (wound "
            f"inward), found {orientation!r}; use validate_mesh(V, F)."
            "orientation"
        )
    return int(orientation)


def check_sphere_points(S, *, n=None, name="S", tol=1e-6):
    """Check an array of points on the unit sphere and return a normalised copy.

    Parameters
    ----------
    S : (k, 3) array_like of float
        Unit vectors (a spherical map: one per vertex).
    n : int, optional
        The number of rows required (the vertices of the mesh it maps).
    name : str, default: "S"
        The name used in messages.
    tol : float, default: 1e-6
        Largest accepted | |s| - 1 |.

    Returns
    -------
    S : (k, 3) numpy float64 array
        A copy, each row divided by its norm.

    Raises
    ------
    ArrayShapeError
        Not numbers, not (k, 3) (or not ``n`` rows), or not unit vectors.
    NonFiniteError
        A row has NaN or infinite coordinates.
    """
    try:
        Sa = np.asarray(S)
    except Exception as exc:  # ragged lists and the like
        raise errors.ArrayShapeError(
            f"{name} must be an (n, 3) float array of unit vectors: could not "
            f"convert it ({exc})"
        ) from exc
    if Sa.dtype.kind not in "fiu" or Sa.dtype == bool:
        raise errors.ArrayShapeError(
            f"{name} must be an (n, 3) float array of unit vectors: could not "
            f"convert dtype {Sa.dtype} to numbers"
        )
    rows = "n" if n is None else str(int(n))
    if Sa.ndim != 2 or Sa.shape[1] != 3 or (n is not None and len(Sa) != n):
        raise errors.ArrayShapeError(
            f"{name} must have shape ({rows}, 3)"
            + ("" if n is None else ", the shape of V (one unit vector per vertex)")
            + f", found {Sa.shape}"
        )
    Sc = np.array(Sa, dtype=np.float64)
    bad = np.flatnonzero(~np.isfinite(Sc).all(axis=1))
    if len(bad):
        raise errors.NonFiniteError(
            f"{name} has {len(bad)} non-finite rows, first at vertex "
            f"{int(bad[0])}; pass the output of a spherical method",
            indices=bad[:SHOW],
        )
    r = np.linalg.norm(Sc, axis=1)
    bad = np.flatnonzero(np.abs(r - 1.0) > tol)
    if len(bad):
        raise errors.ArrayShapeError(
            f"{name} is not made of unit vectors: {len(bad)} rows have norm off 1 "
            f"by more than {tol:g}, first at vertex {int(bad[0])} (norm "
            f"{r[bad[0]]:.6g}); a spherical map must hold unit vectors: "
            "normalise it or recompute it",
            indices=bad[:SHOW],
        )
    return Sc / r[:, None]


@dataclass(frozen=True)
class HalfEdges:
    """The half-edges of a closed, edge-manifold, consistently oriented mesh.

    Half-edge ``h = 3 f + c`` runs from ``F[f, c]`` to ``F[f, (c + 1) % 3]``.
    ``indptr`` and ``indices`` are the CSR pattern of the directed edge
    graph (row: tail, column: head, sorted), which is also the pattern of
    every symmetric edge-weight matrix of the mesh; ``slot`` is the half-edge
    at each CSR entry and ``twin[h]`` the half-edge running the other way.
    """

    indptr: np.ndarray
    indices: np.ndarray
    slot: np.ndarray
    twin: np.ndarray

    def matrix(self, values):
        """The sparse matrix with ``values[h]`` at (tail, head) of each ``h``."""
        import scipy.sparse as sp

        n = len(self.indptr) - 1
        return sp.csr_matrix((np.asarray(values)[self.slot], self.indices.copy(),
                              self.indptr.copy()), shape=(n, n))

    def edges(self):
        """The unique edges ``(i, j)``, ``i < j``, sorted (as ``unique_edges``)."""
        n = len(self.indptr) - 1
        rows = np.repeat(np.arange(n, dtype=np.int64), np.diff(self.indptr))
        up = self.indices > rows
        return np.stack([rows[up], self.indices[up].astype(np.int64)], axis=1)


@dataclass
class MeshCheck:
    """A validated closed genus-0 mesh and the facts found while checking it.

    Attributes
    ----------
    V : (n, 3) numpy float64 array
        Copy of the vertices.
    F : (m, 3) numpy int64 array
        Copy of the faces, as given.
    orientation : int
        +1 when the faces are wound counter-clockwise seen from outside
        (positive signed volume), -1 when they are wound inward; +1 too, with
        a warning, for a flat mesh (no enclosed volume: the winding cannot be
        told, the faces are taken as given).
    signed_volume : float
        Signed volume of the faces as given.
    n_edges : int
        Number of edges.
    bbox_diagonal : float
        Length of the bounding-box diagonal.
    warnings : list of str
        Things a user should know that are not errors (inward winding, a
        flat mesh).
    halfedges : HalfEdges or None
        The half-edges of ``F`` grouped by the check, for methods to reuse
        (None on a check built by hand).
    double_areas : (m,) numpy float64 array or None
        Twice the area of each face, ``|(b - a) x (c - a)|`` over ``F``, as
        the check measured it (None on a check built by hand).
    """

    V: np.ndarray
    F: np.ndarray
    orientation: int
    signed_volume: float
    n_edges: int
    bbox_diagonal: float
    warnings: list = field(default_factory=list)
    halfedges: "HalfEdges | None" = field(default=None, repr=False)
    double_areas: "np.ndarray | None" = field(default=None, repr=False)

    @property
    def F_outward(self):
        """The faces wound outward (``F`` itself, or ``F`` reversed if inward)."""
        return self.F if self.orientation > 0 else self.F[:, ::-1].copy()


#: A closed mesh whose signed volume is below this fraction of the sum of
#: its tetrahedra's absolute volumes encloses nothing (it is flat, within
#: rounding): its winding cannot be told from the geometry.
FLAT_VOLUME = 1e-11


def _signed_volume(V, F, normals=None, *, absolute=False):
    """Signed volume enclosed by the faces; ``normals``: ``(b - a) x (c - a)``
    per face when the caller has them (``(a - o) . ((b - a) x (c - a))`` is
    the tetrahedron ``(o, a, b, c)``'s determinant).  With ``absolute``, also
    the sum of the tetrahedra's absolute volumes."""
    a = V[F[:, 0]]
    if normals is None:
        normals = face_normals(V, F)
    center = V.mean(axis=0)
    t = np.einsum("ij,ij->i", a - center, normals)
    vol = float(t.sum() / 6.0)
    if absolute:
        return vol, float(np.abs(t).sum() / 6.0)
    return vol


def _geometry(V, F, rep, info, problems, zero_area_tol):
    """Zero-area faces, signed volume and orientation, into ``info`` and
    ``problems`` (``rep``: faces that repeat an index, reported already)."""
    diag = info["bbox_diagonal"]
    # zero-area faces
    normals = face_normals(V, F)
    dbl = norms(normals)
    info["_double_areas"] = dbl
    zero = np.flatnonzero(dbl <= 2.0 * zero_area_tol * diag * diag)
    zero = np.setdiff1d(zero, rep)
    info["zero_area_faces"] = int(len(zero))
    if len(zero):
        problems.append((
            errors.DegenerateFaceError,
            f"degenerate faces: {len(zero)} faces have zero area, first at "
            f"faces {first_indices(zero)} (face {int(zero[0])} = "
            f"{F[zero[0]].tolist()}); collapse or remove them",
            zero,
        ))

    vol, total = _signed_volume(V, F, normals, absolute=True)
    info["signed_volume"] = vol
    # an open mesh gets the sign of its volume too (about its centroid)
    info["orientation"] = ("inconsistent" if info["inconsistent_edges"]
                           else "flat" if abs(vol) <= FLAT_VOLUME * total
                           else "outward" if vol > 0 else "inward")


def _sphere_fast_path(V, F, rep, info, zero_area_tol):
    """The analysis of a mesh that is a closed, edge-manifold, consistently
    oriented, connected surface of Euler characteristic 2 with every vertex
    used, from one grouping of its half-edges; None when any of that fails
    (the full analysis then finds and words the problems).

    Every half-edge ``(i, j)`` appears once and so does its reverse ``(j,
    i)``: each edge has two faces traversing it in opposite directions (no
    boundary, no non-manifold edge, consistent orientation).  Faces are
    edge-connected, every vertex starts a half-edge and ``n - m / 2 = 2``, so
    no vertex joins two fans (see the full analysis) and, with more than two
    faces, no two faces repeat a vertex set (same winding repeats a
    half-edge; opposite winding makes a closed two-face component).
    """
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components

    n, m = len(V), len(F)
    if m <= 2 or len(rep) or n >= 2**31 or (3 * m) % 2:
        return None
    if n - m // 2 != 2:  # Euler characteristic n - 3m/2 + m
        return None
    # half-edge h = 3 f + c runs from F[f, c] to F[f, (c + 1) % 3]
    tail = F.ravel()
    head = F[:, [1, 2, 0]].ravel()
    ids = np.arange(3 * m, dtype=np.int64)
    A = sp.csr_matrix((ids, (tail, head)), shape=(n, n))
    A.sum_duplicates()
    if A.nnz != 3 * m or not np.all(np.diff(A.indptr) > 0):
        return None  # a repeated half-edge, or a vertex that starts none
    At = A.T.tocsr()  # the reverses, in the same (row, column) order if present
    At.sort_indices()
    if not (np.array_equal(A.indptr, At.indptr)
            and np.array_equal(A.indices, At.indices)):
        return None
    twin = np.empty(3 * m, dtype=np.int64)
    twin[A.data] = At.data
    # face f's neighbours are the faces of its half-edges' twins: row f of
    # the face graph is entries 3f..3f+2, with no assembly (it is symmetric)
    G = sp.csr_matrix((np.ones(3 * m, dtype=np.int8), twin // 3,
                       np.arange(0, 3 * m + 1, 3)), shape=(m, m))
    if connected_components(G, directed=False)[0] != 1:
        return None
    info["_halfedges"] = HalfEdges(indptr=A.indptr, indices=A.indices,
                                   slot=A.data, twin=twin)
    info.update(
        degenerate_faces=0, duplicate_faces=0, n_edges=3 * m // 2,
        non_manifold_edges=0, components=1, boundary_edges=0,
        boundary_loops=0, closed=True, inconsistent_edges=0,
        unreferenced_vertices=0, non_manifold_vertices=0, manifold=True,
        euler=2, genus=0,
    )
    problems = []
    _geometry(V, F, rep, info, problems, zero_area_tol)
    info["problems"] = problems
    return info


#: How the advice of an error names the cleaning (spherical.mesh.clean); the
#: command line says ``--clean`` (spherical.cli.common.command_words).
_CLEAN = "parameterize(..., clean=True)"


def _coincident(V, F, labels=None):
    """For an error's advice: ``(count, a, b)`` of the used vertices that
    share their exact position with another used vertex (of another face
    component when ``labels``, per face, is given), ``a`` and ``b`` a first
    such pair; ``(0, None, None)`` when there are none."""
    used = np.unique(F)
    first, number = distinct_rows(V[used] + 0.0)
    owner = first[number]  # the first used vertex of each one's position
    twin = np.flatnonzero(used != used[owner])  # not the first of its position
    if labels is not None and len(twin):
        comp = np.empty(len(V), dtype=np.int64)
        comp[F.ravel()] = np.repeat(labels, 3)
        twin = twin[comp[used[twin]] != comp[used[owner[twin]]]]
    if not len(twin):
        return 0, None, None
    b = int(used[twin[0]])
    return len(twin), int(used[owner[twin[0]]]), b


def _analyse(V, F, *, zero_area_tol=1e-12):
    """All facts about a mesh with valid arrays; problems as (class, message)."""
    n, m = len(V), len(F)
    info = {"n_vertices": n, "n_faces": m}
    problems = []

    diag = bbox_diagonal(V)
    info["bbox_diagonal"] = diag

    # repeated indices
    rep = np.flatnonzero(
        (F[:, 0] == F[:, 1]) | (F[:, 1] == F[:, 2]) | (F[:, 2] == F[:, 0])
    )
    fast = _sphere_fast_path(V, F, rep, info, zero_area_tol)
    if fast is not None:
        return fast
    info["degenerate_faces"] = int(len(rep))
    if len(rep):
        problems.append((
            errors.DegenerateFaceError,
            f"degenerate faces: {len(rep)} faces repeat a vertex index, first "
            f"at faces {first_indices(rep)} (face {int(rep[0])} = "
            f"{F[rep[0]].tolist()}); remove them",
            rep,
        ))

    # duplicate faces (same vertex set, any order or winding)
    Fs = np.sort(F, axis=1)
    if float(n) ** 3 < 2.0**62:
        key = (Fs[:, 0] * n + Fs[:, 1]) * n + Fs[:, 2]
        sk = np.sort(key)
        if (sk[1:] == sk[:-1]).any():  # the common case needs the sort only
            _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
        else:
            inv, cnt = np.arange(m), np.ones(m, dtype=np.int64)
    else:
        _, inv, cnt = np.unique(Fs, axis=0, return_inverse=True, return_counts=True)
    inv = inv.ravel()
    dup = np.flatnonzero(cnt[inv] > 1)
    info["duplicate_faces"] = int(len(dup) - len(np.unique(inv[dup])))
    if len(dup):
        problems.append((
            errors.DuplicateFaceError,
            f"duplicate faces: {info['duplicate_faces']} faces repeat the vertices "
            f"of another face, first at faces {first_indices(dup)} (face "
            f"{int(dup[0])} = {F[dup[0]].tolist()}); remove the copies "
            "(e.g. igl.resolve_duplicated_faces)",
            dup,
        ))

    H = directed_edges(F)
    E, count, he = unique_edges(F, n_vertices=n, halfedges=H)
    info["n_edges"] = int(len(E))
    nm_edges = np.flatnonzero(count > 2)
    info["non_manifold_edges"] = int(len(nm_edges))
    if len(nm_edges):
        e0 = E[nm_edges[0]]
        problems.append((
            errors.NonManifoldEdgeError,
            f"non-manifold edges: {len(nm_edges)} edges are shared by more "
            f"than two faces, first edge ({int(e0[0])}, {int(e0[1])}) with "
            f"{int(count[nm_edges[0]])} faces; split or remove the extra faces",
            E[nm_edges[:SHOW]],
        ))

    k, labels = face_components(F, halfedge_edge=he)
    info["components"] = k
    if k > 1:
        sizes = np.bincount(labels)
        second = int(np.argsort(-sizes)[1])
        f2 = int(np.flatnonzero(labels == second)[0])
        touching, a, b = _coincident(V, F, labels)
        advice = ("map each piece on its own (e.g. trimesh.Trimesh.split) or "
                  "keep the largest")
        if touching:
            advice = (f"the pieces touch at {touching} exactly coincident "
                      f"vertices (vertex {b} is at the place of vertex {a}): "
                      f"merge them ({_CLEAN})")
        problems.append((
            errors.ComponentsError,
            f"several components: the faces form {k} connected pieces "
            f"(largest {int(sizes.max())} faces, next {int(sizes[second])} "
            f"faces starting at face {f2}); {advice}",
            np.array([f2]),
        ))

    bnd = H[count[he] == 1]
    loops = edge_loops(bnd, n)
    info["boundary_edges"] = int(len(bnd))
    info["boundary_loops"] = len(loops)
    info["closed"] = len(bnd) == 0
    if len(bnd):
        first_v = int(loops[0].min())
        seam, a, b = _coincident(V, bnd)
        advice = ("fill the holes (e.g. trimesh.repair.fill_holes) before "
                  "mapping to the sphere")
        if seam:
            advice = (f"{seam} boundary vertices lie exactly on other vertices "
                      f"(vertex {b} on vertex {a}): a seam stored twice; merge "
                      f"them ({_CLEAN}), or fill the holes (e.g. "
                      "trimesh.repair.fill_holes)")
        problems.append((
            errors.OpenBoundaryError,
            f"mesh is not closed: {len(loops)} boundary loop"
            f"{'s' if len(loops) != 1 else ''} ({len(bnd)} edges), first at "
            f"vertex {first_v}; {advice}",
            np.array([int(lp.min()) for lp in loops[:SHOW]]),
        ))

    # orientation consistency: an edge whose two faces traverse it in the
    # same direction (the signed count of its half-edges, +1 from the lower
    # vertex and -1 from the higher, is then +-2 instead of 0)
    if not len(nm_edges):
        sign = np.where(H[:, 0] < H[:, 1], 1.0, -1.0)
        net = np.bincount(he, weights=sign, minlength=len(E))
        same = np.flatnonzero((count == 2) & (np.abs(net) == 2))
        twice = np.where(net[same] > 0, E[same, 0] * n + E[same, 1],
                         E[same, 1] * n + E[same, 0])
        twice = np.sort(twice)
        info["inconsistent_edges"] = int(len(twice))
        if len(twice):
            a, b = int(twice[0] // n), int(twice[0] % n)
            hkey = H[:, 0] * n + H[:, 1]
            fa = np.flatnonzero((hkey == twice[0]))[:2] % m
            problems.append((
                errors.OrientationError,
                f"inconsistent orientation: {len(twice)} edges are traversed "
                f"in the same direction by both their faces, first edge "
                f"({a}, {b}) in faces {first_indices(fa)}; re-orient the faces "
                "consistently (e.g. igl.bfs_orient or trimesh.repair.fix_winding)",
                np.stack([twice // n, twice % n], axis=1)[:SHOW],
            ))
    else:
        info["inconsistent_edges"] = None

    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    unref = np.flatnonzero(~used)
    info["unreferenced_vertices"] = int(len(unref))

    n_used = int(used.sum())
    chi = n_used - len(E) + m
    if not len(nm_edges) and not len(bnd) and k == 1 and chi == 2:
        # no vertex can join two fans: splitting such vertices would give a
        # connected closed surface of Euler characteristic above 2
        info["non_manifold_vertices"] = 0
    elif not len(nm_edges):
        fans = vertex_fans(F, n, halfedge_edge=he)
        nm_v = np.flatnonzero(fans > 1)
        info["non_manifold_vertices"] = int(len(nm_v))
        if len(nm_v):
            problems.append((
                errors.NonManifoldVertexError,
                f"non-manifold vertices: {len(nm_v)} vertices join more than "
                f"one fan of faces, first at vertex {first_indices(nm_v)} (vertex "
                f"{int(nm_v[0])} at {V[nm_v[0]].tolist()} joins "
                f"{int(fans[nm_v[0]])} fans); split them "
                "(e.g. igl.split_nonmanifold)",
                nm_v,
            ))
    else:
        info["non_manifold_vertices"] = None
    info["manifold"] = info["non_manifold_edges"] == 0 and info[
        "non_manifold_vertices"
    ] == 0

    info["euler"] = int(chi)
    info["genus"] = None
    if info["closed"] and info["manifold"] and k == 1:
        info["genus"] = (2 - chi) / 2 if chi % 2 else (2 - chi) // 2
        if chi != 2:
            problems.append((
                errors.GenusError,
                f"genus is not 0: Euler characteristic {chi} gives genus "
                f"{info['genus']} ({int(info['genus'])} handle"
                f"{'' if int(info['genus']) == 1 else 's'}); a sphere map "
                "needs a topological sphere: cut the handles or use a "
                "method for higher genus",
                None,
            ))

    if len(unref):
        problems.append((
            errors.UnreferencedVertexError,
            f"unreferenced vertices: {len(unref)} vertices belong to no face, "
            f"first at vertices {first_indices(unref)}; drop them ({_CLEAN}; "
            "or igl.remove_unreferenced)",
            unref,
        ))

    _geometry(V, F, rep, info, problems, zero_area_tol)
    info["problems"] = problems
    return info


def mesh_info(V, F):
    """Measure the topology of a mesh without raising on its problems.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int

    Returns
    -------
    info : dict
        ``n_vertices``, ``n_faces``, ``n_edges``, ``closed``,
        ``boundary_loops``, ``boundary_edges``, ``manifold``,
        ``non_manifold_edges``, ``non_manifold_vertices``, ``components``,
        ``euler``, ``genus`` (None unless closed, manifold and connected),
        ``orientation`` ('outward', 'inward', 'flat': no enclosed volume, so
        the winding cannot be told, or 'inconsistent'),
        ``signed_volume``, ``degenerate_faces``, ``zero_area_faces``,
        ``duplicate_faces``, ``unreferenced_vertices``, ``bbox_diagonal`` and
        ``problems``: a list of ``{"error": class name, "message": str}``.

    Raises
    ------
    MeshError
        Only for problems of the arrays themselves (see :func:`check_arrays`).
    """
    V, F = check_arrays(V, F)
    return _public_info(_analyse(V, F))


def _public_info(info):
    """The analysis with its problems as ``{"error", "message"}`` dicts."""
    info.pop("_halfedges", None)
    info.pop("_double_areas", None)
    info["problems"] = [
        {"error": cls.__name__, "message": msg} for cls, msg, _ in info["problems"]
    ]
    return info


def validate_mesh(V, F):
    """Check that a mesh is a closed, manifold, connected genus-0 surface.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Triangles.

    Returns
    -------
    check : MeshCheck
        Copies of ``V`` and ``F`` and the facts found (orientation, signed
        volume, warnings).  Inward winding is not an error: it is reported in
        ``check.orientation`` and ``check.warnings``.

    Raises
    ------
    MeshError
        The first problem found, as one of its subclasses, in this order:
        array form (:func:`check_arrays`), repeated indices, duplicate faces,
        non-manifold edges, several components, open boundary, inconsistent
        orientation, non-manifold vertices, genus, unreferenced vertices,
        zero-area faces.  When there are several problems the message says so.

    Examples
    --------
    >>> import numpy as np
    >>> from spherical import icosphere, validate_mesh
    >>> V, F = icosphere(1)
    >>> validate_mesh(V, F).orientation
    1
    >>> validate_mesh(V, F[:, ::-1]).orientation
    -1
    """
    V, F = check_arrays(V, F)
    return _check_from(V, F, _analyse(V, F))


@dataclass
class Diagnosis:
    """Every fact about a mesh and, when it is valid, its :class:`MeshCheck`.

    Attributes
    ----------
    info : dict
        As :func:`mesh_info` returns it (``problems`` lists every problem).
    check : MeshCheck or None
        The validated mesh, or None when a problem stops a closed genus-0
        method.
    error : MeshError or None
        The error :func:`validate_mesh` would raise (the first problem).
    """

    info: dict
    check: "MeshCheck | None" = None
    error: "errors.MeshError | None" = None

    @property
    def valid(self):
        """True when the mesh is a valid closed genus-0 mesh."""
        return self.check is not None


def diagnose(V, F):
    """Measure a mesh and validate it in one pass, without raising on its problems.

    Parameters
    ----------
    V : (n, 3) array_like of float
    F : (m, 3) array_like of int

    Returns
    -------
    Diagnosis
        The facts of :func:`mesh_info` and, for a valid mesh, the
        :class:`MeshCheck` of :func:`validate_mesh` (nothing is measured
        twice).

    Raises
    ------
    MeshError
        Only for problems of the arrays themselves (see :func:`check_arrays`).
    """
    V, F = check_arrays(V, F)
    info = _analyse(V, F)
    try:
        check, error = _check_from(V, F, info), None
    except errors.MeshError as exc:
        check, error = None, exc
    return Diagnosis(info=_public_info(info), check=check, error=error)


def _check_from(V, F, info):
    """The MeshCheck of arrays already analysed by :func:`_analyse`, or the
    first problem raised."""
    problems = info["problems"]
    if problems:
        cls, msg, idx = problems[0]
        if len(problems) > 1:
            others = sorted({c.__name__ for c, _, _ in problems[1:]} - {cls.__name__})
            if others:
                msg += f" (also found: {', '.join(others)})"
        raise cls(msg, indices=None if idx is None else np.asarray(idx)[:SHOW])
    flat = info["orientation"] == "flat"
    orientation = 1 if flat or info["signed_volume"] > 0 else -1
    warnings = []
    if flat:
        warnings.append(
            "the mesh encloses no volume (it is flat: signed volume "
            f"{info['signed_volume']:.3g}, zero within rounding), so its winding "
            "cannot be told from the geometry; the faces are taken as wound "
            "outward and flips are counted relative to that winding"
        )
    elif orientation < 0:
        warnings.append(
            "faces are wound inward (negative signed volume); the map keeps the "
            "faces as given and flips are counted relative to that winding"
        )
    return MeshCheck(
        V=V,
        F=F,
        orientation=orientation,
        signed_volume=info["signed_volume"],
        n_edges=info["n_edges"],
        bbox_diagonal=info["bbox_diagonal"],
        warnings=warnings,
        halfedges=info.get("_halfedges"),
        double_areas=info.get("_double_areas"),
    )


def prepare(mesh, F=None):
    """The validated form of a mesh that every method accepts.

    Parameters
    ----------
    mesh : MeshCheck, (n, 3) array_like, path, trimesh.Trimesh or (V, F) pair
        A :class:`MeshCheck` is returned as it is (nothing is validated
        twice); an array is ``V`` with ``F`` as the second argument; any other
        form is converted by :func:`spherical.mesh.convert.mesh_arrays`.
    F : (m, 3) array_like of int, optional
        Faces, when ``mesh`` is the vertex array.

    Returns
    -------
    check : MeshCheck

    Raises
    ------
    MeshError
        As :func:`validate_mesh`.

    Examples
    --------
    >>> from spherical import icosphere
    >>> from spherical.mesh.validate import prepare
    >>> check = prepare(*icosphere(1))
    >>> prepare(check) is check
    True
    """
    if isinstance(mesh, MeshCheck):
        if F is not None:
            raise errors.ArrayShapeError(
                "a MeshCheck already holds its faces: pass it alone, without F")
        return mesh
    if F is None:
        from .convert import mesh_arrays

        mesh, F = mesh_arrays(mesh)
    return validate_mesh(mesh, F)
