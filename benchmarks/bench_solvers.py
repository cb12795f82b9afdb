"""Benchmark of the sparse SPD backends of ``spherical.mesh.sparse.spd_solver``.

Times factor + solve (two right-hand sides, one column at a time, as the
single-triangle map does) of the clamped-cotangent Tutte system (three
vertices pinned) with each backend, SuperLU in symmetric mode, CHOLMOD
(cholespy) and MKL PARDISO (pypardiso, when installed), on icospheres and
corpus meshes from about 600 to 480,000 unknowns, and marks the backend the
size threshold ``_SMALL`` picks (SuperLU up to it, PARDISO above, CHOLMOD
above when pypardiso is missing).  The threshold should sit where the
fastest backend changes.  Systems up to 50,000 unknowns are timed
three times (best kept); SuperLU is skipped above 150,000 unknowns (it takes
tens of seconds there).  The largest system is the bunny subdivided twice of
``bench_sphere_maps.py --scale``.

Usage::

    python benchmarks/bench_solvers.py [--corpus ../shared/meshes] [--no-large]
"""

from __future__ import annotations

import argparse
import importlib
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

DEFAULT_CORPUS = Path(__file__).resolve().parents[2] / "shared" / "meshes"
BACKENDS = ("superlu", "cholmod", "pardiso")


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


def _time(backend, A, rhs, repeats):
    _sparse = importlib.import_module("spherical.mesh.sparse")
    best = np.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        solve = _sparse.spd_solver(A, backend=backend)
        x = solve(rhs)
        best = min(best, time.perf_counter() - t0)
        if solve.backend != backend:
            return None  # not installed: the fallback ran
    res = float(np.abs(A @ x - rhs).max())
    return best, res


def _cases(corpus, large):
    from spherical import icosphere
    from spherical.mesh.io import read_mesh

    for level in (3, 4, 5, 6) + ((7,) if large else ()):
        yield f"icosphere({level})", icosphere(level)
    for name in ("spot.obj", "bunny_closed.obj", "horse.ply", "igea.ply"):
        p = corpus / "good" / name
        if p.exists():
            yield name, read_mesh(p)
    if large and (corpus / "good" / "bunny_closed.obj").exists():
        # the scale mesh of bench_sphere_maps (built and cached there)
        from bench_sphere_maps import _bunny_x2

        yield "bunny x2", _bunny_x2(corpus)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    ap.add_argument("--no-large", action="store_true",
                    help="skip icosphere(7) and the bunny subdivided twice")
    args = ap.parse_args(argv)
    _sparse = importlib.import_module("spherical.mesh.sparse")
    print(f"SuperLU up to {_sparse._SMALL} unknowns, PARDISO above (CHOLMOD "
          "when pypardiso is not installed)")
    print("| system | unknowns | " + " | ".join(f"{b} s" for b in BACKENDS)
          + " | fastest | default |")
    print("|---|---:|" + "---:|" * len(BACKENDS) + "---|---|")
    for name, (V, F) in _cases(args.corpus, not args.no_large):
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
        default = _sparse.spd_solver(A).backend
        fastest = min(times, key=times.get)
        cells = [f"{times[b]:.3g}" if b in times else "" for b in BACKENDS]
        print(f"| {name} | {n} | " + " | ".join(cells) + f" | {fastest} | "
              f"{default}{'' if default == fastest else ' (not the fastest)'} |",
              flush=True)


if __name__ == "__main__":
    main()
