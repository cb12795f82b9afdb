"""Benchmark of point location on a spherical triangulation.

Builds ~100k-face bijective spherical maps, times ``SphereLocator.locate`` on
1 million uniformly random query directions (best of ``--repeat`` runs, wall
clock; build excluded and reported apart, CPU time printed too since the
machine is shared), checks the answers, and compares with a baseline in the
same run: nearest face centroids from a ``scipy.spatial.cKDTree`` (``k``
candidates per query, which misses some queries; its miss rate is printed).
A fourth, ungated case crowds the faces into one cap with a Moebius warp and
draws the queries like the faces (the correspondence workload).

Exits with status 1 when one of the three uniform cases runs below
``--min-rate`` queries per second (wall clock, or CPU time with
``--clock cpu``).  The table goes to ``docs/benchmarks/bench_locate.md`` (see
``doc_table``); ``--no-baseline`` makes the run partial.

Usage::

    python benchmarks/bench_locate.py [--queries 1000000]
        [--repeat 3] [--min-rate 1e6] [--clock wall|cpu] [--no-baseline]
        [--resolution R] [--k K] [--no-doc]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import trimesh
from doc_table import Doc, add_arguments
from scipy.spatial import ConvexHull, cKDTree
from scipy.spatial.transform import Rotation

from spherical.sphere.locate import SphereLocator


def _dets(S, F):
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c))


def perturbed_icosphere(subdivisions=6, jitter=0.1, seed=1):
    """Icosphere, randomly rotated, vertices jittered along the sphere."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    S = np.array(mesh.vertices, dtype=np.float64)
    F = np.array(mesh.faces, dtype=np.int64)
    rng = np.random.default_rng(seed)
    S = S @ Rotation.random(random_state=seed).as_matrix().T
    edge = np.linalg.norm(S[F[:, 0]] - S[F[:, 1]], axis=1).mean()
    S = S + jitter * edge * rng.normal(size=S.shape)
    S /= np.linalg.norm(S, axis=1)[:, None]
    return S, F


def delaunay_sphere(n_points=50002, seed=2):
    """Convex hull (spherical Delaunay) of random points: 2 n - 4 faces."""
    rng = np.random.default_rng(seed)
    S = rng.normal(size=(n_points, 3))
    S /= np.linalg.norm(S, axis=1)[:, None]
    F = ConvexHull(S).simplices.astype(np.int64)
    inward = _dets(S, F) < 0
    F[inward] = F[inward][:, ::-1]
    return S, F


def uv_sphere(count=158):
    """Latitude-longitude sphere: long thin faces, high-valence poles."""
    mesh = trimesh.creation.uv_sphere(count=[count, count])
    S = np.array(mesh.vertices, dtype=np.float64)
    S /= np.linalg.norm(S, axis=1)[:, None]
    return S, np.array(mesh.faces, dtype=np.int64)


def crowded_icosphere(subdivisions=6, scale=30.0):
    """Icosphere warped by a Moebius map that crowds faces into one cap."""
    mesh = trimesh.creation.icosphere(subdivisions=subdivisions)
    S = np.array(mesh.vertices) @ Rotation.from_euler("x", 0.3).as_matrix().T
    w = (S[:, 0] + 1j * S[:, 1]) / (1 + S[:, 2]) * scale
    r2 = np.abs(w) ** 2
    S = np.stack([2 * w.real, 2 * w.imag, 1 - r2], axis=1) / (1 + r2)[:, None]
    return S, np.array(mesh.faces, dtype=np.int64)


def per_face_queries(S, F, q, seed=3):
    """Random points of random faces: queries spread like the mesh."""
    rng = np.random.default_rng(seed)
    f = rng.integers(0, len(F), q)
    Q = np.einsum("qi,qij->qj", rng.dirichlet([1, 1, 1], q), S[F[f]])
    return Q / np.linalg.norm(Q, axis=1)[:, None]


def kdtree_baseline(S, F, Q, k):
    """Nearest-centroid candidates, first containing one (not always found)."""
    t0 = time.perf_counter()
    C = S[F].mean(axis=1)
    tree = cKDTree(C)  # queried on one core, like the locator
    build = time.perf_counter() - t0
    t0 = time.perf_counter()
    _, cand = tree.query(Q, k=k)
    a, b, c = (S[F[cand, i]] for i in range(3))
    Qe = Q[:, None, :]
    d0 = np.einsum("qkj,qkj->qk", Qe, np.cross(b, c))
    d1 = np.einsum("qkj,qkj->qk", Qe, np.cross(c, a))
    d2 = np.einsum("qkj,qkj->qk", Qe, np.cross(a, b))
    ok = (d0 >= 0) & (d1 >= 0) & (d2 >= 0)
    first = ok.argmax(axis=1)
    face = cand[np.arange(len(Q)), first]
    found = ok.any(axis=1)
    return time.perf_counter() - t0, build, face, found


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--queries", type=int, default=1_000_000)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--min-rate", type=float, default=1e6,
                    help="fail below this many queries per second (default 1e6)")
    ap.add_argument("--clock", choices=("wall", "cpu"), default="wall",
                    help="time the gate uses: wall clock (default) or this "
                    "process's CPU time (steadier when the machine is "
                    "oversubscribed)")
    ap.add_argument("--resolution", type=int, default=None,
                    help="grid cells per cube-face edge (default: automatic)")
    ap.add_argument("--no-baseline", action="store_true")
    ap.add_argument("--k", type=int, default=4, help="baseline candidates per query")
    add_arguments(ap,
                  partial="--no-baseline")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Point location on a spherical triangulation", args,
              argv=argv)
    if args.no_baseline:
        doc.partial("no baseline (--no-baseline)")

    rng = np.random.default_rng(0)
    uniform = rng.normal(size=(args.queries, 3))
    uniform /= np.linalg.norm(uniform, axis=1)[:, None]
    # (name, mesh, query distribution, gated by --min-rate)
    cases = [
        ("Delaunay of 50,002 random points", delaunay_sphere, None, True),
        ("icosphere(6), rotated and jittered", perturbed_icosphere, None, True),
        ("UV sphere 158 x 158", uv_sphere, None, True),
        ("icosphere(6) crowded by a Moebius warp (x30), queries spread like "
         "the faces", crowded_icosphere, per_face_queries, False),
    ]
    failed = []
    doc.text(f"`SphereLocator.locate` on {args.queries:,} queries (uniform "
             "directions, or spread like the faces in the last case), best of "
             f"{args.repeat} runs; the locator's build is timed apart.  Target: at "
             f"least {args.min_rate:.3g} queries/s ({args.clock} clock) on the "
             "first three cases.  Baseline: the nearest face centroids of a "
             f"`scipy.spatial.cKDTree` (k = {args.k} candidates per query, so it "
             "misses some queries), timed in the same run; speed-up = baseline "
             "locate time / ours.  The grid column: cells per cube-face edge, "
             "base cells, nodes after splitting crowded cells, cell entries per "
             "face.")
    table = doc.table(
        ["case", "faces", "flipped", "grid", "build s", "locate s (wall)",
         "CPU s", "M queries/s", "target", "outside", "max direction error",
         "baseline build s", "baseline locate s", "baseline M queries/s",
         "baseline misses", "speed-up"], "lrrlrrrrlrrrrrrr")
    for name, make, sample, gated in cases:
        S, F = make()
        Q = uniform if sample is None else sample(S, F, args.queries)
        n_flipped = int((_dets(S, F) <= 0).sum())
        t0 = time.perf_counter()
        locator = SphereLocator(S, F, resolution=args.resolution)
        build = time.perf_counter() - t0
        times, cpu = [], []
        for _ in range(args.repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            face, bary, inside = locator.locate(Q, return_inside=True)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        best = min(times)
        rate = args.queries / (best if args.clock == "wall" else min(cpu))
        P = np.einsum("qi,qij->qj", bary, S[F[face]])
        P /= np.linalg.norm(P, axis=1)[:, None]
        err = float(np.abs(P - Q).max())
        ok = rate >= args.min_rate
        if gated and not ok:
            failed.append(name)
        verdict = ("met" if ok else "MISSED") if gated else "not gated"
        grid = (f"R={locator.resolution}, {locator.n_cells:,}, "
                f"{locator.n_nodes:,}, {locator.n_entries / len(F):.1f}")
        cells = [name, len(F), n_flipped, grid, f"{build:.3f}", f"{best:.3f}",
                 f"{min(cpu):.3f}", f"{rate / 1e6:.2f}", verdict,
                 int((~inside).sum()), f"{err:.1e}"]
        if args.no_baseline:
            cells += [""] * 5
        else:
            tq, tb, bface, found = kdtree_baseline(S, F, Q, args.k)
            agree = float(np.mean(bface[found] == face[found]))
            cells += [f"{tb:.3f}", f"{tq:.3f}", f"{args.queries / tq / 1e6:.2f}",
                      f"{int((~found).sum()):,} (same face as ours on "
                      f"{agree:.2%} of the rest)", f"{tq / best:.1f}x"]
        table.row(*cells)
    if failed:
        return doc.finish(1, "target missed on " + ", ".join(failed))
    return doc.finish(0, "target met on the three gated cases")


if __name__ == "__main__":
    sys.exit(main())
