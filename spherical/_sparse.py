"""Sparse direct solvers shared by the methods: factor once, solve many.

``spd_solver`` factors a sparse symmetric positive definite matrix with
CHOLMOD through cholespy (a runtime dependency) and falls back to SuperLU
when cholespy cannot be imported; ``lu_solver`` is SuperLU for general
matrices.  Both return a function ``solve(b)`` for ``b`` of shape ``(k,)``
or ``(k, r)``.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import errors

__all__ = ["spd_solver", "lu_solver"]


def lu_solver(A, *, step="sparse solve"):
    """SuperLU factorisation of a square sparse matrix; returns ``solve(b)``."""
    try:
        lu = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD")
    except RuntimeError as exc:
        raise errors.MethodError(
            f"{step}: sparse LU factorisation of the {A.shape[0]} x {A.shape[1]} "
            f"system failed ({exc}); is every vertex connected to the fixed ones?"
        ) from exc
    return lu.solve


# below this size SuperLU in symmetric mode (minimum degree on A + A^T, no
# pivoting) factors faster than CHOLMOD through cholespy, whose set-up
# dominates small systems (spot, 2,930 vertices: 5.7 ms against 11 ms); above
# it CHOLMOD's ordering wins by far (igea, 134k: 1.4 s against 4.9 s)
_SMALL = 10000


def _small_spd_solver(A, step):
    """SuperLU without pivoting for a small SPD matrix (full ``A`` built from
    its lower triangle); positive definiteness is checked on the pivots."""
    n = A.shape[0]
    low = sp.tril(sp.csr_matrix(A))
    full = (low + sp.triu(low.T, k=1)).tocsc()
    try:
        lu = spla.splu(full, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options={"SymmetricMode": True})
    except RuntimeError as exc:
        raise errors.MethodError(
            f"{step}: sparse factorisation of the {n} x {n} system failed "
            f"({exc}); the matrix is not positive definite"
        ) from exc
    piv = lu.U.diagonal()
    if not np.all(piv > 0):
        raise errors.MethodError(
            f"{step}: the {n} x {n} system is not positive definite "
            f"({int(np.sum(~(piv > 0)))} non-positive pivots)"
        )

    def solve(b):
        return lu.solve(np.asarray(b, dtype=np.float64))

    return solve


def spd_solver(A, *, step="sparse solve"):
    """Cholesky factorisation of a sparse SPD matrix; returns ``solve(b)``.

    Only the lower triangle of ``A`` is read.  Raises
    :class:`~spherical.errors.MethodError` naming ``step`` when the matrix is
    not positive definite.
    """
    n = A.shape[0]
    if n <= _SMALL:
        return _small_spd_solver(A, step)
    try:
        from cholespy import CholeskySolverD, MatrixType
    except ImportError:  # pragma: no cover - cholespy is a dependency
        return lu_solver(A, step=step)
    C = sp.tril(sp.csr_matrix(A)).tocsc()
    C.sort_indices()
    try:
        solver = CholeskySolverD(n, C.indptr.astype(np.int32), C.indices.astype(np.int32),
                                 C.data.astype(np.float64), MatrixType.CSC)
    except (RuntimeError, ValueError) as exc:
        raise errors.MethodError(
            f"{step}: sparse Cholesky factorisation of the {n} x {n} system failed "
            f"({exc}); the matrix is not positive definite"
        ) from exc

    def solve(b):
        b = np.asarray(b, dtype=np.float64)
        one = b.ndim == 1
        B = np.ascontiguousarray(b.reshape(n, -1))
        X = np.zeros_like(B)
        solver.solve(B, X)
        return X[:, 0] if one else X

    return solve
