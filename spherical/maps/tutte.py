"""Stereographic single-triangle map: Tutte embedding of the mesh minus one face.

:func:`tutte_map` removes one face of a closed genus-0 mesh, maps the open
disc that remains onto that face's triangle by a convex-combination map
(Tutte's theorem makes it an embedding in exact arithmetic), lifts the plane
onto the sphere by inverse stereographic projection and Möbius-centres the
result.  The result is checked face by face: flipped and collapsed faces are
counted and returned, never hidden.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..mesh import errors
from ..sphere.metrics import _collapsed_mask, _triple, collapsed_faces, flipped_faces
from ..sphere.mobius import MobiusInfo, _normalize, inverse_stereographic
from ..mesh.topology import _unique_pairs, unique_edges
from ..mesh.validate import validate_mesh
from ..mesh.geometry import double_areas
from ..mesh.sparse import lu_solver, spd_solver
from ..mesh.weights import (
    _clamped_cotangent_halfedges,
    clamped_cotangent_weights,
    cotangent_weights,
    laplacian,
    mean_value_weights,
    uniform_weights,
)

__all__ = ["tutte_map", "tutte_disc", "TutteResult", "choose_face",
           "face_orientation", "COLLAPSE_TOL"]

#: Smallest height (twice the area over the longest edge) of a chordal face at
#: or below which its orientation is at the float64 resolution of unit vectors
#: (about 100 units in the last place: rounding its vertices, e.g. by a
#: rotation or a file write, could flip it).  Such faces, and flipped ones, are
#: what the repair re-solves.  The *reported* collapsed count uses the
#: toolkit's definition, :func:`spherical.sphere.metrics.collapsed_faces` (chordal
#: area at most 1e-12 of the mean face area).
COLLAPSE_TOL = 1e-14

_WEIGHTS = ("mean_value", "uniform", "cotangent", "clamped_cotangent")
# weights whose interior system is symmetric positive definite (Cholesky)
_SYMMETRIC = ("uniform", "clamped_cotangent")


@dataclass
class TutteResult:
    """A spherical map and what its check found.

    Attributes
    ----------
    S : (n, 3) numpy float64 array
        Unit vectors, one per vertex.
    face : int
        Index (into ``F``) of the removed face, whose vertices were the fixed
        triangle; it maps to the cap around the removed pole.
    weights : str
        The edge weights used.
    flipped : int
        Faces with ``det[a, b, c] * orientation <= 0`` on the sphere
        (:func:`spherical.sphere.metrics.flipped_faces`).
    collapsed : int
        Faces whose chordal area is at most 1e-12 of the mean face area
        (:func:`spherical.sphere.metrics.collapsed_faces`).  On shapes with long
        protrusions (the horse, the scorpion) a convex-combination map packs
        thousands of faces below that, although every one of them is
        correctly oriented.
    flipped_faces, collapsed_faces : numpy int64 arrays
        Their indices (into ``F``).
    min_height : float
        Smallest chordal height of a face (see :func:`face_orientation`);
        above :data:`COLLAPSE_TOL` every orientation is resolved in float64.
    repaired : int
        Faces that were flipped or collapsed after the lift and were
        repaired by a local re-solve (see Notes of :func:`tutte_map`).
    polar_angle : float or None
        Angle (degrees) of the cap around the removed face that was re-solved,
        if that was needed.
    reweighted : int
        Rounds of area-stretch reweighting of the weights (0 when the first
        map had no collapsed face).
    mobius : MobiusInfo or None
        The Möbius normalisation's iterations and final centre, if it ran.
    residual : float
        Largest absolute residual of the planar linear system (relative to the
        size of the triangle), after iterative refinement.
    warnings : list of str
        Notes for the report (inward winding, flips found).
    method : str
        ``"tutte"``, or ``"progressive"`` when no Tutte attempt was bijective
        in float64 and ``fallback=True`` returned the coarse-to-fine map
        instead (the other fields then describe the best Tutte attempt).
    """

    S: np.ndarray
    face: int
    weights: str
    flipped: int
    collapsed: int
    flipped_faces: np.ndarray
    collapsed_faces: np.ndarray
    min_height: float
    repaired: int = 0
    polar_angle: float | None = None
    reweighted: int = 0
    mobius: MobiusInfo | None = None
    residual: float = 0.0
    warnings: list = field(default_factory=list)
    method: str = "tutte"

    @property
    def ok(self):
        """True when no face is flipped or collapsed."""
        return self.flipped == 0 and self.collapsed == 0


def face_orientation(S, F):
    """Orientation determinant and chordal double area of every face of a map.

    Parameters
    ----------
    S : (n, 3) numpy float64 array
        Points on the sphere.
    F : (m, 3) numpy int array
        Faces.

    Returns
    -------
    det : (m,) numpy float64 array
        ``det[a, b, c]``, computed as ``a . ((b - a) x (c - a))`` (the same
        value with less cancellation); positive for a face wound
        counter-clockwise seen from outside.
    height : (m,) numpy float64 array
        Twice the chordal triangle's area divided by its longest edge (its
        smallest height); 0 when two points coincide.

    Notes
    -----
    For points that are close together, ``b - a`` is exact in floating
    point, so the sign of ``det`` is reliable down to faces a few units in
    the last place across; the textbook ``a . (b x c)`` loses it below about
    1e-16 of area.
    """
    det, height, _ = _orientation(S, F)
    return det, height


def _orientation(S, F):
    """``face_orientation`` and twice the chordal area of every face."""
    det, n, (a, b, c) = _triple(S, F, corners=True)  # one gather of the corners
    dbl = np.linalg.norm(n, axis=1)
    ab, ac, cb = b - a, c - a, c - b
    longest = np.sqrt(np.maximum(np.maximum(
        np.einsum("ij,ij->i", ab, ab), np.einsum("ij,ij->i", cb, cb)),
        np.einsum("ij,ij->i", ac, ac)))
    height = np.divide(dbl, longest, out=np.zeros_like(dbl), where=longest > 0)
    return det, height, dbl


def _map_check(S, F):
    """Flipped and collapsed faces (as :mod:`spherical.sphere.metrics` defines them)
    and the smallest chordal height, from one pass over the faces."""
    det, hgt, dbl = _orientation(S, F)
    with np.errstate(invalid="ignore"):
        flipped = np.flatnonzero(~(det > 0)).astype(np.int64)
    collapsed = np.flatnonzero(_collapsed_mask(S, F, 1e-12, dbl)).astype(np.int64)
    return flipped, collapsed, float(hgt.min()), det, hgt


def _face_areas(V, F):
    return 0.5 * double_areas(V, F)


_COARSE_ABOVE = 2000  # vertices; larger meshes use a clustered graph ...
_CLUSTERS = (400, 8000)  # ... of n / 8 clusters, clipped to this range


def _edge_graph(V, E, lab=None, k=None):
    """Symmetric sparse graph of edge lengths (of clusters when ``lab`` is given)."""
    if lab is None:
        P, pairs, k = V, E, len(V)
    else:
        cnt = np.bincount(lab, minlength=k).astype(np.float64)
        P = np.stack([np.bincount(lab, weights=V[:, c], minlength=k) for c in range(3)],
                     axis=1) / cnt[:, None]
        la, lb = lab[E[:, 0]], lab[E[:, 1]]
        keep = la != lb
        la, lb = la[keep], lb[keep]
        pairs = _unique_pairs(np.minimum(la, lb), np.maximum(la, lb), k,
                              inverse=False)[0]
    length = np.linalg.norm(P[pairs[:, 0]] - P[pairs[:, 1]], axis=1)
    G = sp.csr_matrix((length, (pairs[:, 0], pairs[:, 1])), shape=(k, k))
    return G + G.T


def _eccentricity(V, F, n_tips, area, edges=None):
    """Approximate eccentricity of each vertex: largest graph distance to tips.

    Tips are chosen by farthest-point sampling with edge-graph distances.
    Above ``_COARSE_ABOVE`` vertices the graph is that of voxel clusters of
    the vertices (about n / 8, at most 8000; linked where a mesh edge links
    them), so the ``n_tips`` Dijkstra runs cost little on any mesh size; the
    eccentricity only steers the choice of the removed face.
    """
    from scipy.sparse.csgraph import dijkstra

    n = len(V)
    lab = None
    if n > _COARSE_ABOVE:
        cell = np.sqrt(float(area.sum()) / float(np.clip(n // 8, *_CLUSTERS)))
        if cell > 0:
            key = np.floor((V - V.min(axis=0)) / cell).astype(np.int64)
            span = key.max(axis=0) + 1
            key = (key[:, 0] * span[1] + key[:, 1]) * span[2] + key[:, 2]
            _, lab = np.unique(key, return_inverse=True)
    if edges is None:
        edges = (unique_edges(F, n_vertices=n)[0] if lab is None else
                 np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]))
    if lab is None:
        G = _edge_graph(V, edges)
    else:  # the clustered graph dedupes the cluster pairs itself
        G = _edge_graph(V, edges, lab, int(lab.max()) + 1)
    k = G.shape[0]
    n_t = int(min(n_tips, k))
    dmin = dijkstra(G, directed=False, indices=0)
    dmin[~np.isfinite(dmin)] = -1.0
    tips = [int(np.argmax(dmin))]
    D = [dijkstra(G, directed=False, indices=tips[0])]
    dmin = D[0].copy()
    for _ in range(n_t - 1):
        t = int(np.argmax(np.where(np.isfinite(dmin), dmin, -1.0)))
        tips.append(t)
        d = dijkstra(G, directed=False, indices=t)
        D.append(d)
        dmin = np.minimum(dmin, d)
    ecc = np.max(np.stack(D), axis=0)
    return ecc if lab is None else ecc[lab]


def choose_face(V, F, *, n_tips=None, k=1, _area=None, _edges=None):
    """Choose the face to remove: a large, regular face in the fattest part.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
        A closed mesh.
    n_tips : int, optional
        Number of farthest-point samples used as protrusion tips.  Default:
        12 on meshes of at most 10,000 vertices, 24 on larger ones.
    k : int, default: 1
        Number of candidates to return.

    Returns
    -------
    face : int or (k,) numpy int64 array
        Index into ``F`` (``k = 1``), or the ``k`` best candidates, best
        first, each at least 5% of the bounding-box diagonal from the others
        (fewer if the mesh has no room for them).

    Notes
    -----
    Protrusion tips are found by farthest-point sampling with geodesic (edge
    graph) distances.  Each vertex's eccentricity is approximated by its
    largest distance to the tips; the face chosen minimises it (the graph
    centre, inside the bulk of the shape, away from every protrusion), among
    the faces whose quality (``4 sqrt(3) area / sum of squared edges``, 1 for
    equilateral) and area are in the upper part of the mesh's range.
    """
    if n_tips is None:
        n_tips = 12 if len(V) <= 10000 else 24
    area = _face_areas(V, F) if _area is None else _area
    ecc = _eccentricity(V, F, n_tips, area, _edges)
    ecc_f = (ecc[F[:, 0]] + ecc[F[:, 1]] + ecc[F[:, 2]]) / 3.0
    P0, P1, P2 = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]

    def sq_len(d):  # the sum of squares in np.sum's order, without its overhead
        return d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1] + d[:, 2] * d[:, 2]

    sq = sq_len(P1 - P0) + sq_len(P2 - P1) + sq_len(P0 - P2)
    quality = 4.0 * np.sqrt(3.0) * area / sq
    good = (quality >= np.quantile(quality, 0.5)) & (area >= np.quantile(area, 0.5))
    if not good.any():
        good = np.ones(len(F), dtype=bool)
    score = np.where(good, ecc_f, np.inf)
    if k <= 1:
        return int(np.argmin(score))
    order = np.argsort(score, kind="stable")
    order = order[np.isfinite(score[order])]
    gap = 0.05 * float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
    chosen = [int(order[0])]
    cen = [V[F[order[0]]].mean(axis=0)]
    for f in order[1:]:
        if len(chosen) >= k:
            break
        c = V[F[f]].mean(axis=0)
        if np.min(np.linalg.norm(np.array(cen) - c, axis=1)) > gap:
            chosen.append(int(f))
            cen.append(c)
    return np.asarray(chosen, dtype=np.int64)


def tutte_map(V, F, *, weights="mean_value", face=None, normalize=True,
              refine=3, repair=True, reweight=8, fallback=True, return_info=False):
    """Map a closed genus-0 mesh to the unit sphere through one triangle.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Faces of a closed, manifold, genus-0 mesh (outward or inward wound).
    weights : {"mean_value", "uniform", "cotangent"}, default: "mean_value"
        Edge weights of the planar map: mean-value (Floater 2003) and uniform
        weights are positive, so the map is an embedding (in exact
        arithmetic); cotangent weights can be negative and fold the map.
    face : int, optional
        The face to remove.  Default: :func:`choose_face`.
    normalize : bool, default: True
        Möbius-centre the result (3D face areas as masses).
    refine : int, default: 3
        Iterative-refinement steps of the planar solve (residual correction
        with the same factorisation).
    repair : bool, default: True
        Re-solve small regions around faces that come out flipped or
        collapsed (see Notes); the re-solved positions are kept only where
        they remove bad faces.
    reweight : int, default: 8
        When the map has collapsed faces, at most this many rounds of
        area-stretch reweighting (see Notes); 0 disables it.
    fallback : bool, default: True
        When the map still has bad faces, try again with the other positive
        weights and then with the next candidate faces of
        :func:`choose_face` (at most 4 attempts) and keep the first bijective
        map; if none is bijective in float64, return the coarse-to-fine
        progressive map instead (``method == "progressive"`` in the result;
        bijective by construction).  The result's ``warnings`` list the
        attempts.  With ``fallback=False`` the one map is returned as it is,
        bad faces counted.
    return_info : bool, default: False
        Return a :class:`TutteResult` (the map and its check) instead of the
        map alone.

    Returns
    -------
    S : (n, 3) numpy float64 array
        Unit vectors, one per vertex, or a :class:`TutteResult` with
        ``return_info=True``.  The map is oriented like the faces as given:
        for an inward-wound mesh its faces are wound inward on the sphere too.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh (see
        :func:`spherical.validate_mesh`), ``weights`` is unknown or ``face``
        is not a face index.
    MethodError
        The sparse factorisation failed.

    Notes
    -----
    Tutte, "How to draw a graph", 1963; Floater, "Parametrization and smooth
    approximation of surface triangulations", CAGD 1997; mean-value weights
    from Floater 2003.  Steps: the removed face's three vertices go to the
    corners of an equilateral triangle (circumradius 1), the open disc is
    solved with one sparse LU factorisation (:func:`scipy.sparse.linalg.splu`)
    for both coordinates, refined by residual correction in coordinates
    relative to the planar centre of area (which keeps the precision of the
    densely packed vertices).  The plane is scaled so that half of the 3D
    area lies inside the unit circle (the two poles balanced, as Choi, Lam
    and Lui's FLASH rescales its big triangle), lifted by inverse
    stereographic projection and Möbius-centred (Baden, Crane and Kazhdan
    2018).

    The face removed by default (:func:`choose_face`) is a large, regular
    face near the graph centre of the mesh, away from every protrusion: on
    the corpus it matters more than anything else (a random face gives up to
    hundreds of flipped faces on the horse and the scorpion, the chosen one
    none).

    After the lift, two things can go wrong in float64 and are checked:
    (1) the few faces next to the removed one are very large (the disc is
    bounded by only three vertices) and, as chordal triangles, can flip;
    (2) convex-combination maps pack long protrusions exponentially densely,
    and faces there can collapse.  With ``repair=True`` a bad face is
    re-solved in a small disc around it, with the disc's outer ring fixed,
    as convex combinations in the gnomonic chart (where a chordal triangle's
    orientation is exactly that of its image), and if bad faces remain, the
    cap around the removed face is re-solved in the stereographic chart
    centred on it (compare the south-pole step of FLASH).  Every re-solve is
    kept only if it removes bad faces, so the repair never makes the map
    worse.  The final map is checked and the counts returned: with
    ``return_info=False`` a map with flipped or collapsed faces is still
    returned, so ask for ``return_info=True`` when bijectivity matters.

    Reweighting: where the map packs a protrusion, each weight ``W[i, j]``
    is divided by ``sqrt(sigma_j)``, ``sigma_j`` the linear compression of
    the current map at vertex j (from the mean log area ratio of its faces,
    clipped to [1e-2, 1e2]; for the symmetric uniform and clamped cotangent
    weights by ``(sigma_i sigma_j) ** 0.25``, so that they stay symmetric and
    one Cholesky factorisation solves each round), and the disc is solved
    again, at most ``reweight`` times, keeping the best map; the weights stay
    positive, so every round is again a Tutte embedding.  This is the stretch-minimising
    reweighting of Yoshizawa, Belyaev and Seidel ("A fast and simple
    stretch-minimizing mesh parameterization", SMI 2004) with the area
    stretch of the lifted map.  On the horse it removes all 3,579 collapsed
    faces in five rounds and lowers the mean |log area ratio| from 5.3 to
    1.9; on the scorpion it only helps a little.

    Orientation is tested with ``a . ((b - a) x (c - a))`` (see
    :func:`face_orientation`), which is reliable for faces far smaller than
    the textbook ``a . (b x c)`` can resolve: on the horse and the scorpion,
    faces of 1e-11 across are correctly oriented but ``a . (b x c)`` gets
    hundreds of them wrong.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(2)
    >>> r = tutte_map(ico.vertices, ico.faces, return_info=True)
    >>> r.flipped, r.collapsed, bool(np.allclose(np.linalg.norm(r.S, axis=1), 1))
    (0, 0, True)
    """
    check = validate_mesh(V, F)
    res = _tutte_map_checked(check, weights=weights, face=face, normalize=normalize,
                             refine=refine, repair=repair, reweight=reweight,
                             fallback=fallback)
    return res if return_info else res.S


def _weights(V, F, kind, check=None):
    """Edge weights ``kind``; ``check``, the validation of the mesh (whose
    ``F`` is this ``F`` or ``F`` reversed: the weights are the same), spares
    the assembly with the half-edges and areas it measured."""
    if (kind == "clamped_cotangent" and check is not None
            and check.halfedges is not None):
        return _clamped_cotangent_halfedges(V, check.F, check.halfedges,
                                            double_areas=check.double_areas)
    if kind == "mean_value":
        return mean_value_weights(V, F)
    if kind == "uniform":
        return uniform_weights(F, len(V))
    if kind == "cotangent":
        return cotangent_weights(V, F)
    if kind == "clamped_cotangent":
        return clamped_cotangent_weights(V, F)
    raise errors.MeshError(
        f"unknown weights {kind!r}: choose one of {', '.join(_WEIGHTS)}"
    )


def _solve_fixed(W, b, bc, mass, *, refine=3, step="tutte_map", active=None,
                 symmetric=False, more=False):
    """Solve ``laplacian(W) x = 0`` on the free rows, ``x[b] = bc``.

    One sparse factorisation for both coordinates (Cholesky when
    ``symmetric``: ``W`` symmetric and positive, so the interior block is
    symmetric positive definite; LU otherwise), then residual correction in
    coordinates relative to a local origin (the ``mass``-weighted centre of
    the free vertices), where densely packed vertices keep their precision.
    Returns ``(D, origin, residual)`` with ``x = D + origin``; vertices
    outside ``active`` (default: all) are NaN.  ``more``: also returns
    ``again(k)``, which continues with ``k`` more refinement steps on the
    same factorisation and returns a new ``(D, origin, residual)``.
    """
    n = W.shape[0]
    L = laplacian(W)
    free = np.ones(n, dtype=bool) if active is None else np.array(active, dtype=bool)
    free[b] = False
    idx = np.flatnonzero(free)
    A = sp.csr_matrix(L[idx][:, idx])
    Wib = -sp.csr_matrix(L[idx][:, b])  # = W[I, B]
    solve = (spd_solver if symmetric else lu_solver)(A, step=step)
    x = solve(Wib @ bc)
    if not np.isfinite(x).all():
        raise errors.MethodError(
            f"{step}: the planar solve returned non-finite positions"
        )
    mw = mass[idx]
    org = (mw @ x) / mw.sum() if mw.sum() > 0 else x.mean(axis=0)
    db = bc - org

    def refined(d, k):
        for _ in range(max(int(k), 0)):
            r = Wib @ db - A @ d
            if not np.any(r):
                break
            d = d + solve(r)
        r = Wib @ db - A @ d
        res = float(np.abs(r).max()) if len(r) else 0.0
        D = np.full((n, bc.shape[1]), np.nan)
        D[idx] = d
        D[b] = db
        return D, org, res

    D, org, res = refined(x - org, refine)
    if not more:
        return D, org, res
    return D, org, res, lambda k: refined(D[idx], k)


def _vertex_area(V, F, area=None):
    area = _face_areas(V, F) if area is None else area
    mass = np.zeros(len(V))
    for k in range(3):
        mass += np.bincount(F[:, k], weights=area / 3.0, minlength=len(V))
    return mass


def tutte_disc(V, F, b, bc, *, weights="mean_value", refine=3):
    """Convex-combination (Tutte) map of a disc with fixed boundary positions.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions.
    F : (m, 3) array_like of int
        Faces of a connected mesh (e.g. an open disc).
    b : (k,) array_like of int
        Fixed vertices (e.g. :func:`spherical.boundary_loop`).
    bc : (k, 2) array_like of float
        Their positions (e.g. :func:`spherical.map_to_circle`).
    weights : {"mean_value", "uniform", "cotangent"}, default: "mean_value"
        Edge weights (see :mod:`spherical.mesh.weights`).
    refine : int, default: 3
        Steps of iterative refinement of the solve.

    Returns
    -------
    UV : (n, 2) numpy float64 array
        Every free vertex at the weighted mean of its neighbours.  With
        positive weights and the boundary of a disc on a convex polygon this
        is an embedding (Tutte 1963, Floater 1997): every face keeps its
        orientation.  Vertices used by no face of ``F`` (and not in ``b``)
        are NaN, so ``V`` may be the vertices of a larger mesh.

    Raises
    ------
    MeshError
        Bad arrays or unknown ``weights``.
    MethodError
        The factorisation failed (a component with no fixed vertex).

    Examples
    --------
    >>> import numpy as np
    >>> from spherical.mesh.boundary import boundary_loop, map_to_circle
    >>> V = np.array([[0., 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0]])
    >>> F = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 4], [0, 4, 1]])
    >>> loop = boundary_loop(F)
    >>> UV = tutte_disc(V, F, loop, map_to_circle(V, loop))
    >>> bool(np.allclose(UV[0], 0.0))  # the centre vertex at the centre
    True
    """
    Va = np.asarray(V)
    if Va.dtype.kind not in "fiu" or Va.ndim != 2 or Va.shape[1] != 3:
        raise errors.ArrayShapeError(
            f"V must be an (n, 3) float array, found shape {Va.shape}"
        )
    V = np.asarray(Va, dtype=np.float64)
    n = len(V)
    W = _weights(V, F, weights)
    F = np.asarray(F, dtype=np.int64)
    b = np.asarray(b)
    if b.dtype.kind not in "iu" or b.ndim != 1 or len(b) == 0:
        raise errors.ArrayShapeError(
            f"b must be a non-empty 1-D integer array, found shape {b.shape}"
        )
    b = b.astype(np.int64)
    if b.min() < 0 or b.max() >= n or len(np.unique(b)) != len(b):
        raise errors.FaceIndexError(
            f"b must hold distinct vertex indices in 0..{n - 1}"
        )
    bc = np.asarray(bc, dtype=np.float64)
    if bc.shape != (len(b), 2) or not np.isfinite(bc).all():
        raise errors.ArrayShapeError(
            f"bc must be a finite ({len(b)}, 2) array, found shape {bc.shape}"
        )
    used = np.zeros(n, dtype=bool)
    used[F.ravel()] = True
    D, org, _ = _solve_fixed(W, b, bc, _vertex_area(V, F), refine=refine,
                             step="tutte_disc", active=used)
    return D + org


def _planar(V, F, f, kind, *, refine=3, mass=None, check=None, more=False):
    """Planar map of ``F`` minus face ``f`` onto its triangle; (D, origin, res)
    and, with ``more``, the refiner of :func:`_solve_fixed`."""
    W = _weights(V, F, kind, check)
    if mass is None:
        mass = _vertex_area(V, F)
    a, b, c = (int(i) for i in F[f])
    # the open disc's boundary runs a -> c -> b (opposite to the removed face);
    # placing a, c, b counter-clockwise keeps the remaining faces counter-clockwise
    ang = np.pi / 2 + 2.0 * np.pi * np.arange(3) / 3.0
    corner = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    return _solve_fixed(W, np.array([a, c, b]), corner, mass,
                        refine=refine, symmetric=kind in _SYMMETRIC, more=more)


def _lift(D, mass):
    """Scale the plane so half of the mass lies inside the unit circle, lift."""
    r = np.linalg.norm(D, axis=1)
    order = np.argsort(r)
    cm = np.cumsum(mass[order])
    med = r[order][np.searchsorted(cm, 0.5 * cm[-1])]
    if not np.isfinite(med) or med <= 0:
        med = float(r.max()) if r.max() > 0 else 1.0
    z = D / med
    z[:, 1] = -z[:, 1]  # the lift from the north pole reverses orientation
    return inverse_stereographic(z)


def _bad_faces(S, F):
    det, h = face_orientation(S, F)
    return (det <= 0) | (h <= COLLAPSE_TOL)


def _repair(S, F, W, *, max_rings=8, max_rounds=8, max_regions=500):
    """Re-solve small discs around bad faces in a gnomonic chart.

    Each connected group of flipped or collapsed faces is grown by k rings; the
    vertices inside (all neighbours in the disc) are re-solved as convex
    combinations (weights ``W``) of their neighbours in the gnomonic
    (central) projection onto the tangent plane at the disc's centre, where
    the orientation of a chordal triangle is exactly the orientation of its
    image.  A re-solve is kept only if it leaves no bad face in the disc; a
    disc that fails grows by one ring in the next round.

    Returns the new ``S`` and the number of bad faces repaired.
    """
    from scipy.sparse.csgraph import connected_components

    n = len(S)
    bad = _bad_faces(S, F)
    n_bad0 = int(bad.sum())
    if n_bad0 == 0:
        return S, 0
    S = S.copy()
    A = sp.csr_matrix((np.ones(W.nnz), W.indices, W.indptr), shape=W.shape)
    A = ((A + A.T) > 0).astype(np.float64).tocsr()
    Wc = sp.csr_matrix(W)
    m = len(F)
    VF = sp.csr_matrix(
        (np.ones(3 * m), (F.ravel(), np.repeat(np.arange(m), 3))), shape=(n, m)
    )
    rings = 1
    for _ in range(max_rounds):
        if not bad.any():
            break
        inreg = np.zeros(n, dtype=bool)
        inreg[F[bad].ravel()] = True
        for _ in range(rings):
            inreg = inreg | (A @ inreg.astype(np.float64) > 0)
        idx = np.flatnonzero(inreg)
        k, lab = connected_components(A[idx][:, idx], directed=False)
        # a vertex is free when all its neighbours are in the region
        n_out = A @ (~inreg).astype(np.float64)
        free_all = inreg & (n_out == 0)
        order = np.argsort(lab, kind="stable")
        starts = np.searchsorted(lab[order], np.arange(k + 1))
        for g in range(min(k, max_regions)):
            C = idx[order[starts[g]:starts[g + 1]]]
            fr = C[free_all[C]]
            if len(fr) == 0:
                continue
            cen = S[C].mean(axis=0)
            nc = np.linalg.norm(cen)
            if nc == 0:
                continue
            cen = cen / nc
            if np.min(S[C] @ cen) <= 0.05:
                continue  # too large for one chart
            e1 = np.cross(cen, [1.0, 0.0, 0.0])
            if np.linalg.norm(e1) < 0.5:
                e1 = np.cross(cen, [0.0, 1.0, 0.0])
            e1 /= np.linalg.norm(e1)
            e2 = np.cross(cen, e1)
            P = S[C]
            hgt = P @ cen
            G = np.stack([P @ e1, P @ e2], axis=1) / hgt[:, None]
            pos = np.full(n, -1, dtype=np.int64)
            pos[C] = np.arange(len(C))
            fixed = C[~free_all[C]]
            Wff = Wc[fr][:, fr]
            Wfb = Wc[fr][:, fixed]
            d = np.asarray(Wc[fr].sum(axis=1)).ravel()
            Amat = sp.csc_matrix(sp.diags(d) - Wff)
            try:
                sol = spla.splu(Amat).solve(Wfb @ G[pos[fixed]])
            except RuntimeError:
                continue
            if not np.isfinite(sol).all():
                continue
            new = cen[None, :] + sol[:, :1] * e1[None, :] + sol[:, 1:] * e2[None, :]
            new /= np.linalg.norm(new, axis=1)[:, None]
            faces = np.unique(VF[C].indices)
            old = S[fr].copy()
            before = int(bad[faces].sum())
            S[fr] = new
            after = _bad_faces(S, F[faces])
            if after.any() and int(after.sum()) >= before:
                S[fr] = old
            else:
                bad[faces] = after
        rings += 1
        if rings > max_rings:
            break
        bad = _bad_faces(S, F)
    n_bad = int(_bad_faces(S, F).sum())
    return S, n_bad0 - n_bad


def _polar_resolve(S, F, W, f, theta):
    """Re-solve the cap of angle ``theta`` around the removed face's pole.

    The Tutte map of a disc bounded by only three vertices leaves a few very
    large faces next to the removed one; after the lift they can cover so
    much of the sphere that their chordal triangles flip.  Here the vertices
    of the spherical cap around the removed face (the connected part of it
    that holds the removed face) are placed again as convex combinations of
    their neighbours, in the stereographic chart centred on the pole, with
    the vertices around the cap fixed: the removed face is an ordinary face
    there, and the cap's faces get sizes like those of a disc map (in the
    spirit of the south-pole step of Choi, Lam and Lui's FLASH).  Returns
    the new map, or None when the cap is not usable.
    """
    from scipy.sparse.csgraph import connected_components

    n = len(S)
    p = S[F[f]].sum(axis=0)
    p = p / np.linalg.norm(p)
    e1 = np.cross(p, [1.0, 0.0, 0.0])
    if np.linalg.norm(e1) < 0.5:
        e1 = np.cross(p, [0.0, 1.0, 0.0])
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(p, e1)
    A = sp.csr_matrix(W)
    A = ((A + A.T) > 0).astype(np.float64).tocsr()
    cap = np.flatnonzero(S @ p > np.cos(theta))
    if len(cap) < 4 or not np.all(np.isin(F[f], cap)):
        return None
    _, lab = connected_components(A[cap][:, cap], directed=False)
    keep = lab == lab[np.flatnonzero(cap == F[f, 0])[0]]
    inreg = np.zeros(n, dtype=bool)
    inreg[cap[keep]] = True
    R = np.flatnonzero(inreg)
    bnd = np.flatnonzero((A @ inreg.astype(np.float64) > 0) & ~inreg)
    if len(bnd) < 3 or len(R) >= n - 3:
        return None
    den = 1.0 + S[bnd] @ p
    if np.any(den <= 1e-12):
        return None
    wb = np.stack([S[bnd] @ e1, S[bnd] @ e2], axis=1) / den[:, None]
    Wc = sp.csr_matrix(W)
    Wr = Wc[R]
    d = np.asarray(Wr.sum(axis=1)).ravel()
    M = sp.csc_matrix(sp.diags(d) - Wr[:, R])
    try:
        sol = spla.splu(M).solve(Wr[:, bnd] @ wb)
    except RuntimeError:
        return None
    if not np.isfinite(sol).all():
        return None
    r2 = np.einsum("ij,ij->i", sol, sol)
    X = (2.0 * sol[:, :1] * e1 + 2.0 * sol[:, 1:] * e2
         + (1.0 - r2)[:, None] * p) / (1.0 + r2)[:, None]
    S2 = S.copy()
    S2[R] = X / np.linalg.norm(X, axis=1)[:, None]
    return S2


_POLAR_ANGLES = (30.0, 45.0, 60.0, 90.0, 120.0)


def _reweighted(V, F, f, W, mass, *, normalize, refine, max_iter, repair=True,
                symmetric=False):
    """Area-stretch reweighting of the convex-combination map (see tutte_map).

    Starting from weights ``W``, repeatedly divides ``W[i, j]`` by
    ``sigma_j ** 0.5``, where ``sigma_j = exp(-mean log area ratio / 2)`` is
    the linear compression at vertex j of the current (lifted, centred) map,
    clipped to [1e-2, 1e2], and solves again (``symmetric``: by
    ``(sigma_i sigma_j) ** 0.25``, which keeps symmetric weights symmetric, so
    each round is one Cholesky factorisation).  The weights stay positive, so
    each map is a Tutte embedding.  Each round is repaired (when it has at
    most 1000 flipped faces) and scored by (flipped, collapsed) faces; stops
    at a clean map or after two rounds without improvement.  Returns the
    best map as ``(S, res, info, iterations, W)``, or None if no round
    improved on the first map.
    """
    a, b, c = (int(i) for i in F[f])
    ang = np.pi / 2 + 2.0 * np.pi * np.arange(3) / 3.0
    corner = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    bnd = np.array([a, c, b])
    m = mass / mass.sum()
    a3 = _face_areas(V, F)
    a3 = a3 / a3.sum()
    n = len(V)
    cnt = np.zeros(n)
    for k in range(3):
        cnt += np.bincount(F[:, k], minlength=n)
    best = None
    best_score = None
    worse = 0
    Wk = sp.csr_matrix(W)
    S = None
    for it in range(max_iter + 1):
        D, _, res = _solve_fixed(Wk, bnd, corner, mass, refine=refine,
                                 symmetric=symmetric)
        if not np.isfinite(D).all():
            break
        S = _lift(D, mass)
        info = None
        if normalize:
            S, nit, mu, mu0 = _normalize(S, m)
            info = MobiusInfo(iterations=nit, center_norm=mu, initial_center_norm=mu0)
        n_fl = len(flipped_faces(S, F))
        if 0 < n_fl <= 1000 and repair:
            S, _ = _repair(S, F, Wk)
            n_fl = len(flipped_faces(S, F))
        # a flip breaks bijectivity, a tiny face does not: flips count first
        score = (n_fl, len(collapsed_faces(S, F)))
        if best_score is None or score < best_score:
            best, best_score, worse = (S, res, info, it, Wk), score, 0
        else:
            worse += 1
        if score == (0, 0) or worse >= 2:
            break
        a2 = _face_areas(S, F)
        a2 = a2 / a2.sum()
        lr = np.log(np.maximum(a2, 1e-300) / a3)
        lv = np.zeros(n)
        for k in range(3):
            lv += np.bincount(F[:, k], weights=lr, minlength=n)
        sig = np.clip(np.exp(-0.5 * lv / cnt), 1e-2, 1e2)
        Wc = sp.coo_matrix(Wk)
        # symmetric weights stay symmetric (so Cholesky still applies): the
        # geometric mean of the two ends' compressions
        scale = (np.sqrt(np.sqrt(sig[Wc.row] * sig[Wc.col])) if symmetric
                 else np.sqrt(sig[Wc.col]))
        Wk = sp.csr_matrix((Wc.data / scale, (Wc.row, Wc.col)), shape=Wk.shape)
    if best is None or best[3] == 0:
        return None
    return best


def _attempt(V, F, f, weights, mass, *, normalize, refine, repair, reweight=8,
             check=None, lazy_refine=False):
    """One removed face and one weighting: the map and its check.

    ``check``: the mesh's validation, whose half-edges and areas the weights
    reuse (see :func:`_weights`).  ``lazy_refine``: the ``refine`` steps run
    only when the map without them has a flipped or collapsed face (they
    cannot change a map that is already bijective by more than round-off,
    and cost a solve each).
    """
    m = mass / mass.sum()

    def lifted(D):
        S = _lift(D, mass)
        if not normalize:
            return S, None
        S, it, mu, mu0 = _normalize(S, m)
        return S, MobiusInfo(iterations=it, center_norm=mu, initial_center_norm=mu0)

    chk = None
    if lazy_refine and refine > 0:
        D, _, res, again = _planar(V, F, f, weights, refine=0, mass=mass,
                                   check=check, more=True)
        S, info = lifted(D)
        chk = _map_check(S, F)
        if len(chk[0]) or len(chk[1]):
            D, _, res = again(refine)
            S, info = lifted(D)
            chk = None
        del again  # frees the factorisation
    else:
        D, _, res = _planar(V, F, f, weights, refine=refine, mass=mass, check=check)
        S, info = lifted(D)
    n_reweight = 0
    W_used = None
    if reweight and len(collapsed_faces(S, F)):
        out = _reweighted(V, F, f, _weights(V, F, weights, check), mass,
                          normalize=normalize, refine=refine, max_iter=int(reweight),
                          repair=repair, symmetric=weights in _SYMMETRIC)
        if out is not None:
            S, res, info, n_reweight, W_used = out
            chk = None
    repaired = 0
    polar = None
    if chk is None:
        chk = _map_check(S, F)
    if repair:
        det, hgt = chk[3], chk[4]
        n_bad0 = n_bad = int(((det <= 0) | (hgt <= COLLAPSE_TOL)).sum())
        if n_bad:
            W = W_used if W_used is not None else _weights(
                V, F, weights if weights != "cotangent" else "mean_value", check)
            S, _ = _repair(S, F, W)
            n_bad = int(_bad_faces(S, F).sum())
        if n_bad:
            # big faces around the removed one: re-solve a cap around it
            for deg in _POLAR_ANGLES:
                S2 = _polar_resolve(S, F, W, f, np.radians(deg))
                if S2 is None:
                    continue
                if normalize:
                    S2, _, _, _ = _normalize(S2, m)
                S2, _ = _repair(S2, F, W)
                b2 = int(_bad_faces(S2, F).sum())
                if b2 < n_bad:
                    S, n_bad, polar = S2, b2, deg
                if n_bad == 0:
                    break
        repaired = n_bad0 - n_bad
        if repaired and normalize:
            # the repair moved the centre a little: centre again if that keeps
            # the repaired map as good as it is
            S2, it, mu, _ = _normalize(S, m)
            if _bad_faces(S2, F).sum() <= n_bad:
                S = S2
                info = MobiusInfo(iterations=info.iterations + it, center_norm=mu,
                                  initial_center_norm=info.initial_center_norm)
            else:
                info = MobiusInfo(iterations=info.iterations,
                                  center_norm=float(np.linalg.norm(m @ S)),
                                  initial_center_norm=info.initial_center_norm)
    if repair and n_bad0:  # else S is the map checked above
        chk = _map_check(S, F)
    flipped, collapsed, min_height = chk[:3]
    return TutteResult(
        S=S,
        face=int(f),
        weights=weights,
        flipped=int(len(flipped)),
        collapsed=int(len(collapsed)),
        flipped_faces=flipped,
        collapsed_faces=collapsed,
        min_height=min_height,
        repaired=int(repaired),
        polar_angle=polar,
        reweighted=int(n_reweight),
        mobius=info,
        residual=res,
    )


def _tutte_map_checked(check, *, weights="mean_value", face=None, normalize=True,
                       refine=3, repair=True, reweight=8, fallback=True,
                       max_attempts=4, lazy_refine=False):
    """:func:`tutte_map` on a validated mesh (a :class:`MeshCheck`);
    ``lazy_refine``: see :func:`_attempt`."""
    if weights not in _WEIGHTS:
        raise errors.MeshError(
            f"unknown weights {weights!r}: choose one of {', '.join(_WEIGHTS)}"
        )
    V = check.V
    F = check.F_outward
    m = len(F)
    # F's faces are check.F's, maybe reversed: the same areas
    area = (_face_areas(V, F) if check.double_areas is None
            else 0.5 * check.double_areas)
    if face is None:
        edges = None if check.halfedges is None else check.halfedges.edges()
        faces = choose_face(V, F, k=max(1, int(max_attempts) // 2) if fallback else 1,
                            _area=area, _edges=edges)
        faces = np.atleast_1d(faces).tolist()
    else:
        if isinstance(face, (bool, np.bool_)) or not isinstance(face, (int, np.integer)):
            raise errors.MeshError(f"face must be an integer face index, found {face!r}")
        f = int(face)
        if not 0 <= f < m:
            raise errors.MeshError(
                f"face {f} is out of range: the mesh has {m} faces (0..{m - 1})"
            )
        faces = [f]
    # attempts: the asked weights first, then the other positive weights,
    # then the next candidate faces
    kinds = [weights]
    if fallback:
        kinds += [w for w in ("mean_value", "uniform") if w != weights]
    plan = [(f, w) for f in faces for w in kinds]
    if not fallback:
        plan = plan[:1]
    plan = plan[: max(1, int(max_attempts))]
    mass = _vertex_area(V, F, area)
    best = None
    tried = []
    for f, w in plan:
        r = _attempt(V, F, f, w, mass, normalize=normalize, refine=refine,
                     repair=repair, reweight=reweight,
                     check=check, lazy_refine=lazy_refine)
        tried.append(f"face {f}, weights={w!r}: {r.flipped} flipped, "
                     f"{r.collapsed} collapsed")
        if best is None or (r.flipped, r.collapsed) < (best.flipped, best.collapsed):
            best = r
        if r.ok:
            break
    best.warnings = list(check.warnings)
    if len(tried) > 1:
        best.warnings.append(
            "tutte map: tried " + "; ".join(tried) + f"; kept face {best.face}, "
            f"weights={best.weights!r}"
        )
    if not best.ok:
        best.warnings.append(
            f"tutte map is not bijective in float64: {best.flipped} flipped and "
            f"{best.collapsed} collapsed faces (area below 1e-12 of the mean; "
            f"weights={best.weights!r}, removed face {best.face}); long "
            "protrusions are packed too densely for a convex-combination map"
        )
        if fallback:
            _progressive_instead(check, best)
    return best


def _progressive_instead(check, r):
    """Put the coarse-to-fine map into result ``r`` (a failed float64 map).

    Convex-combination maps pack long protrusions exponentially densely; when
    float64 cannot hold that (see the Notes of :func:`tutte_map`), the
    progressive map (Praun and Hoppe 2003; bijective by construction, see
    :func:`spherical.progressive_map`) replaces it, ``r.method`` says so and
    the flip and collapse counts are those of the map returned.
    """
    from .progressive import _progressive_map_checked

    F = check.F_outward
    S = _progressive_map_checked(check)
    flipped, collapsed = flipped_faces(S, F), collapsed_faces(S, F)
    r.warnings.append(
        f"fell back to the coarse-to-fine progressive map: {len(flipped)} flipped "
        f"and {len(collapsed)} collapsed faces"
    )
    _adopt_map(r, S, F, flipped, collapsed)
    r.method = "progressive"
    r.mobius = None
    return r


def _adopt_map(r, S, F, flipped, collapsed):
    """Put the map ``S`` into result ``r`` with its ``flipped`` and
    ``collapsed`` faces (counted over the outward faces ``F``) and its
    smallest chordal height."""
    _, hgt = face_orientation(S, F)
    r.S = S
    r.flipped, r.collapsed = int(len(flipped)), int(len(collapsed))
    r.flipped_faces, r.collapsed_faces = flipped, collapsed
    r.min_height = float(hgt.min())
    return r

