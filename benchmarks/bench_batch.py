"""Benchmark of ``spherical batch``: 1 worker against 2 workers in the same run.

The target (from the issue): 40 meshes of 5k to 30k faces, mapped by
:func:`spherical.cli.batch.batch` with 2 worker processes at least 1.7 times faster
than with 1, on a 2-core machine.  The meshes are star-shaped, smoothly
perturbed UV spheres and icospheres (fixed seeds, written to a temporary
folder), so ``method="auto"`` maps them all with the kernel map.  Each timing is
the wall time of a whole batch, pool start-up included, into a fresh output
folder; with ``--repeat`` the two are run alternately and each keeps its best.

Run::

    python benchmarks/bench_batch.py               # exit 1 if < 1.7
    python benchmarks/bench_batch.py --min-speedup 1.5 --repeat 2

The machine's load average is printed before and after: on a shared machine
the second core is not really free and the speed-up is depressed, so the
figure means something only on an idle machine (load well below 1).  The CPU
time of the workers is printed too: when it is about the same with 2 workers
as with 1, the pool adds no work and only the free cores limit the speed-up.
The tables go to ``docs/benchmarks/bench_batch.md`` (see ``doc_table``);
another ``--count`` than 40 makes the run partial.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from doc_table import Doc, add_arguments, load_average

from spherical.cli.batch import batch
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import write_mesh
from spherical.mesh.uv_sphere import uv_sphere


def perturbed(V, seed):
    """Radial smooth bumps (amplitude <= 0.2): star-shaped with a wide kernel."""
    u = V / np.linalg.norm(V, axis=1, keepdims=True)
    rng = np.random.default_rng(seed)
    r = np.ones(len(u))
    for freq, amp in [(2.0, 0.09), (3.0, 0.06), (4.0, 0.04)]:
        ph = rng.uniform(0, 2 * np.pi, 3)
        r += amp * (np.sin(freq * u[:, 0] + ph[0]) * np.sin(freq * u[:, 1] + ph[1])
                    * np.sin(freq * u[:, 2] + ph[2]))
    return u * r[:, None]


COUNT = 40


def make_meshes(folder, count=COUNT, lo=5000, hi=30000):
    """``count`` meshes with face counts spread evenly over [lo, hi]."""
    sizes = []
    for i, target in enumerate(np.linspace(lo, hi, count)):
        if i % 8 == 0:  # every eighth an icosphere: 5120 or 20480 faces
            V, F = icosphere(4 if target < 15000 else 5)
        else:  # UV sphere with cols = 1.5 rows: 3 rows (rows - 1) faces
            rows = max(4, int(round(np.sqrt(target / 3.0) + 0.5)))
            V, F = uv_sphere(rows, int(round(1.5 * rows)))
        write_mesh(folder / f"mesh{i:02d}.ply", perturbed(V, seed=i), F)
        sizes.append(len(F))
    return sizes


def _autogroup():
    try:
        return Path("/proc/sys/kernel/sched_autogroup_enabled").read_text().strip() == "1"
    except OSError:
        return False


def load():
    return f"load average {load_average()}"


def _children_cpu():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def timed(folder, out, workers):
    t = time.perf_counter()
    c = _children_cpu()
    rows = batch([folder], out, workers=workers, force=True)
    wall = time.perf_counter() - t
    cpu = _children_cpu() - c  # the workers are joined, so they are counted
    failed = [r for r in rows if r["status"] != "ok"]
    if failed:
        raise SystemExit(f"{len(failed)} meshes failed, e.g. {failed[0]['mesh']}: "
                         f"{failed[0]['error']}: {failed[0]['message']}")
    return wall, sum(r["seconds"] for r in rows), cpu


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--count", type=int, default=COUNT,
                    help=f"meshes (default: {COUNT})")
    ap.add_argument("--repeat", type=int, default=1,
                    help="alternate runs, best of N for each (default: 1)")
    ap.add_argument("--min-speedup", type=float, default=1.7,
                    help="exit 1 below this speed-up (default: 1.7)")
    add_arguments(ap,
                  partial="another --count than 40")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "spherical batch: 1 worker against 2", args, argv=argv)
    if args.count != COUNT:
        doc.partial(f"{args.count} meshes instead of {COUNT}")
    try:
        idle = os.getloadavg()[0] < 1.0
    except OSError:
        idle = False

    with tempfile.TemporaryDirectory(prefix="bench_batch_") as tmp:
        tmp = Path(tmp)
        folder = tmp / "meshes"
        folder.mkdir()
        sizes = make_meshes(folder, args.count)
        doc.text(f"`spherical.cli.batch.batch` over {len(sizes)} star-shaped "
                 f"meshes ({min(sizes)} to {max(sizes)} faces, {sum(sizes)} in "
                 "all; smoothly perturbed UV spheres and icospheres, so `auto` "
                 "maps them with the kernel map), with 1 worker and with 2, run "
                 f"alternately {args.repeat} time(s), pool start-up included.  "
                 f"Target: speed-up (best 1-worker wall / best 2-worker wall) >= "
                 f"{args.min_speedup}, which needs two free cores.")
        table = doc.table(["run", "workers", "wall s", "inside parameterize s",
                           "CPU s in the workers", "load average after"],
                          "rrrrrl")
        best = {1: np.inf, 2: np.inf}
        work = {}
        cpu_best = {1: np.inf, 2: np.inf}
        for rep in range(args.repeat):
            for w in (1, 2):
                wall, inside, cpu = timed(folder, tmp / f"out{w}_{rep}", w)
                best[w] = min(best[w], wall)
                cpu_best[w] = min(cpu_best[w], cpu)
                work[w] = inside
                table.row(rep + 1, w, f"{wall:.2f}", f"{inside:.2f}", f"{cpu:.2f}",
                          load_average())
    speedup = best[1] / best[2]
    table = doc.table(["measure", "value"], "lr")
    table.row("1 worker, best wall s", f"{best[1]:.2f}")
    table.row("2 workers, best wall s", f"{best[2]:.2f}")
    table.row(f"speed-up (target >= {args.min_speedup})", f"{speedup:.2f}")
    table.row("per-mesh overhead with 1 worker, ms (wall minus time inside "
              "parameterize, pool start-up included)",
              f"{(best[1] - work[1]) / len(sizes) * 1e3:.0f}")
    table.row("CPU-bound estimate, not a measurement: 2 x CPU(1 worker) / "
              "CPU(2 workers), the speed-up two free cores would give",
              f"{2 * cpu_best[1] / cpu_best[2]:.2f}")
    notes = []
    if not idle:
        notes.append("The machine was not idle at the start (1-minute load "
                     f"average {doc.load_start.split()[0]} >= 1): the second "
                     "worker did not have a free core, so the speed-up is "
                     "depressed and says little about the batch itself.")
    if _autogroup():
        notes.append("The kernel's autogroup scheduler shares the CPUs between "
                     "login sessions, so on a busy shared machine a second worker "
                     "gets no extra CPU time.")
    for note in notes:
        doc.text(note)
    if speedup < args.min_speedup:
        print("FAILED: speed-up below the target", file=sys.stderr)
        return doc.finish(1, f"target missed: speed-up {speedup:.2f} < "
                          f"{args.min_speedup}"
                          + ("" if idle else " (machine not idle)"))
    return doc.finish(0, f"target met: speed-up {speedup:.2f} >= {args.min_speedup}")


if __name__ == "__main__":
    sys.exit(main())
