"""Sweeps and seconds to zero flipped faces of ``relax`` on the good corpus meshes.

``relax`` (centroid projection + Laplacian relaxation with Möbius re-centring)
guarantees nothing; this benchmark measures, on every good corpus mesh, the
first checked sweep with no flipped face and the seconds to get there
(centroid projection included), and the flips that remain after
``--max-sweeps`` when it never gets there.  The goal of issue 4 for speed: on
the 60k-face bunny, zero flips within a few seconds *if it gets there at
all*; on the corpus it does not, and the table says so.

Run::

    /tmp/venv/bin/python benchmarks/bench_relax.py                    # all meshes
    /tmp/venv/bin/python benchmarks/bench_relax.py bumpy.off --weights cotangent
    /tmp/venv/bin/python benchmarks/bench_relax.py --max-sweeps 500
    /tmp/venv/bin/python benchmarks/bench_relax.py --schedule implicit --tau 100

``--schedule`` compares the Jacobi sweeps (one sparse product per sweep),
the implicit (backward-Euler, factor once, one solve per step) schedule and
the multiresolution start (relax every level of the collapse hierarchy,
prolong by one-ring means) in the same run; for the implicit schedule
"sweeps" are solves, and it returns its map with the fewest flips.  The
"fewest flips" column is the smallest count seen at a check (or returned).

Prints a markdown table; exit status 0 (there is no target to miss: the table
is the result).
"""

from __future__ import annotations

import argparse
import itertools
import sys
import time
from pathlib import Path

from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import distortion_summary
from spherical.maps.relax import _relax_checked
from spherical.mesh.validate import validate_mesh

CORPUS = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", help="file names in good/ (default: all)")
    ap.add_argument("--weights", default="uniform",
                    help="uniform, cotangent or mean_value (comma-separated)")
    ap.add_argument("--max-sweeps", type=int, default=2000)
    ap.add_argument("--schedule", default="jacobi,implicit,multires",
                    help="jacobi, implicit or multires (comma-separated; "
                    "default: all three, compared in the same run)")
    ap.add_argument("--tau", type=float, default=1000.0,
                    help="time step of the implicit schedule")
    args = ap.parse_args(argv)
    good = CORPUS / "good"
    paths = ([good / m for m in args.meshes] if args.meshes
             else sorted(good.iterdir(), key=lambda p: p.stat().st_size))
    print("| mesh | faces | schedule | weights | flips first | first zero sweep | "
          "seconds to zero | sweeps run | fewest flips | flips last | seconds | "
          "independent flips |")
    print("|---|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    for p in paths:
        V, F = read_mesh(p)
        for schedule, weights in itertools.product(args.schedule.split(","),
                                                   args.weights.split(",")):
            t0 = time.perf_counter()
            check = validate_mesh(V, F)
            r = _relax_checked(check, weights=weights, max_sweeps=args.max_sweeps,
                               schedule=schedule, tau=args.tau)
            seconds = time.perf_counter() - t0
            s = distortion_summary(check.V, check.F, r.S,
                                   orientation=check.orientation)
            zero = "never" if r.first_zero_sweep is None else str(r.first_zero_sweep)
            tz = ("-" if r.first_zero_seconds is None
                  else f"{r.first_zero_seconds:.2f}")
            sweeps = (f"{r.sweeps} (+{r.coarse_sweeps} coarse)" if r.coarse_sweeps
                      else str(r.sweeps))
            print(f"| {p.name} | {len(F)} | {schedule} | {weights} | {r.flips_first} | "
                  f"{zero} | {tz} | {sweeps} | {min(min(r.history['flips']), r.flips)} | {r.flips} | "
                  f"{seconds:.1f} | {s['flipped']} |", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
