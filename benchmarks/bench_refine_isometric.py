"""The two flip-safe refinements side by side on the good corpus meshes.

For each mesh: its ``auto`` map, that map refined towards equal area
(:func:`spherical.maps.refine_area.refine_area`) and towards an isometry
(:func:`spherical.maps.refine_isometric.refine_isometric`), each with its
defaults.  Every map is measured with
:func:`spherical.sphere.metrics.distortion_summary`: flipped and collapsed faces,
area-weighted mean conformal distortion, mean |log area ratio| and the
largest area ratio; the refinements' seconds are their own (the map's not
included).  Prints a markdown table (and writes it with ``--out``).

Run::

    /tmp/venv/bin/python benchmarks/bench_refine_isometric.py            # all good meshes
    /tmp/venv/bin/python benchmarks/bench_refine_isometric.py bunny_closed.obj spot.obj

Exit status 1 when a refined map has a flipped or collapsed face.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import spherical
from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import distortion_summary
from spherical.maps.refine_area import _refine_area_checked
from spherical.maps.refine_isometric import _refine_isometric_checked
from spherical.mesh.validate import validate_mesh

CORPUS = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes"


def _cell(check, S, seconds=None):
    s = distortion_summary(check.V, check.F, S, orientation=check.orientation)
    text = (f"{s['flipped']}/{s['collapsed']}, {s['conformal']['mean']:.3f}, "
            f"{s['mean_abs_log_area_ratio']:.3f}, {s['max_area_ratio']:.3g}")
    if seconds is not None:
        text += f", {seconds:.1f} s"
    return text, s["flipped"] == 0 and s["collapsed"] == 0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", default=str(CORPUS))
    ap.add_argument("--out", default=None, help="also write the table as markdown")
    ap.add_argument("names", nargs="*", help="mesh file names (default: all good ones)")
    args = ap.parse_args(argv)
    good = Path(args.corpus) / "good"
    paths = sorted(p for p in good.iterdir() if p.suffix.lower() in spherical.mesh.io.MESH_SUFFIXES)
    if args.names:
        paths = [p for p in paths if p.name in args.names]
    if not paths:
        print(f"no meshes in {good}", file=sys.stderr)
        return 2
    rows = ["| mesh | faces | auto map | area refined | isometric refined | isometric steps |",
            "|---|---:|---|---|---|---|",
            "| | | flipped/collapsed, conformal, mean abs log area, max area ratio | "
            "same, seconds | same, seconds | |"]
    ok = True
    for path in paths:
        V, F = read_mesh(path)
        check = validate_mesh(V, F)
        m = spherical.parameterize((V, F))
        start, _ = _cell(check, m.S)
        t = time.perf_counter()
        ra = _refine_area_checked(check, m.S)
        area, ok_a = _cell(check, ra.S, time.perf_counter() - t)
        t = time.perf_counter()
        ri = _refine_isometric_checked(check, m.S)
        iso, ok_i = _cell(check, ri.S, time.perf_counter() - t)
        ok &= ok_a and ok_i
        steps = f"{ri.iterations} ({ri.stopped}{', areas first' if ri.area_first else ''})"
        line = (f"| {path.name} | {len(F)} | {m.method}: {start} | {area} | {iso} | "
                f"{steps} |")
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
