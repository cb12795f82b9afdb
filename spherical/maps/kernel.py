"""Star-shaped kernel map: radial projection from a point of the mesh's kernel.

The *kernel* of a closed polyhedron is the set of points that see every face
from inside: the intersection of the inner halfspaces of all face planes.  A
mesh whose kernel has interior is *star-shaped*, and projecting every vertex
radially from any interior point of the kernel onto the unit sphere is a
bijection with no flipped face.  :func:`kernel` builds the kernel polyhedron,
:func:`kernel_map` projects from its volume centroid, :func:`is_star_shaped`
measures how star-shaped a mesh is (for ``spherical info``).

All geometry is done in a normalised frame (bounding-box centre at the origin,
bounding-box diagonal 1), so every tolerance and every margin below is relative
to the bounding-box diagonal.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from itertools import chain

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import HalfspaceIntersection, QhullError

from ..mesh import errors
from ..mesh.geometry import cross
from ..mesh.validate import prepare
from .result import Details, finish

__all__ = ["Kernel", "KernelDetails", "kernel", "kernel_map", "is_star_shaped"]

# A cheap candidate (vertex, area or volume centroid) is used as the interior
# point of the halfspace intersection when it lies at least this far (relative
# to the bounding-box diagonal) inside every face plane; otherwise the
# Chebyshev centre is computed by linear programming.
_SAFE_INTERIOR = 1e-3
# Box on the LP variables (normalised frame, the mesh lies in [-0.5, 0.5]^3):
# keeps the cutting-plane sub-problems bounded, never binds on a star-shaped mesh.
_LP_BOX = 2.0
# Planes added per cutting-plane round and the starting number of planes.
_LP_START = 256
_SAMPLE = 8192  # planes of the sampled first test of ``decide`` (auto)
_LP_ADD = 512
_LP_MAX_ROUNDS = 200
# Tolerance of the LP and of the plane tests, normalised units.
_TOL = 1e-9
# Qhull: skip the final outer-plane check (Q5) and the bookkeeping of
# near-inside points (Q8); neither changes the intersection (and the centre
# and the map are checked against every face afterwards); ~15% faster on
# large kernels.
_QHULL_OPTIONS = "Q5 Q8"
_HIGHS_OPTIONS = {
    "primal_feasibility_tolerance": 1e-10,
    "dual_feasibility_tolerance": 1e-10,
}


@dataclass(frozen=True)
class Kernel:
    """The kernel polyhedron of a star-shaped mesh.

    Attributes
    ----------
    vertices : (k, 3) numpy float64 array
        Vertices of the kernel polyhedron (in the mesh's coordinates).
    faces : (h, 3) numpy int64 array
        Triangles of its convex hull, indices into ``vertices``, wound
        counter-clockwise seen from outside.
    center : (3,) numpy float64 array
        Volume centroid of the kernel polyhedron: the centre of the map.
    chebyshev_center : (3,) numpy float64 array
        Centre of the largest ball inside the kernel.
    inradius : float
        Radius of that ball, in the mesh's units.
    relative_inradius : float
        ``inradius`` divided by the mesh's bounding-box diagonal.
    volume : float
        Volume of the kernel polyhedron.
    n_planes : int
        Number of face planes that bound the kernel (its non-redundant planes).
    """

    vertices: np.ndarray
    faces: np.ndarray
    center: np.ndarray
    chebyshev_center: np.ndarray
    inradius: float
    relative_inradius: float
    volume: float
    n_planes: int


@dataclass
class KernelDetails(Details):
    """What :func:`kernel_map` did (``SphericalMap.details``).

    Attributes
    ----------
    center : (3,) numpy float64 array
        The point every vertex was projected from.
    relative_inradius : float or None
        The kernel's inradius relative to the bounding-box diagonal (None
        when a ``center`` was given and no kernel was computed).
    kernel : Kernel or None
        The kernel polyhedron (not in the report).
    """

    center: np.ndarray
    relative_inradius: float | None
    kernel: Kernel | None = field(default=None, metadata={"report": False})


# ---------------------------------------------------------------------------
# geometry in the normalised frame


def _frame(V):
    """Bounding-box centre and diagonal, and V in the normalised frame."""
    lo, hi = V.min(axis=0), V.max(axis=0)
    mid = 0.5 * (lo + hi)
    diag = float(np.linalg.norm(hi - lo))
    return mid, diag, (V - mid) / diag


def _planes(Vn, Fo):
    """Unit outward normals ``N`` and offsets ``d``: inside is ``N @ x < d``."""
    a, b, c = Vn[Fo[:, 0]], Vn[Fo[:, 1]], Vn[Fo[:, 2]]
    N = cross(b - a, c - a)
    length = np.linalg.norm(N, axis=1)
    N /= length[:, None]
    d = np.einsum("ij,ij->i", N, a)
    return N, d, a, b, c, 0.5 * length


def _cheap_candidates(Vn, a, b, c, area):
    """Vertex, area-weighted and volume centroid of the surface (normalised)."""
    vertex_centroid = Vn.mean(axis=0)
    fc = (a + b + c) / 3.0
    area_centroid = (area[:, None] * fc).sum(axis=0) / area.sum()
    # signed volumes of the tetrahedra (origin, a, b, c)
    vol = np.einsum("ij,ij->i", a, cross(b, c)) / 6.0
    total = vol.sum()
    cands = [vertex_centroid, area_centroid]
    if abs(total) > 1e-300:
        cands.append((vol[:, None] * fc).sum(axis=0) * 0.75 / total)
    return np.array(cands)


def _chebyshev(N, d, x0, *, stop_at_zero=False):
    """Chebyshev centre of ``{x : N @ x <= d}`` by a cutting-plane LP.

    Maximises ``r`` subject to ``N[f] @ x + r <= d[f]`` for every face ``f``
    (``N`` has unit rows, so ``r`` is the distance to the nearest plane, and
    negative when no point is inside them all: then ``-r`` is the smallest
    possible worst violation).  Only a few planes are active at the optimum,
    so the LP is solved on a growing subset: start from the planes nearest to
    ``x0``, add the planes the current solution violates, stop when it
    violates none; the result is then optimal for all planes.

    A subset's optimum bounds the full one from above, so with
    ``stop_at_zero`` the rounds stop as soon as a subset gives ``r <= 0``:
    the mesh is then certainly not star-shaped, and ``-r`` is a lower bound
    of the worst violation (enough for ``--method auto``, which only needs
    the answer).

    Returns
    -------
    x : (3,) float64, r : float, worst : (k,) int64
        The centre, the radius (normalised units) and the planes at distance
        ``r`` from ``x`` (the active planes, nearest first).
    """
    m = len(N)
    margin0 = d - N @ x0
    k = min(m, _LP_START)
    active = np.argpartition(margin0, k - 1)[:k] if k < m else np.arange(m)
    bounds = [(-_LP_BOX, _LP_BOX)] * 3 + [(None, 1.0)]
    cost = np.array([0.0, 0.0, 0.0, -1.0])
    for _ in range(_LP_MAX_ROUNDS):
        A = np.concatenate([N[active], np.ones((len(active), 1))], axis=1)
        res = linprog(
            cost, A_ub=A, b_ub=d[active], bounds=bounds, method="highs",
            options=_HIGHS_OPTIONS,
        )
        if res.status == 4:  # numerical difficulties at the tight tolerances:
            # once more at HiGHS's own (a 42-vertex CSG union needed it)
            res = linprog(cost, A_ub=A, b_ub=d[active], bounds=bounds,
                          method="highs")
        if res.status != 0:
            raise errors.MethodError(
                "kernel: the Chebyshev-centre linear program failed "
                f"({res.message}) on {len(active)} of {m} face planes"
            )
        x, r = res.x[:3], float(res.x[3])
        if stop_at_zero and r <= 0:
            sub = d[active] - N[active] @ x
            near = np.flatnonzero(sub <= r + 10 * _TOL)
            return x, r, active[near[np.argsort(sub[near])]]
        margin = d - N @ x
        outside = margin < r - _TOL
        outside[active] = False  # within the solver's tolerance there
        viol = np.flatnonzero(outside)
        if not len(viol):
            near = np.flatnonzero(margin <= r + 10 * _TOL)
            return x, r, near[np.argsort(margin[near])]
        if len(viol) > _LP_ADD:
            viol = viol[np.argpartition(margin[viol], _LP_ADD - 1)[:_LP_ADD]]
        active = np.union1d(active, viol)
    raise errors.MethodError(
        "kernel: the Chebyshev-centre linear program did not converge in "
        f"{_LP_MAX_ROUNDS} cutting-plane rounds ({len(active)} of {m} planes)"
    )


def _halfspace_intersection(N, dist, step):
    """Qhull's intersection of ``{y : N @ y <= dist}`` (all ``dist`` > 0)."""
    H = np.concatenate([N, -dist[:, None]], axis=1)
    try:
        hs = HalfspaceIntersection(H, np.zeros(3), qhull_options=_QHULL_OPTIONS)
    except QhullError as exc:
        raise errors.MethodError(
            f"kernel: halfspace intersection failed at the {step} step on "
            f"{len(N)} planes ({str(exc).splitlines()[0]})"
        ) from exc
    if not np.isfinite(hs.intersections).all():
        raise errors.MethodError(
            f"kernel: halfspace intersection at the {step} step is unbounded"
        )
    return hs


def _incidence(facets):
    """(plane, vertex) pairs of the polytope from Qhull's dual facets.

    Dual facet ``i`` is the vertex ``hs.intersections[i]`` and lists the
    planes through it.  (``hs.dual_vertices`` fails on non-simplicial dual
    facets in scipy 1.17, so the lists are read directly.)
    """
    lens = np.fromiter(map(len, facets), dtype=np.int64, count=len(facets))
    plane = np.fromiter(chain.from_iterable(facets), dtype=np.int64, count=lens.sum())
    vertex = np.repeat(np.arange(len(facets), dtype=np.int64), lens)
    return plane, vertex


def _polytope_faces(P, N, plane, vertex):
    """Outward fan triangles of the convex polygons of a polytope's planes.

    The vertices on each plane are sorted by angle around their mean in a
    right-handed basis of the plane (counter-clockwise seen from outside)
    and fanned from the first one.  Planes with fewer than three vertices
    (touching the polytope in an edge or a vertex) give no triangle.
    """
    n_planes = int(plane.max()) + 1
    count = np.bincount(plane, minlength=n_planes)
    sums = [np.bincount(plane, weights=P[vertex, k], minlength=n_planes)
            for k in range(3)]
    mean = np.stack(sums, axis=1) / np.maximum(count, 1)[:, None]
    n = N[plane]
    # e1: the unit axis least aligned with n, made orthogonal to n
    axis = np.eye(3)[np.argmin(np.abs(n), axis=1)]
    e1 = axis - np.einsum("ij,ij->i", axis, n)[:, None] * n
    e1 /= np.linalg.norm(e1, axis=1)[:, None]
    e2 = np.cross(n, e1)
    rel = P[vertex] - mean[plane]
    angle = np.arctan2(np.einsum("ij,ij->i", rel, e2), np.einsum("ij,ij->i", rel, e1))
    order = np.lexsort((angle, plane))
    plane, vertex = plane[order], vertex[order]
    start = np.concatenate([[0], np.cumsum(count)[:-1]])
    pos = np.arange(len(plane)) - start[plane]
    inner = np.flatnonzero((pos >= 1) & (pos <= count[plane] - 2))
    return np.stack(
        [vertex[start[plane[inner]]], vertex[inner], vertex[inner + 1]], axis=1
    )


def _kernel_polytope(N, d, c):
    """The kernel ``{x : N @ x <= d}`` around an interior point ``c``.

    Returns
    -------
    P : (k, 3) float64
        Kernel vertices (normalised frame).
    T : (h, 3) int64
        Outward triangles of the kernel's boundary, indices into ``P``.
    planes : (p,) int64
        The face planes that bound the kernel (its non-redundant planes).

    Notes
    -----
    All planes go to Qhull at once.  Qhull's cost is driven by the size of
    the output (the kernel's complexity): a redundant plane is a dual point
    inside the hull and is dropped as soon as it is found inside, so
    throwing planes away beforehand (Akl-Toussaint against a coarse kernel)
    was measured to cost more than it saves (see benchmarks/bench_kernel.py).
    """
    dist = d - N @ c
    hs = _halfspace_intersection(N, dist, "kernel")
    plane, vertex = _incidence(hs.dual_facets)
    T = _polytope_faces(hs.intersections, N, plane, vertex)
    return hs.intersections + c, T, np.unique(plane)


def _volume_centroid(P, T):
    """Volume and centroid of a closed outward triangulated polytope."""
    o = P.mean(axis=0)
    a, b, c = P[T[:, 0]] - o, P[T[:, 1]] - o, P[T[:, 2]] - o
    vol = np.einsum("ij,ij->i", a, cross(b, c)) / 6.0
    volume = float(vol.sum())
    if not volume > 0:
        raise errors.MethodError(
            f"kernel: the kernel polyhedron has volume {volume:.3g} "
            "(numerically degenerate)"
        )
    centroid = o + (vol[:, None] * (a + b + c)).sum(axis=0) / (4.0 * volume)
    return volume, centroid


# ---------------------------------------------------------------------------
# messages


def _not_star_error(r, worst, *, bound=False):
    f = int(worst[0]) if len(worst) else None
    where = f", e.g. face {f}" if f is not None else ""
    return errors.NotStarShaped(
        "mesh is not star-shaped: no point sees every face from inside (the "
        f"best point is {'at least ' if bound else ''}{-r:.3g} of the "
        "bounding-box diagonal outside some face "
        f"plane{where}); use a bijective method such as method='tutte'",
        indices=np.asarray(worst[:5], dtype=np.int64),
        inradius=float(r),
    )


def _thin_error(r, min_inradius, worst):
    return errors.NotStarShaped(
        "mesh kernel is too thin for a safe radial projection: the kernel's "
        f"inradius is {r:.3g} of the bounding-box diagonal, below the safe "
        f"margin min_inradius={min_inradius:g}; use a bijective method such "
        "as method='tutte' (or lower min_inradius)",
        indices=np.asarray(worst[:5], dtype=np.int64),
        inradius=float(r),
    )


def _check_min_inradius(min_inradius):
    value = float(min_inradius)
    if not np.isfinite(value) or value < 0:
        raise ValueError(
            f"min_inradius must be a finite number >= 0, got {min_inradius!r}"
        )
    return value


# ---------------------------------------------------------------------------
# the steps on a validated mesh


def _candidates(check):
    """The face planes in the normalised frame and the cheap interior candidate
    with the largest margin (smallest distance inside the planes).

    Returns ``(mid, diag, N, d, candidate, margin)``: the frame is
    ``(V - mid) / diag``, plane ``k`` is ``N[k] . x <= d[k]``.
    """
    mid, diag, Vn = _frame(check.V)
    N, d, a, b, c, area = _planes(Vn, check.F_outward)
    cands = _cheap_candidates(Vn, a, b, c, area)
    margins = (d[None, :] - cands @ N.T).min(axis=1)
    best = int(np.argmax(margins))
    return mid, diag, N, d, cands[best], float(margins[best])


def _refute_on_a_sample(check):
    """Raise NotStarShaped when the planes of every k-th face (about
    ``_SAMPLE`` of them) already leave no interior point: their intersection
    contains the kernel, so an empty one proves the mesh is not star-shaped
    without the planes of all faces (a third of ``auto``'s kernel test on
    a scanned animal of 954k faces).  Returns quietly otherwise."""
    F = check.F_outward
    faces = np.arange(0, len(F), max(1, len(F) // _SAMPLE))
    mid, diag, Vn = _frame(check.V)
    N, d, *_ = _planes(Vn, F[faces])
    x, r, worst = _chebyshev(N, d, Vn.mean(axis=0), stop_at_zero=True)
    if r <= 0:
        raise _not_star_error(r, faces[worst], bound=True)


def _check_center(center):
    try:
        c = np.asarray(center, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise errors.ArrayShapeError(
            f"center must be 3 real numbers, could not convert it ({exc})"
        ) from exc
    if c.shape != (3,):
        raise errors.ArrayShapeError(
            f"center must have shape (3,), found {c.shape}"
        )
    if not np.isfinite(c).all():
        raise errors.NonFiniteError(
            f"center must be finite, found {c.tolist()}"
        )
    return c.copy()


def _project_checked(check, center):
    """S = (V - c) / |V - c|, and the faces it flips (relative to F's winding)."""
    Y = check.V - center
    S = Y / np.linalg.norm(Y, axis=1)[:, None]
    F = check.F
    det = np.einsum("ij,ij->i", S[F[:, 0]], cross(S[F[:, 1]], S[F[:, 2]]))
    flipped = np.flatnonzero(det * check.orientation <= 0)
    return S, flipped


# ---------------------------------------------------------------------------
# public API


def kernel(V, F=None, *, min_inradius=1e-6, decide=False):
    """Kernel of a closed mesh: the points that see every face from inside.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Triangles of a closed, manifold, genus-0 surface, wound consistently
        (outward or inward: the winding is detected from the signed volume).
    min_inradius : float, default: 1e-6
        Smallest radius, relative to the bounding-box diagonal, of a ball
        inside the kernel for the kernel to count as usable.
    decide : bool, default: False
        Stop the Chebyshev linear program at the first subset of planes that
        proves the mesh is not star-shaped (the error's violation is then a
        lower bound): faster refutation, as the automatic choice wants.

    Returns
    -------
    kernel : Kernel
        The kernel polyhedron (vertices, outward hull triangles), its volume
        centroid ``center``, its Chebyshev centre and inradius, its volume.

    Raises
    ------
    MeshError
        The mesh is not a closed genus-0 surface (see
        :func:`spherical.mesh.validate.validate_mesh`).
    NotStarShaped
        The kernel is empty (``inradius`` of the exception < 0 is how far the
        best point lies outside some face plane) or its inradius is below
        ``min_inradius``; both relative to the bounding-box diagonal.
    MethodError
        Qhull or the linear program failed on a numerically degenerate kernel.

    Notes
    -----
    The kernel is the intersection of the inner halfspaces of the face planes
    (unit normals from the outward winding), computed with Qhull's halfspace
    intersection [1]_ around an interior point: the best of the vertex, area
    and volume centroids when it is at least 1e-3 of the diagonal inside
    every plane, else the Chebyshev centre [2]_ from a linear program (HiGHS)
    solved by cutting planes [3]_ (only a few planes are active at the
    optimum).  The kernel's boundary is triangulated from Qhull's dual facets
    (each kernel face polygon is sorted by angle and fanned), and the centre
    is the kernel's volume centroid, by tetrahedral decomposition.  The
    Chebyshev ball of the kernel is then found from the kernel's own planes.

    References
    ----------
    .. [1] C. B. Barber, D. P. Dobkin, H. Huhdanpaa, "The Quickhull algorithm
       for convex hulls", ACM TOMS 22(4), 1996.
    .. [2] S. Boyd, L. Vandenberghe, "Convex Optimization", Cambridge
       University Press, 2004, section 8.5.1 (Chebyshev centre).
    .. [3] J. E. Kelley, "The cutting-plane method for solving convex
       programs", J. SIAM 8(4), 1960.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> from spherical.maps.kernel import kernel
    >>> m = trimesh.creation.icosphere(subdivisions=2)
    >>> K = kernel(m.vertices, m.faces)   # a convex mesh is its own kernel
    >>> bool(np.isclose(K.volume, m.volume))
    True
    """
    check = prepare(V, F)
    min_inradius = _check_min_inradius(min_inradius)
    if decide and len(check.F) > 4 * _SAMPLE:
        _refute_on_a_sample(check)
    mid, diag, N, d, cand, margin = _candidates(check)
    if margin >= max(_SAFE_INTERIOR, min_inradius):
        interior = cand
    else:
        x, r, worst = _chebyshev(N, d, cand, stop_at_zero=decide)
        if r <= 0:
            raise _not_star_error(r, worst, bound=decide)
        if r < min_inradius:
            raise _thin_error(r, min_inradius, worst)
        interior = x
    Q, T, planes = _kernel_polytope(N, d, interior)
    volume, centroid = _volume_centroid(Q, T)
    # Chebyshev ball of the kernel: only its own planes matter
    xc, rc, worst = _chebyshev(N[planes], d[planes], centroid)
    if rc < min_inradius:
        raise _thin_error(rc, min_inradius, planes[worst])
    if float((d - N @ centroid).min()) <= 0:
        raise errors.MethodError(
            "kernel: the centroid of the kernel polyhedron is not strictly "
            "inside every face plane (the kernel is numerically degenerate)"
        )
    return Kernel(
        vertices=Q * diag + mid,
        faces=T,
        center=centroid * diag + mid,
        chebyshev_center=xc * diag + mid,
        inradius=rc * diag,
        relative_inradius=rc,
        volume=volume * diag**3,
        n_planes=int(len(planes)),
    )


def kernel_map(V, F=None, *, center=None, min_inradius=1e-6, decide=False):
    """Map a star-shaped mesh to the unit sphere by radial projection.

    Every vertex is projected onto the unit sphere from the centre ``c`` of
    the mesh's kernel: ``S = (V - c) / |V - c|``.  The map is bijective when
    ``c`` is strictly inside the kernel; the result is checked (no face may
    flip) before it is returned.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        Triangles of a closed, manifold, genus-0 surface, wound consistently.
    center : (3,) array_like of float, optional
        Project from this point instead of the kernel's volume centroid; it
        must lie at least ``min_inradius`` (relative to the bounding-box
        diagonal) inside every face plane.  The kernel is then not computed.
    min_inradius : float, default: 1e-6
        Safe margin, relative to the bounding-box diagonal: the smallest
        inradius of the kernel (or distance of ``center`` to a face plane).
    decide : bool, default: False
        As in :func:`kernel`.

    Returns
    -------
    SphericalMap
        Unit vectors ``.S``, one per vertex; the faces ``F`` on ``S`` have the
        same winding as on ``V`` (zero flipped faces); :class:`KernelDetails`.

    Raises
    ------
    MeshError
        The mesh is not a closed genus-0 surface (see
        :func:`spherical.mesh.validate.validate_mesh`), or ``center`` is not 3
        finite numbers (``ArrayShapeError``, ``NonFiniteError``).
    NotStarShaped
        The kernel is empty or thinner than ``min_inradius``, or ``center``
        is not inside every face plane by that margin.
    MethodError
        A numerical step failed, or the projection flipped a face.

    Notes
    -----
    See :func:`kernel` for how the kernel and its centre are computed.  A
    point strictly inside every face plane sees each face with positive
    orientation, so the radial projection from it preserves the orientation
    of every face.

    Examples
    --------
    >>> import numpy as np, trimesh
    >>> from spherical.maps.kernel import kernel_map
    >>> m = trimesh.creation.icosphere(subdivisions=2)
    >>> r = kernel_map(m.vertices * [1.0, 2.0, 0.5], m.faces)
    >>> bool(np.allclose(np.linalg.norm(r.S, axis=1), 1.0)), r.flipped
    (True, 0)
    """
    t0 = time.perf_counter()
    check = prepare(V, F)
    min_inradius = _check_min_inradius(min_inradius)
    kern = None
    if center is None:
        kern = kernel(check, min_inradius=min_inradius, decide=decide)
        c = kern.center
    else:
        c = _check_center(center)
        mid, diag, Vn = _frame(check.V)
        N, d = _planes(Vn, check.F_outward)[:2]
        margin = d - N @ ((c - mid) / diag)
        worst = int(np.argmin(margin))
        if margin[worst] <= min_inradius:
            bad = np.flatnonzero(margin <= min_inradius)
            m0 = float(margin[worst])
            where = (f"{-m0:.3g} of the bounding-box diagonal outside" if m0 <= 0
                     else f"only {m0:.3g} of the bounding-box diagonal inside")
            raise errors.NotStarShaped(
                f"center {c.tolist()} is not inside the kernel by the safe margin "
                f"min_inradius={min_inradius:g}: it is {where} the plane of face "
                f"{worst} ({len(bad)} face planes closer than that); omit "
                "center= to use the kernel's centroid, or pass a point of "
                "spherical.kernel(V, F) such as its center",
                indices=bad[np.argsort(margin[bad])][:5],
            )
    S, flipped = _project_checked(check, c)
    if len(flipped):
        raise errors.MethodError(
            f"kernel_map: radial projection flipped {len(flipped)} faces, first "
            f"at faces {', '.join(str(int(i)) for i in flipped[:5])}: the centre "
            "is numerically too close to some face planes; use a bijective "
            "method such as method='tutte'"
        )
    if kern is None:
        details = KernelDetails(center=c.copy(), relative_inradius=None)
    else:
        details = KernelDetails(center=kern.center, relative_inradius=float(
            kern.relative_inradius), kernel=kern)
    return finish(check, S, method="kernel", details=details, started=t0,
                  options=dict(center=center, min_inradius=min_inradius,
                               decide=decide))


def is_star_shaped(V, F=None, *, min_inradius=1e-6):
    """Whether a closed mesh is star-shaped, and by how much.

    Parameters
    ----------
    V : (n, 3) array_like of float, or MeshCheck
        Vertex positions, or a validated mesh (then ``F`` is None).
    F : (m, 3) array_like of int
        A closed, manifold, genus-0 surface, wound consistently.
    min_inradius : float, default: 1e-6
        The answer is True when the kernel's inradius exceeds this fraction
        of the bounding-box diagonal (then :func:`kernel_map` succeeds); pass
        0 for the strict geometric test.

    Returns
    -------
    star_shaped : bool
    relative_margin : float
        Radius of the largest ball inside the kernel relative to the
        bounding-box diagonal; negative when the kernel is empty: then minus
        the smallest worst distance by which a point lies outside a face plane.

    Raises
    ------
    MeshError
        The mesh is not a closed genus-0 surface.

    Examples
    --------
    >>> import trimesh
    >>> from spherical.maps.kernel import is_star_shaped
    >>> m = trimesh.creation.icosphere(subdivisions=2)
    >>> ok, margin = is_star_shaped(m.vertices, m.faces)
    >>> ok, round(margin, 3)
    (True, 0.284)
    """
    check = prepare(V, F)
    min_inradius = _check_min_inradius(min_inradius)
    _, _, N, d, cand, _ = _candidates(check)
    r = _chebyshev(N, d, cand)[1]
    return bool(r > min_inradius), float(r)
