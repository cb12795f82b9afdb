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


def spd_solver(A, *, step="sparse solve"):
    """Cholesky factorisation of a sparse SPD matrix; returns ``solve(b)``.

    Only the lower triangle of ``A`` is read.  Raises
    :class:`~spherical.errors.MethodError` naming ``step`` when the matrix is
    not positive definite.
    """
    try:
        from cholespy import CholeskySolverD, MatrixType
    except ImportError:  # pragma: no cover - cholespy is a dependency
        return lu_solver(A, step=step)
    n = A.shape[0]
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
