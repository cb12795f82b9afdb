"""The balanced map: bounded angle and area distortion, coarse to fine.

Conformal maps of a shape with long thin limbs crush the limbs' areas
exponentially (area ratios of 10^8 and more), and a refinement that starts
from such a map stays trapped near it.  :func:`balanced_map` never builds
one: it coarsens the mesh to a tetrahedron by levels of half-edge collapses
(:mod:`spherical.maps.hierarchy`), puts the vertices back level by level
strictly inside the spherical kernel of their one-ring
(:func:`spherical.maps.progressive.coarse_to_fine`, bijective at every
level), and after each level lowers the symmetric Dirichlet energy of that
level's mesh (:mod:`spherical.maps.dirichlet`: angles and areas together)
with flip-safe, over-relaxed, coloured Gauss-Seidel sweeps.  Sweeps move
one ring per sweep; what they leave along a long limb (its image stretched
around the base and not yet shrunk along its length) is taken out by a few
whole-mesh proxy steps on the full mesh
(:func:`spherical.maps.refine_isometric.proxy_descent`).  Every choice
depends on the geometry only (:func:`spherical.maps.hierarchy.geometric_order`),
so a rotated, renumbered copy of a mesh gets the same map.

A coarse level's triangles do not have the surface's shape: a coarse face on
a thin limb spans a long stretch of it.  Each coarse face therefore stands for
the fine-mesh area its vertices represent, and keeps its 3D shape only where
that is a fair picture of the surface (its own area within a factor of two
of the area it stands for, or a well-shaped triangle); elsewhere its rest
shape is the equilateral triangle of that area.  The full mesh uses its own
triangles.  The limbs are thus unrolled at the coarse levels, where it is
cheap, and the fine levels only settle the details.

What no map can do: a very long thin protrusion has both distortions
large at once.  A ring around it separates the surface, so its image is a
closed curve around the image of everything beyond it, at least
``sqrt(A (4 pi - A))`` long (the spherical isoperimetric inequality, ``A``
that image's area); by Cauchy-Schwarz along the ring, the segment next to
a ring of length ``c`` with area ratio ``rho`` (the surface scaled to area
``4 pi``) has a mean conformal distortion of at least ``l^2 / (c^2 rho)``
for an image of length ``l``.  The protrusion is therefore best laid out as
a band around the sphere, its rings along latitude circles, and its middle
either stretched around or shrunk; a meandering layout with small
cross-sections would not be a bijection (a small ring cannot enclose the
rest of the protrusion).  For a coiled chain of forty beads with narrow
necks (a ring-to-ring conformal modulus of about 30) the bound alone is a
conformal mean of 12 at a mean ``|log area ratio|`` of 1.4, and of 16 at
0.8.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from ..mesh import errors
from ..mesh.validate import prepare
from .dirichlet import LocalSweeps, SymmetricDirichlet
from .hierarchy import build_hierarchy, geometric_order
from .progressive import coarse_to_fine
from .refine_isometric import proxy_descent
from .result import Details, finish

__all__ = ["BalancedDetails", "balanced_map", "rest_triangles", "settle_extremes"]

_SQRT3 = np.sqrt(3.0)
_WINDOW = 5  # the final level stops when these many sweeps gain less than tol


@dataclass
class BalancedDetails(Details):
    """What :func:`balanced_map` did (``SphericalMap.details``).

    Attributes
    ----------
    levels : int
        Levels of the hierarchy.
    sweeps : int
        Gauss-Seidel sweeps over all levels.
    final_sweeps : int
        Sweeps on the full mesh.
    energy_start, energy : float
        Symmetric Dirichlet energy (1 for an isometry) of the full mesh when
        its last vertices went back, and at the end.
    global_steps : int
        Whole-mesh steps taken after the final sweeps.
    stopped : str
        Why the final sweeps stopped: ``"tolerance"`` (the energy gained
        less than ``tol`` per sweep over the last five), ``"stationary"`` (no
        vertex could move) or ``"sweeps"`` (``max_sweeps`` was reached).
    seconds_hierarchy : float
        Time of the coarsening.
    extreme_faces, extreme_left : int
        Faces whose area ratio was beyond 100 (or below 1/100) after the
        sweeps, and after the last pass over them
        (:func:`settle_extremes`).
    history : list of float
        The energy of the full mesh after each final sweep (the start's
        less each sweep's decrease), then after each whole-mesh step (not in
        the report).
    """

    levels: int
    sweeps: int = 0
    final_sweeps: int = 0
    global_steps: int = 0
    energy_start: float = 0.0
    energy: float = 0.0
    stopped: str = "tolerance"
    seconds_hierarchy: float = 0.0
    extreme_faces: int = 0
    extreme_left: int = 0
    history: list = field(default_factory=list, metadata={"report": False})


def rest_triangles(V, F, targets, *, original=None, fair=2.0, quality=0.5):
    """Rest triangles for a coarse level: 3D where fair, equilateral elsewhere.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
        The mesh's vertices.
    F : (k, 3) numpy int64 array
        The level's faces.
    targets : (k,) numpy float64 array
        The 3D area each face stands for (positive).
    original : (k,) array_like of bool, optional
        Faces of the full mesh: they keep their own triangle, area included.
    fair : float, default: 2.0
        A face keeps its 3D shape when its own area is within this factor of
        its target ...
    quality : float, default: 0.5
        ... or when its quality ``4 sqrt(3) area / sum of squared edges``
        (1 for an equilateral triangle) is above this.

    Returns
    -------
    (a, b, c) : three (k, 3) numpy float64 arrays
        The rest corners, each triangle of area ``targets`` (an original face:
        its own).
    kept : float
        The share of faces that kept their 3D shape.
    """
    a, b, c = V[F[:, 0]], V[F[:, 1]], V[F[:, 2]]
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    sq = (np.einsum("ij,ij->i", b - a, b - a) + np.einsum("ij,ij->i", c - b, c - b)
          + np.einsum("ij,ij->i", a - c, a - c))
    with np.errstate(divide="ignore", invalid="ignore"):
        q = 4.0 * _SQRT3 * area / sq
        ratio = area / targets
        s = np.sqrt(targets / area)
    keep = (((ratio > 1.0 / fair) & (ratio < fair)) | (q > quality)) & (area > 0)
    if original is not None:
        own = np.asarray(original, dtype=bool) & (area > 0)
        keep |= own
        s = np.where(own, 1.0, s)
    s = np.where(keep, s, 1.0)
    side = np.sqrt(4.0 * targets / _SQRT3)  # the equilateral triangle's edge
    zero = np.zeros_like(side)
    eq = (np.zeros((len(F), 3)), np.stack([side, zero, zero], axis=1),
          np.stack([0.5 * side, 0.5 * _SQRT3 * side, zero], axis=1))
    k = keep[:, None]
    rest = (np.where(k, a, eq[0]), np.where(k, a + (b - a) * s[:, None], eq[1]),
            np.where(k, a + (c - a) * s[:, None], eq[2]))
    return rest, float(keep.mean())


# Levels holding up to _COARSE of the faces get every sweep.  Levels up to
# _FINE too, but stop once a sweep gains less than _MID_TOL * tol (along long
# limbs these sweeps set the layout, slowly but steadily; on a nearly
# isometric surface they soon gain nothing).  Beyond _FINE only the vertices
# put back and their neighbours move, a third of the sweeps, stopped once a
# sweep gains less than tol.
_COARSE = 0.125
_FINE = 0.5
_MID_TOL = 0.1
_OMEGA = 1.9  # over-relaxation of the sweeps (LocalSweeps(omega=...))
_GLOBAL_GAIN = 1e-3  # whole-mesh steps stop after one that gains less
# ... and are taken only when the sweeps leave the energy above this (1: an
# isometry): a nearly isometric map gains nothing visible from them, and each
# costs a sparse factorisation of the whole mesh
_GLOBAL_FROM = 1.25


def area_ratios(V, F, X):
    """Per face, its share of the sphere over its share of the surface
    (chordal triangles; as :func:`spherical.sphere.metrics.distortion`)."""
    def double(P):
        a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
        return np.linalg.norm(np.cross(b - a, c - a), axis=1)

    a3, a2 = double(V), double(X)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (a2 / a2.sum()) / (a3 / a3.sum())


def settle_extremes(V, F, X, *, bound=100.0, rings=3, rounds=3, sweeps=100,
                    area_weight=1.0):
    """A last local pass where faces have extreme area ratios.

    The symmetric Dirichlet energy weighs each face by its area, so a
    cluster of tiny faces (as a CSG union leaves along its seams, next to
    long slivers) can be blown up a thousand times at almost no cost to the
    energy.  Around every face whose area ratio is beyond ``bound`` (or
    below ``1 / bound``), the vertices within ``rings`` rings sweep an
    energy in which every face weighs at least as much as the mean face
    (``area_floor=1``, :class:`spherical.maps.dirichlet.SymmetricDirichlet`),
    until no vertex moves or ``sweeps`` sweeps; ``rounds`` times while such
    faces remain.  The sweeps never flip a face.

    Parameters
    ----------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
        The mesh, wound outward.
    X : (n, 3) numpy float64 array
        A bijective map of it on the unit sphere; moved in place.

    Returns
    -------
    found, left : int
        Extreme faces before and after.
    """
    def extreme():
        q = area_ratios(V, F, X)
        return np.flatnonzero((q > bound) | (q < 1.0 / bound))

    bad = extreme()
    found = len(bad)
    if not found:
        return 0, 0
    energy = SymmetricDirichlet(V, F, area_weight=area_weight, area_floor=1.0)
    for _ in range(rounds):
        near = np.zeros(len(V), dtype=bool)
        near[F[bad].ravel()] = True
        for _ in range(rings):
            near[F[near[F].any(axis=1)].ravel()] = True
        local = LocalSweeps(energy, len(V), near)
        for _ in range(sweeps):
            if not local.sweep(X):
                break
        left = extreme()
        if not len(left) or len(left) >= len(bad):
            bad = left
            break
        bad = left
    return found, len(bad)


def _level_sweeps(n_sweeps, share):
    """Sweeps for a level holding ``share`` of the faces: more where cheap."""
    return int(n_sweeps if share <= _FINE else max(2, n_sweeps // 3))


def balanced_map(V, F=None, *, sweeps=40, tol=1e-3, max_sweeps=400, area_weight=1.0,
                 global_steps=8, progress=False):
    """Map a closed genus-0 mesh to the sphere with balanced distortion.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Faces of a closed, manifold, genus-0 mesh (outward or inward wound).
    sweeps : int, default: 40
        Gauss-Seidel sweeps after each coarse level (levels holding more than
        an eighth of the faces stop early once a sweep gains less than a
        tenth of ``tol``; those holding more than half of them move only the
        vertices put back and their neighbours, with a third of the sweeps,
        at least 2, stopped once a sweep gains less than ``tol``).
    tol : float, default: 1e-3
        The full mesh's sweeps stop when the energy gained less than this
        fraction per sweep over the last five.
    max_sweeps : int, default: 400
        At most this many sweeps on the full mesh.
    area_weight : float, default: 1.0
        ``alpha`` of the energy ``|J|^2 + alpha |J^-1|^2``: above 1 areas
        weigh more than angles.
    global_steps : int, default: 8
        After the full mesh's sweeps, if they left the energy above 1.25 (1
        for an isometry), at most this many whole-mesh proxy steps
        (:func:`spherical.maps.refine_isometric.proxy_descent`), until one
        gains less than 0.1% of the energy; 0: none.
    progress : bool, default: False
        Show a tqdm progress bar.

    Returns
    -------
    SphericalMap
        ``method == "balanced"``: bijective by construction (every level is
        an embedding and no step flips a face) and checked; its
        :class:`BalancedDetails`.

    Raises
    ------
    MeshError
        The mesh is not a valid closed genus-0 mesh, or an option is out of
        range.
    MethodError
        A numerical step failed.

    Notes
    -----
    Coarse to fine after Praun and Hoppe ("Spherical parametrization and
    remeshing", SIGGRAPH 2003), with the symmetric Dirichlet energy of Smith
    and Schaefer ("Bijective parameterization with free boundaries",
    SIGGRAPH 2015) in place of their stretch: see the module docstring.

    Examples
    --------
    >>> from spherical import icosphere
    >>> V, F = icosphere(2)
    >>> r = balanced_map(V * [1.6, 1.0, 0.7], F)
    >>> r.method, r.flipped, r.collapsed
    ('balanced', 0, 0)
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    for name, value, low in (("sweeps", sweeps, 0), ("max_sweeps", max_sweeps, 1),
                             ("global_steps", global_steps, 0)):
        if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < low:
            raise errors.MeshError(f"{name} must be an integer >= {low}, found {value!r}")
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not tol >= 0:
        raise errors.MeshError(f"tol must be a non-negative number, found {tol!r}")
    if (isinstance(area_weight, bool) or not isinstance(area_weight, (int, float))
            or not 0 < area_weight < np.inf):
        raise errors.MeshError(
            f"area_weight must be a positive number, found {area_weight!r}")
    V, F = check.V, check.F_outward
    n, m = len(V), len(F)
    rank = geometric_order(V, F)  # the sweeps' order: geometry, not numbering
    H, Fc, alive = build_hierarchy(V, F, order=rank)
    t_h = time.perf_counter() - t0
    bar = None
    if progress:
        from tqdm.auto import tqdm

        bar = tqdm(total=n - 4 + max_sweeps, desc="balanced map", unit="step")
    total = 0
    details = BalancedDetails(levels=len(H.levels), seconds_hierarchy=t_h)
    try:
        for st in coarse_to_fine(V, F, H, Fc.copy(), alive.copy()):
            Fa = st.faces
            if bar is not None:
                bar.update(len(st.removed))
            if len(Fa) < 16 and not st.final:
                continue
            verts = np.unique(Fa)
            idx = np.full(n, -1, dtype=np.int64)
            idx[verts] = np.arange(len(verts))
            Fl = idx[Fa]
            if st.final:
                energy = SymmetricDirichlet(V[verts], Fl, area_weight=area_weight)
            else:
                rest, _ = rest_triangles(V, Fa, st.targets, original=st.original)
                energy = SymmetricDirichlet(None, Fl, rest=rest, area_weight=area_weight)
            movable = None
            if not st.final and len(Fa) > _FINE * m:
                # a fine level: only the vertices put back and their neighbours
                near = np.zeros(n, dtype=bool)
                near[st.removed] = True
                near[Fa[near[Fa].any(axis=1)].ravel()] = True
                movable = near[verts]
            local = LocalSweeps(energy, len(verts), movable, priority=rank[verts],
                                omega=_OMEGA)
            Xl = st.X[verts]
            Xl /= np.linalg.norm(Xl, axis=1)[:, None]
            if not st.final:
                # a fine level stops early once a sweep gains less than tol (a
                # middle level: a tenth of it; the coarse levels never)
                E = energy(Xl)[0] if len(Fa) > _COARSE * m and tol > 0 else None
                stop = tol if movable is not None else _MID_TOL * tol
                for _ in range(_level_sweeps(sweeps, len(Fa) / m)):
                    local.sweep(Xl)
                    total += 1
                    if E is not None:
                        E -= local.gained
                        if local.gained < stop * E:
                            break
                st.X[verts] = Xl
                continue
            E = energy(Xl)[0]
            details.energy_start = E
            hist = [E]
            stopped = "sweeps"
            for k in range(max_sweeps):
                moved = local.sweep(Xl)
                total += 1
                E -= local.gained  # what the sweep took off: no evaluation
                hist.append(E)
                if bar is not None:
                    bar.update(1)
                    bar.set_postfix(energy=f"{E:.4g}")
                if moved == 0:
                    stopped = "stationary"
                    break
                if len(hist) > _WINDOW and hist[-1 - _WINDOW] - hist[-1] < (
                        tol * _WINDOW * hist[-1]):
                    stopped = "tolerance"
                    break
            details.final_sweeps = len(hist) - 1
            if global_steps and E > _GLOBAL_FROM:
                Xl, eg = proxy_descent(energy, Xl, steps=global_steps, min_gain=_GLOBAL_GAIN)
                details.global_steps = len(eg) - 1
                hist.extend(eg[1:])
                if bar is not None:
                    bar.set_postfix(energy=f"{eg[-1]:.4g}")
            details.energy = energy(Xl)[0]
            details.stopped, details.history = stopped, hist
            st.X[verts] = Xl
            S = st.X
            details.extreme_faces, details.extreme_left = settle_extremes(
                V, F, S, area_weight=area_weight)
    finally:
        if bar is not None:
            bar.total = bar.n  # the sweeps stopped by tolerance
            bar.refresh()
            bar.close()
    details.sweeps = total
    return finish(check, S / np.linalg.norm(S, axis=1)[:, None], method="balanced",
                  details=details, started=t0,
                  options=dict(sweeps=sweeps, tol=tol, max_sweeps=max_sweeps,
                               area_weight=area_weight, global_steps=global_steps))
