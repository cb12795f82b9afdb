"""Stereographic single-triangle map: Tutte embedding of the mesh minus one face.

:func:`tutte_map` removes one face of a closed genus-0 mesh, maps the open
disc that remains onto that face's triangle by a convex-combination map
(Tutte's theorem makes it an embedding in exact arithmetic), lifts the plane
onto the sphere by inverse stereographic projection and Möbius-centres the
result.  The result is checked face by face: flipped and collapsed faces are
counted and returned, never hidden.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.disc import solve_disc
from ..mesh.geometry import double_areas, vertex_areas
from ..mesh.topology import unique_edges, unique_pairs
from ..mesh.validate import prepare
from ..mesh.weights import WEIGHTS, edge_weights
from ..sphere.metrics import (
    collapsed_faces,
    collapsed_mask,
    face_orientation,
    flipped_faces,
)
from ..sphere.mobius import MobiusInfo, mobius_center, stereographic_lift
from .repair import COLLAPSE_TOL, bad_faces, repair_map, resolve_cap
from .result import Details, finish

__all__ = ["tutte_map", "TutteDetails", "choose_face"]

# weights whose interior system is symmetric positive definite (Cholesky)
_SYMMETRIC = ("uniform", "clamped_cotangent")


@dataclass
class TutteDetails(Details):
    """What :func:`tutte_map` did (``SphericalMap.details``).

    Attributes
    ----------
    face : int
        Index (into ``F``) of the removed face, whose vertices were the fixed
        triangle; it maps to the cap around the removed pole.
    weights : str
        The edge weights used.
    min_height : float
        Smallest chordal height of a face (see
        :func:`spherical.sphere.metrics.face_orientation`); above
        :data:`spherical.maps.repair.COLLAPSE_TOL` every orientation is
        resolved in float64.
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
    tried : list of str
        The attempts (removed face, weights) with their counts, when there
        were several.
    flipped_faces, collapsed_faces : numpy int64 arrays
        Indices (into ``F``) of the flipped and collapsed faces (not in the
        report).
    """

    face: int
    weights: str
    min_height: float
    repaired: int = 0
    polar_angle: float | None = None
    reweighted: int = 0
    mobius: MobiusInfo | None = None
    residual: float = 0.0
    tried: list = field(default_factory=list)
    flipped_faces: np.ndarray = field(default=None, metadata={"report": False})
    collapsed_faces: np.ndarray = field(default=None, metadata={"report": False})


@dataclass
class _Try:
    """One attempt: a map and its own check (flipped and collapsed faces)."""

    S: np.ndarray
    details: TutteDetails
    flipped: int
    collapsed: int

    @property
    def ok(self):
        return self.flipped == 0 and self.collapsed == 0


def _map_check(S, F):
    """Flipped and collapsed faces (as :mod:`spherical.sphere.metrics` defines them)
    and the smallest chordal height, from one pass over the faces."""
    det, hgt, dbl = face_orientation(S, F)
    with np.errstate(invalid="ignore"):
        flipped = np.flatnonzero(~(det > 0)).astype(np.int64)
    collapsed = np.flatnonzero(collapsed_mask(S, F, 1e-12, dbl)).astype(np.int64)
    return flipped, collapsed, float(hgt.min()), det, hgt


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
        pairs = unique_pairs(np.minimum(la, lb), np.maximum(la, lb), k,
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


def choose_face(V, F=None, *, n_tips=None, k=1):
    """Choose the face to remove: a large, regular face in the fattest part.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None and its
        face areas and edges are reused).
    F : (m, 3) array_like of int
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

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh.

    Notes
    -----
    Protrusion tips are found by farthest-point sampling with geodesic (edge
    graph) distances.  Each vertex's eccentricity is approximated by its
    largest distance to the tips; the face chosen minimises it (the graph
    centre, inside the bulk of the shape, away from every protrusion), among
    the faces whose quality (``4 sqrt(3) area / sum of squared edges``, 1 for
    equilateral) and area are in the upper part of the mesh's range.
    """
    check = prepare(V, F)
    V, F = check.V, check.F
    if n_tips is None:
        n_tips = 12 if len(V) <= 10000 else 24
    area = (0.5 * double_areas(V, F) if check.double_areas is None
            else 0.5 * check.double_areas)
    edges = None if check.halfedges is None else check.halfedges.edges()
    ecc = _eccentricity(V, F, n_tips, area, edges)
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


def tutte_map(V, F=None, *, weights="mean_value", face=None, normalize=True,
              refine=3, repair=True, reweight=8, fallback=True, retry=None,
              max_attempts=4, lazy_refine=False):
    """Map a closed genus-0 mesh to the unit sphere through one triangle.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Faces of a closed, manifold, genus-0 mesh (outward or inward wound).
    weights : {"mean_value", "uniform", "cotangent", "clamped_cotangent"}, default: "mean_value"
        Edge weights of the planar map: mean-value (Floater 2003), uniform
        and clamped cotangent weights are positive, so the map is an
        embedding (in exact arithmetic); cotangent weights can be negative
        and fold the map.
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
        If no attempt is bijective in float64, return the coarse-to-fine
        progressive map instead (``method == "progressive"`` in the result;
        bijective by construction), as :data:`spherical.maps.policy.POLICY`
        says; the result's ``warnings`` and ``attempts`` say so.  With
        ``fallback=False`` the best Tutte map is returned as it is, bad faces
        counted.
    retry : bool, optional
        When the map has bad faces, try again with the other positive
        weights and then with the next candidate faces of
        :func:`choose_face` (at most ``max_attempts`` attempts) and keep the
        first bijective map.  Default: the value of ``fallback``.
    max_attempts : int, default: 4
        At most this many attempts when retrying.
    lazy_refine : bool, default: False
        Run the ``refine`` steps only when the map without them has a
        flipped or collapsed face (they cannot change a bijective map by more
        than round-off, and each costs a solve).

    Returns
    -------
    SphericalMap
        The map (``.S``, unit vectors, oriented like the faces as given: for
        an inward-wound mesh its faces are wound inward on the sphere too),
        its flipped and collapsed faces counted from it, and
        :class:`TutteDetails`.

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
    shapes with protrusions it matters more than anything else (a random face gives up to
    hundreds of flipped faces on shapes with long legs, the chosen one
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
    worse.  The final map is checked and the counts returned
    (``result.flipped``, ``result.collapsed``).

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
    stretch of the lifted map.  On a four-legged animal it removes all 3,579 collapsed
    faces in five rounds and lowers the mean |log area ratio| from 5.3 to
    1.9; on a shape with many long thin legs it only helps a little.

    Orientation is tested with ``a . ((b - a) x (c - a))`` (see
    :func:`face_orientation`), which is reliable for faces far smaller than
    the textbook ``a . (b x c)`` can resolve: on shapes with long legs,
    faces of 1e-11 across are correctly oriented but ``a . (b x c)`` gets
    hundreds of them wrong.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(2)
    >>> r = tutte_map(ico.vertices, ico.faces)
    >>> r.flipped, r.collapsed, bool(np.allclose(np.linalg.norm(r.S, axis=1), 1))
    (0, 0, True)
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    retry = fallback if retry is None else bool(retry)
    options = dict(weights=weights, face=face, normalize=normalize, refine=refine,
                   repair=repair, reweight=reweight, retry=retry,
                   max_attempts=max_attempts, lazy_refine=lazy_refine)
    if fallback:
        from .policy import run

        return run("tutte", check, options, started=t0)
    if weights not in WEIGHTS:
        raise errors.MeshError(
            f"unknown weights {weights!r}: choose one of {', '.join(WEIGHTS)}"
        )
    V = check.V
    F = check.F_outward
    m = len(F)
    if face is None:
        faces = choose_face(check, k=max(1, int(max_attempts) // 2) if retry else 1)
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
    if retry:
        kinds += [w for w in ("mean_value", "uniform") if w != weights]
    plan = [(f, w) for f in faces for w in kinds]
    plan = plan[: max(1, int(max_attempts))] if retry else plan[:1]
    mass = vertex_areas(V, F, check.double_areas)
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
    notes = []
    if len(tried) > 1:
        best.details.tried = tried
        notes.append(
            "tutte map: tried " + "; ".join(tried) + f"; kept face "
            f"{best.details.face}, weights={best.details.weights!r}")
    if not best.ok:
        notes.append(
            f"tutte map is not bijective in float64: {best.flipped} flipped and "
            f"{best.collapsed} collapsed faces (area below 1e-12 of the mean; "
            f"weights={best.details.weights!r}, removed face {best.details.face}); "
            "a long thin protrusion is packed too densely for a "
            "convex-combination map")
    return finish(check, best.S, method="tutte", details=best.details,
                  warnings=notes, started=t0, options=options)


def _weights(V, F, kind, check=None):
    """Edge weights ``kind`` of ``(V, F)``, or of the validated mesh ``check``
    (whose ``F`` is this ``F`` or ``F`` reversed: the same weights)."""
    return edge_weights(V, F, kind=kind) if check is None else edge_weights(
        check, kind=kind)


def _triangle_corners():
    """Counter-clockwise corners of the equilateral triangle of circumradius 1."""
    ang = np.pi / 2 + 2.0 * np.pi * np.arange(3) / 3.0
    return np.stack([np.cos(ang), np.sin(ang)], axis=1)


def _planar(V, F, f, kind, *, refine=3, mass, check=None):
    """Planar map of ``F`` minus face ``f`` onto its triangle (a DiscSolution)."""
    W = _weights(V, F, kind, check)
    a, b, c = (int(i) for i in F[f])
    # the open disc's boundary runs a -> c -> b (opposite to the removed face);
    # placing a, c, b counter-clockwise keeps the remaining faces counter-clockwise
    return solve_disc(W, np.array([a, c, b]), _triangle_corners(), mass,
                      refine=refine, step="tutte_map", symmetric=kind in _SYMMETRIC)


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
    p = S[F[f]].sum(axis=0)
    p = p / np.linalg.norm(p)
    A = sp.csr_matrix(W)
    A = ((A + A.T) > 0).astype(np.float64).tocsr()
    out = resolve_cap(S, W, A, p, theta, F[f])
    return None if out is None else out[0]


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
    corner = _triangle_corners()
    bnd = np.array([a, c, b])
    m = mass / mass.sum()
    a3 = 0.5 * double_areas(V, F)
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
        sol = solve_disc(Wk, bnd, corner, mass, refine=refine, step="tutte_map",
                         symmetric=symmetric)
        D, res = sol.D, sol.residual
        del sol  # frees the factorisation
        if not np.isfinite(D).all():
            break
        S = stereographic_lift(D, mass)
        info = None
        if normalize:
            S, info = mobius_center(S, m)
        n_fl = len(flipped_faces(S, F))
        if 0 < n_fl <= 1000 and repair:
            S, _ = repair_map(S, F, Wk)
            n_fl = len(flipped_faces(S, F))
        # a flip breaks bijectivity, a tiny face does not: flips count first
        score = (n_fl, len(collapsed_faces(S, F)))
        if best_score is None or score < best_score:
            best, best_score, worse = (S, res, info, it, Wk), score, 0
        else:
            worse += 1
        if score == (0, 0) or worse >= 2:
            break
        a2 = 0.5 * double_areas(S, F)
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
    """One removed face and one weighting: the map and its own check (a _Try).

    ``check``: the mesh's validation, whose half-edges and areas the weights
    reuse.  ``lazy_refine``: see :func:`tutte_map`.
    """
    m = mass / mass.sum()

    def lifted(D):
        S = stereographic_lift(D, mass)
        if not normalize:
            return S, None
        return mobius_center(S, m)

    chk = None
    if lazy_refine and refine > 0:
        sol = _planar(V, F, f, weights, refine=0, mass=mass, check=check)
        S, info = lifted(sol.D)
        res = sol.residual
        chk = _map_check(S, F)
        if len(chk[0]) or len(chk[1]):
            sol = sol.refined(refine)
            S, info = lifted(sol.D)
            res = sol.residual
            chk = None
        del sol  # frees the factorisation
    else:
        sol = _planar(V, F, f, weights, refine=refine, mass=mass, check=check)
        S, info = lifted(sol.D)
        res = sol.residual
        del sol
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
            S, _ = repair_map(S, F, W)
            n_bad = int(bad_faces(S, F).sum())
        if n_bad:
            # big faces around the removed one: re-solve a cap around it
            for deg in _POLAR_ANGLES:
                S2 = _polar_resolve(S, F, W, f, np.radians(deg))
                if S2 is None:
                    continue
                if normalize:
                    S2 = mobius_center(S2, m)[0]
                S2, _ = repair_map(S2, F, W)
                b2 = int(bad_faces(S2, F).sum())
                if b2 < n_bad:
                    S, n_bad, polar = S2, b2, deg
                if n_bad == 0:
                    break
        repaired = n_bad0 - n_bad
        if repaired and normalize:
            # the repair moved the centre a little: centre again if that keeps
            # the repaired map as good as it is
            S2, again = mobius_center(S, m)
            if bad_faces(S2, F).sum() <= n_bad:
                S = S2
                info = MobiusInfo(iterations=info.iterations + again.iterations,
                                  center_norm=again.center_norm,
                                  initial_center_norm=info.initial_center_norm)
            else:
                info = MobiusInfo(iterations=info.iterations,
                                  center_norm=float(np.linalg.norm(m @ S)),
                                  initial_center_norm=info.initial_center_norm)
    if repair and n_bad0:  # else S is the map checked above
        chk = _map_check(S, F)
    flipped, collapsed, min_height = chk[:3]
    details = TutteDetails(
        face=int(f), weights=weights, min_height=min_height,
        repaired=int(repaired), polar_angle=polar, reweighted=int(n_reweight),
        mobius=info, residual=float(res), flipped_faces=flipped,
        collapsed_faces=collapsed)
    return _Try(S, details, int(len(flipped)), int(len(collapsed)))
