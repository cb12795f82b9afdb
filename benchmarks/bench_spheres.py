"""Time spherical.icosphere against trimesh.creation.icosphere.

Both run in the same process, interleaved, at subdivisions 5..8; the best of a
few repeats is kept.  Prints a table with seconds and the ratio ours / trimesh
and exits with status 1 if any ratio exceeds ``1 + tolerance``.  uv_sphere is
timed against trimesh.creation.uv_sphere for information only (trimesh's UV
sphere has duplicate seam and pole vertices, so it is not the same mesh).
The tables go to ``docs/benchmarks/bench_spheres.md`` (see ``doc_table``);
every run is a full one.

Usage::

    python benchmarks/bench_spheres.py [--repeats 5] [--tolerance 0.0] [--no-doc]
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np
import trimesh
from doc_table import Doc, add_arguments

from spherical.mesh.icosphere import icosphere
from spherical.mesh.uv_sphere import uv_sphere

LEVELS = (5, 6, 7, 8)


def seconds(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def best_time(fn, repeats):
    return min(seconds(fn) for _ in range(repeats))


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5,
                        help="repeats per level and implementation (best kept)")
    parser.add_argument("--tolerance", type=float, default=0.0,
                        help="allowed slowdown: fail if ours/trimesh > 1 + this")
    add_arguments(parser)
    args = parser.parse_args(argv)
    doc = Doc(__file__, "Sphere generation: spherical against trimesh", args,
              argv=argv)

    # warm up both (imports, first allocations)
    icosphere(3)
    trimesh.creation.icosphere(subdivisions=3)

    doc.text("## icosphere", "",
             "`spherical.icosphere(k)` against `trimesh.creation.icosphere(k)`, "
             f"best of {args.repeats} interleaved runs (3 at k = 8), seconds.")
    table = doc.table(["k", "faces", "ours s", "trimesh s", "ratio"], "rrrrr")
    worst = 0.0
    for k in LEVELS:
        # level 8 takes ~0.3 s per trimesh call: fewer repeats keep the run short
        reps = args.repeats if k < 8 else max(1, min(args.repeats, 3))
        ours = theirs = np.inf
        for _ in range(reps):  # interleave so load changes hit both alike
            ours = min(ours, seconds(lambda: icosphere(k)))
            theirs = min(theirs, seconds(
                lambda: trimesh.creation.icosphere(subdivisions=k)))
        V, F = icosphere(k)
        T = trimesh.creation.icosphere(subdivisions=k)
        if (len(V), len(F)) != (len(T.vertices), len(T.faces)):
            print(f"count mismatch at k={k}: ours {len(V)}/{len(F)}, "
                  f"trimesh {len(T.vertices)}/{len(T.faces)}")
            return doc.finish(2, f"face counts differ at k={k}")
        ratio = ours / theirs
        worst = max(worst, ratio)
        table.row(k, len(F), f"{ours:.4f}", f"{theirs:.4f}", f"{ratio:.3f}")

    doc.text("## uv_sphere (information only)", "",
             "trimesh duplicates the seam and pole vertices, so the meshes differ.")
    table = doc.table(["rows x cols", "ours s", "trimesh s", "ratio"], "lrrr")
    for rows, cols in ((64, 128), (256, 512), (512, 1024)):
        ours = best_time(lambda: uv_sphere(rows, cols), args.repeats)
        theirs = best_time(
            lambda: trimesh.creation.uv_sphere(count=[rows, cols]), args.repeats)
        table.row(f"{rows} x {cols}", f"{ours:.4f}", f"{theirs:.4f}",
                  f"{ours / theirs:.3f}")

    limit = 1.0 + args.tolerance
    if worst > limit:
        verdict = (f"target missed: icosphere is slower than trimesh (worst "
                   f"ratio {worst:.3f} > {limit:.3f})")
        print(f"\nFAIL: {verdict}")
        return doc.finish(1, verdict)
    verdict = f"target met: worst icosphere ratio {worst:.3f} <= {limit:.3f}"
    print(f"\nOK: {verdict}")
    return doc.finish(0, verdict)


if __name__ == "__main__":
    sys.exit(main())
