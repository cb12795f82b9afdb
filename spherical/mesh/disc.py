"""Convex-combination (Tutte) maps of discs with fixed boundary positions.

The sparse solve every disc-based sphere method shares: fix some vertices,
put every other one at the weighted mean of its neighbours, i.e. solve
``laplacian(W) x = 0`` on the free rows.  :func:`solve_disc` factors the
interior system once for both coordinates and refines the solution by
residual correction about a local origin; :func:`tutte_disc` is the
one-off form on a mesh.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np
import scipy.sparse as sp

from . import errors
from .geometry import vertex_areas
from .sparse import lu_solver, spd_solver
from .weights import edge_weights, laplacian

__all__ = ["DiscSolution", "solve_disc", "tutte_disc"]


@dataclass
class DiscSolution:
    """Positions from :func:`solve_disc`, relative to a local origin.

    Attributes
    ----------
    D : (n, d) numpy float64 array
        Positions minus ``origin``; NaN for vertices outside the active set.
    origin : (d,) numpy float64 array
        The mass-weighted centre of the free vertices (densely packed
        vertices keep their precision in coordinates relative to it).
    residual : float
        Largest absolute residual of the free rows after refinement.
    """

    D: np.ndarray
    origin: np.ndarray
    residual: float
    _more: Callable = field(default=None, repr=False)

    @property
    def X(self):
        """The absolute positions, ``D + origin``."""
        return self.D + self.origin

    def refined(self, steps):
        """The same solution after ``steps`` more residual corrections with
        the same factorisation (a new :class:`DiscSolution`)."""
        return self._more(self.D, steps)


def solve_disc(W, b, bc, masses, *, refine=3, step="disc solve", active=None,
               symmetric=False):
    """Solve ``laplacian(W) x = 0`` on the free rows with ``x[b] = bc``.

    Parameters
    ----------
    W : (n, n) scipy.sparse matrix
        Edge weights (:mod:`spherical.mesh.weights`).
    b : (k,) numpy int64 array
        Fixed vertices.
    bc : (k, d) numpy float64 array
        Their positions.
    masses : (n,) numpy float64 array
        Vertex masses (e.g. :func:`spherical.mesh.geometry.vertex_areas`),
        which place the local origin.
    refine : int, default: 3
        Steps of residual correction with the same factorisation.
    step : str, default: "disc solve"
        Named in the errors.
    active : (n,) array_like of bool, optional
        Vertices to solve for (default: all); the others come out NaN.
    symmetric : bool, default: False
        ``W`` is symmetric and positive, so the interior block is symmetric
        positive definite and a Cholesky factorisation solves it
        (:func:`spherical.mesh.sparse.spd_solver`); otherwise sparse LU.

    Returns
    -------
    DiscSolution
        Its :meth:`DiscSolution.refined` continues the refinement with the
        same factorisation.

    Raises
    ------
    MethodError
        The factorisation failed or returned non-finite positions.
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
        raise errors.MethodError(f"{step}: the planar solve returned non-finite positions")
    mw = masses[idx]
    org = (mw @ x) / mw.sum() if mw.sum() > 0 else x.mean(axis=0)
    db = bc - org

    def refined(D, k):
        d = D[idx]
        for _ in range(max(int(k), 0)):
            r = Wib @ db - A @ d
            if not np.any(r):
                break
            d = d + solve(r)
        r = Wib @ db - A @ d
        res = float(np.abs(r).max()) if len(r) else 0.0
        out = np.full((n, bc.shape[1]), np.nan)
        out[idx] = d
        out[b] = db
        return DiscSolution(out, org, res, refined)

    start = np.full((n, bc.shape[1]), np.nan)
    start[idx] = x - org
    return refined(start, refine)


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
    >>> from spherical import boundary_loop, map_to_circle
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
    W = edge_weights(V, F, kind=weights)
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
    sol = solve_disc(W, b, bc, vertex_areas(V, F), refine=refine,
                     step="tutte_disc", active=used)
    return sol.X
