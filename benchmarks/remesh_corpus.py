"""Remesh every good corpus mesh by each scheme and print the quality table.

    python benchmarks/remesh_corpus.py [--meshes DIR] [--out table.md]
        [--refine area] [NAME ...]

For each mesh: its spherical map (``auto``, through
:func:`remesh.remeshing_map` as ``spherical remesh`` does), then ``--grid icosphere:5``,
``--delaunay 10000`` with Fibonacci samples and with area samples; the table
gives closedness, genus, faces whose normal opposes the original surface, and
the symmetric Hausdorff and mean distances relative to the bounding-box
diagonal.  Exits non-zero if any result is not a closed genus-0 mesh.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import spherical
from remesh import delaunay_remesh, grid_remesh, remeshing_map
from spherical.mesh.io import read_mesh

HERE = Path(__file__).resolve().parent
DEFAULT = HERE.parent.parent / "shared" / "meshes" / "good"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default=str(DEFAULT))
    ap.add_argument("--out", default=None, help="also write the table as markdown")
    ap.add_argument("--level", type=int, default=5)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--refine", choices=("area",), default=None,
                    help="remesh through the area-refined map (equal-area sampling)")
    ap.add_argument("names", nargs="*", help="mesh file names (default: all)")
    args = ap.parse_args(argv)
    paths = sorted(p for p in Path(args.meshes).iterdir()
                   if p.suffix.lower() in spherical.mesh.io.MESH_SUFFIXES)
    if args.names:
        paths = [p for p in paths if p.name in args.names]
    if not paths:
        print(f"no meshes in {args.meshes}", file=sys.stderr)
        return 2
    rows = ["| mesh | map | map s | mean abs log area | scheme | vertices | closed, genus | "
            "normal flips | Hausdorff | mean dist | min angle |",
            "|---|---|---:|---:|---|---:|---|---:|---:|---:|---:|"]
    ok = True
    for path in paths:
        V, F = read_mesh(path)
        t = time.perf_counter()
        # the map `spherical remesh` uses (remesh.remeshing_map), unless refined
        m = (remeshing_map((V, F)) if args.refine is None
             else spherical.parameterize((V, F), refine=args.refine))
        tm = time.perf_counter() - t
        la = m.report["distortion"]["mean_abs_log_area_ratio"]
        schemes = [
            (f"icosphere:{args.level}",
             lambda: grid_remesh(m.V, m.F, m.S, level=args.level)),
            (f"delaunay {args.n} fibonacci",
             lambda: delaunay_remesh(m.V, m.F, m.S, args.n)),
            (f"delaunay {args.n} area",
             lambda: delaunay_remesh(m.V, m.F, m.S, args.n, sampling="area")),
        ]
        for name, run in schemes:
            q = run().report
            good = q["closed"] and q["genus"] == 0 and q["manifold"]
            ok &= good
            line = (f"| {path.name} | {m.method} | {tm:.1f} | {la:.2f} | {name} | "
                    f"{q['vertices']} | {'yes' if q['closed'] else 'NO'}, "
                    f"{q['genus']} | {q['normal_flips']} | {q['hausdorff']:.4f} | "
                    f"{q['mean_distance']:.5f} | {q['min_angle']:.1f} |")
            rows.append(line)
            print(line, flush=True)
    table = "\n".join(rows)
    if args.out:
        Path(args.out).write_text(table + "\n")
    print()
    print(table)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
