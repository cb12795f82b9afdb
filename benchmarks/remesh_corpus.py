"""Remesh every good corpus mesh by each scheme and print the quality table.

    python benchmarks/remesh_corpus.py [--meshes DIR] [--refine area|isometric]
        [--level 5] [--n 10000] [--no-doc] [NAME ...]

For each mesh: its spherical map (``auto``, through
:func:`remesh.remeshing_map` as ``spherical remesh`` does), then ``--grid icosphere:5``,
``--delaunay 10000`` with Fibonacci samples and with area samples; the table
gives closedness, genus, faces whose normal opposes the original surface, and
the symmetric Hausdorff and mean distances relative to the bounding-box
diagonal.  Exits non-zero if any result is not a closed genus-0 mesh.  The
table goes to ``docs/benchmarks/remesh_corpus.md`` (see ``doc_table``); named
meshes make the run partial, and a run with ``--refine`` is recorded as such
in the file's command.
"""

from __future__ import annotations

import argparse
import sys
import time

from corpus import CORPUS, good_meshes
from doc_table import Doc, add_arguments

from remesh import delaunay_remesh, grid_remesh, remeshing_map
from spherical.mesh.io import read_mesh


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--meshes", default=str(CORPUS / "good"))
    ap.add_argument("--level", type=int, default=5)
    ap.add_argument("--n", type=int, default=10000)
    ap.add_argument("--refine", choices=("area", "isometric"), default=None,
                    help="remesh through the refined map (as `spherical remesh "
                    "--refine` does)")
    ap.add_argument("names", nargs="*",
                    help="names (or parts of names) of meshes (default: all)")
    add_arguments(ap,
                  partial="named meshes")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Pull-back remeshing on the corpus", args, argv=argv)
    paths, note = good_meshes(args.names, folder=args.meshes)
    if note:
        doc.partial(note)
    how = f"refined by `{args.refine}`" if args.refine else "not refined"
    doc.text("Each mesh's map from `remesh.remeshing_map` (what `spherical remesh` "
             f"uses; {how}), then `grid_remesh(level={args.level})`, "
             f"`delaunay_remesh({args.n})` with Fibonacci samples and with area "
             "samples, each with default options (points added where the remesh "
             "would be more than 0.5% of the diagonal from the surface, so "
             "\"vertices\" can exceed the grid's or the samples').  "
             "\"normal flips\": pulled-back faces whose normal opposes "
             "the original surface, left after the default repair; Hausdorff "
             "(symmetric) and mean distance relative to the bounding-box "
             "diagonal; min angle in degrees.  Target: every result closed, "
             "manifold, genus 0.")
    table = doc.table(["mesh", "map", "map s", "mean abs log area", "scheme",
                       "vertices", "closed, genus", "normal flips", "Hausdorff",
                       "mean dist", "min angle"], "llrrlrlrrrr")
    bad = []
    for path in paths:
        V, F = read_mesh(path)
        t = time.perf_counter()
        m = remeshing_map((V, F), refine=args.refine)
        tm = time.perf_counter() - t
        la = m.report()["distortion"]["mean_abs_log_area_ratio"]
        check = m.mesh
        schemes = [
            (f"icosphere:{args.level}",
             lambda: grid_remesh(check, None, m.S, level=args.level)),
            (f"delaunay {args.n} fibonacci",
             lambda: delaunay_remesh(check, None, m.S, args.n)),
            (f"delaunay {args.n} area",
             lambda: delaunay_remesh(check, None, m.S, args.n, sampling="area")),
        ]
        for name, run in schemes:
            q = run().report
            good = q["closed"] and q["genus"] == 0 and q["manifold"]
            if not good:
                bad.append(f"{path.name} {name}")
            table.row(path.name, m.method, f"{tm:.1f}", f"{la:.2f}", name,
                      q["vertices"], f"{'yes' if q['closed'] else 'NO'}, {q['genus']}",
                      q["normal_flips"], f"{q['hausdorff']:.4f}",
                      f"{q['mean_distance']:.5f}", f"{q['min_angle']:.1f}")
    if bad:
        return doc.finish(1, "target missed: not a closed genus-0 manifold: "
                          + ", ".join(bad))
    return doc.finish(0, f"target met: all {len(table.rows)} remeshes closed, "
                      "manifold, genus 0")


if __name__ == "__main__":
    sys.exit(main())
