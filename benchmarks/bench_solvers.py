"""Benchmark of the sparse SPD backends of ``spherical.mesh.sparse.spd_solver``.

Times factor + solve (two right-hand sides, one column at a time, as the
single-triangle map does) of the clamped-cotangent Tutte system (three
vertices pinned) with each backend, SuperLU in symmetric mode, CHOLMOD
(cholespy) and MKL PARDISO (pypardiso, when installed), on icospheres and
corpus meshes from about 600 to 480,000 unknowns, and marks the backend
``spd_solver`` picks by default (by size: SuperLU up to a threshold, PARDISO
above, CHOLMOD above when pypardiso is missing; the threshold is found here
by asking ``spd_solver`` itself).  The threshold should sit where the
fastest backend changes.  Systems up to 50,000 unknowns are timed
three times (best kept); SuperLU is skipped above 150,000 unknowns (it takes
tens of seconds there).  The largest system is the bunny subdivided twice of
``bench_sphere_maps.py --scale``.  There is no target: the exit status is 0
unless a backend fails.  The table goes to ``docs/benchmarks/bench_solvers.md``
(see ``doc_table``); ``--no-large`` or a missing corpus mesh makes the run
partial.

Usage::

    python benchmarks/bench_solvers.py [--corpus ../shared/meshes] [--no-large]
        [--no-doc]
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from corpus import CORPUS, bunny_x2
from doc_table import Doc, add_arguments

from spherical.mesh.sparse import spd_solver

BACKENDS = ("superlu", "cholmod", "pardiso")
CORPUS_MESHES = ("spot.obj", "bunny_closed.obj", "horse.ply", "igea.ply")


def _system(V, F):
    """The interior block of the clamped-cotangent Laplacian with the first
    face's corners pinned, and the two right-hand sides of the map."""
    from spherical.mesh.validate import validate_mesh
    from spherical.mesh.weights import clamped_cotangent_weights, laplacian

    check = validate_mesh(V, F)
    L = laplacian(clamped_cotangent_weights(check.V, check.F)).tocsr()
    b = check.F[0]
    free = np.ones(len(V), dtype=bool)
    free[b] = False
    idx = np.flatnonzero(free)
    A = sp.csr_matrix(L[idx][:, idx])
    rhs = -(L[idx][:, b] @ np.array([[0.0, 1.0], [-0.87, -0.5], [0.87, -0.5]]))
    return A, np.ascontiguousarray(rhs)


def default_threshold(limit=1 << 21):
    """The largest system size that ``spd_solver`` gives to SuperLU by
    default (bisection on identity matrices, which cost nothing to factor),
    or None when it keeps SuperLU up to ``limit``."""
    def superlu(n):
        return spd_solver(sp.identity(n, format="csr")).backend == "superlu"

    if superlu(limit):
        return None
    lo, hi = 1, limit  # superlu(lo) holds, superlu(hi) does not
    while hi - lo > 1:
        mid = (lo + hi) // 2
        lo, hi = (mid, hi) if superlu(mid) else (lo, mid)
    return lo


def _time(backend, A, rhs, repeats):
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        solve = spd_solver(A, backend=backend)
        x = solve(rhs)
        best = min(best, time.perf_counter() - t0)
        if solve.backend != backend:
            return None  # not installed: the fallback ran
    res = float(np.abs(A @ x - rhs).max())
    return best, res


def _cases(corpus, large, doc):
    from spherical import icosphere
    from spherical.mesh.io import read_mesh

    for level in (3, 4, 5, 6) + ((7,) if large else ()):
        yield f"icosphere({level})", icosphere(level)
    for name in CORPUS_MESHES:
        p = corpus / "good" / name
        if p.exists():
            yield name, read_mesh(p)
        else:
            doc.partial(f"{name} not in the corpus")
    if large and (corpus / "good" / "bunny_closed.obj").exists():
        # the scale mesh of bench_sphere_maps (cached in /tmp)
        yield "bunny x2", bunny_x2(corpus)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=CORPUS)
    ap.add_argument("--no-large", action="store_true",
                    help="skip icosphere(7) and the bunny subdivided twice")
    add_arguments(ap,
                  partial="--no-large, or without one of the corpus meshes")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Sparse SPD backends of spd_solver", args, argv=argv)
    if args.no_large:
        doc.partial("no icosphere(7) and no bunny subdivided twice (--no-large)")
    small = default_threshold()
    above = ("PARDISO above (CHOLMOD when pypardiso is not installed)"
             if small is not None else "")
    doc.text("Factor + solve (two right-hand sides, one column at a time) of the "
             "clamped-cotangent Tutte system with the first face's corners "
             "pinned, seconds, best of 3 up to 50,000 unknowns (else 1); SuperLU "
             "is not run above 150,000 unknowns.  `spd_solver` picks SuperLU "
             f"up to {small} unknowns, {above}; \"default\" is its pick, which "
             "should be the fastest.")
    table = doc.table(["system", "unknowns"] + [f"{b} s" for b in BACKENDS]
                      + ["fastest", "default"], "lr" + "r" * len(BACKENDS) + "ll")
    misses = 0
    for name, (V, F) in _cases(args.corpus, not args.no_large, doc):
        A, rhs = _system(V, F)
        n = A.shape[0]
        repeats = 3 if n <= 50000 else 1
        times = {}
        for backend in BACKENDS:
            if backend == "superlu" and n > 150000:
                continue
            r = _time(backend, A, rhs, repeats)
            if r is not None:
                times[backend] = r[0]
        default = spd_solver(A).backend
        fastest = min(times, key=times.get)
        misses += default != fastest
        cells = [f"{times[b]:.3g}" if b in times else "" for b in BACKENDS]
        table.row(name, n, *cells, fastest,
                  default + ("" if default == fastest else " (not the fastest)"))
    return doc.finish(0, f"no target; the default is not the fastest on "
                      f"{misses} of {len(table.rows)} systems")


if __name__ == "__main__":
    sys.exit(main())
