"""Sparse direct solvers shared by the methods: factor once, solve many.

``spd_solver`` factors a sparse symmetric positive definite matrix: systems
of up to ``_SMALL`` unknowns with SuperLU in symmetric mode, larger ones with
MKL PARDISO through pypardiso when it is installed (the optional ``fast``
extra; multithreaded: two to four times faster than CHOLMOD from 10k to 480k
unknowns on two cores; in MKL's reproducible mode, so that the same matrix
gives the same solution bit for bit), else with CHOLMOD through cholespy (a runtime
dependency); SuperLU is the last resort when neither imports.
``lu_solver`` is SuperLU for general matrices.  Both return a function
``solve(b)`` for ``b`` of shape ``(k,)`` or ``(k, r)``.  ``SPDSequence``
factors a sequence of SPD matrices with one sparsity pattern (the steps of an
iterative refinement): PARDISO orders and analyses the pattern once, then
each matrix costs only its numerical factorisation (at 100k unknowns the
analysis is 60% of one factorisation).
"""

from __future__ import annotations

import os
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from . import errors

__all__ = ["spd_solver", "lu_solver", "SPDSequence", "memory_error", "PARDISO_ERRORS"]


def lu_solver(A, *, step="sparse solve"):
    """SuperLU factorisation of a square sparse matrix; returns ``solve(b)``."""
    try:
        lu = spla.splu(sp.csc_matrix(A), permc_spec="COLAMD")
    except MemoryError as exc:
        raise memory_error(step, A.shape[0], A.nnz, "SuperLU") from exc
    except RuntimeError as exc:
        raise errors.MethodError(
            f"{step}: sparse LU factorisation of the {A.shape[0]} x {A.shape[1]} "
            f"system failed ({exc}); is every vertex connected to the fixed ones?"
        ) from exc
    return lu.solve


# up to this size SuperLU in symmetric mode (minimum degree on A + A^T, no
# pivoting) factors faster than CHOLMOD through cholespy, whose set-up
# dominates small systems (2,930 unknowns: 7.6 ms against 10.2 ms for
# factor + solve); above it CHOLMOD's ordering wins by far (134k unknowns:
# 1.3 s against 6.2 s) and PARDISO more so (below)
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
    except MemoryError as exc:
        raise memory_error(step, n, full.nnz, "SuperLU") from exc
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


def _not_spd(step, n, exc):
    return errors.MethodError(
        f"{step}: sparse Cholesky factorisation of the {n} x {n} system failed "
        f"({exc}); the matrix is not positive definite"
    )


#: What PARDISO's error codes mean (MKL reference, ``pardiso`` ``error``).
PARDISO_ERRORS = {
    -1: "input inconsistent",
    -2: "not enough memory",
    -3: "reordering problem",
    -4: "zero pivot: the matrix is not positive definite",
    -5: "unclassified internal error",
    -6: "reordering failed",
    -7: "diagonal matrix is singular",
    -8: "32-bit integer overflow (the factor is too large for PARDISO's "
        "32-bit interface)",
    -9: "not enough memory for the out-of-core solver",
    -10: "error opening out-of-core files",
    -11: "read/write error with out-of-core files",
}


def _gigabytes(kb):
    return f"{kb / 2**20:.1f} GB" if kb >= 2**17 else f"{kb / 2**10:.0f} MB"


def memory_error(step, n, nnz, solver, *, needed_kb=None, detail=None):
    """The MemoryError of a sparse factorisation that ran out of memory.

    Parameters
    ----------
    step : str
        The method step that factored.
    n, nnz : int
        Unknowns and stored nonzeros of the system.
    solver : str
        ``"PARDISO"``, ``"CHOLMOD"`` or ``"SuperLU"``.
    needed_kb : int, optional
        The solver's own estimate of the memory the factorisation needs (KB).
    detail : str, optional
        The solver's message.

    Returns
    -------
    MemoryError
        Saying so: ``"tutte_map: solve: out of memory: PARDISO could not
        allocate the factorisation of the 1,050,002 x 1,050,002 system (7.3M
        nonzeros; it needs about 2.4 GB)"``.
    """
    need = f"; it needs about {_gigabytes(needed_kb)}" if needed_kb else ""
    more = f" ({detail})" if detail else ""
    return MemoryError(
        f"{step}: out of memory: {solver} could not allocate the factorisation "
        f"of the {n:,} x {n:,} system ({nnz:,} nonzeros{need}){more}")


def _pardiso_failure(step, U, solver, exc):
    """The exception to raise for a PARDISO error: out of memory as a
    MemoryError, a zero pivot as 'not positive definite', the rest named."""
    n, nnz = U.shape[0], U.nnz
    code = getattr(exc, "value", None)
    if code in (-2, -9):
        iparm = getattr(solver, "iparm", None)
        needed = None
        if iparm is not None and len(iparm) > 16:
            # peak of the analysis, or permanent + factorisation memory (KB)
            needed = int(max(iparm[14], iparm[15] + iparm[16])) or None
        return memory_error(step, n, nnz, "PARDISO", needed_kb=needed,
                            detail=f"PARDISO error {code}")
    if code in (-4, -7) or not isinstance(code, int):
        return _not_spd(step, n, exc)
    what = PARDISO_ERRORS.get(code, "unknown error")
    return errors.MethodError(
        f"{step}: PARDISO failed on the {n:,} x {n:,} system: error {code}, {what}")


def _cholmod_failure(step, n, nnz, exc):
    """CHOLMOD's (cholespy's) error: out of memory said as such."""
    if isinstance(exc, MemoryError) or "memory" in str(exc).lower():
        return memory_error(step, n, nnz, "CHOLMOD", detail=str(exc) or None)
    return _not_spd(step, n, exc)


class _PardisoFactor:
    """A PARDISO factorisation (real SPD, upper triangle in CSR) that frees
    MKL's memory for it when it is garbage collected."""

    def __init__(self, solver, U, step="sparse solve"):
        self._solver, self._U = solver, U
        self.step = step  # the method step that factored, for error messages

    def __call__(self, b):
        from pypardiso.pardiso_wrapper import PyPardisoError

        b = np.asarray(b, dtype=np.float64)
        try:
            if b.ndim == 1:
                return self._solver.solve(self._U, np.ascontiguousarray(b))
            # one right-hand side at a time: PARDISO's multi-RHS solve is several
            # times slower per column (477k unknowns: 0.6 s for two, 0.13 s for
            # one)
            X = np.empty_like(b)
            for j in range(b.shape[1]):
                X[:, j] = self._solver.solve(self._U, np.ascontiguousarray(b[:, j]))
            return X
        except PyPardisoError as exc:
            raise _pardiso_failure(self.step, self._U, self._solver, exc) from exc

    def __del__(self):
        try:
            self._solver.free_memory(everything=True)
        except Exception:  # pragma: no cover - interpreter shutdown
            pass


def _prepare_pypardiso():
    """Settings read when pypardiso loads MKL, made before it does.

    ``MKL_CBWR=AUTO`` (unless set): MKL's conditional numerical
    reproducibility, without which PARDISO's threads sum in a varying order
    and the same matrix factors to results that differ from run to run in
    the last bits (4e-10 after the balanced map's whole-mesh steps, enough to
    change a remesh by a vertex).  ``PYPARDISO_MKL_RT`` (pypardiso's
    documented setting) to the MKL runtime installed next to Python, when it
    is unset: otherwise pypardiso searches the whole ``sys.prefix`` tree for
    it on import and again for every solver (0.4 s each in a virtual
    environment)."""
    os.environ.setdefault("MKL_CBWR", "AUTO")
    if os.environ.get("PYPARDISO_MKL_RT"):
        return
    import glob
    import site

    for base in (sys.prefix, site.USER_BASE or ""):
        for pattern in ("lib/libmkl_rt.so*", "lib/libmkl_rt*.dylib",
                        "Library/bin/mkl_rt*.dll"):
            found = sorted(glob.glob(os.path.join(base, pattern)), key=len)
            if found:
                os.environ["PYPARDISO_MKL_RT"] = found[0]
                return


def _lower_csc(A):
    """The lower triangle of ``A`` in CSC, sorted, float64: what every
    Cholesky backend here reads."""
    C = sp.tril(sp.csr_matrix(A)).tocsc()
    C.sort_indices()
    return C if C.dtype == np.float64 else C.astype(np.float64)


def _upper_csr(C):
    """The lower triangle ``C`` (CSC) as the upper triangle in CSR, which
    PARDISO's SPD mode reads: the same arrays."""
    return sp.csr_matrix((C.data, C.indices, C.indptr), shape=C.shape)


def _pardiso_solver(C, step):
    """PARDISO on the lower triangle ``C`` (CSC, sorted); None when pypardiso
    or its MKL runtime is not installed."""
    _prepare_pypardiso()
    try:
        from pypardiso.pardiso_wrapper import PyPardisoError, PyPardisoSolver

        solver = PyPardisoSolver(mtype=2)  # real symmetric positive definite
    except (ImportError, OSError):
        return None
    U = _upper_csr(C)
    try:
        solver.factorize(U)
    except (PyPardisoError, ValueError) as exc:
        failure = _pardiso_failure(step, U, solver, exc)
        solver.free_memory(everything=True)
        raise failure from exc
    return _PardisoFactor(solver, U, step)


def _cholmod_solver(C, step):
    """CHOLMOD through cholespy on the lower triangle ``C`` (CSC, sorted);
    None when cholespy is not installed."""
    try:
        from cholespy import CholeskySolverD, MatrixType
    except ImportError:  # pragma: no cover - cholespy is a dependency
        return None
    n = C.shape[0]
    try:
        solver = CholeskySolverD(n, C.indptr.astype(np.int32), C.indices.astype(np.int32),
                                 C.data.astype(np.float64), MatrixType.CSC)
    except (RuntimeError, ValueError, MemoryError) as exc:
        raise _cholmod_failure(step, n, C.nnz, exc) from exc

    def solve(b):
        b = np.asarray(b, dtype=np.float64)
        one = b.ndim == 1
        B = np.ascontiguousarray(b.reshape(n, -1))
        X = np.zeros_like(B)
        solver.solve(B, X)
        return X[:, 0] if one else X

    return solve


# above _SMALL PARDISO (two threads here) is the fastest: factor + two
# one-column solves of the Tutte system (benchmarks/bench_solvers.py) take,
# SuperLU / CHOLMOD / PARDISO, 0.0505 / 0.0585 / 0.0264 s at 10k unknowns,
# 0.172 / 0.177 / 0.081 s at 30k, 6.24 / 1.33 / 0.48 s at 134k,
# - / 7.2 / 1.8 s at 477k; from 2.5k to 8k SuperLU and PARDISO are
# within 10% of each other, below that SuperLU or CHOLMOD win


def spd_solver(A, *, step="sparse solve", backend=None):
    """Cholesky factorisation of a sparse SPD matrix; returns ``solve(b)``.

    Only the lower triangle of ``A`` is read.  ``backend`` (``"superlu"``,
    ``"cholmod"`` or ``"pardiso"``) asks for one; by default the size decides
    (see the module docstring).  PARDISO falls back to CHOLMOD when pypardiso
    is not installed; ``solve.backend`` names the solver that factored.
    Raises :class:`~spherical.mesh.errors.MethodError` naming ``step`` when the
    matrix is not positive definite, and ``MemoryError`` (:func:`memory_error`:
    the step, the system's size and, from PARDISO, the memory it needs) when
    the factorisation runs out of memory, PARDISO's error -2 included.
    """
    n = A.shape[0]
    if backend is None:
        # above _SMALL: PARDISO, or CHOLMOD when pypardiso is not installed
        backend = "superlu" if n <= _SMALL else "pardiso"
    if backend not in ("superlu", "cholmod", "pardiso"):
        raise ValueError(f"unknown backend {backend!r}")
    if backend == "superlu":
        solve = _small_spd_solver(A, step)
        solve.backend = "superlu"
        return solve
    C = _lower_csc(A)
    solve = _pardiso_solver(C, step) if backend == "pardiso" else None
    if solve is not None:
        solve.backend = "pardiso"
        return solve
    solve = _cholmod_solver(C, step)
    if solve is not None:
        solve.backend = "cholmod"
        return solve
    lu = lu_solver(A, step=step)  # pragma: no cover - neither is installed

    def solve(b):  # pragma: no cover
        return lu(b)

    solve.backend = "superlu"  # pragma: no cover
    return solve  # pragma: no cover


class SPDSequence:
    """Factorisations of SPD matrices that share one sparsity pattern.

    ``factor(A)`` returns ``solve(b)`` as :func:`spd_solver` does; only the
    lower triangle of ``A`` is read.  With PARDISO (above ``_SMALL``
    unknowns, when pypardiso is installed) the fill-reducing ordering and the
    symbolic analysis of the first matrix serve every later matrix with the
    same pattern, and each ``factor`` is a numerical factorisation only; a
    matrix with another pattern is analysed anew.  Other backends factor
    each matrix from scratch.  A ``solve`` is valid until the next
    ``factor`` in its ``slot``: the factorisations of one slot share
    PARDISO's memory (freed with the sequence); a caller that keeps two
    factorisations alive at once gives them different slots, each analysed
    once.
    """

    def __init__(self, *, step="sparse solve"):
        self.step = step
        # slot -> (PyPardisoSolver with an analysed pattern, (indptr, indices))
        self._slots = {}
        self._no_pardiso = False  # pypardiso failed to load once: CHOLMOD

    def factor(self, A, slot=0):
        n = A.shape[0]
        if n <= _SMALL:
            return spd_solver(A, step=self.step)
        if self._no_pardiso:
            return spd_solver(A, step=self.step, backend="cholmod")
        U = _upper_csr(_lower_csc(A))
        solver, pattern = self._slots.get(slot, (None, None))
        same = (pattern is not None and np.array_equal(pattern[0], U.indptr)
                and np.array_equal(pattern[1], U.indices))
        if not same:
            self._free(slot)
            _prepare_pypardiso()
            try:
                from pypardiso.pardiso_wrapper import PyPardisoSolver

                solver = PyPardisoSolver(mtype=2)
            except (ImportError, OSError):
                self._no_pardiso = True
                return spd_solver(A, step=self.step, backend="cholmod")
            self._slots[slot] = (solver, (U.indptr.copy(), U.indices.copy()))
            phase = 12  # analysis and numerical factorisation
        else:
            phase = 22  # numerical factorisation with the analysed pattern
        from pypardiso.pardiso_wrapper import PyPardisoError

        try:
            solver._check_A(U)
            solver.set_phase(phase)
            solver._call_pardiso(U, np.zeros((n, 1)))
        except (PyPardisoError, ValueError) as exc:
            failure = _pardiso_failure(self.step, U, solver, exc)
            self._free(slot)
            raise failure from exc
        # what pypardiso's solve compares the matrix with (phase 33, no refactor)
        solver.factorized_A = (solver._hash_csr_matrix(U)
                               if U.nnz > solver.size_limit_storage else U.copy())
        solve = _SharedPardisoFactor(solver, U, self.step)
        solve.backend = "pardiso"
        return solve

    def _free(self, slot):
        solver, _ = self._slots.pop(slot, (None, None))
        if solver is not None:
            try:
                solver.free_memory(everything=True)
            except Exception:  # pragma: no cover - interpreter shutdown
                pass

    def close(self):
        """Free PARDISO's memory (also done when the sequence is collected)."""
        for slot in list(self._slots):
            self._free(slot)

    def __del__(self):
        self.close()


class _SharedPardisoFactor(_PardisoFactor):
    """A factorisation owned by an :class:`SPDSequence`, which frees it."""

    def __del__(self):
        pass
