"""Untangling a few flipped (u, v) faces by local convex-combination solves."""

from __future__ import annotations

import numpy as np
from scipy.sparse.linalg import spsolve

from spherical import errors
from spherical.mesh.validate import check_indices, check_values
from spherical.mesh.weights import laplacian, mean_value_weights, uniform_weights

from .atlas import uv_signed_area

__all__ = ["untangle", "within_rings"]


def untangle(UV, F, fixed, X=None, *, rounds=6):
    """Re-solve the neighbourhoods of flipped (u, v) faces.

    Parameters
    ----------
    UV : (n, 2) array_like of float
        A (u, v) layout of a mesh with boundary, with a few faces of signed
        area <= 0.
    F : (m, 3) array_like of int
        Its faces, counter-clockwise where the layout is right.
    fixed : (n,) array_like of bool
        Vertices that never move (e.g. a boundary held in place).
    X : (n, 2) or (n, 3) array_like of float, optional
        The triangles whose mean-value weights the solves use; default: the
        layout ``UV`` itself.
    rounds : int, default: 6
        Solves at most; round ``r`` (from 0) frees the vertices within ``r``
        rings of the flipped faces.

    Returns
    -------
    UV : (n, 2) numpy float64 array
        The new layout (a copy; the input is not modified).
    moved : (n,) numpy bool array
        The vertices that a kept solve moved.

    Raises
    ------
    DegenerateFaceError
        A triangle of ``X`` (of ``UV`` by default) has a zero-length edge or
        zero area, where mean-value weights are undefined.
    MeshError
        ``UV`` is not (n, 2) finite numbers, ``F`` not (m, 3) indices into
        it, ``fixed`` not n booleans, or ``X`` not (n, 2) or (n, 3) finite
        numbers.

    Notes
    -----
    Each round, the free vertices (``r`` rings around the flipped faces, never
    the ``fixed`` ones) move to the convex combination of their neighbours
    with the mean-value weights (Floater 2003) of the triangles ``X[F]``,
    every other vertex held: a local Tutte / Floater solve.  A round is kept
    when it leaves no more flipped faces than before.  The weights of the
    layout itself come from unsigned angles, so they are positive even where
    it is tangled, and they reproduce every vertex that lies inside its own
    untangled star: the solve changes little but the tangles.

    Examples
    --------
    >>> import numpy as np
    >>> UV = np.array([[0., 0], [1, 0], [1, 1], [0, 1], [0.3, 0.6]])
    >>> F = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    >>> bad = UV.copy()
    >>> bad[4] = [1.5, -0.5]  # the inner vertex pushed out: faces flip
    >>> out, moved = untangle(bad, F, np.arange(5) < 4, X=UV)
    >>> int((uv_signed_area(out, F) <= 0).sum()), out[4].round(9).tolist()
    (0, [0.3, 0.6])
    """
    UV = check_values(UV, (None, 2), name="UV")
    n = len(UV)
    F = check_indices(F, n, (None, 3), name="F")
    fixed = np.asarray(fixed)
    if fixed.shape != (n,) or fixed.dtype != bool:
        raise errors.ArrayShapeError(
            f"fixed must be ({n},) booleans, one per vertex, found shape "
            f"{fixed.shape} and dtype {fixed.dtype}")
    if X is not None:
        X = np.asarray(X)
        X = check_values(X, (n, X.shape[-1] if X.ndim == 2 and X.shape[-1] in (2, 3)
                             else 3), name="X")
    Lap = laplacian(mean_value_weights(UV if X is None else X, F))
    A = uniform_weights(F, n)
    moved = np.zeros(n, dtype=bool)
    for r in range(rounds):  # a few rounds, each one sparse solve
        bad = uv_signed_area(UV, F) <= 0
        if not bad.any():
            break
        mask = within_rings(A, F[bad], r)
        free = np.flatnonzero(mask & ~fixed)
        if not len(free):
            break
        held = np.flatnonzero(~(mask & ~fixed))
        Lff = Lap[free][:, free].tocsc()
        trial = UV.copy()
        trial[free] = spsolve(Lff, -(Lap[free][:, held] @ UV[held])).reshape(-1, 2)
        if (uv_signed_area(trial, F) <= 0).sum() <= bad.sum():
            UV = trial
            moved[free] = True
    return UV, moved


def within_rings(A, seeds, rings):
    """The vertices at most ``rings`` edges away from some seed vertices.

    Parameters
    ----------
    A : (n, n) scipy.sparse matrix
        Non-negative, positive exactly on the mesh edges (e.g.
        :func:`spherical.mesh.weights.uniform_weights`).
    seeds : array_like of int
        Seed vertex indices, any shape (e.g. the corners ``F[faces]`` of some
        faces).
    rings : int
        How many rings of neighbours to add (0: the seeds themselves).

    Returns
    -------
    mask : (n,) numpy bool array

    Examples
    --------
    >>> import numpy as np
    >>> from spherical.mesh.weights import uniform_weights
    >>> path = np.array([[0, 1, 2], [1, 3, 2], [2, 3, 4], [3, 5, 4]])
    >>> within_rings(uniform_weights(path, 6), [0], 1).tolist()
    [True, True, True, False, False, False]
    """
    if np.size(seeds):
        seeds = check_indices(np.ravel(seeds), A.shape[0], (None,), name="seeds")
    else:
        seeds = np.zeros(0, dtype=np.int64)
    if isinstance(rings, bool) or int(rings) != rings or rings < 0:
        raise ValueError(f"rings must be a whole number >= 0, found {rings!r}")
    mask = np.zeros(A.shape[0], dtype=bool)
    mask[seeds] = True
    for _ in range(int(rings)):  # one sparse product per ring
        mask |= (A @ mask.astype(np.float64)) > 0
    return mask
