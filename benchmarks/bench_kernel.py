"""Benchmark of the star-shaped kernel map against one sparse LU factorisation.

The target (from the issue): on a ~300k-face star-shaped mesh the whole
``kernel_map`` (validation included) takes at most half the time of one
``scipy.sparse.linalg.splu`` factorisation of the mesh's cotangent Laplacian
(``-L + 1e-8 I`` in CSC form, ``L = igl.cotmatrix(V, F)``), both measured in
the same run.  The machine is shared, so the two are run alternately
``--repeat`` times, each timing is the best of its runs, and only the ratio
is judged.

Run::

    python benchmarks/bench_kernel.py            # exit 1 if ratio > 0.5
    python benchmarks/bench_kernel.py --max-ratio 0.7 --repeat 5

It also times ``kernel_map`` on the star-shaped corpus meshes good/bumpy.off
and good/boat.obj when they are present (no target there).  The tables go to
``docs/benchmarks/bench_kernel.md`` (see ``doc_table``); a run with another
``--subdivisions`` than 7 or without the corpus is marked partial.
"""

from __future__ import annotations

import argparse
import sys
import time

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import trimesh
from corpus import CORPUS
from doc_table import Doc, add_arguments

from spherical.maps.kernel import kernel, kernel_map
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import prepare, validate_mesh
from spherical.sphere.metrics import flipped_faces

SUBDIVISIONS = 7


def bumpy_sphere(subdivisions=7, *, seed=0):
    """A star-shaped, non-convex icosphere: radii perturbed by smooth bumps.

    The radius is 1 plus a sum of a few low-frequency products of sines with
    random phases (fixed ``seed``); amplitude 0.22 keeps it star-shaped from
    the origin with a large kernel (the hard case for the halfspace
    intersection: the kernel has ~1e5 faces).
    """
    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    V = np.asarray(m.vertices, dtype=np.float64)
    F = np.asarray(m.faces, dtype=np.int64)
    u = V / np.linalg.norm(V, axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    r = np.ones(len(u))
    for freq, amp in [(2.0, 0.10), (3.0, 0.07), (4.0, 0.05)]:
        ph = rng.uniform(0, 2 * np.pi, 3)
        r += amp * (
            np.sin(freq * u[:, 0] + ph[0])
            * np.sin(freq * u[:, 1] + ph[1])
            * np.sin(freq * u[:, 2] + ph[2])
        )
    return u * r[:, None], F


def best_time(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def flips(V, F, S):
    """Flipped faces of ``S``, recounted here from the mesh's winding."""
    check = prepare(V, F)
    return int(flipped_faces(S, F, orientation=check.orientation).sum())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subdivisions", type=int, default=SUBDIVISIONS,
                    help="icosphere subdivisions (7 = 327,680 faces)")
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs")
    ap.add_argument("--max-ratio", type=float, default=0.5,
                    help="fail (exit 1) when kernel_map / splu exceeds this")
    add_arguments(ap,
                  partial="another --subdivisions than 7, or without the corpus meshes")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Star-shaped kernel map against one sparse LU "
              "factorisation", args, argv=argv)
    if args.subdivisions != SUBDIVISIONS:
        doc.partial(f"icosphere({args.subdivisions}) instead of the target's "
                    f"icosphere({SUBDIVISIONS})")

    V, F = bumpy_sphere(args.subdivisions)
    L = igl.cotmatrix(V, F)
    A = (-L + 1e-8 * sp.identity(L.shape[0], format="csc")).tocsc()
    # interleave the two so that both see the same load on a shared machine
    t_map = t_lu = t_val = np.inf
    for _ in range(args.repeat):
        t, r = best_time(lambda: kernel_map(V, F), 1)
        t_map = min(t_map, t)
        t_lu = min(t_lu, best_time(lambda: spla.splu(A), 1)[0])
        t_val = min(t_val, best_time(lambda: validate_mesh(V, F), 1)[0])
    K = kernel(V, F)
    n_flips = flips(V, F, r.S)
    ratio = t_map / t_lu
    doc.text("## The target mesh", "",
             f"A bumpy star-shaped icosphere({args.subdivisions}) (radii perturbed "
             "by smooth bumps, fixed seed): the whole `kernel_map(V, F)`, "
             "validation included, against one `scipy.sparse.linalg.splu` of its "
             "cotangent Laplacian (`-L + 1e-8 I`), run alternately, best of "
             f"{args.repeat} each.  Target: ratio <= {args.max_ratio}, no flipped "
             "face (recounted here).")
    table = doc.table(
        ["vertices", "faces", "kernel vertices", "bounding planes",
         "relative inradius", "flipped", "max abs(norm - 1)", "kernel_map s",
         "validation alone s", "splu s", "ratio"], "rrrrrrrrrrr")
    table.row(len(V), len(F), len(K.vertices), K.n_planes,
              f"{K.relative_inradius:.4f}", n_flips,
              f"{np.abs(np.linalg.norm(r.S, axis=1) - 1).max():.1e}",
              f"{t_map:.3f}", f"{t_val:.3f}", f"{t_lu:.3f}", f"{ratio:.3f}")

    doc.text("## Star-shaped corpus meshes (no target)", "",
             f"`kernel_map(V, F)`, best of {args.repeat}.")
    table = doc.table(["mesh", "faces", "kernel_map s", "flipped"], "lrrr")
    for name in ["good/bumpy.off", "good/boat.obj"]:
        path = CORPUS / name
        if not path.exists():
            doc.partial(f"{name} not present")
            continue
        Vc, Fc = read_mesh(path)
        t, rc = best_time(lambda: kernel_map(Vc, Fc), args.repeat)
        table.row(name, len(Fc), f"{t:.3f}", flips(Vc, Fc, rc.S))

    if n_flips:
        print(f"FAIL: {n_flips} flipped faces")
        return doc.finish(1, f"target missed: {n_flips} flipped faces")
    if ratio > args.max_ratio:
        print(f"FAIL: ratio {ratio:.3f} > {args.max_ratio}")
        return doc.finish(1, f"target missed: ratio {ratio:.3f} > {args.max_ratio}")
    print("OK")
    return doc.finish(0, f"target met: ratio {ratio:.3f} <= {args.max_ratio}")


if __name__ == "__main__":
    sys.exit(main())
