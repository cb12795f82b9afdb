"""The two flip-safe refinements side by side on the good corpus meshes.

For each mesh: its ``auto`` map, that map refined towards equal area
(:func:`spherical.maps.refine_area.refine_area`) and towards an isometry
(:func:`spherical.maps.refine_isometric.refine_isometric`), each with its
defaults.  Every map is measured with
:func:`spherical.sphere.metrics.distortion_summary`: flipped and collapsed faces,
area-weighted mean conformal distortion, mean |log area ratio| and the
largest area ratio; the refinements' seconds are their own (the map's not
included).  Prints a markdown table and writes it to
``docs/benchmarks/bench_refine_isometric.md`` (see ``doc_table``; named meshes
make the run partial).

Run::

    python benchmarks/bench_refine_isometric.py            # all good meshes
    python benchmarks/bench_refine_isometric.py bunny_closed.obj spot.obj

Exit status 1 when a refined map has a flipped or collapsed face.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from corpus import CORPUS, good_meshes
from doc_table import Doc, add_arguments

from spherical.maps.parameterize import parameterize
from spherical.maps.refine_area import refine_area
from spherical.maps.refine_isometric import refine_isometric
from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import distortion_summary


def _cell(check, S, seconds=None):
    s = distortion_summary(check, S=S)
    text = (f"{s['flipped']}/{s['collapsed']}, {s['conformal']['mean']:.3f}, "
            f"{s['mean_abs_log_area_ratio']:.3f}, {s['max_area_ratio']:.3g}")
    if seconds is not None:
        text += f", {seconds:.1f} s"
    return text, s["flipped"] == 0 and s["collapsed"] == 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default=str(CORPUS))
    ap.add_argument("names", nargs="*",
                    help="names (or parts of names) of good meshes (default: all)")
    add_arguments(ap,
                  partial="named meshes")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "The two flip-safe refinements side by side", args,
              argv=argv)
    paths, note = good_meshes(args.names, folder=Path(args.corpus) / "good")
    if note:
        doc.partial(note)
    doc.text("Each mesh's `auto` map (`parameterize`), then `refine_area(result)` "
             "and `refine_isometric(result)` with their defaults.  Each cell: "
             "flipped/collapsed faces, conformal distortion (area-weighted mean), "
             "mean abs log area ratio, max area ratio (`distortion_summary`), "
             "and the refinement's own seconds.  Target: no flipped or collapsed "
             "face after either refinement.")
    table = doc.table(["mesh", "faces", "auto map", "area refined",
                       "isometric refined", "isometric steps"], "lrllll")
    bad = []
    for path in paths:
        V, F = read_mesh(path)
        m = parameterize((V, F))
        check = m.mesh
        start, _ = _cell(check, m.S)
        t = time.perf_counter()
        ra = refine_area(m)
        area, ok_a = _cell(check, ra.S, time.perf_counter() - t)
        t = time.perf_counter()
        ri = refine_isometric(m)
        iso, ok_i = _cell(check, ri.S, time.perf_counter() - t)
        if not (ok_a and ok_i):
            bad.append(path.name)
        d = ri.details
        steps = f"{d.iterations} ({d.stopped}{', areas first' if d.area_first else ''})"
        table.row(path.name, len(F), f"{m.method}: {start}", area, iso, steps)
    if bad:
        return doc.finish(1, "target missed: a refined map has flipped or "
                          "collapsed faces on " + ", ".join(bad))
    return doc.finish(0, f"target met: both refined maps bijective on all "
                      f"{len(paths)} meshes")


if __name__ == "__main__":
    sys.exit(main())
