"""The symmetric Dirichlet energy of a spherical map, and flip-safe local sweeps.

Per face, with ``J`` the Jacobian of the linear map from the rest triangle
(the 3D face, the surface scaled to the sphere's area ``4 pi``) to the
chordal triangle,

    e_f = |J|^2 + |J^-1|^2 = |J|^2 (1 + A^2 / det^2),

with ``|J|^2 = sum_k cot_k |e_k|^2 / (2 A)`` (the rest triangle's area ``A``
and cotangents, the chordal edges ``e_k``) and ``det = det[a, b, c] / 2``,
the oriented volume that :func:`spherical.sphere.metrics.flipped_faces`
tests, so the energy is an exact barrier: infinite on any flipped or
degenerate face.  The energy of a map is the area-weighted mean of
``e_f / 4`` (1 for an isometry).  :class:`SymmetricDirichlet` evaluates it
and its gradient; :class:`LocalSweeps` lowers it by coloured Gauss-Seidel
sweeps of per-vertex Newton steps, each checked to keep every face of the
vertex's star positively oriented (Praun and Hoppe's local optimisation of
spherical parametrisations, SIGGRAPH 2003, with this energy).
"""

from __future__ import annotations

import os

import numpy as np

from ..mesh import errors
from ..mesh.geometry import cross
from ..mesh.topology import colour_classes, vertex_colouring
from ..mesh.weights import halfedge_cotangents
from ..sphere.tangent import tangent_basis

__all__ = ["LocalSweeps", "SymmetricDirichlet", "energy_partials"]

try:  # the compiled sweep (numba, a dependency); the numpy sweep otherwise
    os.environ.setdefault("NUMBA_CACHE_DIR", os.path.join(
        os.path.expanduser("~"), ".cache", "spherical", "numba"))
    import numba as _numba
except ImportError:  # pragma: no cover - numba is a dependency
    _numba = None

# a vertex moves only if its star's energy drops by more than this share:
# a step that gains less is round-off, and accepting it would make the result
# depend on the order of summation (a renumbered copy would drift apart)
_GAIN = 1e-9


def _dot(u, v):
    return np.einsum("ij,ij->i", u, v)


def energy_partials(A, D, det, weight, area_weight=1.0):
    """A face's energy as a function of ``D`` and ``det``, and its partials.

    The energy of a face is ``e = w A D (1 + alpha (A / det)^2)``, with
    ``D = |J|^2`` (quadratic in the corners), ``det`` the oriented area
    (linear in each corner), ``A`` the rest area and ``w`` the face's weight.

    Parameters
    ----------
    A, D, det, weight : (k,) numpy float64 arrays
    area_weight : float, default: 1.0
        ``alpha``.

    Returns
    -------
    e, fD, fdet, fDdet, fdd : (k,) numpy float64 arrays
        ``e`` and its derivatives ``de/dD``, ``de/ddet``, ``d2e/dD ddet`` and
        ``d2e/ddet2`` (``d2e/dD2`` is 0); ``e`` is infinite where ``det <=
        0``.
    """
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        r = A / det
        fD = weight * A * (1.0 + area_weight * r * r)
        e = np.where(det > 0, fD * D, np.inf)
        A3 = A * A * A
        fDdet = -2.0 * area_weight * weight * A3 / det**3
        fdet = fDdet * D
        fdd = 6.0 * area_weight * weight * A3 * D / det**4
    return e, fD, fdet, fDdet, fdd


class SymmetricDirichlet:
    """The symmetric Dirichlet energy of maps of one mesh (outward faces).

    Parameters
    ----------
    V : (n, 3) numpy float64 array
        The rest positions (the surface).
    F : (m, 3) numpy int64 array
        Faces, wound outward.
    double_areas : (m,) numpy float64 array, optional
        Twice the face areas, when known.
    rest : tuple of three (m, 3) arrays, optional
        Rest triangles per face (corners ``a, b, c``), used instead of
        ``V[F]``: a coarse level may stand for more surface than its own
        triangles have (see :func:`spherical.maps.balanced.balanced_map`).
    area_weight : float, default: 1.0
        ``alpha`` in ``|J|^2 + alpha |J^-1|^2``: above 1 areas weigh more
        than angles (1: the symmetric Dirichlet energy proper).
    area_floor : float, default: 0.0
        Every face weighs at least this fraction of the mean face's area
        (0: each face weighs its own area, the energy proper); a floor
        makes tiny faces matter (:func:`spherical.maps.balanced.settle_extremes`).

    Attributes
    ----------
    F : (m, 3) numpy int64 array
    A : (m,) numpy float64 array
        Rest areas, scaled so that they sum to ``4 pi``.
    C : (m, 3) numpy float64 array
        Cotangent of the rest corner opposite each vertex's edge (column k:
        the corner of vertex k is opposite edge ``(k+1, k+2)``... precisely,
        ``C[:, k]`` weighs the chordal edge opposite vertex ``k``).
    weight : (m,) numpy float64 array
        ``max(1, area_floor * mean(A) / A) / (4 sum A)``: the energy is
        ``sum weight A D (1 + area_weight r^2)``.
    Binv : (m, 2, 2) numpy float64 array
        Inverse of the rest triangle's edge matrix in its own frame.
    """

    def __init__(self, V, F, double_areas=None, *, rest=None, area_weight=1.0,
                 area_floor=0.0):
        self.F = F
        self.area_weight = float(area_weight)
        if rest is None:
            RV, RF = V, F
        else:
            m = len(F)
            RV = np.stack(rest, axis=1).reshape(-1, 3)
            RF = np.arange(3 * m, dtype=np.int64).reshape(m, 3)
            double_areas = None
        # half the cotangent of the corner opposite each half-edge (corners
        # 2, 0, 1 of each face) and twice each face's area
        half, dbl = halfedge_cotangents(RV, RF, double_areas)
        scale = 4.0 * np.pi / (0.5 * dbl.sum())  # area scale: the sphere's
        self.A = 0.5 * dbl * scale
        self.weight = np.maximum(1.0, area_floor * self.A.mean() / self.A) / (4.0 * self.A.sum())
        # cotangent of the corner opposite edge k (k = vertex index)
        self.C = 2.0 * half.reshape(-1, 3)[:, [1, 2, 0]]
        # the rest triangle in its own frame: edges b - a and c - a as columns
        a, b, c = RV[RF[:, 0]], RV[RF[:, 1]], RV[RF[:, 2]]
        ab = np.linalg.norm(b - a, axis=1)
        s = np.sqrt(scale)
        Dr = np.zeros((len(F), 2, 2))
        Dr[:, 0, 0] = ab * s
        Dr[:, 0, 1] = np.einsum("ij,ij->i", c - a, b - a) / ab * s
        Dr[:, 1, 1] = dbl / ab * s  # the height over b - a
        inv = np.zeros_like(Dr)  # inverse of an upper triangular 2 x 2
        inv[:, 0, 0] = 1.0 / Dr[:, 0, 0]
        inv[:, 1, 1] = 1.0 / Dr[:, 1, 1]
        inv[:, 0, 1] = -Dr[:, 0, 1] / (Dr[:, 0, 0] * Dr[:, 1, 1])
        self.Binv = inv

    def __call__(self, X, grad=False):
        """``(energy, det)``, or ``(energy, det, gradient)`` with ``grad``;
        the energy is infinite when a face is flipped or degenerate."""
        F, A, C = self.F, self.A, self.C
        a, b, c = X[F[:, 0]], X[F[:, 1]], X[F[:, 2]]
        e0, e1, e2 = c - b, a - c, b - a  # opposite vertices 0, 1, 2
        q0, q1, q2 = (np.einsum("ij,ij->i", e, e) for e in (e0, e1, e2))
        D = (C[:, 0] * q0 + C[:, 1] * q1 + C[:, 2] * q2) / (2.0 * A)
        bc = cross(b, c)
        det = 0.5 * np.einsum("ij,ij->i", a, bc)  # oriented area, as J's
        if not np.all(det > 0):
            return (np.inf, det) if not grad else (np.inf, det, None)
        r = A / det
        al = self.area_weight
        E = float(np.sum(self.weight * A * D * (1.0 + al * r * r)))
        if not grad:
            return E, det
        # d(A D (1 + r^2)) / dx: the Dirichlet part with factor (1 + r^2) ...
        k = (self.weight * (1.0 + al * r * r))[:, None]
        gA = k * (C[:, 1, None] * e1 - C[:, 2, None] * e2)
        gB = k * (C[:, 2, None] * e2 - C[:, 0, None] * e0)
        gC = k * (C[:, 0, None] * e0 - C[:, 1, None] * e1)
        # ... and the area part, through det (d det / da = (b x c) / 2 ...)
        s = (-al * self.weight * A * A * A * D / (det * det * det))[:, None]
        gA += s * bc
        gB += s * cross(c, a)
        gC += s * cross(a, b)
        n = len(X)
        G = np.zeros_like(X)
        for j in range(3):
            G[:, j] = (np.bincount(F[:, 0], gA[:, j], n) + np.bincount(F[:, 1], gB[:, j], n)
                       + np.bincount(F[:, 2], gC[:, j], n))
        return E, det, G


class LocalSweeps:
    """Coloured Gauss-Seidel sweeps of flip-safe per-vertex Newton steps.

    Parameters
    ----------
    energy : SymmetricDirichlet
        The energy to lower.
    n : int
        Number of vertices of the map.
    movable : (n,) array_like of bool, optional
        The vertices that may move (default: all).
    priority : (n,) array_like of float, optional
        The order of the colouring (:func:`spherical.mesh.topology.
        vertex_colouring`); default: each vertex's rest area, so that the
        sweeps depend on the geometry, not on the vertex numbering (pass
        :func:`spherical.maps.hierarchy.geometric_order` to break its ties
        by position too).
    omega : float, default: 1.0
        Over-relaxation: each vertex first tries ``omega`` times its Newton
        step, then halves it (``1 <= omega < 2``).  Point relaxation removes
        smooth, long-range errors slowly (a limb whose image must stretch
        around its base and shrink along its length relaxes one ring per
        sweep); over-relaxed steps carry them further per sweep.

    Notes
    -----
    The vertices are split into independent sets (a greedy colouring in the
    priority's order; no face holds two vertices of a set), so the
    vertices of one set move at once, each changing only the faces of its
    own star.  A vertex's step is the Newton step of its star's energy in
    its tangent plane: the exact gradient and Hessian of ``A D (1 + A^2 /
    det^2)`` in the one moving corner (``D`` is quadratic and ``det`` linear
    in it), with the sphere's curvature term ``-(g . x) I``, made positive
    definite by raising its smaller eigenvalue.  The step is halved, vertex
    by vertex, until the star's energy decreases with every face positively
    oriented; a vertex that finds no such step stays where it is.  So the
    energy never increases and no face ever flips.  With ``omega > 1`` the
    first trial is the over-relaxed step (successive over-relaxation), with
    the same test.
    """

    def __init__(self, energy, n, movable=None, priority=None, omega=1.0):
        if isinstance(omega, bool) or not 1.0 <= omega < 2.0:
            raise errors.MeshError(f"omega must be in [1, 2), found {omega!r}")
        self.energy = energy
        self.omega = float(omega)
        F, C = energy.F, energy.C
        self.classes = []
        if priority is None:
            priority = np.bincount(F.ravel(), np.repeat(energy.A, 3), n)
        if _greedy is not None:
            # greedy colouring in the priority's order (compiled, one pass),
            # of the movable vertices only: the others keep no colour
            faces = np.arange(len(F))
            if movable is not None:
                mov = np.asarray(movable, dtype=bool)
                faces = np.flatnonzero(mov[F].any(axis=1))
            Fm = F[faces]
            E = np.concatenate([Fm[:, [0, 1]], Fm[:, [1, 2]], Fm[:, [2, 0]]])
            E = np.concatenate([E, E[:, ::-1]])
            E = E[np.argsort(E[:, 0], kind="stable")]
            indptr = np.searchsorted(E[:, 0], np.arange(n + 1))
            order = np.lexsort((np.arange(n), np.asarray(priority, dtype=np.float64)))[::-1]
            if movable is not None:
                order = order[mov[order]]
            colour = _greedy(indptr, E[:, 1].copy(), order.copy())
            groups = [(vs, faces[f], loc, b, c) for vs, f, loc, b, c
                      in colour_classes(Fm, n, colour) if colour[vs[0]] >= 0]
            movable = None  # every class holds movable vertices only
        else:
            groups = vertex_colouring(F, n, priority=priority)
        for vs, f, loc, b, c in groups:
            if movable is not None:
                keep = np.asarray(movable, dtype=bool)[vs]
                if not keep.any():
                    continue
                pos = np.cumsum(keep) - 1
                corner = keep[loc]
                vs, f, loc, b, c = vs[keep], f[corner], pos[loc[corner]], b[corner], c[corner]
            k = np.argmax(F[f] == vs[loc][:, None], axis=1)
            # cotangents of the corners opposite the edges (a, b), (a, c), (b, c)
            self.classes.append((vs, f, loc, b, c, C[f, (k + 2) % 3],
                                 C[f, (k + 1) % 3], C[f, k]))

    def _terms(self, a, B, Cc, f, cab, cac, cbc, bc, grad=True):
        en = self.energy
        A = en.A[f]
        eab, eac, ebc = a - B, a - Cc, Cc - B
        D = (cab * _dot(eab, eab) + cac * _dot(eac, eac) + cbc * _dot(ebc, ebc)) / (2 * A)
        det = 0.5 * _dot(a, bc)
        e, fD, fdet, fDdet, fdd = energy_partials(A, D, det, en.weight[f], en.area_weight)
        if not grad:
            return e
        gD = (cab[:, None] * eab + cac[:, None] * eac) / A[:, None]
        gdet = 0.5 * bc
        return e, fD[:, None] * gD + fdet[:, None] * gdet, fD * (cab + cac) / A, \
            fDdet, fdd, gD, gdet

    def sweep(self, X, *, halvings=12, compiled=None):
        """One sweep over every colour class; moves ``X`` in place and
        returns the number of vertices that moved; ``self.gained`` is then
        what the sweep lowered the energy by (the sum of the moved stars'
        decreases: each face is in the star of at most one vertex of a
        class).  ``compiled``: use the compiled sweep (default: when numba
        is available) or the numpy one (the same steps, for checking)."""
        if compiled is None:
            compiled = _kernel is not None
        moved, self.gained = 0, 0.0
        if compiled:
            A, w = self.energy.A, self.energy.weight
            al = float(self.energy.area_weight)
            for vs, f, loc, b, c, cab, cac, cbc in self.classes:
                k, g = _kernel(X, vs, np.searchsorted(loc, np.arange(len(vs) + 1)),
                               f, b, c, cab, cac, cbc, A, w, al, halvings, _GAIN,
                               self.omega)
                moved += int(k)
                self.gained += float(g)
            return moved
        for vs, f, loc, b, c, cab, cac, cbc in self.classes:
            k = len(vs)
            a0 = X[vs]
            B, Cc = X[b], X[c]
            bc = cross(B, Cc)
            e, g, h, fDdet, fdd, gD, gdet = self._terms(a0[loc], B, Cc, f, cab, cac,
                                                        cbc, bc)
            T1, T2 = tangent_basis(a0)
            t1, t2 = T1[loc], T2[loc]
            g1, g2 = _dot(g, t1), _dot(g, t2)
            gD1, gD2 = _dot(gD, t1), _dot(gD, t2)
            gd1, gd2 = _dot(gdet, t1), _dot(gdet, t2)
            curv = -_dot(g, a0[loc])  # moving along the sphere bends by -(g . x)
            H11 = h + 2.0 * fDdet * gD1 * gd1 + fdd * gd1 * gd1 + curv
            H22 = h + 2.0 * fDdet * gD2 * gd2 + fdd * gd2 * gd2 + curv
            H12 = fDdet * (gD1 * gd2 + gD2 * gd1) + fdd * gd1 * gd2
            G1, G2 = np.bincount(loc, g1, k), np.bincount(loc, g2, k)
            S11, S22 = np.bincount(loc, H11, k), np.bincount(loc, H22, k)
            S12 = np.bincount(loc, H12, k)
            # positive definite: raise the smaller eigenvalue of each 2 x 2
            mid = 0.5 * (S11 + S22)
            rad = np.sqrt(0.25 * (S11 - S22) ** 2 + S12 * S12)
            low = np.maximum(1e-8 * np.abs(mid + rad), 1e-300)
            shift = np.maximum(low - (mid - rad), 0.0)
            S11, S22 = S11 + shift, S22 + shift
            dH = S11 * S22 - S12 * S12
            step = (-(S22 * G1 - S12 * G2) / dH)[:, None] * T1 + \
                (-(S11 * G2 - S12 * G1) / dH)[:, None] * T2
            E0 = np.bincount(loc, e, k)
            t = np.full(k, self.omega)
            todo = np.isfinite(step).all(axis=1)
            new = a0.copy()
            sel = np.flatnonzero(todo[loc])
            for _ in range(halvings):
                cand = a0 + t[:, None] * step
                cand /= np.linalg.norm(cand, axis=1)[:, None]
                ls = loc[sel]
                e2 = self._terms(cand[ls], B[sel], Cc[sel], f[sel], cab[sel], cac[sel],
                                 cbc[sel], bc[sel], grad=False)
                E2 = np.bincount(ls, e2, k)  # infinite where a face flipped
                ok = todo & (E2 < E0 * (1.0 - _GAIN))
                new[ok] = cand[ok]
                self.gained += float(np.sum(E0[ok] - E2[ok]))
                todo &= ~ok
                if not todo.any():
                    break
                t[todo] *= 0.5
                sel = sel[todo[loc[sel]]]
            X[vs] = new
            moved += int(k - todo.sum())
        return moved


def _corner_terms(X, a0, a1, a2, bj, cj, cab, cac, cbc, Ar):
    """One face of a star with its moving corner at ``a``: ``|J|^2`` times
    the rest area (``D``), the oriented area ``det``, the edges ``a - b``,
    ``a - c`` and ``b x c`` (the compiled sweep's shared arithmetic)."""
    B0, B1, B2 = X[bj, 0], X[bj, 1], X[bj, 2]
    C0, C1, C2 = X[cj, 0], X[cj, 1], X[cj, 2]
    x0, x1, x2 = a0 - B0, a1 - B1, a2 - B2
    y0, y1, y2 = a0 - C0, a1 - C1, a2 - C2
    z0, z1, z2 = C0 - B0, C1 - B1, C2 - B2
    D = (cab * (x0 * x0 + x1 * x1 + x2 * x2) + cac * (y0 * y0 + y1 * y1 + y2 * y2)
         + cbc * (z0 * z0 + z1 * z1 + z2 * z2)) / (2.0 * Ar)
    q0, q1, q2 = B1 * C2 - B2 * C1, B2 * C0 - B0 * C2, B0 * C1 - B1 * C0
    det = 0.5 * (a0 * q0 + a1 * q1 + a2 * q2)
    return D, det, x0, x1, x2, y0, y1, y2, q0, q1, q2


def _sweep_class(X, vs, start, f, b, c, cab, cac, cbc, A, w, al, halvings, gain,
                 omega):
    """The per-vertex Newton steps of one colour class, compiled: the same
    arithmetic as the numpy path of :meth:`LocalSweeps.sweep`, vertex by
    vertex (the vertices of a class share no face, so each may move at
    once).  Returns the number of vertices that moved and the energy they
    took off."""
    moved = 0
    gained = 0.0
    for i in range(len(vs)):
        v = vs[i]
        a0, a1, a2 = X[v, 0], X[v, 1], X[v, 2]
        # the tangent basis of spherical.sphere.tangent.tangent_basis
        if abs(a0) < 0.9:
            h0, h1, h2 = 1.0, 0.0, 0.0
        else:
            h0, h1, h2 = 0.0, 1.0, 0.0
        u0, u1, u2 = a1 * h2 - a2 * h1, a2 * h0 - a0 * h2, a0 * h1 - a1 * h0
        un = np.sqrt(u0 * u0 + u1 * u1 + u2 * u2)
        u0, u1, u2 = u0 / un, u1 / un, u2 / un
        s0, s1, s2 = a1 * u2 - a2 * u1, a2 * u0 - a0 * u2, a0 * u1 - a1 * u0
        G1 = G2 = S11 = S22 = S12 = E0 = 0.0
        for j in range(start[i], start[i + 1]):
            fj = f[j]
            Ar, wj = A[fj], w[fj]
            D, det, x0, x1, x2, y0, y1, y2, q0, q1, q2 = _corner(
                X, a0, a1, a2, b[j], c[j], cab[j], cac[j], cbc[j], Ar)
            r = Ar / det
            E0 += wj * Ar * D * (1.0 + al * r * r)
            gD0 = (cab[j] * x0 + cac[j] * y0) / Ar
            gD1 = (cab[j] * x1 + cac[j] * y1) / Ar
            gD2 = (cab[j] * x2 + cac[j] * y2) / Ar
            gd0, gd1, gd2 = 0.5 * q0, 0.5 * q1, 0.5 * q2
            A3 = Ar * Ar * Ar
            fD = wj * Ar * (1.0 + al * r * r)
            fdet = -2.0 * al * wj * A3 * D / (det * det * det)
            fDdet = -2.0 * al * wj * A3 / (det * det * det)
            fdd = 6.0 * al * wj * A3 * D / (det * det * det * det)
            g0, g1, g2 = fD * gD0 + fdet * gd0, fD * gD1 + fdet * gd1, fD * gD2 + fdet * gd2
            h = fD * (cab[j] + cac[j]) / Ar
            gt1 = g0 * u0 + g1 * u1 + g2 * u2
            gt2 = g0 * s0 + g1 * s1 + g2 * s2
            gDt1 = gD0 * u0 + gD1 * u1 + gD2 * u2
            gDt2 = gD0 * s0 + gD1 * s1 + gD2 * s2
            gdt1 = gd0 * u0 + gd1 * u1 + gd2 * u2
            gdt2 = gd0 * s0 + gd1 * s1 + gd2 * s2
            curv = -(g0 * a0 + g1 * a1 + g2 * a2)
            G1 += gt1
            G2 += gt2
            S11 += h + 2.0 * fDdet * gDt1 * gdt1 + fdd * gdt1 * gdt1 + curv
            S22 += h + 2.0 * fDdet * gDt2 * gdt2 + fdd * gdt2 * gdt2 + curv
            S12 += fDdet * (gDt1 * gdt2 + gDt2 * gdt1) + fdd * gdt1 * gdt2
        mid = 0.5 * (S11 + S22)
        rad = np.sqrt(0.25 * (S11 - S22) ** 2 + S12 * S12)
        low = max(1e-8 * abs(mid + rad), 1e-300)
        shift = max(low - (mid - rad), 0.0)
        S11 += shift
        S22 += shift
        dH = S11 * S22 - S12 * S12
        d1 = -(S22 * G1 - S12 * G2) / dH
        d2 = -(S11 * G2 - S12 * G1) / dH
        st0, st1, st2 = d1 * u0 + d2 * s0, d1 * u1 + d2 * s1, d1 * u2 + d2 * s2
        if not (np.isfinite(st0) and np.isfinite(st1) and np.isfinite(st2)):
            continue
        t = omega
        for _ in range(halvings):
            p0, p1, p2 = a0 + t * st0, a1 + t * st1, a2 + t * st2
            pn = np.sqrt(p0 * p0 + p1 * p1 + p2 * p2)
            p0, p1, p2 = p0 / pn, p1 / pn, p2 / pn
            E2 = 0.0
            for j in range(start[i], start[i + 1]):
                fj = f[j]
                Ar, wj = A[fj], w[fj]
                D, det = _corner(X, p0, p1, p2, b[j], c[j], cab[j], cac[j], cbc[j], Ar)[:2]
                if not det > 0.0:
                    E2 = np.inf
                    break
                r = Ar / det
                E2 += wj * Ar * D * (1.0 + al * r * r)
            if E2 < E0 * (1.0 - gain):
                X[v, 0], X[v, 1], X[v, 2] = p0, p1, p2
                moved += 1
                gained += E0 - E2
                break
            t *= 0.5
    return moved, gained


def _greedy_colouring(indptr, indices, order):
    """Greedy colouring: each vertex, in ``order``, takes the smallest colour
    none of its neighbours (CSR ``indptr``, ``indices``) has."""
    n = len(indptr) - 1
    colour = np.full(n, -1, dtype=np.int64)
    seen = np.full(n + 1, -1, dtype=np.int64)  # seen[c] == v: a neighbour of v has c
    for v in order:
        for j in range(indptr[v], indptr[v + 1]):
            c = colour[indices[j]]
            if c >= 0:
                seen[c] = v
        c = 0
        while seen[c] == v:
            c += 1
        colour[v] = c
    return colour


if _numba is None:  # pragma: no cover - numba is a dependency
    _kernel = _greedy = None
else:
    # _sweep_class calls _corner: the compiled _corner_terms, inlined
    _corner = _numba.njit(inline="always", error_model="numpy")(_corner_terms)
    _kernel = _numba.njit(cache=True, nogil=True, error_model="numpy")(_sweep_class)
    _greedy = _numba.njit(cache=True, nogil=True)(_greedy_colouring)
