"""The shared sparse direct solvers: both paths of ``spd_solver`` solve SPD
systems, read only the lower triangle, and refuse indefinite matrices."""

from __future__ import annotations

import importlib

import numpy as np
import pytest
import scipy.sparse as sp

from spherical import errors, icosphere
from spherical.weights import cotangent_weights

_sparse = importlib.import_module("spherical._sparse")


def _laplacian(level):
    V, F = icosphere(level)
    W = sp.csr_matrix(cotangent_weights(V, F))
    L = sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W
    return (L + 1e-3 * sp.eye(len(V))).tocsc()


@pytest.mark.parametrize("level, small", [(3, True), (6, False)])
def test_spd_solver_solves_both_paths(level, small):
    A = _laplacian(level)
    assert (A.shape[0] <= _sparse._SMALL) is small
    rng = np.random.default_rng(0)
    B = rng.normal(size=(A.shape[0], 2))
    # only the lower triangle is read: garbage above the diagonal is ignored
    junk = 7.0 * sp.triu(A, k=1)
    solve = _sparse.spd_solver(sp.tril(A) + junk)
    X = solve(B)
    assert np.abs(A @ X - B).max() < 1e-8 * np.abs(B).max()
    x = solve(B[:, 0])
    assert x.shape == (A.shape[0],)
    assert np.allclose(x, X[:, 0])


@pytest.mark.parametrize("level", [3, 6])
def test_spd_solver_refuses_an_indefinite_matrix(level):
    A = _laplacian(level) - 0.5 * sp.eye(_laplacian(level).shape[0])
    with pytest.raises(errors.MethodError, match="positive definite"):
        _sparse.spd_solver(A, step="test")
