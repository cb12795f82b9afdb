"""A one-chart (u, v) atlas: cut to a disc, flatten with a free boundary."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp

from spherical import errors
from spherical.mesh.sparse import spd_solver
from spherical.mesh.topology import boundary_edges
from spherical.mesh.validate import prepare
from spherical.mesh.weights import laplacian, uniform_weights

from .atlas import (
    Atlas,
    boundary_crossings,
    crossing_pairs,
    flat_triangles,
    uv_distortion,
    uv_signed_area,
)
from .cut_to_disk import cut_to_disk
from .untangle import untangle, within_rings

__all__ = ["disk_atlas"]

_METHODS = ("slim", "lscm", "tutte")


class _Chart:
    """Per-face gradient operators of a disc mesh, for (u, v) charts of it.

    Each 3D triangle is laid out in its own orthonormal frame; the Jacobian of
    a chart ``U`` (n, 2) on face f is ``J = [[a, b], [c, d]]`` with
    ``(a, c) = (Gx @ U)[f]`` and ``(b, d) = (Gy @ U)[f]``.  ``A`` holds the 3D
    face areas.  The symmetric Dirichlet energy of a chart is
    ``sum_f A_f (|J|^2 + |J^-1|^2)`` (``4 * A.sum()`` for an isometry).
    """

    def __init__(self, V, F):
        n, m = len(V), len(F)
        P, dbl = flat_triangles(V, F)
        l1, p12, p22 = P[:, 0, 0], P[:, 0, 1], P[:, 1, 1]  # p22 > 0
        # J = [u1 - u0, u2 - u0] P^-1 with P = [[l1, p12], [0, p22]]
        dx = np.stack([-1.0 / l1, 1.0 / l1, np.zeros(m)], axis=1)
        dy = np.stack([(p12 - l1) / (l1 * p22), -p12 / (l1 * p22), 1.0 / p22], axis=1)
        rows = np.repeat(np.arange(m), 3)
        self.Gx = sp.csr_matrix((dx.ravel(), (rows, F.ravel())), shape=(m, n))
        self.Gy = sp.csr_matrix((dy.ravel(), (rows, F.ravel())), shape=(m, n))
        self.GxT, self.GyT = self.Gx.T.tocsr(), self.Gy.T.tocsr()
        self.A = 0.5 * dbl
        self.F, self.n = F, n
        self._solve = self._lap = None

    def laplacian(self, weights=None):
        """``sum_f w_f (gx gx^T + gy gy^T)``, ``w = A`` by default: cotangent."""
        W = sp.diags(self.A if weights is None else weights)
        return (self.GxT @ W @ self.Gx + self.GyT @ W @ self.Gy).tocsr()

    def jacobians(self, U):
        return self.Gx @ U, self.Gy @ U  # (a, c), (b, d)

    @staticmethod
    def _det_fro(Jx, Jy):
        a, c = Jx[:, 0], Jx[:, 1]
        b, d = Jy[:, 0], Jy[:, 1]
        return a * d - b * c, a * a + b * b + c * c + d * d

    def energy(self, Jx, Jy):
        """Symmetric Dirichlet energy; ``inf`` once a face is flipped."""
        det, fro = self._det_fro(Jx, Jy)
        if not (det > 0).all():
            return np.inf
        return float((self.A * fro * (1.0 + 1.0 / (det * det))).sum())

    def gradient(self, Jx, Jy):
        """Gradient (n, 2) of :meth:`energy` at a chart with these Jacobians."""
        a, c = Jx[:, 0], Jx[:, 1]
        b, d = Jy[:, 0], Jy[:, 1]
        det, fro = self._det_fro(Jx, Jy)
        inv2 = 1.0 / (det * det)
        k1 = 2.0 * self.A * (1.0 + inv2)
        k2 = -2.0 * self.A * fro * inv2 / det  # times the cofactor matrix
        gx = np.stack([k1 * a + k2 * d, k1 * c - k2 * b], axis=1)
        gy = np.stack([k1 * b - k2 * c, k1 * d + k2 * a], axis=1)
        return self.GxT @ gx + self.GyT @ gy

    def proxy_weights(self, Jx, Jy):
        """SLIM's per-face weight ``A W^T W`` (m11, m12, m22) for this chart.

        With ``J = U diag(s1, s2) V^T``, ``W^T W = U diag(w1, w2) U^T`` and
        ``w = (s - s^-3) / (s - 1) = (1 + s)(1 + s^2) / s^3``: the reweighted
        quadratic whose gradient at the chart is the energy's gradient.
        """
        a, c = Jx[:, 0], Jx[:, 1]
        b, d = Jy[:, 0], Jy[:, 1]
        e, f = 0.5 * (a + d), 0.5 * (a - d)
        g, h = 0.5 * (c + b), 0.5 * (c - b)
        q, r = np.hypot(e, h), np.hypot(f, g)
        s1, s2 = q + r, q - r
        phi = 0.5 * (np.arctan2(h, e) + np.arctan2(g, f))  # left singular frame
        w1 = (1.0 + s1) * (1.0 + s1 * s1) / s1**3
        w2 = (1.0 + s2) * (1.0 + s2 * s2) / s2**3
        cs, sn = np.cos(phi), np.sin(phi)
        return (self.A * (w1 * cs * cs + w2 * sn * sn),
                self.A * ((w1 - w2) * cs * sn),
                self.A * (w1 * sn * sn + w2 * cs * cs))

    def proxy_apply(self, X, M):
        """Hessian of SLIM's quadratic with weights ``M`` applied to ``X``."""
        m11, m12, m22 = M
        Jx, Jy = self.Gx @ X, self.Gy @ X
        Z = [np.stack([m11 * J[:, 0] + m12 * J[:, 1], m12 * J[:, 0] + m22 * J[:, 1]], 1)
             for J in (Jx, Jy)]
        return 2.0 * (self.GxT @ Z[0] + self.GyT @ Z[1])

    def use_preconditioner(self, weights=None):
        """Precondition with the Laplacian of these face weights from now on.

        None: the cotangent Laplacian, factored once and kept; otherwise a new
        factorisation for the weights given.
        """
        if weights is not None:
            # a weighted factorisation only speeds CG up: keep the weights'
            # range sane, and fall back to the cotangent one if it fails
            w = np.clip(weights, self.A, 1e8 * self.A)
            try:
                self._solve = self._factor(w)
                return
            except errors.MethodError:
                pass
        if self._lap is None:
            self._lap = self._factor(None)
        self._solve = self._lap

    def _factor(self, weights):
        L = self.laplacian(weights)[1:, 1:]  # vertex 0 held: the solve is regular
        return spd_solver(2.0 * L, step="disk_atlas: SLIM preconditioner")

    def precondition(self, R):
        """Apply the pseudo-inverse of twice the preconditioning Laplacian."""
        if self._solve is None:
            self.use_preconditioner()
        Z = np.zeros_like(R)
        Z[1:] = self._solve(R[1:])
        return Z - Z.mean(axis=0)

    def best_scale(self, U):
        """The factor ``s`` minimising the energy of ``s U`` (closed form)."""
        det, fro = self._det_fro(*self.jacobians(U))
        p = float((self.A * fro).sum())
        q = float((self.A * fro / (det * det)).sum())
        return (q / p) ** 0.25


def _tutte(V, F, bnd):
    """Uniform-weight Tutte embedding with the boundary on the unit circle."""
    import igl

    n = len(V)
    bc = np.asarray(
        igl.map_vertices_to_circle(np.asfortranarray(V), bnd.astype(np.int32))
    )
    Lap = laplacian(uniform_weights(F, n))
    is_b = np.zeros(n, dtype=bool)
    is_b[bnd] = True
    free = np.flatnonzero(~is_b)
    X = np.zeros((n, 2))
    X[bnd] = bc
    if len(free):
        solve = spd_solver(Lap[free][:, free], step="disk_atlas: Tutte embedding")
        X[free] = solve(-(Lap[free][:, bnd] @ bc))
    return X


def _lscm(V, chart, bnd):
    """LSCM with the two boundary vertices farthest apart pinned.

    Minimises ``sum_f A_f ((a - d)^2 + (b + c)^2)`` (the Cauchy-Riemann
    residual of each face's Jacobian) with one Cholesky solve.
    """
    n = chart.n
    b0 = int(bnd[0])
    b1 = int(bnd[np.argmax(np.linalg.norm(V[bnd] - V[b0], axis=1))])
    dist = float(np.linalg.norm(V[b1] - V[b0]))
    Ad = sp.diags(chart.A)
    Gx, Gy, GxT, GyT = chart.Gx, chart.Gy, chart.GxT, chart.GyT
    Lap = GxT @ Ad @ Gx + GyT @ Ad @ Gy
    T = GxT @ Ad @ Gy
    S = T.T - T  # couples u and v; vanishes but on the boundary
    H = sp.bmat([[Lap, S], [S.T, Lap]]).tocsr()
    x = np.zeros(2 * n)
    x[b1] = dist
    fixed = np.zeros(2 * n, dtype=bool)
    fixed[[b0, b1, n + b0, n + b1]] = True
    free, held = np.flatnonzero(~fixed), np.flatnonzero(fixed)
    solve = spd_solver(H[free][:, free], step="disk_atlas: LSCM")
    x[free] = solve(-(H[free][:, held] @ x[held]))
    return np.stack([x[:n], x[n:]], axis=1)


def _counter_clockwise(U, F):
    """Mirror a consistently wound chart that came out clockwise."""
    if uv_signed_area(U, F).sum() < 0:
        U = U.copy()
        U[:, 0] *= -1.0
    return U


def _good(U, F, max_flips):
    return bool(np.isfinite(U).all()) and int(
        (uv_signed_area(U, F) <= 0).sum()) <= max_flips


def _max_step(Jx, Jy, Kx, Ky):
    """Largest ``t`` for which no Jacobian ``J + t K`` reaches ``det = 0``."""
    a, c, b, d = Jx[:, 0], Jx[:, 1], Jy[:, 0], Jy[:, 1]
    p, r, q, s = Kx[:, 0], Kx[:, 1], Ky[:, 0], Ky[:, 1]
    g = a * d - b * c  # > 0
    h = a * s + d * p - b * r - c * q
    k = p * s - q * r
    disc = h * h - 4.0 * k * g
    real = disc >= 0
    root = -0.5 * (h + np.copysign(np.sqrt(np.where(real, disc, 0.0)), h))
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = np.where(real & (k != 0), root / k, np.inf)
        t2 = np.where(real & (root != 0), g / root, np.inf)
    t = np.minimum(np.where(t1 > 0, t1, np.inf), np.where(t2 > 0, t2, np.inf))
    return float(t.min()) if len(t) else np.inf


def _dot(a, b):
    """Inner product of two arrays (numpy's loops: BLAS threads would only
    contend for the cores at these sizes)."""
    return float(np.multiply(a, b).sum())


def _pcg(chart, M, rhs, x, its):
    """A few preconditioned conjugate-gradient steps on SLIM's quadratic."""
    x = x.copy()
    r = rhs - chart.proxy_apply(x, M)
    z = chart.precondition(r)
    p = z.copy()
    rz = rz0 = _dot(r, z)
    for _ in range(its):  # its is small (5 or 20)
        if not rz > 1e-12 * rz0:
            break
        Hp = chart.proxy_apply(p, M)
        pHp = _dot(p, Hp)
        if not pHp > 0:
            break
        alpha = rz / pHp
        x += alpha * p
        r -= alpha * Hp
        z = chart.precondition(r)
        rz_new = _dot(r, z)
        p = z + (rz_new / rz) * p
        rz = rz_new
    return x


class _Boundary:
    """Boundary edges of the disc and a neighbourhood operator for freezing."""

    def __init__(self, F, n, rings=2):
        self.B = boundary_edges(F, n_vertices=n)
        self.adj = uniform_weights(F, n)
        self.rings = rings

    def crossings(self, U):
        B = self.B
        return crossing_pairs(U[B[:, 0]], U[B[:, 1]], B)

    def around(self, pairs):
        """Vertices within ``rings`` edges of the crossing boundary edges."""
        return within_rings(self.adj, self.B[pairs.ravel()], self.rings)


def _line_search(chart, U, E, g, d, Jx, Jy, boundary, freeze, max_halvings=40):
    """Backtracking (Armijo) step along ``d`` that keeps the chart injective.

    The step starts below the first flip (80% of it); with ``boundary`` the
    boundary must not cross itself either: the vertices near the crossing
    edges then keep their place (``freeze``) or the whole step is halved.
    Returns ``(U, E, Jx, Jy)`` of the step taken, or None.
    """
    Kx, Ky = chart.jacobians(d)
    gd = _dot(g, d)
    t = min(1.0, 0.8 * _max_step(Jx, Jy, Kx, Ky))
    for _ in range(max_halvings):  # each: one energy (and crossing) test
        if not (gd < 0 and t > 0):
            return None
        Tx, Ty = Jx + t * Kx, Jy + t * Ky
        Et = chart.energy(Tx, Ty)
        if Et <= E + 1e-4 * t * gd:
            Ut = U + t * d
            pairs = boundary.crossings(Ut) if boundary is not None else ()
            if not len(pairs):
                return Ut, Et, Tx, Ty
            if freeze:
                d = np.where(boundary.around(pairs)[:, None], 0.0, d)
                Kx, Ky = chart.jacobians(d)
                gd = _dot(g, d)
                t = min(t, 0.8 * _max_step(Jx, Jy, Kx, Ky))
                continue
        t *= 0.5
    return None


def _slim(chart, U, iterations, *, injective=True, tol=0.01, atol=1e-3, hard=3.0):
    """Minimise the symmetric Dirichlet energy from a flip-free chart ``U``.

    Each iteration takes SLIM's step [2]_ (the minimiser of its reweighted
    quadratic), solved inexactly by preconditioned conjugate gradients, then
    a line search that keeps every face unflipped and, when ``injective``,
    the boundary from crossing itself.  While the energy is more than
    ``hard`` times an isometry's (faces squeezed by orders of magnitude, e.g.
    uncut protrusions of a Tutte start) the preconditioner is the Laplacian
    weighted by SLIM's weights, factored anew, and CG takes 20 steps;
    otherwise the cotangent Laplacian, factored once, and 5 steps.  Stops
    after ``iterations``, or once two iterations in a row lowered the excess
    energy ``E / (4 area) - 1`` by less than ``tol`` of itself or ``atol``,
    whichever is smaller.

    Returns ``(U, iterations done, why it stopped, E / (4 area))``.
    """
    boundary = _Boundary(chart.F, chart.n) if injective else None
    Jx, Jy = chart.jacobians(U)
    E = chart.energy(Jx, Jy)
    scale = 4.0 * float(chart.A.sum())
    d = np.zeros_like(U)
    done, calm, stop = 0, 0, "iterations"
    if not np.isfinite(E):
        return U, 0, "stalled", E / scale  # a flipped start: nothing to do
    for _ in range(int(iterations)):  # each: a gradient, a few CG steps
        g = chart.gradient(Jx, Jy)
        M = chart.proxy_weights(Jx, Jy)
        strong = E > hard * scale
        chart.use_preconditioner(0.5 * (M[0] + M[2]) if strong else None)
        d = _pcg(chart, M, -g, d, 20 if strong else 5)
        if not _dot(g, d) < 0:
            d = -chart.precondition(g)
        step = _line_search(chart, U, E, g, d, Jx, Jy, boundary, injective)
        if step is None and injective:
            step = _line_search(chart, U, E, g, d, Jx, Jy, boundary, False)
        if step is None:
            stop = "stalled"
            break
        drop = (E - step[1]) / scale
        U, E, Jx, Jy = step
        done += 1
        small = max(min(tol * (E / scale - 1.0), atol), 1e-12)  # 0 at an isometry
        calm = calm + 1 if drop < small else 0
        if calm >= 2:
            stop = "converged"
            break
    return U, done, stop, E / scale


def _start(V, F, chart, bnd, order):
    """The first flip-free start of ``order`` ("tutte", "lscm"), scaled.

    Returns ``(U, init, lscm_flipped, untangled, note)``; when no start is
    flip-free the last one tried comes back as it is.
    """
    note = []
    lscm_flips, untangled = None, 0
    for kind in order:
        if kind == "tutte":
            U, init = _counter_clockwise(_tutte(V, F, bnd), F), "tutte"
        else:
            U, init = _counter_clockwise(_lscm(V, chart, bnd), F), "lscm"
            lscm_flips = int((uv_signed_area(U, F) <= 0).sum())
            if lscm_flips:
                # a few flipped faces (often at a seam tip): re-solve their
                # neighbourhoods (not possible where LSCM collapsed a face to
                # a point or a segment: its mean-value weights are undefined)
                try:
                    Uu, moved = untangle(U, F, np.zeros(len(V), dtype=bool))
                except errors.DegenerateFaceError:
                    Uu = None
                if Uu is not None and _good(Uu, F, 0):
                    U, init, untangled = Uu, "lscm+untangle", int(moved.sum())
        if _good(U, F, 0):
            break
        note.append(f"the {init} start flipped "
                    f"{int((uv_signed_area(U, F) <= 0).sum())} faces")
    if _good(U, F, 0):
        U = U * chart.best_scale(U)
    return U, init, lscm_flips, untangled, note


def disk_atlas(V, F=None, *, through=None, method="slim", iterations=60, n_points=6,
               allow_overlap=False):
    """(u, v) atlas of a closed genus-0 mesh as one disc-shaped chart.

    Parameters
    ----------
    V : (n, 3) array_like of float, or spherical.MeshCheck
        Vertex positions of a closed, manifold, genus-0 mesh, or the mesh
        already validated (:func:`spherical.mesh.validate.prepare`).
    F : (m, 3) array_like of int, optional
        Triangles; None when ``V`` is a ``MeshCheck``.
    through : array_like of int, optional
        Vertices the seam must visit (see :func:`cutting.cut_to_disk`).
    method : {"slim", "lscm", "tutte"}, default: "slim"
        ``"lscm"``: least-squares conformal map with two boundary vertices
        pinned (free boundary).  ``"tutte"``: uniform Tutte embedding onto a
        circle (never flipped, but very distorted).  ``"slim"``: start from
        the Tutte embedding (an embedding: no flip, no overlap) and minimise
        the symmetric Dirichlet energy with SLIM steps, free boundary, keeping
        the chart flip-free and (unless ``allow_overlap``) free of overlaps.
    iterations : int, default: 60
        At most this many SLIM iterations; SLIM stops earlier once the energy
        has stalled (typically after 10 to 40).
    n_points : int, default: 6
        High-curvature vertices the seam joins (see :func:`cut_to_disk`).
    allow_overlap : bool, default: False
        A free-boundary flattening can be locally injective (no flip) and still
        overlap itself (its boundary crosses itself).  By default no SLIM step
        lets the boundary cross itself (where a step would, the vertices near
        the crossing keep their place), so the chart is globally injective.
        True starts from LSCM (its flipped faces untangled, or Tutte when that
        fails), checks no crossing and may return an overlapping chart
        (counted in ``report["boundary_crossings"]``).  Methods ``"lscm"`` and
        ``"tutte"`` return their chart as it is.

    Returns
    -------
    atlas : Atlas
        ``layout="disk"``; ``uv`` scaled into ``[0, 1]^2`` with its aspect
        ratio kept (the longer side spans [0, 1]).  ``report``: ``method``,
        ``init`` (the start: ``"tutte"``, ``"lscm"``, or ``"lscm+untangle"``
        when a few faces LSCM flipped were re-solved locally), ``untangled``
        (vertices moved by that), ``lscm_flipped`` (faces LSCM flipped; None
        when LSCM did not run), ``flipped`` (final), ``boundary_crossings``
        (pairs of crossing boundary edges of the chart returned: > 0 means it
        overlaps itself; 0 for ``"slim"`` unless ``allow_overlap``),
        ``slim_iterations`` (SLIM iterations taken), ``slim_stop``
        (``"converged"``, ``"iterations"`` or ``"stalled"``: no step lowered
        the energy any more; None when SLIM did not run), ``slim_energy``
        (symmetric Dirichlet energy over 4 times the area: 1 for an isometry),
        ``fallback`` (None, or what was used instead and why),
        ``distortion`` (:func:`cutting.uv_distortion`), ``seam_length``,
        ``relative_seam_length``, ``terminals``, ``seconds``.

    Raises
    ------
    MeshError
        Not a closed genus-0 manifold (see
        :func:`spherical.mesh.validate.validate_mesh`); unknown ``method``.
    MethodError
        A sparse factorisation failed, or the chart collapsed.

    Notes
    -----
    LSCM is the conformal flattening of Lévy et al. [1]_.  SLIM [2]_ minimises
    the symmetric Dirichlet energy by solving, at each step, a quadratic
    reweighted so its gradient is the energy's.  Here that quadratic is
    solved inexactly by conjugate gradients: 5 steps preconditioned by the
    cotangent Laplacian, factored once (the fixed proxy of Kovalsky et al.
    [4]_), and, while the chart is still far from isometric (energy above 3
    times an isometry's), 20 steps preconditioned by the Laplacian weighted
    by SLIM's weights, factored anew each iteration.  The line search never
    crosses a flip (the first root of each face's Jacobian determinant along
    the step), so the chart stays flip-free when its start is; without
    ``allow_overlap`` every step is also tested for boundary crossings (a
    grid of boundary edges, see :func:`cutting.boundary_crossings`).
    Tutte's theorem [3]_ guarantees a flip-free, overlap-free start (uniform
    weights, convex boundary); it is scaled to the energy's best size before
    SLIM.  The result is checked, never assumed: ``report["flipped"]`` counts
    faces with signed (u, v) area <= 0 and ``report["boundary_crossings"]``
    the overlaps.

    .. [1] B. Lévy, S. Petitjean, N. Ray and J. Maillot, "Least squares
       conformal maps for automatic texture atlas generation", SIGGRAPH 2002.
    .. [2] M. Rabinovich, R. Poranne, D. Panozzo and O. Sorkine-Hornung,
       "Scalable locally injective mappings", ACM TOG 2017.
    .. [3] W. T. Tutte, "How to draw a graph", Proc. London Math. Soc. 1963.
    .. [4] S. Z. Kovalsky, M. Galun and Y. Lipman, "Accelerated quadratic
       proxy for geometric optimization", ACM TOG 2016.

    Examples
    --------
    >>> import trimesh
    >>> m = trimesh.creation.icosphere(2)
    >>> a = disk_atlas(m.vertices, m.faces)
    >>> a.report["flipped"], bool((a.uv >= 0).all() and (a.uv <= 1).all())
    (0, True)
    """
    import igl

    if method not in _METHODS:
        raise errors.MeshError(
            f"unknown disk_atlas method {method!r}; use one of {', '.join(_METHODS)}"
        )
    t0 = time.perf_counter()
    check = prepare(V, F)
    c = cut_to_disk(check, through=through, n_points=n_points)
    Vc, Fc = c.V, c.F
    bnd = np.asarray(igl.boundary_loop(Fc), dtype=np.int64)
    chart = _Chart(Vc, Fc)

    report = {"method": method}
    fallback = None
    lscm_flips, untangled = None, 0
    done, stop, energy = 0, None, None
    if method == "tutte":
        U, init = _counter_clockwise(_tutte(Vc, Fc, bnd), Fc), "tutte"
    elif method == "lscm":
        U, init = _counter_clockwise(_lscm(Vc, chart, bnd), Fc), "lscm"
        lscm_flips = int((uv_signed_area(U, Fc) <= 0).sum())
    else:
        order = ("lscm", "tutte") if allow_overlap else ("tutte", "lscm")
        U, init, lscm_flips, untangled, note = _start(Vc, Fc, chart, bnd, order)
        if not _good(U, Fc, 0):
            fallback = "; ".join(note) + ": no flip-free start, SLIM skipped"
        else:
            injective = not allow_overlap
            if note:
                fallback = "; ".join(note) + f": SLIM started from {init}"
            crossings = boundary_crossings(U, Fc) if injective else 0
            if crossings:
                injective = False
                fallback = (f"{fallback or 'the ' + init + ' start'} overlapped "
                            f"itself ({crossings} boundary crossings): SLIM ran "
                            "without the overlap check")
            if iterations > 0:
                U, done, stop, energy = _slim(chart, U, iterations,
                                              injective=injective)
    # scale into [0, 1]^2, aspect ratio kept
    U = U - U.min(axis=0)
    ext = float(U.max())
    if not np.isfinite(ext) or ext <= 0:
        raise errors.MethodError(
            f"disk_atlas: the {init} chart collapsed (extent {ext})"
        )
    U = np.clip(U / ext, 0.0, 1.0)
    uv = U[Fc]
    flipped = int((uv_signed_area(uv) <= 0).sum())
    report.update(
        init=init,
        lscm_flipped=lscm_flips,
        flipped=flipped,
        fallback=fallback,
        untangled=untangled,
        boundary_crossings=boundary_crossings(U, Fc),
        slim_iterations=done,
        slim_stop=stop,
        slim_energy=energy,
        distortion=uv_distortion(check.V, check.F, uv),
        seam_length=c.info["seam_length"],
        relative_seam_length=c.info["relative_seam_length"],
        terminals=c.info["terminals"],
        seconds=time.perf_counter() - t0,
    )
    return Atlas(
        uv=uv,
        V_cut=Vc,
        F_cut=Fc,
        UV_cut=U,
        parent=c.parent,
        seam=c.edges,
        layout="disk",
        report=report,
    )
