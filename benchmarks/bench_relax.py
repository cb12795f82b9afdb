"""Sweeps and seconds to zero flipped faces of ``relax`` on the good corpus meshes.

``relax`` (centroid projection + Laplacian relaxation with Möbius re-centring)
guarantees nothing; this benchmark measures, on every good corpus mesh, the
first checked sweep with no flipped face and the seconds to get there
(centroid projection included), and the flips that remain after
``--max-sweeps`` when it never gets there.  The goal of issue 4 for speed: on
a 60k-face mesh with a few thin protrusions, zero flips within a few seconds
*if it gets there at all*; on the corpus it does not, and the table says so.

Run::

    python benchmarks/bench_relax.py                    # all meshes
    python benchmarks/bench_relax.py bumpy.off --weights cotangent
    python benchmarks/bench_relax.py --max-sweeps 500
    python benchmarks/bench_relax.py --schedule implicit --tau 100

``--schedule`` compares the Jacobi sweeps (one sparse product per sweep),
the implicit (backward-Euler, factor once, one solve per step) schedule and
the multiresolution start (relax every level of the collapse hierarchy,
prolong by one-ring means) in the same run; for the implicit schedule
"sweeps" are solves, and it returns its map with the fewest flips.  The
"fewest flips" column is the smallest count seen at a check (or returned).

Prints a markdown table and writes it to ``docs/benchmarks/bench_relax.md``
(see ``doc_table``; named meshes or fewer schedules than the default make the
run partial); exit status 0 (there is no target to miss: the table is the
result).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time

from corpus import good_meshes
from doc_table import Doc, add_arguments

from spherical.maps.relax import SCHEDULES, relax_map
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import prepare
from spherical.sphere.metrics import distortion_summary

COLUMNS = ["mesh", "faces", "schedule", "weights", "flips first", "first zero sweep",
           "seconds to zero", "sweeps run", "fewest flips", "flips last", "seconds",
           "independent flips"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*",
                    help="names (or parts of names) of good meshes (default: all)")
    ap.add_argument("--weights", default="uniform",
                    help="uniform, cotangent or mean_value (comma-separated)")
    ap.add_argument("--max-sweeps", type=int, default=2000)
    ap.add_argument("--schedule", default="jacobi,implicit,multires",
                    help="jacobi, implicit or multires (comma-separated; "
                    "default: all three, compared in the same run)")
    ap.add_argument("--tau", type=float, default=1000.0,
                    help="time step of the implicit schedule")
    add_arguments(ap,
                  partial="named meshes or fewer schedules than the default three")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Laplacian relaxation (relax_map): sweeps to zero "
              "flipped faces", args, argv=argv)
    paths, note = good_meshes(args.meshes, order="size")
    if note:
        doc.partial(note)
    schedules = args.schedule.split(",")
    left_out = [s for s in SCHEDULES if s not in schedules]
    if left_out:
        doc.partial(f"schedules {', '.join(left_out)} not run")
    doc.text(f"`relax_map` on the good corpus meshes, at most {args.max_sweeps} "
             f"sweeps, implicit time step {args.tau:g}.  \"flips first\": after "
             "the start (centroid projection, or the coarse-to-fine start of "
             "`multires`); \"fewest flips\": the smallest count seen at a check "
             "or returned; \"independent flips\": recounted here by "
             "`distortion_summary`; seconds include validation and the start.")
    table = doc.table(COLUMNS, "lrllrrrrrrrr")
    never = 0
    for p in paths:
        V, F = read_mesh(p)
        for schedule, weights in itertools.product(schedules,
                                                   args.weights.split(",")):
            t0 = time.perf_counter()
            check = prepare(V, F)
            r = relax_map(check, weights=weights, max_sweeps=args.max_sweeps,
                          schedule=schedule, tau=args.tau)
            seconds = time.perf_counter() - t0
            d = r.details
            s = distortion_summary(check, S=r.S)
            never += d.first_zero_sweep is None
            zero = "never" if d.first_zero_sweep is None else str(d.first_zero_sweep)
            tz = ("-" if d.first_zero_seconds is None
                  else f"{d.first_zero_seconds:.2f}")
            sweeps = (f"{d.sweeps} (+{d.coarse_sweeps} coarse)" if d.coarse_sweeps
                      else str(d.sweeps))
            fewest = min(min(d.history.get("flips", [r.flipped])), r.flipped)
            table.row(p.name, len(F), schedule, weights, d.flips_first, zero, tz,
                      sweeps, fewest, r.flipped, f"{seconds:.1f}", s["flipped"])
    return doc.finish(0, f"no target; {never} of {len(table.rows)} runs never "
                      "reached zero flipped faces")


if __name__ == "__main__":
    sys.exit(main())
