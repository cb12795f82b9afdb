"""The shared sparse direct solvers: both paths of ``spd_solver`` solve SPD
systems, read only the lower triangle, and refuse indefinite matrices."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import scipy.sparse as sp

from spherical import errors, icosphere
from spherical.mesh.weights import cotangent_weights

_sparse = importlib.import_module("spherical.mesh.sparse")


def _laplacian(level):
    V, F = icosphere(level)
    W = sp.csr_matrix(cotangent_weights(V, F))
    L = sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W
    return (L + 1e-3 * sp.eye(len(V))).tocsc()


def _have_pardiso():
    # asking for PARDISO gives CHOLMOD when pypardiso cannot be used
    solve = _sparse.spd_solver(sp.eye(2, format="csr"), backend="pardiso")
    return solve.backend == "pardiso"


_BACKENDS = ["superlu", "cholmod",
             pytest.param("pardiso", marks=pytest.mark.skipif(
                 not _have_pardiso(), reason="pypardiso (the fast extra) not installed"))]


@pytest.mark.parametrize("level, backend", [(3, "superlu"), (5, "pardiso")])
def test_spd_solver_picks_the_backend_by_size(level, backend):
    # icospheres of 642 and 10242 vertices on both sides of the threshold
    A = _laplacian(level)
    solve = _sparse.spd_solver(A)
    if backend == "pardiso" and not _have_pardiso():
        backend = "cholmod"  # the fallback without the fast extra
    assert solve.backend == backend
    b = np.ones(A.shape[0])
    assert np.abs(A @ solve(b) - b).max() < 1e-8


@pytest.mark.parametrize("backend", _BACKENDS)
@pytest.mark.parametrize("level", [3, 6])
def test_spd_solver_solves_with_every_backend(level, backend):
    A = _laplacian(level)
    rng = np.random.default_rng(0)
    B = rng.normal(size=(A.shape[0], 2))
    # only the lower triangle is read: garbage above the diagonal is ignored
    junk = 7.0 * sp.triu(A, k=1)
    solve = _sparse.spd_solver(sp.tril(A) + junk, backend=backend)
    assert solve.backend == backend
    X = solve(B)
    assert np.abs(A @ X - B).max() < 1e-8 * np.abs(B).max()
    x = solve(B[:, 0])
    assert x.shape == (A.shape[0],)
    assert np.allclose(x, X[:, 0])


@pytest.mark.parametrize("backend", _BACKENDS)
@pytest.mark.parametrize("level", [3, 6])
def test_spd_solver_refuses_an_indefinite_matrix(level, backend):
    A = _laplacian(level) - 0.5 * sp.eye(_laplacian(level).shape[0])
    with pytest.raises(errors.MethodError, match="positive definite"):
        _sparse.spd_solver(A, step="test", backend=backend)


def test_spd_solver_names_an_unknown_backend():
    with pytest.raises(ValueError, match="unknown backend"):
        _sparse.spd_solver(_laplacian(1), backend="umfpack")


def test_pardiso_falls_back_to_cholmod_without_pypardiso(monkeypatch):
    import sys

    # a None entry in sys.modules makes the import raise ImportError
    monkeypatch.setitem(sys.modules, "pypardiso", None)
    monkeypatch.setitem(sys.modules, "pypardiso.pardiso_wrapper", None)
    A = _laplacian(3)
    solve = _sparse.spd_solver(A, backend="pardiso")
    assert solve.backend == "cholmod"
    b = np.arange(A.shape[0], dtype=np.float64)
    assert np.abs(A @ solve(b) - b).max() < 1e-8 * np.abs(b).max()


def test_spd_sequence_reuses_the_analysis_and_solves_every_matrix():
    # icosphere:5 (10242 unknowns, above the threshold): two matrices with one
    # pattern and different values, then one with another pattern
    A = _laplacian(5)
    n = A.shape[0]
    rng = np.random.default_rng(3)
    seq = _sparse.SPDSequence(step="test")
    B = A + sp.diags(rng.uniform(0.5, 2.0, n))  # same pattern (diagonal present)
    C = (A + 0.01 * sp.eye(n)) @ (A + 0.01 * sp.eye(n))  # wider pattern
    for M in (A, B, C, A):
        b = rng.normal(size=n)
        x = seq.factor(M)(b)
        assert np.abs(M @ x - b).max() < 1e-8 * np.abs(b).max() * max(1.0, abs(M).max())
    if _have_pardiso():
        assert seq.factor(B).backend == "pardiso"
        # the same pattern is not analysed again: the solver object is kept
        solver = seq._slots[0][0]
        seq.factor(A)
        assert seq._slots[0][0] is solver
        seq.factor(C)
        assert seq._slots[0][0] is not solver
    # an indefinite matrix with the kept pattern is refused, naming the step
    with pytest.raises(errors.MethodError, match="test"):
        seq.factor(A - 10.0 * sp.eye(n))
    seq.close()


def test_spd_sequence_without_pypardiso_uses_cholmod(monkeypatch):
    import sys

    monkeypatch.setitem(sys.modules, "pypardiso", None)
    monkeypatch.setitem(sys.modules, "pypardiso.pardiso_wrapper", None)
    A = _laplacian(5)  # above the SuperLU threshold
    seq = _sparse.SPDSequence(step="test")
    b = np.arange(A.shape[0], dtype=np.float64)
    for M in (A, 2.0 * A):
        solve = seq.factor(M)
        assert solve.backend == "cholmod" and seq._no_pardiso
        assert np.abs(M @ solve(b) - b).max() < 1e-8 * np.abs(b).max() * abs(M).max()
    with pytest.raises(errors.MethodError, match="test"):
        seq.factor(A - 10.0 * sp.eye(A.shape[0]))


def test_pardiso_out_of_memory_is_said_as_such(monkeypatch):
    # PARDISO's error -2 is "not enough memory"; it used to be reported as "the
    # matrix is not positive definite".  A solver that reports it, with the
    # memory its analysis estimated (iparm 15-17, in KB), stands in for a
    # machine without the memory.
    pardiso = pytest.importorskip("pypardiso.pardiso_wrapper")
    if not _have_pardiso():
        pytest.skip("pypardiso (the fast extra) not installed")

    def short_of_memory(self, A):
        self.iparm[14], self.iparm[15], self.iparm[16] = 3_000_000, 100, 2_500_000
        raise pardiso.PyPardisoError(-2)

    monkeypatch.setattr(pardiso.PyPardisoSolver, "factorize", short_of_memory)
    A = _laplacian(2)
    with pytest.raises(MemoryError, match=r"tutte: out of memory: PARDISO could not "
                       r"allocate the factorisation of the [\d,]+ x [\d,]+ system "
                       r"\([\d,]+ nonzeros; it needs about 2\.9 GB\)"):
        _sparse.spd_solver(A, step="tutte", backend="pardiso")

    def zero_pivot(self, A):
        raise pardiso.PyPardisoError(-4)

    monkeypatch.setattr(pardiso.PyPardisoSolver, "factorize", zero_pivot)
    with pytest.raises(errors.MethodError, match="not positive definite"):
        _sparse.spd_solver(A, step="tutte", backend="pardiso")

    def overflow(self, A):
        raise pardiso.PyPardisoError(-8)

    monkeypatch.setattr(pardiso.PyPardisoSolver, "factorize", overflow)
    with pytest.raises(errors.MethodError, match="error -8, 32-bit integer overflow"):
        _sparse.spd_solver(A, step="tutte", backend="pardiso")
