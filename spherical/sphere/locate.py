"""Point location on a spherical triangulation.

For many query directions on the unit sphere, find the face of a spherical map
``(S, F)`` that contains each one, and its barycentric coordinates on the
chordal triangle that the ray from the centre crosses.

:class:`SphereLocator` builds the acceleration structure once and answers many
queries; :func:`locate` is the one-off form.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ..mesh import errors
from ..mesh.errors import SHOW, first_indices
from ..mesh.validate import check_arrays

__all__ = ["SphereLocator", "locate"]

_CELLS_PER_FACE = 8.0  # automatic grid: about this many cells per mesh face
_AUTO_MAX = 1024  # automatic grid: at most this many cells along a cube edge
_MAX_TOL = 1e-6  # above this the containment test stops meaning "on the face"
_PAIR_CHUNK = 1 << 21  # (face, cell) or (query, face) pairs handled at once
_ROUNDS = 4  # candidates tested one round at a time before the ragged pass
_SPLIT = 8  # a grid cell listing more faces than this is split in 2 x 2
_LEVELS = 10  # at most this many splits below the base grid
_GROWTH = 1.5  # a split may list this many times the cell's entries in all
_SHRINK = 0.75  # ... or more if its longest child list is this much shorter
_NEAREST = 16  # candidates of a query whose cell lists no face




def _check_queries(Q):
    """Validate query directions; return them as a (3, q) float64 array."""
    try:
        Qa = np.asarray(Q)
    except Exception as exc:  # ragged lists and the like
        raise errors.ArrayShapeError(
            f"Q must be an array of query points: could not convert it ({exc})"
        ) from exc
    if Qa.dtype.kind not in "fiu" or Qa.dtype == bool:
        raise errors.ArrayShapeError(
            f"Q must hold real numbers, found dtype {Qa.dtype}; "
            "pass a (q, 3) float64 array"
        )
    if Qa.ndim != 2 or Qa.shape[1] != 3:
        hint = " (for a single point use Q[None, :])" if Qa.shape == (3,) else ""
        raise errors.ArrayShapeError(
            f"Q must have shape (q, 3), found {Qa.shape}{hint}"
        )
    # one transposed float64 copy: the caller's array is never touched and
    # every later step works on contiguous coordinate rows
    Qt = np.array(Qa.T, dtype=np.float64, order="C", copy=True)
    if not np.isfinite(Qt).all():
        bad = np.flatnonzero(~np.isfinite(Qt).all(axis=0))
        raise errors.NonFiniteError(
            f"non-finite queries: {len(bad)} query points have NaN or infinite "
            f"coordinates, first at rows {first_indices(bad)}; remove them",
            indices=bad[:SHOW],
        )
    return Qt


def _cells(Qt, R):
    """Cube face and cell of each direction given as (3, q) coordinate rows.

    Cube face ``2 k + (x_k < 0)`` holds the directions whose largest absolute
    coordinate is axis ``k``; on it the gnomonic coordinates are
    ``u = x_{k+1} / |x_k|`` and ``v = x_{k+2} / |x_k|`` (axes mod 3), both in
    ``[-1, 1]``, and cell ``(i, j)`` of an ``R x R`` grid covers ``u`` in
    ``[-1 + 2 i / R, -1 + 2 (i + 1) / R]`` (same for ``v`` and ``j``).
    Returns ``cube, i, j`` (int64), or ``None, rows, None`` with the rows of
    zero directions.
    """
    q = Qt.shape[1]
    ax, ay, az = np.abs(Qt)
    isx = (ax >= ay) & (ax >= az)
    isy = ~isx & (ay >= az)
    isz = ~(isx | isy)
    cube = np.empty(q, dtype=np.int64)
    ci = np.empty(q, dtype=np.int64)
    cj = np.empty(q, dtype=np.int64)
    half = R / 2.0
    for k, mask in ((0, isx), (1, isy), (2, isz)):
        sel = np.flatnonzero(mask)
        w = Qt[k, sel]
        scale = np.abs(w)
        zero = sel[scale == 0.0]  # only the zero vector has a zero major axis
        if len(zero):
            return None, zero, None
        inv = half / scale
        i = (Qt[(k + 1) % 3, sel] * inv + half).astype(np.int64)
        np.minimum(i, R - 1, out=i)
        np.maximum(i, 0, out=i)
        j = (Qt[(k + 2) % 3, sel] * inv + half).astype(np.int64)
        np.minimum(j, R - 1, out=j)
        np.maximum(j, 0, out=j)
        c = (w < 0).astype(np.int64)
        c += 2 * k
        cube[sel] = c
        ci[sel] = i
        cj[sel] = j
    return cube, ci, cj


class SphereLocator:
    """Locate query directions in a spherical triangulation, built once.

    The sphere is covered by a cube-map grid: 6 cube faces of ``R x R`` cells
    in gnomonic coordinates (central projection onto the cube, in which great
    circles are straight lines).  Every face is listed in each cell its
    spherical triangle meets, by a conservative test that is exact up to a
    tiny margin (bounding box of the face's gnomonic image, and its three
    edge planes against the cell's corners: the separating-axis test).  Cells
    listing more than 8 faces (crowded regions, high-valence vertices) are
    split into 2 x 2 children, up to 10 times (a quadtree per cell).  A query
    finds its cell in constant time, walks down the split cells, and tests the
    few faces listed there, vectorised over all queries.

    Parameters
    ----------
    S : (n, 3) array_like of float
        Vertex positions on the sphere.  Rows are directions: they are
        normalised internally (a copy; the input is never modified).
    F : (m, 3) array_like of int
        Faces, all counter-clockwise seen from outside (``orientation=1``) or
        all clockwise (``orientation=-1``).
    orientation : {1, -1}, default: 1
        Winding of ``F`` on the sphere.  It is checked (see Raises) and
        defines :attr:`n_flipped`; the location itself works with each face's
        own winding, so ``(S, F)`` and ``(S, F[:, ::-1])`` with
        ``orientation=-1`` give the same faces (barycentric columns reversed).
    resolution : int or None, default: None
        Cells along each edge of a cube face (``R``, 1 to 4096).  ``None``
        picks about eight cells per mesh face, ``R = ceil(sqrt(8 m / 6))``
        (at most 1024).  Only speed and memory depend on it, not the answer
        for a query that some face contains.
    tol : float, default: 1e-12
        A face contains a query when its three barycentric coordinates are all
        ``>= -tol``.  Between 0 and 1e-6.

    Attributes
    ----------
    n_faces : int
        Number of faces ``m``.
    orientation : int
        The winding given.
    tol : float
        The containment tolerance.
    resolution : int
        Cells along each edge of a cube face.
    n_cells : int
        Base cells, ``6 R^2``.
    n_nodes : int
        Base cells plus the children of split cells.
    n_entries : int
        Total length of the cell lists (face-cell incidences).
    n_flipped : int
        Faces wound against ``orientation`` on the sphere, or degenerate
        (``orientation * det[a, b, c] <= 0``).  A bijective map has none; a
        map with flips covers some directions several times (or, if it is
        not of degree one, not at all), and :meth:`locate` still returns a
        face for them (see Notes).
    n_degenerate : int
        Faces whose plane passes (to rounding) through the centre: they
        cover no region of the sphere and are never returned.

    Raises
    ------
    ArrayShapeError, EmptyMeshError, FaceIndexError, NonFiniteError
        From :func:`spherical.mesh.validate.check_arrays`.
    DegenerateFaceError
        A vertex used by a face is the zero vector (it has no direction).
    OrientationError
        ``orientation`` is not 1 or -1, or the faces are wound the other way
        round on the sphere (negative total signed volume of the tetrahedra
        centre-a-b-c for ``orientation=1``; the message says which value to
        pass).
    MeshError
        ``tol`` outside ``[0, 1e-6]`` or ``resolution`` not in 1..4096.

    Notes
    -----
    The barycentric coordinates of a direction ``q`` in face ``(a, b, c)``
    are those of the point where the ray ``t q`` meets the plane through
    ``a, b, c``: ``b0 : b1 : b2 = det[q, b, c] : det[a, q, c] : det[a, b, q]``,
    normalised to sum 1 (the ray crosses the chordal triangle, at ``t > 0``,
    iff these three determinants have the sign of ``det[a, b, c]``).  The
    face contains ``q`` when all three are ``>= -tol``; they are then clamped
    to ``>= 0`` and renormalised.  This is the inverse of the barycentric
    pull-back through chordal triangles used for spherical remeshing by
    Praun and Hoppe, "Spherical parametrization and remeshing", SIGGRAPH 2003
    (who locate points by a walk from a hint face; the grid needs no hints).
    The cell test is the separating-axis theorem for convex polygons, valid
    here because the gnomonic projection maps spherical triangles inside a
    hemisphere to planar triangles.

    Ties (a query on an edge or a vertex, contained by several faces) go to
    the face of lowest index, so the answer depends neither on the grid nor
    on the order in which candidates are tested.  On a map with flips, a
    query covered by several faces gets the lowest-index face wound as
    ``orientation`` says, and a flipped face only if no other face contains
    it.  If rounding leaves a query
    in no face, it gets the candidate face of its cell with the largest
    minimum barycentric coordinate (clamped and renormalised; among the 16
    faces with the nearest centroids if its cell lists none, which happens
    only on maps that do not cover the sphere); the ``inside`` output of
    :meth:`locate` tells these queries apart.

    Speed: about 3 to 4 million queries per second of CPU time on one core
    against a 100k-face map (``benchmarks/bench_locate.py``); the build
    takes about half a second to a second.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(subdivisions=2)
    >>> S, F = np.asarray(ico.vertices), np.asarray(ico.faces)
    >>> locator = SphereLocator(S, F)
    >>> Q = np.array([[0.0, 0.0, 1.0], [1.0, 2.0, 3.0]])
    >>> face, bary = locator.locate(Q)
    >>> face.shape, bary.shape
    ((2,), (2, 3))
    >>> bool(np.all(bary >= 0)) and np.allclose(bary.sum(axis=1), 1.0)
    True
    >>> P = np.einsum("qi,qij->qj", bary, S[F[face]])   # on the chordal face
    >>> np.allclose(P / np.linalg.norm(P, axis=1)[:, None],
    ...             Q / np.linalg.norm(Q, axis=1)[:, None])
    True
    """

    def __init__(self, S, F, *, orientation=1, resolution=None, tol=1e-12):
        S, F = check_arrays(S, F)
        if (isinstance(orientation, bool)
                or not isinstance(orientation, (int, np.integer))
                or orientation not in (1, -1)):
            raise errors.OrientationError(
                f"orientation must be 1 (faces counter-clockwise seen from "
                f"outside) or -1 (clockwise), found {orientation!r}"
            )
        if (isinstance(tol, bool)
                or not isinstance(tol, (int, float, np.floating, np.integer))
                or not 0.0 <= float(tol) <= _MAX_TOL):
            raise errors.MeshError(
                f"tol must be a number in [0, {_MAX_TOL:g}], found {tol!r}"
            )
        m = len(F)
        if resolution is None:
            resolution = int(
                min(_AUTO_MAX, np.ceil(np.sqrt(_CELLS_PER_FACE * m / 6.0)))
            )
        elif (isinstance(resolution, bool)
              or not isinstance(resolution, (int, np.integer))
              or not 1 <= int(resolution) <= 4096):
            raise errors.MeshError(
                f"resolution must be an integer in 1..4096 (cells along a "
                f"cube-face edge), found {resolution!r}"
            )
        R = int(resolution)

        norms = np.linalg.norm(S, axis=1)
        used = np.zeros(len(S), dtype=bool)
        used[F.ravel()] = True
        zero = np.flatnonzero(used & (norms == 0.0))
        if len(zero):
            raise errors.DegenerateFaceError(
                f"vertices at the origin: {len(zero)} vertices used by faces "
                f"are the zero vector, first at vertices {first_indices(zero)}; a "
                "spherical map needs a direction for every vertex",
                indices=zero[:SHOW],
            )
        norms[norms == 0.0] = 1.0
        S = S / norms[:, None]

        a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
        # D_i(q) = q . n_i are the sub-tetrahedra determinants:
        # det[q, b, c] = q . (b x c), det[a, q, c] = q . (c x a), ...
        n0, n1, n2 = np.cross(b, c), np.cross(c, a), np.cross(a, b)
        det = np.einsum("ij,ij->i", a, n0)
        total = float(det.sum())
        if orientation * total < 0:
            raise errors.OrientationError(
                f"faces are wound the other way round on the sphere: the "
                f"signed volume of the chordal tetrahedra is {total / 6:.6g} "
                f"for orientation={orientation}; pass "
                f"orientation={-orientation}"
            )
        flipped = orientation * det <= 0
        # a face whose plane (nearly) passes through the centre covers no open
        # region of the sphere: it is left out of the grid
        degenerate = np.abs(det) <= 1e-14 * np.linalg.norm(
            np.stack([n0, n1, n2], axis=1), axis=2
        ).max(axis=1)
        self.n_faces = m
        self.resolution = R
        self.n_cells = 6 * R * R
        self.n_flipped = int(flipped.sum())
        self.n_degenerate = int(degenerate.sum())
        self.orientation = int(orientation)
        self.tol = float(tol)
        self._S = S
        self._F = F
        self._tree = None  # built on first need by _nearest_faces

        # normals signed by each face's own winding: then "q . n_i >= 0 for
        # i = 0, 1, 2" says that the ray t q, t > 0, crosses the chordal
        # triangle, whichever way the face is wound (flipped faces included)
        own = np.where(det < 0, -1.0, 1.0)
        N = np.stack([n0, n1, n2], axis=1) * own[:, None, None]  # (m, 3, 3)
        # nine contiguous rows, so that a query gathers each of them once
        self._N = np.ascontiguousarray(N.reshape(m, 9).T)  # (9, m)
        self._build_grid(S, F, N, np.flatnonzero(~degenerate), flipped)

    # ------------------------------------------------------------------ build
    def _build_grid(self, S, F, En, rastered, flipped):
        """Cell lists in CSR form: ``_offsets`` (6R^2 + 1,), ``_ids``."""
        R = self.resolution
        m = len(F)
        in_grid = np.zeros(m, dtype=bool)
        in_grid[rastered] = True
        tol = self.tol
        edge_len = np.linalg.norm(En, axis=2)  # (m, 3)
        Nf = np.linalg.norm(En.sum(axis=1), axis=1)  # |(b - a) x (c - a)|
        # a query q (unit) contained within tol satisfies n_i . q >= -tol |N_f|;
        # a cell corner direction has length <= sqrt(3): see the proof in
        # _cells_of_faces; 1e-10 |n_i| absorbs rounding of the query's cell
        slack = np.sqrt(3.0) * (tol * Nf[:, None] + 1e-10 * edge_len)  # (m, 3)
        grid = np.linspace(-1.0, 1.0, R + 1)
        grid[0], grid[-1] = -1.0, 1.0
        u_margin = 1e-9 + 20.0 * tol  # gnomonic units

        # bounding caps of the triangles (centre: the normalised vertex sum;
        # radius: the largest angle to a vertex; a cap narrower than a
        # hemisphere holds the spherical convex hull of the vertices)
        centre = S[F].sum(axis=1)
        centre /= np.maximum(np.linalg.norm(centre, axis=1), 1e-300)[:, None]
        cos_r = np.einsum("fij,fj->fi", S[F], centre).min(axis=1)
        cap_r = np.arccos(np.clip(cos_r, -1.0, 1.0))
        cap_r[cos_r <= 0] = np.pi  # wider than a hemisphere: no bound
        # every direction of a cube face's pyramid lies within this angle of
        # its axis
        pyramid = np.arccos(1.0 / np.sqrt(3.0)) + 1e-9

        cells, faces = [], []
        for k in range(3):
            kp, kr = (k + 1) % 3, (k + 2) % 3
            for sgn in (1.0, -1.0):
                cube = 2 * k + (sgn < 0)
                w = sgn * S[:, k][F]  # (m, 3)
                axis_angle = np.arccos(np.clip(sgn * centre[:, k], -1.0, 1.0))
                anyfront = (w > 0).any(axis=1) & (axis_angle - cap_r <= pyramid)
                allfront = (w > 0).all(axis=1)
                lo_u = np.full(m, -1.0)
                hi_u = np.full(m, 1.0)
                lo_v = np.full(m, -1.0)
                hi_v = np.full(m, 1.0)
                sel = np.flatnonzero(allfront)
                wf = w[sel]
                up = S[:, kp][F[sel]] / wf
                vp = S[:, kr][F[sel]] / wf
                lo_u[sel] = up.min(axis=1) - u_margin
                hi_u[sel] = up.max(axis=1) + u_margin
                lo_v[sel] = vp.min(axis=1) - u_margin
                hi_v[sel] = vp.max(axis=1) + u_margin
                keep = (in_grid & anyfront & (lo_u <= 1) & (hi_u >= -1)
                        & (lo_v <= 1) & (hi_v >= -1))
                fidx = np.flatnonzero(keep)
                if not len(fidx):
                    continue
                i0, i1, j0, j1 = (
                    np.clip(np.floor((x[fidx] + 1.0) * (R / 2.0)), 0, R - 1)
                    .astype(np.int64)
                    for x in (lo_u, hi_u, lo_v, hi_v)
                )
                cnt = (i1 - i0 + 1) * (j1 - j0 + 1)
                # chunks of faces whose (face, cell) pairs fit in memory
                chunk = (np.cumsum(cnt) - cnt) // _PAIR_CHUNK
                cut = np.flatnonzero(np.diff(chunk)) + 1
                starts = np.concatenate([[0], cut])
                stops = np.concatenate([cut, [len(fidx)]])
                for s0, s1 in zip(starts, stops):
                    sl = slice(s0, s1)
                    c_, f_ = self._cells_of_faces(
                        fidx[sl], i0[sl], i1[sl], j0[sl], j1[sl],
                        En, slack, grid, k, kp, kr, sgn,
                    )
                    cells.append(c_ + cube * R * R)
                    faces.append(f_)
        cells = np.concatenate(cells) if cells else np.zeros(0, np.int64)
        faces = np.concatenate(faces) if faces else np.zeros(0, np.int64)
        # each cell's list in the tie-breaking order: faces wound as
        # ``orientation`` says first, flipped ones after, by index within each
        rank = faces + m * flipped[faces]
        order = np.argsort(cells * (2 * m) + rank)
        cells, faces = cells[order], faces[order]
        nodes, faces, child = self._refine(
            S, F, En, slack, u_margin, cells, faces
        )
        # the refinement emits each node's list contiguously, in that order
        idtype = np.int32 if m < 2**31 else np.int64
        self._ids = faces.astype(idtype)
        counts = np.bincount(nodes, minlength=len(child))
        offsets = np.zeros(len(child) + 1, dtype=np.int64)
        np.cumsum(counts, out=offsets[1:])
        self._offsets = offsets
        self._child = child
        # queries descend split cells using cell indices at the finest level
        self._levels = _LEVELS if (child >= 0).any() else 0
        self.n_nodes = int(len(child))
        self.n_entries = int(len(self._ids))

    def _refine(self, S, F, En, slack, u_margin, cells, faces):
        """Split crowded cells into 2 x 2 children, level by level (a quadtree).

        ``cells, faces`` are the level-0 (cell, face) pairs sorted by cell,
        then in tie-breaking order; children inherit that order.  A cell
        listing more than ``_SPLIT`` faces is split (down to ``_LEVELS``
        levels below the base grid); its faces are tested again against each
        child cell with the same conservative test as the base grid.  Returns
        the leaf (node, face) pairs grouped by node in that order, and
        ``child``: for each
        node the index of its first child (children ``2 di + dj`` follow) or
        -1 for a leaf.  Nodes ``0 .. 6 R^2 - 1`` are the base cells.
        """
        R = self.resolution
        n_base = 6 * R * R
        child = [np.full(n_base, -1, dtype=np.int64)]
        n_nodes = n_base
        cube = cells // (R * R)
        ci = (cells // R) % R
        cj = cells % R
        node = cells
        block_start = 0
        out_nodes, out_faces = [], []
        for level in range(_LEVELS + 1):
            if not len(node):
                break
            # nodes are sorted: runs of equal node are the cells' lists
            start = np.flatnonzero(np.concatenate([[True], node[1:] != node[:-1]]))
            count = np.diff(np.concatenate([start, [len(node)]]))
            crowded = count > _SPLIT if level < _LEVELS else np.zeros(len(count), bool)
            if not crowded.any():
                out_nodes.append(node)
                out_faces.append(faces)
                break
            # candidate children of every crowded cell (provisional numbers
            # 4 p + 2 di + dj, p the parent's rank among the crowded cells)
            cand = np.repeat(crowded, count)
            prank = np.repeat(np.cumsum(crowded) - 1, count)[cand]
            f, cu, pi, pj = faces[cand], cube[cand], ci[cand], cj[cand]
            lo_u, hi_u, lo_v, hi_v = self._face_boxes(S, F, f, cu, u_margin)
            # four children per pair, in the order of the parent's list
            q = np.repeat(np.arange(len(f)), 4)
            di = np.tile(np.array([0, 0, 1, 1]), len(f))
            dj = np.tile(np.array([0, 1, 0, 1]), len(f))
            f, cu = f[q], cu[q]
            ci2, cj2 = 2 * pi[q] + di, 2 * pj[q] + dj
            Rl = R << (level + 1)
            ua, ub = ci2 * (2.0 / Rl) - 1.0, (ci2 + 1) * (2.0 / Rl) - 1.0
            va, vb = cj2 * (2.0 / Rl) - 1.0, (cj2 + 1) * (2.0 / Rl) - 1.0
            ok = (ub >= lo_u[q]) & (ua <= hi_u[q]) & (vb >= lo_v[q]) & (va <= hi_v[q])
            k = cu // 2
            sgn = 1.0 - 2.0 * (cu % 2)
            for e in range(3):
                nw = En[f, e, k] * sgn
                nu = En[f, e, (k + 1) % 3]
                nv = En[f, e, (k + 2) % 3]
                best = nw + np.maximum(nu * ua, nu * ub) + np.maximum(nv * va, nv * vb)
                ok &= best >= -slack[f, e]
            # a split pays when the children's lists are shorter; where long
            # thin faces cross the cell they are listed again in several
            # children and splitting only multiplies the entries (the maps of
            # shapes with long protrusions have bundles of such slivers): a
            # cell is split only if its longest child list is at most
            # _SHRINK times its own, or its children list at most _GROWTH
            # times its entries in all; otherwise it stays a leaf
            n_par = int(crowded.sum())
            pq = prank[q]
            par_count = count[crowded]
            child_pairs = np.bincount(pq[ok], minlength=n_par)
            longest = np.bincount((4 * pq + 2 * di + dj)[ok],
                                  minlength=4 * n_par).reshape(n_par, 4).max(axis=1)
            accept = ((longest <= _SHRINK * par_count)
                      | (child_pairs <= _GROWTH * par_count))
            crowded[np.flatnonzero(crowded)[~accept]] = False
            split = np.repeat(crowded, count)
            out_nodes.append(node[~split])
            out_faces.append(faces[~split])
            if not crowded.any():
                break
            parents = node[start[crowded]]
            base = n_nodes + 4 * np.arange(len(parents), dtype=np.int64)
            n_nodes += 4 * len(parents)
            # the parents are nodes of this level: all in the last block
            child[-1][parents - block_start] = base
            block_start = base[0]
            child.append(np.full(4 * len(parents), -1, dtype=np.int64))
            newrank = np.cumsum(accept) - 1
            ok &= accept[pq]
            node = base[newrank[pq]] + 2 * di + dj
            order = np.argsort(node[ok], kind="stable")
            node, faces = node[ok][order], f[ok][order]
            cube, ci, cj = cu[ok][order], ci2[ok][order], cj2[ok][order]
        child = np.concatenate(child)
        nodes = np.concatenate(out_nodes) if out_nodes else np.zeros(0, np.int64)
        faces = np.concatenate(out_faces) if out_faces else np.zeros(0, np.int64)
        # each level's leaves are sorted and numbered after the previous
        # level's: the concatenation is sorted by node, lists still in order
        return nodes, faces, child

    @staticmethod
    def _face_boxes(S, F, f, cube, u_margin):
        """Bounding box of each face's gnomonic image on a cube face (pairs)."""
        k = cube // 2
        sgn = 1.0 - 2.0 * (cube % 2)
        Ff = F[f]  # (P, 3 corners)
        w = S[Ff, k[:, None]] * sgn[:, None]  # (P, 3)
        pu = S[Ff, ((k + 1) % 3)[:, None]]
        pv = S[Ff, ((k + 2) % 3)[:, None]]
        front = (w > 0).all(axis=1)
        lo_u = np.full(len(f), -1.0)
        hi_u = np.full(len(f), 1.0)
        lo_v = np.full(len(f), -1.0)
        hi_v = np.full(len(f), 1.0)
        uu = pu[front] / w[front]
        vv = pv[front] / w[front]
        lo_u[front] = uu.min(axis=1) - u_margin
        hi_u[front] = uu.max(axis=1) + u_margin
        lo_v[front] = vv.min(axis=1) - u_margin
        hi_v[front] = vv.max(axis=1) + u_margin
        return lo_u, hi_u, lo_v, hi_v

    @staticmethod
    def _cells_of_faces(fidx, i0, i1, j0, j1, En, slack, grid, k, kp, kr, sgn):
        """Cells of one cube face that each face's triangle meets.

        Scanline rasterisation of the gnomonic image: for each face and each
        row ``i`` of its bounding box, the cells ``j`` kept are those for which
        no edge plane of the face has all four cell corners strictly outside
        it.  That set is an interval of ``j``, computed in closed form.

        The test is conservative: a cell is the set of positive combinations
        of its corner directions ``d`` (``|d| <= sqrt(3)``) and a unit query
        ``q`` in it is ``q_w * sum(mu_c d_c)`` with ``mu`` convex and
        ``q_w >= 1/sqrt(3)``; so ``n . q >= -t`` implies
        ``max_c n . d_c >= -sqrt(3) t``, and ``slack`` holds ``sqrt(3) t``.
        """
        R = len(grid) - 1
        half = R / 2.0
        ni = i1 - i0 + 1
        rep = np.repeat(np.arange(len(fidx)), ni)
        ci = i0[rep] + (np.arange(len(rep)) - np.repeat(np.cumsum(ni) - ni, ni))
        f = fidx[rep]
        lo = j0[rep].astype(np.float64)
        hi = j1[rep].astype(np.float64)
        ua, ub = grid[ci], grid[ci + 1]
        for e in range(3):
            n = En[f, e]  # (rows, 3)
            nw, nu, nv = n[:, k] * sgn, n[:, kp], n[:, kr]
            # need max over the corners of nw + nu u + nv v >= -slack, i.e.
            # max(nv v_j, nv v_{j+1}) >= T with
            T = -slack[f, e] - nw - np.maximum(nu * ua, nu * ub)
            with np.errstate(divide="ignore", invalid="ignore"):
                x = (T / nv + 1.0) * half  # grid coordinate where nv v = T
            pos, neg = nv > 0, nv < 0
            # nv > 0: v_{j+1} >= T / nv  <=>  j >= ceil(x) - 1
            lo = np.where(pos, np.maximum(lo, np.ceil(x - 1e-7) - 1.0), lo)
            # nv < 0: v_j <= T / nv  <=>  j <= floor(x)
            hi = np.where(neg, np.minimum(hi, np.floor(x + 1e-7)), hi)
            # nv == 0: the whole row, or none of it
            hi = np.where(~pos & ~neg & (T > 0), -1.0, hi)
        lo = np.clip(lo, 0.0, float(R))  # also tames infinite bounds
        hi = np.minimum(hi, R - 1.0)
        cnt = np.maximum(hi - lo + 1.0, 0.0).astype(np.int64)
        lo = lo.astype(np.int64)
        rep = np.repeat(np.arange(len(cnt)), cnt)
        cj = lo[rep] + (np.arange(len(rep)) - np.repeat(np.cumsum(cnt) - cnt, cnt))
        return ci[rep] * R + cj, f[rep]

    # ---------------------------------------------------------------- queries
    def locate(self, Q, *, return_inside=False):
        """Face containing each query direction and its barycentric coordinates.

        Parameters
        ----------
        Q : (q, 3) array_like of float
            Query points; each row is a non-zero direction (it need not have
            unit length; the answer depends only on the direction).
        return_inside : bool, default: False
            Also return ``inside``.

        Returns
        -------
        face : (q,) numpy int64 array
            Index of the face containing each query (lowest index on ties,
            unflipped faces first; see the class Notes).
        bary : (q, 3) numpy float64 array
            Barycentric coordinates in that face, ``>= 0``, summing to 1,
            in the order of the face's corners ``F[face]``.
        inside : (q,) numpy bool array
            Only with ``return_inside=True``: False where no face contained the
            query within ``tol`` and the best candidate was returned instead
            (none on a bijective map, up to rounding).

        Raises
        ------
        ArrayShapeError
            ``Q`` is not a (q, 3) array of real numbers, or has a zero row.
        NonFiniteError
            ``Q`` has NaN or infinite coordinates.
        """
        Qt = _check_queries(Q)
        q = Qt.shape[1]
        face = np.empty(q, dtype=np.int64)
        inside = np.ones(q, dtype=bool)
        if q == 0:
            bary = np.empty((0, 3), dtype=np.float64)
            return (face, bary, inside) if return_inside else (face, bary)

        R = self.resolution
        fine = self._levels
        cube, ci, cj = _cells(Qt, R << fine)
        if cube is None:
            zero = np.sort(ci)
            raise errors.ArrayShapeError(
                f"zero queries: {len(zero)} query points are the zero vector, "
                f"first at rows {first_indices(zero)}; every query needs a direction",
                indices=zero[:SHOW],
            )
        if fine:
            cell = (cube * R + (ci >> fine)) * R + (cj >> fine)
            self._descend(cell, ci, cj)
        else:
            cell = (cube * R + ci) * R + cj
        pos = self._offsets[cell]
        end = self._offsets[cell + 1]

        ids = self._ids
        bt = np.empty((3, q), dtype=np.float64)  # barycentrics as rows
        # Round k tests the k-th face listed in each query's cell, for the
        # queries no earlier round has placed.  Lists are in tie-breaking
        # order (unflipped faces by index, then flipped ones), so the first
        # face found is the one the rule picks.  idx is None in round 0:
        # every query, no gathers.
        idx = None
        exhausted = []
        for _ in range(_ROUNDS):
            live = pos < end
            if not live.all():
                gone = np.flatnonzero(~live)
                exhausted.append(gone if idx is None else idx[gone])
                keep = np.flatnonzero(live)
                idx = keep if idx is None else idx[keep]
                pos, end = pos[keep], end[keep]
            if idx is not None and not len(idx):
                break
            f = ids[pos]
            d0, d1, d2, ok = self._contains(Qt, idx, f)
            hit = np.flatnonzero(ok)
            self._store(face, bt, hit if idx is None else idx[hit],
                        f[hit], d0[hit], d1[hit], d2[hit])
            if len(hit) == len(f):
                idx = idx[:0] if idx is not None else np.zeros(0, np.int64)
                break
            miss = np.flatnonzero(~ok)
            idx = miss if idx is None else idx[miss]
            pos = pos[miss]
            pos += 1
            end = end[miss]
        if idx is not None and len(idx):
            # the few queries left (cells with long lists): all their
            # remaining candidates at once instead of one round per candidate
            exhausted.append(self._ragged(Qt, idx, pos, end, face, bt))

        bary = np.ascontiguousarray(bt.T)
        if exhausted:
            lost = np.concatenate(exhausted)
            inside[lost] = False
            self._fallback(Qt, lost, cell[lost], face, bary)
        return (face, bary, inside) if return_inside else (face, bary)

    def _descend(self, node, ci, cj):
        """Walk each query down the split cells to its leaf (in place)."""
        child = self._child
        sub = np.flatnonzero(child[node] >= 0)
        level = 0
        while len(sub):
            shift = self._levels - 1 - level
            nxt = child[node[sub]]
            nxt += 2 * ((ci[sub] >> shift) & 1)
            nxt += (cj[sub] >> shift) & 1
            node[sub] = nxt
            sub = sub[child[nxt] >= 0]
            level += 1

    def _contains(self, Qt, qi, f):
        """Barycentric numerators of (query ``qi``, face ``f``) pairs and containment.

        ``qi`` None means every query, in order.  Returns ``d0, d1, d2`` (the
        sub-tetrahedra determinants, signed by the face's own winding) and the
        mask ``d0 + d1 + d2 > 0`` and ``d_i >= -tol (d0 + d1 + d2)``.
        """
        N = self._N
        if qi is None:
            qx, qy, qz = Qt
        else:
            qx, qy, qz = Qt[0, qi], Qt[1, qi], Qt[2, qi]
        d0 = N[0, f] * qx
        d0 += N[1, f] * qy
        d0 += N[2, f] * qz
        d1 = N[3, f] * qx
        d1 += N[4, f] * qy
        d1 += N[5, f] * qz
        d2 = N[6, f] * qx
        d2 += N[7, f] * qy
        d2 += N[8, f] * qz
        thr = d0 + d1
        thr += d2
        ok = thr > 0
        thr *= -self.tol
        ok &= d0 >= thr
        ok &= d1 >= thr
        ok &= d2 >= thr
        return d0, d1, d2, ok

    @staticmethod
    def _store(face, bt, dst, f, d0, d1, d2):
        """Write faces and clamped, renormalised barycentrics of found queries."""
        face[dst] = f
        np.maximum(d0, 0.0, out=d0)
        np.maximum(d1, 0.0, out=d1)
        np.maximum(d2, 0.0, out=d2)
        inv = d0 + d1
        inv += d2
        np.reciprocal(inv, out=inv)
        d0 *= inv
        d1 *= inv
        d2 *= inv
        bt[0, dst] = d0
        bt[1, dst] = d1
        bt[2, dst] = d2

    def _ragged(self, Qt, idx, pos, end, face, bt):
        """First containing face among all remaining candidates; returns the misses."""
        cnt = end - pos
        start = np.cumsum(cnt) - cnt
        chunk = start // _PAIR_CHUNK
        cut = np.concatenate([[0], np.flatnonzero(np.diff(chunk)) + 1, [len(idx)]])
        missed = []
        for c0, c1 in zip(cut[:-1], cut[1:]):
            ct = cnt[c0:c1]
            rep = np.repeat(np.arange(c1 - c0), ct)
            local = np.arange(len(rep)) - np.repeat(np.cumsum(ct) - ct, ct)
            f = self._ids[pos[c0:c1][rep] + local]
            d0, d1, d2, ok = self._contains(Qt, idx[c0:c1][rep], f)
            hit = np.flatnonzero(ok)
            seg = rep[hit]  # nondecreasing: the first hit of a query is the
            first = np.ones(len(seg), dtype=bool)  # face the tie rule picks
            first[1:] = seg[1:] != seg[:-1]
            sel = hit[first]
            self._store(face, bt, idx[c0:c1][seg[first]],
                        f[sel], d0[sel], d1[sel], d2[sel])
            found = np.zeros(c1 - c0, dtype=bool)
            found[seg] = True
            missed.append(idx[c0:c1][~found])
        return np.concatenate(missed)

    def _scores(self, Qt, qi, f):
        """Barycentric coordinates and the smallest of them, per (query, face) pair."""
        N = self._N
        qx, qy, qz = Qt[0, qi], Qt[1, qi], Qt[2, qi]
        d = np.stack([
            N[0, f] * qx + N[1, f] * qy + N[2, f] * qz,
            N[3, f] * qx + N[4, f] * qy + N[5, f] * qz,
            N[6, f] * qx + N[7, f] * qy + N[8, f] * qz,
        ], axis=1)
        s = d.sum(axis=1)
        good = s > 0
        score = np.full(len(f), -np.inf)
        score[good] = d[good].min(axis=1) / s[good]
        return d, score

    @staticmethod
    def _finish(d):
        b = np.maximum(d, 0.0)
        tot = b.sum(axis=1, keepdims=True)
        flat = tot[:, 0] <= 0
        b[flat] = 1.0 / 3.0
        tot[flat] = 1.0
        return b / tot

    def _fallback(self, Qt, lost, cells, face, bary):
        """Best candidate face for queries that no candidate contained."""
        off = self._offsets
        start, stop = off[cells], off[cells + 1]
        cnt = stop - start
        has = cnt > 0
        if has.any():
            ql, st, ct = lost[has], start[has], cnt[has]
            rep = np.repeat(np.arange(len(ql)), ct)
            local = np.arange(int(ct.sum())) - np.repeat(np.cumsum(ct) - ct, ct)
            f = self._ids[st[rep] + local].astype(np.int64)
            d, score = self._scores(Qt, ql[rep], f)
            # best per query: largest score, then lowest face index
            order = np.lexsort((f, -score, rep))
            first = np.concatenate([[0], np.flatnonzero(np.diff(rep[order])) + 1])
            pick = order[first]
            found = np.isfinite(score[pick])
            face[ql[found]] = f[pick[found]]
            bary[ql[found]] = self._finish(d[pick[found]])
            rest = ql[~found]
        else:
            rest = np.zeros(0, dtype=np.int64)
        rest = np.concatenate([lost[~has], rest])
        if len(rest):
            self._nearest_faces(Qt, rest, face, bary)

    def _nearest_faces(self, Qt, rest, face, bary):
        """Last resort, for maps that leave cells empty: the nearest faces.

        Candidates are the ``_NEAREST`` faces whose (normalised) centroids are
        closest to the query; the best is picked as in :meth:`_fallback`.
        """
        if self._tree is None:
            C = self._S[self._F].sum(axis=1)
            C /= np.maximum(np.linalg.norm(C, axis=1), 1e-300)[:, None]
            self._tree = cKDTree(C)
        k = min(_NEAREST, self.n_faces)
        P = Qt[:, rest].T
        P = P / np.linalg.norm(P, axis=1)[:, None]
        _, cand = self._tree.query(P, k=k)
        cand = np.asarray(cand, dtype=np.int64).reshape(len(rest), k)
        d, score = self._scores(Qt, np.repeat(rest, k), cand.ravel())
        score = score.reshape(len(rest), k)
        best = score.max(axis=1)
        pick = np.where(score == best[:, None], cand, self.n_faces).min(axis=1)
        none = ~np.isfinite(best)
        pick[none] = cand[none, 0]  # nothing faces the query: the nearest
        col = (cand == pick[:, None]).argmax(axis=1)
        face[rest] = pick
        d = d.reshape(len(rest), k, 3)[np.arange(len(rest)), col]
        bary[rest] = self._finish(d)


def locate(S, F, Q, *, orientation=1, return_inside=False, resolution=None, tol=1e-12):
    """Face of a spherical map containing each query direction, and barycentrics.

    One-off form of :class:`SphereLocator` (build the locator once instead
    when querying the same map several times).

    Parameters
    ----------
    S : (n, 3) array_like of float
        Vertex positions on the unit sphere (rows are normalised internally).
    F : (m, 3) array_like of int
        Faces, wound as ``orientation`` says.
    Q : (q, 3) array_like of float
        Query directions (non-zero; need not be unit length).
    orientation : {1, -1}, default: 1
        1 when ``F`` is counter-clockwise seen from outside, -1 when clockwise.
    return_inside : bool, default: False
        Also return the ``inside`` mask (see :meth:`SphereLocator.locate`).
    resolution : int or None, default: None
        Grid resolution, see :class:`SphereLocator`.
    tol : float, default: 1e-12
        Containment tolerance on the barycentric coordinates.

    Returns
    -------
    face : (q,) numpy int64 array
        Containing face of each query (lowest index on ties).
    bary : (q, 3) numpy float64 array
        Barycentric coordinates on the chordal triangle ``S[F[face]]``
        crossed by the ray from the centre: ``>= 0``, summing to 1.
    inside : (q,) numpy bool array
        Only with ``return_inside=True``.

    Raises
    ------
    MeshError
        As :class:`SphereLocator` and :meth:`SphereLocator.locate`.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(subdivisions=1)
    >>> S, F = np.asarray(ico.vertices), np.asarray(ico.faces)
    >>> face, bary = locate(S, F, S[:3])          # the vertices themselves
    >>> bool(np.all(np.any(F[face] == np.arange(3)[:, None], axis=1)))
    True
    >>> np.round(bary.max(axis=1), 12).tolist()
    [1.0, 1.0, 1.0]
    """
    locator = SphereLocator(
        S, F, orientation=orientation, resolution=resolution, tol=tol
    )
    return locator.locate(Q, return_inside=return_inside)
