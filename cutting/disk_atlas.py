"""A one-chart (u, v) atlas: cut to a disc, flatten with a free boundary."""

from __future__ import annotations

import time

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import spsolve

from spherical import errors
from spherical.validate import validate_mesh

from ._untangle import untangle
from .atlas import Atlas, boundary_crossings, uv_distortion, uv_signed_area
from .cut_to_disk import cut_to_disk

__all__ = ["disk_atlas"]

_METHODS = ("slim", "lscm", "tutte")


def _tutte(V, F, bnd):
    """Uniform-weight Tutte embedding with the boundary on the unit circle."""
    import igl

    n = len(V)
    bc = np.asarray(
        igl.map_vertices_to_circle(np.asfortranarray(V), bnd.astype(np.int32))
    )
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    W = sp.coo_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    W = ((W + W.T) > 0).astype(np.float64)
    Lap = (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()
    is_b = np.zeros(n, dtype=bool)
    is_b[bnd] = True
    free = np.flatnonzero(~is_b)
    X = np.zeros((n, 2))
    X[bnd] = bc
    Lff = Lap[free][:, free].tocsc()
    X[free] = spsolve(Lff, -(Lap[free][:, bnd] @ bc))
    return X


def _lscm(V, F, bnd):
    """LSCM with the two boundary vertices farthest apart pinned."""
    import igl

    b0 = bnd[0]
    b1 = bnd[np.argmax(np.linalg.norm(V[bnd] - V[b0], axis=1))]
    d = float(np.linalg.norm(V[b1] - V[b0]))
    uv, _ = igl.lscm(V, F, np.array([b0, b1]), np.array([[0.0, 0.0], [d, 0.0]]))
    return np.asarray(uv)


def _orient(U, F):
    """Mirror a consistently wound chart that came out clockwise."""
    if uv_signed_area(U, F).sum() < 0:
        U = U.copy()
        U[:, 0] *= -1.0
    return U


def _slim_data(V, F, U0):
    """SLIM's precomputation: symmetric Dirichlet, free boundary, start ``U0``."""
    import igl

    return igl.slim_precompute(
        np.asfortranarray(V),
        np.asfortranarray(F.astype(np.int32)),
        np.asfortranarray(U0),
        igl.SYMMETRIC_DIRICHLET,
        np.zeros(0, dtype=np.int32),
        np.zeros((0, 2), order="F"),
        0.0,
    )


def _slim(V, F, U0, iterations):
    """``iterations`` SLIM steps (symmetric Dirichlet, free boundary)."""
    import igl

    data = _slim_data(V, F, U0)
    return np.ascontiguousarray(igl.slim_solve(data, int(iterations)))


def _slim_injective(V, F, U0, iterations, *, chunk=5):
    """SLIM in chunks, keeping the last chart without flips and overlap.

    SLIM never flips a face but can make the free boundary cross itself; the
    chunk after which it first does is undone.  ``U0`` must be injective.
    """
    import igl

    data = _slim_data(V, F, U0)
    U, done = U0, 0
    while done < iterations:  # iterations / chunk rounds
        step = min(chunk, iterations - done)
        U1 = np.ascontiguousarray(igl.slim_solve(data, step))
        if not _good(U1, F, 0) or boundary_crossings(U1, F):
            break
        U, done = U1, done + step
    return U, done


def _good(U, F, max_flips):
    return bool(np.isfinite(U).all()) and int(
        (uv_signed_area(U, F) <= 0).sum()) <= max_flips


def disk_atlas(V, F, *, through=None, method="slim", iterations=20, n_points=6,
               allow_overlap=False):
    """(u, v) atlas of a closed genus-0 mesh as one disc-shaped chart.

    Parameters
    ----------
    V : (n, 3) array_like of float
        Vertex positions of a closed, manifold, genus-0 mesh.
    F : (m, 3) array_like of int
        Triangles.
    through : array_like of int, optional
        Vertices the seam must visit (see :func:`cutting.cut_to_disk`).
    method : {"slim", "lscm", "tutte"}, default: "slim"
        ``"lscm"``: least-squares conformal map with two boundary vertices
        pinned (free boundary).  ``"tutte"``: uniform Tutte embedding onto a
        circle (never flipped, but very distorted).  ``"slim"``: start from
        LSCM (its flipped faces untangled, or Tutte when that fails) and
        minimise the symmetric Dirichlet energy with SLIM, free boundary,
        which keeps the chart flip-free.
    iterations : int, default: 20
        SLIM iterations.
    n_points : int, default: 6
        High-curvature vertices the seam joins (see :func:`cut_to_disk`).
    allow_overlap : bool, default: False
        A free-boundary flattening can be locally injective (no flip) and still
        overlap itself (its boundary crosses itself).  By default SLIM runs in
        chunks of 5 iterations from an injective start (LSCM, or the Tutte
        embedding when LSCM overlaps) and stops before the first chunk that
        would make the boundary cross itself, so the chart is globally
        injective.  True runs all iterations and keeps an overlapping chart
        (counted in ``report["boundary_crossings"]``).  Methods ``"lscm"`` and
        ``"tutte"`` return their chart as it is.

    Returns
    -------
    atlas : Atlas
        ``layout="disk"``; ``uv`` scaled into ``[0, 1]^2`` with its aspect
        ratio kept (the longer side spans [0, 1]).  ``report``: ``method``,
        ``init`` (``"lscm"``, ``"lscm+untangle"`` when
        a few faces LSCM flipped were re-solved locally, or ``"tutte"``),
        ``untangled`` (vertices moved by that), ``lscm_flipped`` (faces LSCM
        flipped), ``flipped`` (final), ``boundary_crossings`` (pairs of
        crossing boundary edges of the chart returned: > 0 means it overlaps
        itself, which LSCM and SLIM do not exclude; 0 for ``"slim"`` unless
        ``allow_overlap``), ``slim_iterations`` (SLIM iterations kept),
        ``fallback`` (None, or what was used instead and why),
        ``distortion`` (:func:`cutting.uv_distortion`), ``seam_length``,
        ``relative_seam_length``, ``terminals``, ``seconds``.

    Raises
    ------
    MeshError
        Not a closed genus-0 manifold (see
        :func:`spherical.validate.validate_mesh`); unknown ``method``.

    Notes
    -----
    LSCM is the conformal flattening of Lévy et al. [1]_; SLIM [2]_ minimises
    the symmetric Dirichlet energy with a line search that never crosses a
    flip, so it stays flip-free when its start is.  Tutte's theorem [3]_
    guarantees a flip-free start (uniform weights, convex boundary).  A few
    faces flipped by LSCM are first re-solved locally (mean-value convex
    combinations of their neighbourhoods).  The result is
    checked, never assumed: ``report["flipped"]`` counts faces with signed
    (u, v) area <= 0 and ``report["boundary_crossings"]`` the overlaps.

    .. [1] B. Lévy, S. Petitjean, N. Ray and J. Maillot, "Least squares
       conformal maps for automatic texture atlas generation", SIGGRAPH 2002.
    .. [2] M. Rabinovich, R. Poranne, D. Panozzo and O. Sorkine-Hornung,
       "Scalable locally injective mappings", ACM TOG 2017.
    .. [3] W. T. Tutte, "How to draw a graph", Proc. London Math. Soc. 1963.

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
    check = validate_mesh(V, F)
    c = cut_to_disk(check.V, check.F, through=through, n_points=n_points)
    Vc, Fc = c.V, c.F
    bnd = np.asarray(igl.boundary_loop(Fc), dtype=np.int64)

    report = {"method": method}
    lscm_flips = None
    untangled = 0
    if method == "tutte":
        U0, init = _tutte(Vc, Fc, bnd), "tutte"
    else:
        U0 = _orient(_lscm(Vc, Fc, bnd), Fc)
        lscm_flips = int((uv_signed_area(U0, Fc) <= 0).sum())
        init = "lscm"
        if lscm_flips and method == "slim":
            # a few flipped faces (often at a seam tip): re-solve their
            # neighbourhoods; if that fails, start from the Tutte embedding
            Uu, moved = untangle(U0, Fc, np.zeros(len(Vc), dtype=bool))
            if _good(Uu, Fc, 0):
                U0, init, untangled = Uu, "lscm+untangle", int(moved.sum())
            else:
                U0, init = _tutte(Vc, Fc, bnd), "tutte"
    U0 = _orient(U0, Fc)
    U = U0
    fallback = None
    done = 0
    # Tutte packs the interior densely: SLIM needs more steps from there
    its = int(iterations) * (3 if init == "tutte" else 1)
    crossings = boundary_crossings(U0, Fc)
    if method == "slim" and iterations > 0:
        if allow_overlap:
            U1 = _slim(Vc, Fc, U0, its)
            if _good(U1, Fc, int((uv_signed_area(U0, Fc) <= 0).sum())):
                U, done = U1, its
            else:
                fallback = f"SLIM from {init} flipped faces: kept {init}"
        else:
            if crossings or not _good(U0, Fc, 0):
                # the start overlaps itself: start from Tutte (an embedding)
                fallback = (f"{init} start overlapped itself ({crossings} "
                            "boundary crossings): SLIM started from tutte")
                U0, init = _orient(_tutte(Vc, Fc, bnd), Fc), "tutte"
                its = 3 * int(iterations)
            U, done = _slim_injective(Vc, Fc, U0, its)
            if done < its and init != "tutte":
                # stopped early to avoid an overlap: SLIM from Tutte may get
                # further; keep the less distorted of the two
                T = _orient(_tutte(Vc, Fc, bnd), Fc)
                UT, doneT = _slim_injective(Vc, Fc, T, 3 * int(iterations))
                dA, dT = (uv_distortion(Vc, Fc, X[Fc]) for X in (U, UT))
                if dT["conformal"] + dT["area"] < dA["conformal"] + dA["area"]:
                    fallback = (f"SLIM from {init} stopped after {done} of {its} "
                                "iterations (overlap): used SLIM from tutte")
                    U, done, init = UT, doneT, "tutte"
    crossings = boundary_crossings(U, Fc)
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
