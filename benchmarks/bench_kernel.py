"""Benchmark of the star-shaped kernel map against one sparse LU factorisation.

The target (from the issue): on a ~300k-face star-shaped mesh the whole
``kernel_map`` (validation included) takes at most half the time of one
``scipy.sparse.linalg.splu`` factorisation of the mesh's cotangent Laplacian
(``-L + 1e-8 I`` in CSC form, ``L = igl.cotmatrix(V, F)``), both measured in
the same run.  The machine is shared, so the two are run alternately
``--repeat`` times, each timing is the best of its runs, and only the ratio
is judged.

Run::

    /tmp/venv/bin/python benchmarks/bench_kernel.py            # exit 1 if ratio > 0.5
    /tmp/venv/bin/python benchmarks/bench_kernel.py --max-ratio 0.7 --repeat 5

It also times ``kernel_map`` on the star-shaped corpus meshes good/bumpy.off
and good/boat.obj when they are present (no target there).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import igl
import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
import trimesh

from spherical.mesh.io import read_mesh
from spherical.maps.kernel import kernel, kernel_map
from spherical.mesh.validate import validate_mesh

CORPUS = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes"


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
    check = validate_mesh(V, F)
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    return int(np.sum(det * check.orientation <= 0))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--subdivisions", type=int, default=7,
                    help="icosphere subdivisions (7 = 327,680 faces)")
    ap.add_argument("--repeat", type=int, default=3, help="best of N runs")
    ap.add_argument("--max-ratio", type=float, default=0.5,
                    help="fail (exit 1) when kernel_map / splu exceeds this")
    args = ap.parse_args(argv)

    V, F = bumpy_sphere(args.subdivisions)
    print(f"bumpy icosphere: {len(V)} vertices, {len(F)} faces")

    L = igl.cotmatrix(V, F)
    A = (-L + 1e-8 * sp.identity(L.shape[0], format="csc")).tocsc()
    # interleave the two so that both see the same load on a shared machine
    t_map = t_lu = t_val = np.inf
    for _ in range(args.repeat):
        t, S = best_time(lambda: kernel_map(V, F), 1)
        t_map = min(t_map, t)
        t_lu = min(t_lu, best_time(lambda: spla.splu(A), 1)[0])
        t_val = min(t_val, best_time(lambda: validate_mesh(V, F), 1)[0])
    K = kernel(V, F)
    print(f"  kernel: {len(K.vertices)} vertices, {K.n_planes} bounding planes, "
          f"relative inradius {K.relative_inradius:.4f}")
    n_flips = flips(V, F, S)
    print(f"  flipped faces: {n_flips}, "
          f"max | |S| - 1 |: {np.abs(np.linalg.norm(S, axis=1) - 1).max():.1e}")

    ratio = t_map / t_lu
    print(f"  kernel_map (with validation): {t_map:.3f} s "
          f"(validation alone {t_val:.3f} s)")
    print(f"  splu of -L + 1e-8 I:          {t_lu:.3f} s")
    print(f"  ratio kernel_map / splu:      {ratio:.3f} (target <= {args.max_ratio})")

    for name in ["good/bumpy.off", "good/boat.obj"]:
        path = CORPUS / name
        if not path.exists():
            print(f"{name}: not present, skipped")
            continue
        Vc, Fc = read_mesh(path)
        t, Sc = best_time(lambda: kernel_map(Vc, Fc), args.repeat)
        print(f"{name}: {len(Fc)} faces, kernel_map {t:.3f} s, "
              f"flipped faces {flips(Vc, Fc, Sc)}")

    if n_flips:
        print(f"FAIL: {n_flips} flipped faces")
        return 1
    if ratio > args.max_ratio:
        print(f"FAIL: ratio {ratio:.3f} > {args.max_ratio}")
        return 1
    print("OK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
