"""Check both (u, v) layouts on every good corpus mesh and print the table.

    python benchmarks/atlas_corpus.py [--meshes DIR] [--no-progressive] [--no-doc]
        [NAME ...]

For each mesh: :func:`cutting.cut_to_disk` (boundary loops, Euler
characteristic, seam length relative to the edge-length sum), the ``disk``
atlas, and the ``latlong`` atlas of the ``auto`` spherical map (and of the
coarse-to-fine progressive map, whose thin sphere triangles are the hard case
for the lat/long projection).  Every atlas is checked with this script's own
formulas: (u, v) in [0, 1]^2, flipped (u, v) triangles (signed area <= 0), no
face spanning the seam (the chart's boundary does not cross itself, so with no
flipped face the chart covers its image once), welding the cut mesh gives
back the original vertices and faces exactly, and the OBJ written reads back
with the same (u, v) per corner.  Exits 1 if any check fails.  The table goes
to ``docs/benchmarks/atlas_corpus.md`` (see ``doc_table``); named meshes or
``--no-progressive`` make the run partial.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from corpus import CORPUS, good_meshes
from doc_table import Doc, add_arguments

from cutting import (
    boundary_crossings,
    cut_to_disk,
    disk_atlas,
    latlong_atlas,
    read_obj_with_uv,
    weld,
    write_obj_with_uv,
)
from spherical.maps.parameterize import parameterize
from spherical.maps.progressive import progressive_map
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import boundary_edges, edge_loops, unique_edges


def _checks(V, F, at, tmp):
    uv = at.uv
    p, q, r = uv[:, 0], uv[:, 1], uv[:, 2]
    signed = (q[:, 0] - p[:, 0]) * (r[:, 1] - p[:, 1]) - (r[:, 0] - p[:, 0]) * (
        q[:, 1] - p[:, 1])
    du = uv[:, :, 0].max(axis=1) - uv[:, :, 0].min(axis=1)
    # with no flipped face, a chart whose boundary does not cross itself
    # covers its image once: no face wraps across the seam
    tiled = boundary_crossings(at.UV_cut, at.F_cut) == 0
    Vw, Fw = weld(at.V_cut, at.F_cut, at.parent)
    path = Path(tmp) / "atlas.obj"
    write_obj_with_uv(path, V, F, uv)
    V2, F2, uv2 = read_obj_with_uv(path)
    return {
        "flipped": int((signed <= 0).sum()),
        "in01": bool(uv.min() >= 0 and uv.max() <= 1),
        "max_du": float(du.max()),
        "tiled": bool(tiled),
        "weld": bool(np.array_equal(Vw, V) and np.array_equal(Fw, F)),
        "obj": bool(np.array_equal(F2, F) and np.array_equal(uv2, uv)),
        "conformal": float(at.report["distortion"]["conformal"]),
        "seconds": float(at.report["seconds"]),
        "how": at.report.get("untangle", at.report.get("method", "")),
    }


def _ok(c):
    return c["flipped"] == 0 and c["in01"] and c["weld"] and c["obj"] and c["tiled"]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*",
                    help="names (or parts of names) of meshes (default: all)")
    ap.add_argument("--meshes", default=str(CORPUS / "good"))
    ap.add_argument("--no-progressive", action="store_true",
                    help="skip the latlong atlas of the progressive map")
    add_arguments(ap,
                  partial="named meshes or --no-progressive")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "(u, v) atlases on the corpus: disk and latlong", args,
              argv=argv)
    paths, note = good_meshes(args.names, folder=args.meshes)
    if note:
        doc.partial(note)
    if args.no_progressive:
        doc.partial("no latlong atlas of the progressive map (--no-progressive)")
    doc.text("For each mesh: `cut_to_disk` (boundary loops, Euler characteristic, "
             "seam length relative to the edge-length sum), the `disk` atlas, "
             "and the `latlong` atlas of the `auto` map (and of the progressive "
             "map).  Checked here: flipped (u, v) triangles, (u, v) in [0, 1]^2, "
             "the largest u extent of a face, no face spanning the seam, an exact "
             "weld back to the input and an exact OBJ round trip; conformal is "
             "the atlas's own distortion report; seconds: the atlas and these "
             "checks; \"how\": the latlong atlas's untangling or the disk "
             "atlas's method.")
    table = doc.table(["mesh", "cut: loops, euler, seam", "atlas", "flipped",
                       "in [0,1]", "max du", "no seam-spanning face", "weld", "OBJ",
                       "conformal", "seconds", "how"], "lllrlrlllrrl")
    failed = []
    with tempfile.TemporaryDirectory() as tmp:
        for path in paths:
            V, F = read_mesh(path)
            cm = cut_to_disk(V, F)
            loops = edge_loops(boundary_edges(cm.F), len(cm.V))
            euler = len(np.unique(cm.F)) - len(unique_edges(cm.F)[0]) + len(cm.F)
            cut_txt = (f"{len(loops)}, {euler}, "
                       f"{cm.info['relative_seam_length']:.4f}")
            if len(loops) != 1 or euler != 1:
                failed.append(f"{path.name} cut")
            atlases = [("disk", lambda: disk_atlas(V, F))]
            res = parameterize(path)
            atlases.append((f"latlong ({res.method} map)",
                            lambda S=res.S: latlong_atlas(V, F, S)))
            if not args.no_progressive and res.method != "progressive":
                atlases.append(("latlong (progressive map)",
                                lambda: latlong_atlas(V, F, progressive_map(V, F).S)))
            for tag, make in atlases:
                t0 = time.perf_counter()
                c = _checks(V, F, make(), tmp)
                ok = _ok(c)
                if not ok:
                    failed.append(f"{path.name} {tag}")
                table.row(path.name, cut_txt, tag, c["flipped"], c["in01"],
                          f"{c['max_du']:.3f}", c["tiled"], c["weld"], c["obj"],
                          f"{c['conformal']:.3f}",
                          f"{time.perf_counter() - t0:.2f}",
                          f"{c['how']}{'' if ok else ' FAILED'}")
    if failed:
        return doc.finish(1, f"{len(failed)} checks failed: " + ", ".join(failed))
    return doc.finish(0, f"every check passed on {len(table.rows)} atlases of "
                      f"{len(paths)} meshes")


if __name__ == "__main__":
    sys.exit(main())
