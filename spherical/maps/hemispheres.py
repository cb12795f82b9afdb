"""Two-hemisphere map: cut the surface into two discs, map each to a hemisphere.

:func:`hemispheres_map` splits a closed genus-0 mesh along a closed edge loop
into two discs of about equal area, maps both discs onto the unit disc by
convex-combination maps with the same (chord-length) positions for the shared
loop, and lifts them onto the two hemispheres by inverse stereographic
projection, which maps the unit disc exactly onto a hemisphere.  The loop is
the area-median level set of a harmonic function between the two ends of the
shape, snapped to mesh edges and checked: both sides must be discs and the
loop simple.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp

from ..mesh import errors
from ..mesh.boundary import boundary_loop, map_to_circle
from ..mesh.disc import solve_disc
from ..mesh.geometry import double_areas, vertex_areas
from ..mesh.topology import boundary_edges, face_components, unique_edges
from ..mesh.validate import prepare
from ..mesh.weights import edge_weights, uniform_weights
from ..sphere.metrics import collapsed_faces, face_orientation, flipped_faces
from ..sphere.mobius import MobiusInfo, inverse_stereographic, mobius_center
from .repair import bad_faces, repair_map
from .result import Details, finish

__all__ = ["hemispheres_map", "HemispheresDetails", "split_hemispheres"]


@dataclass
class HemispheresDetails(Details):
    """What :func:`hemispheres_map` did (``SphericalMap.details``).

    Attributes
    ----------
    side : (m,) numpy bool array
        True for the faces of the first disc (mapped to the southern
        hemisphere before the Möbius normalisation).
    loop : (b,) numpy int64 array
        The cut loop, ordered along the boundary of the first disc.
    area_fraction : float
        Share of the 3D area on the first side.
    weights : str
        The edge weights used.
    min_height : float
        Smallest chordal height of a face.
    repaired : int
        Bad faces removed by the local re-solve.
    mobius : MobiusInfo or None
        The Möbius normalisation's iterations and final centre.
    resolved : int
        Area refinement steps that resolved collapsed faces (``resolve``).
    flipped_faces, collapsed_faces : numpy int64 arrays
        Indices of the flipped and collapsed faces of the two-disc map
        before any resolve (not in the report).
    """

    side: np.ndarray = field(metadata={"report": False})
    loop: np.ndarray = field(metadata={"report": False})
    area_fraction: float
    weights: str
    min_height: float
    repaired: int = 0
    mobius: MobiusInfo | None = None
    resolved: int = 0
    flipped_faces: np.ndarray = field(default=None, metadata={"report": False})
    collapsed_faces: np.ndarray = field(default=None, metadata={"report": False})


@dataclass
class _Try:
    """One weighting of the two-disc map: the map, its details, its notes."""

    S: np.ndarray
    details: HemispheresDetails
    flipped: int
    collapsed: int
    warnings: list

    @property
    def ok(self):
        return self.flipped == 0 and self.collapsed == 0


def _far_pair(V, F):
    """Two vertices far apart along the surface (a double sweep of Dijkstra)."""
    from scipy.sparse.csgraph import dijkstra

    n = len(V)
    E, _, _ = unique_edges(F, n_vertices=n)
    length = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)
    G = sp.csr_matrix((length, (E[:, 0], E[:, 1])), shape=(n, n))
    p = int(np.argmax(dijkstra(G, directed=False, indices=0)))
    q = int(np.argmax(dijkstra(G, directed=False, indices=p)))
    return p, q


def _harmonic(V, F, p, q):
    """Harmonic function (uniform weights), 0 at ``p`` and 1 at ``q``."""
    n = len(V)
    W = uniform_weights(F, n)
    sol = solve_disc(W, np.array([p, q]), np.array([[0.0], [1.0]]), np.ones(n),
                     refine=1, step="hemispheres_map", symmetric=True)
    return sol.X[:, 0]


def _is_disc(F, n):
    """True when the faces form one connected disc with a simple boundary."""
    if len(F) == 0:
        return False
    k, _ = face_components(F)
    if k != 1:
        return False
    B = boundary_edges(F, n_vertices=n)
    if len(B) == 0:
        return False
    out_deg = np.bincount(B[:, 0], minlength=n)
    if np.any(out_deg > 1):
        return False
    used = np.unique(F)
    E, _, _ = unique_edges(F, n_vertices=n)
    return len(used) - len(E) + len(F) == 1


def _largest_component(F, mask):
    idx = np.flatnonzero(mask)
    if len(idx) == 0:
        return mask
    k, lab = face_components(F[idx])
    if k <= 1:
        return mask
    big = np.argmax(np.bincount(lab))
    out = np.zeros_like(mask)
    out[idx[lab == big]] = True
    return out


def _clean_side(F, n, side, *, max_iter=50):
    """Make both sides connected and the cut simple; None if that fails."""
    vf_rows = F.ravel()
    vf_cols = np.repeat(np.arange(len(F)), 3)
    VF = sp.csr_matrix((np.ones(len(vf_rows)), (vf_rows, vf_cols)),
                       shape=(n, len(F)))
    for _ in range(max_iter):
        side = _largest_component(F, side)
        side = ~_largest_component(F, ~side)
        if not side.any() or side.all():
            return None
        A, B = F[side], F[~side]
        if _is_disc(A, n) and _is_disc(B, n):
            # a face with all three vertices on the loop would lie flat on the
            # equator.  An ear (two edges on the loop) goes to the other side,
            # which shortens the loop; a face with one loop edge whose third
            # vertex also touches the loop takes that vertex's whole fan to
            # its own side, so the vertex leaves the loop.
            Bd = boundary_edges(A, n_vertices=n)
            on = np.zeros(n, dtype=bool)
            on[Bd.ravel()] = True
            ear = np.flatnonzero(on[F].all(axis=1))
            if len(ear) == 0:
                return side
            key = set((Bd[:, 0] * n + Bd[:, 1]).tolist())
            key |= set((Bd[:, 1] * n + Bd[:, 0]).tolist())
            # work on one side at a time (the larger one first): two ears
            # facing each other across the loop would otherwise swap forever
            big = side.sum() >= (~side).sum()
            pick = ear[side[ear] == big]
            ear = pick if len(pick) else ear
            side = side.copy()
            for f in ear[:50]:
                a, b, c = (int(v) for v in F[f])
                edges = [(a, b, c), (b, c, a), (c, a, b)]
                on_loop = [(x * n + y) in key for x, y, _ in edges]
                if sum(on_loop) >= 2:
                    side[f] = ~side[f]
                else:
                    k = on_loop.index(True) if any(on_loop) else 0
                    apex = edges[k][2]
                    side[VF[apex].indices] = side[f]
            continue
        # pinched loop: a vertex where the cut passes twice; give its whole
        # fan to the smaller side
        Bd = boundary_edges(A, n_vertices=n)
        out_deg = np.bincount(Bd[:, 0], minlength=n)
        pinch = np.flatnonzero(out_deg > 1)
        if len(pinch) == 0:
            return None
        fan = np.unique(VF[pinch].indices)
        if side.sum() <= (~side).sum():
            side = side.copy()
            side[fan] = True
        else:
            side = side.copy()
            side[fan] = False
    return None


def split_hemispheres(V, F=None, *, fraction=0.5):
    """Split a closed genus-0 mesh into two discs along an edge loop.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        A closed genus-0 mesh.
    fraction : float, default: 0.5
        Target share of the 3D area on the first side.

    Returns
    -------
    side : (m,) numpy bool array
        True for the faces of the first disc.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh.
    MethodError
        No level set near the target gave two discs with a simple loop.

    Notes
    -----
    The function is the harmonic function (uniform weights) with value 0 and
    1 at two vertices far apart along the surface (a double sweep of
    Dijkstra); the faces are split at the area-weighted ``fraction``
    quantile of its value at the face centroids, and the split is cleaned up:
    the largest connected piece of each side is kept, a vertex where the
    loop touches itself gives its faces to the smaller side, and a face with
    all three vertices on the loop (it would lie flat on the equator) goes to
    the other side.  If that fails,
    nearby quantiles are tried.
    """
    check = prepare(V, F)
    V, F = check.V, check.F_outward
    n = len(V)
    p, q = _far_pair(V, F)
    u = _harmonic(V, F, p, q)
    uf = u[F].mean(axis=1)
    area = 0.5 * double_areas(V, F)
    order = np.argsort(uf, kind="stable")
    cum = np.cumsum(area[order]) / area.sum()
    for frac in (fraction, fraction - 0.05, fraction + 0.05, fraction - 0.1,
                 fraction + 0.1, fraction - 0.2, fraction + 0.2):
        if not 0.0 < frac < 1.0:
            continue
        k = int(np.searchsorted(cum, frac))
        side = np.zeros(len(F), dtype=bool)
        side[order[: max(k, 1)]] = True
        side = _clean_side(F, n, side)
        if side is not None:
            return side
    raise errors.MethodError(
        "hemispheres_map: splitting the surface: no level set of the harmonic "
        "function between the mesh's two far ends gave two discs with a simple "
        "loop; use tutte_map instead"
    )


def hemispheres_map(V, F=None, *, weights="mean_value", normalize=True, repair=True,
                    fallback=True, retry=None, resolve=False, side=None):
    """Map a closed genus-0 mesh to the sphere as two discs on two hemispheres.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Faces of a closed, manifold, genus-0 mesh (outward or inward wound).
    weights : {"mean_value", "uniform", "cotangent"}, default: "mean_value"
        Edge weights of the two disc maps (the positive ones give embeddings).
    normalize : bool, default: True
        Möbius-centre the result (3D face areas as masses).
    repair : bool, default: True
        Re-solve small discs around flipped or collapsed faces (see
        :func:`spherical.tutte_map`).
    fallback : bool, default: True
        If the map is not bijective in float64 (a long thin protrusion
        packed below what float64 resolves), or no cut loop is found (a mesh
        of a few vertices), return the coarse-to-fine progressive map instead
        (``method == "progressive"`` in the result), as
        :data:`spherical.maps.policy.POLICY` says; the result's ``warnings``
        and ``attempts`` say what happened.
    retry : bool, optional
        If the map has bad faces, map again with the other positive weights
        (mean-value <-> uniform) and keep the better map.  Default: the
        value of ``fallback``.
    resolve : bool, default: False
        When the map has collapsed but no flipped faces, first grow them by
        flip-safe area refinement until none is collapsed
        (:func:`spherical.refine_area` with ``uncollapse=True``, at most 60
        steps), which keeps the map close to the two conformal-ish discs
        elsewhere; the progressive map only if that fails.  Slower (tens of
        seconds on a shape with many long thin limbs) but far more conformal
        than the progressive map, which matters for pull-back remeshing.
    side : (m,) array_like of bool, optional
        The split to use (True for the faces of the first disc), e.g. from
        :func:`split_hemispheres`.  Default: :func:`split_hemispheres`.

    Returns
    -------
    SphericalMap
        Unit vectors ``.S``, oriented like the faces as given, the counts of
        flipped and collapsed faces and :class:`HemispheresDetails`.

    Raises
    ------
    MeshError
        Invalid mesh (see :func:`spherical.validate_mesh`) or unknown weights.
    MethodError
        No usable cut loop was found, or a solve failed.

    Notes
    -----
    The cut comes from :func:`split_hemispheres`.  The loop is placed on the
    unit circle by chord length (:func:`spherical.map_to_circle`); each side
    is solved with one sparse LU factorisation (:func:`spherical.tutte_disc`
    machinery, with residual refinement about a local origin).  The first
    side goes to the southern hemisphere and the second, whose disc map is
    mirrored because its faces run the loop the other way, to the northern
    one, by inverse stereographic projection and its reflection, which agree
    on the unit circle (the equator).  The map is then Möbius-centred
    (Baden, Crane and Kazhdan 2018) and checked face by face.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> ico = trimesh.creation.icosphere(2)
    >>> r = hemispheres_map(ico.vertices, ico.faces)
    >>> r.flipped, r.collapsed, abs(r.details.area_fraction - 0.5) < 0.1
    (0, 0, True)
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    retry = fallback if retry is None else bool(retry)
    options = dict(weights=weights, normalize=normalize, repair=repair,
                   retry=retry, resolve=resolve)
    if fallback:
        from .policy import run

        if side is not None:
            options["side"] = side
        return run("hemispheres", check, options, started=t0)
    if weights not in ("mean_value", "uniform", "cotangent"):
        raise errors.MeshError(
            f"unknown weights {weights!r}: choose one of mean_value, uniform, "
            "cotangent"
        )
    V = check.V
    F = check.F_outward
    if side is None:
        side = split_hemispheres(check)
    else:
        side = np.asarray(side, dtype=bool)
        if side.shape != (len(F),):
            raise errors.ArrayShapeError(
                f"side must have one bool per face ({len(F)}), found shape "
                f"{side.shape}")
    r = _hemispheres_attempt(check, V, F, side, weights, normalize, repair)
    notes = []
    if retry and not r.ok:
        other = "uniform" if weights != "uniform" else "mean_value"
        r2 = _hemispheres_attempt(check, V, F, side, other, normalize, repair)
        note = (f"hemispheres map: weights={weights!r} gave {r.flipped} flipped "
                f"and {r.collapsed} collapsed faces, weights={other!r} "
                f"{r2.flipped} and {r2.collapsed}")
        if (r2.flipped, r2.collapsed) < (r.flipped, r.collapsed):
            r = r2
        notes.append(note + f"; kept {r.details.weights!r}")
    notes += r.warnings
    S = r.S
    if resolve and not r.ok and r.flipped == 0:
        S = _resolve_collapsed(check, r, notes)
    return finish(check, S, method="hemispheres", details=r.details,
                  warnings=notes, started=t0, options=options)


# at most this many refinement steps to resolve collapsed faces (a shape with
# many long thin limbs: 6,086 collapsed faces took 30)
_RESOLVE_STEPS = 60


def _resolve_collapsed(check, r, notes):
    """Grow the collapsed faces of a flip-free map ``r`` by flip-safe area
    refinement, stopping as soon as none is collapsed
    (:func:`spherical.refine_area` with ``uncollapse``); returns the refined
    map when it is bijective (else ``r.S``), and says what happened in
    ``notes``."""
    from .refine_area import refine_area

    n0 = r.collapsed
    try:
        ref = refine_area(check, S=r.S, iters=_RESOLVE_STEPS, tol=0.0,
                          target=0.0, uncollapse=True)
    except errors.MethodError as exc:
        notes.append(f"resolving {n0} collapsed faces failed ({exc})")
        return r.S
    steps = ref.details.iterations
    if not ref.bijective:
        notes.append(
            f"{steps} steps of flip-safe area refinement left "
            f"{ref.flipped} flipped and {ref.collapsed} of {n0} collapsed faces")
        return r.S
    r.details.resolved = int(steps)
    notes.append(
        f"resolved {n0} collapsed faces by {steps} steps of flip-safe "
        "area refinement (refine_area, stopped when none was left)")
    return ref.S


def _hemispheres_attempt(check, V, F, side, weights, normalize, repair):
    """One weighting of the two-disc map on a given split."""
    n = len(V)
    FA, FB = F[side], F[~side]
    loop = boundary_loop(FA)
    UVb = map_to_circle(V, loop)
    mass = vertex_areas(V, F, check.double_areas)
    W = edge_weights(check, kind=weights)
    z = np.zeros((n, 2))
    for Fs in (FA, FB):
        used = np.zeros(n, dtype=bool)
        used[Fs.ravel()] = True
        # weights of this side only: rows of its interior vertices see only
        # their own side's faces (all their faces are on this side)
        X = solve_disc(W, loop, UVb, mass * used, active=used,
                       step="hemispheres_map").X
        inner = used.copy()
        inner[loop] = False
        z[inner] = X[inner]
    z[loop] = UVb
    inA = np.zeros(n, dtype=bool)
    inA[FA.ravel()] = True
    inA[loop] = False
    zm = z.copy()
    zm[:, 1] = -zm[:, 1]  # the lift from the north pole reverses orientation
    S = inverse_stereographic(zm)
    north = ~inA
    north[loop] = False
    S[north, 2] = -S[north, 2]  # the second disc goes to the other hemisphere
    S[loop, 2] = 0.0
    info = None
    m = mass / mass.sum()
    if normalize:
        S, info = mobius_center(S, m)
    repaired = 0
    if repair:
        Wp = W if weights != "cotangent" else edge_weights(check, kind="mean_value")
        S, repaired = repair_map(S, F, Wp)
        if repaired and normalize:
            S2, again = mobius_center(S, m)
            if bad_faces(S2, F).sum() <= bad_faces(S, F).sum():
                S = S2
                info = MobiusInfo(iterations=info.iterations + again.iterations,
                                  center_norm=again.center_norm,
                                  initial_center_norm=info.initial_center_norm)
    _, hgt, _ = face_orientation(S, F)
    flipped = flipped_faces(S, F)
    collapsed = collapsed_faces(S, F)
    area = 0.5 * double_areas(V, F)
    warnings = []
    if len(flipped) or len(collapsed):
        warnings.append(
            f"hemispheres map is not bijective in float64: {len(flipped)} flipped "
            f"and {len(collapsed)} collapsed faces (area below 1e-12 of the mean; "
            f"weights={weights!r})"
        )
    details = HemispheresDetails(
        side=side, loop=loop, area_fraction=float(area[side].sum() / area.sum()),
        weights=weights, min_height=float(hgt.min()), repaired=int(repaired),
        mobius=info, flipped_faces=flipped, collapsed_faces=collapsed)
    return _Try(S, details, int(len(flipped)), int(len(collapsed)), warnings)
