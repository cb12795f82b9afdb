"""Benchmark of the flip-safe area refinement on the good corpus meshes.

The target (from issue 4): starting from a bijective map, ``refine_area``
brings the area-weighted mean |log area ratio| (``distortion_summary``'s
``mean_abs_log_area_ratio``) to at most half of the starting map's, with zero
flipped faces, in at most 30 times the starting map's own time, both measured
in the same run.  For scale: the spherical density-equalizing map (Lyu, Lui
and Choi, SIAM J. Imaging Sci. 2024), run from its authors' Octave code on
this kind of machine, took 626 s on a 28k-vertex bunny and stopped
unconverged with a flipped face and mean |log area ratio| 0.65.

The starting map of each mesh is the first of ``--start`` (default
``tutte,progressive``) that is bijective with no collapsed face; the kernel
map is tried first on star-shaped meshes when ``kernel`` is in the list.
``tutte`` itself falls back to the progressive map when its float64 map has
collapsed faces (on meshes with long, thin, curled protrusions): that row
says ``tutte->progressive`` and counts both times.  The default run then adds
the meshes of ``--progressive`` (by default the two corpus meshes with the
thinnest long limbs) from the progressive map alone, timed on its own: the
sliver-ridden maps that the area refinement used to stall on.  The machine
is shared, so only the ratio of the two times is judged.

Run::

    python benchmarks/bench_refine_area.py            # all good meshes
    python benchmarks/bench_refine_area.py bumpy.off spot.obj
    python benchmarks/bench_refine_area.py --start kernel,tutte
    python benchmarks/bench_refine_area.py --start progressive horse.ply

Exit status 1 when a mesh misses a target (ratio > 0.5, a flip, or time
ratio > 30).  The table goes to ``docs/benchmarks/bench_refine_area.md`` (see
``doc_table``); named meshes or an empty ``--progressive`` make the run
partial.
"""

from __future__ import annotations

import argparse
import sys
import time

from corpus import CORPUS, good_meshes
from doc_table import Doc, add_arguments

from spherical.maps.kernel import kernel_map
from spherical.maps.progressive import progressive_map
from spherical.maps.refine_area import refine_area
from spherical.maps.tutte import tutte_map
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import prepare
from spherical.sphere.metrics import distortion_summary

STARTS = {"kernel": kernel_map, "tutte": tutte_map, "progressive": progressive_map}


def _start_map(check, name):
    """The starting map and the name of the method that made it (``a->b``
    when method ``a`` gave way to ``b``)."""
    if name not in STARTS:
        raise SystemExit(f"unknown start method {name!r} (one of {', '.join(STARTS)})")
    r = STARTS[name](check)
    return r.S, (name if r.method == name else f"{name}->{r.method}")


def run(path, starts, iters):
    V, F = read_mesh(path)
    for start in starts:
        t0 = time.perf_counter()
        try:
            check = prepare(V, F)
            S0, label = _start_map(check, start)
        except Exception as exc:  # noqa: BLE001 - report and try the next start
            print(f"  {path.name}: {start} failed ({type(exc).__name__}); next start",
                  file=sys.stderr)
            continue
        t_start = time.perf_counter() - t0
        s0 = distortion_summary(check, S=S0)
        if s0["flipped"] or s0["collapsed"]:
            print(f"  {path.name}: {start} map has {s0['flipped']} flipped and "
                  f"{s0['collapsed']} collapsed faces; next start", file=sys.stderr)
            continue
        t0 = time.perf_counter()
        r = refine_area(check, S=S0, iters=iters)
        t_ref = time.perf_counter() - t0
        s1 = distortion_summary(check, S=r.S)
        # first step whose all-face mean |log area ratio| is at most half the
        # start's (the history counts every face; the metric leaves out
        # collapsed ones, which the starts used here do not have)
        d = r.details
        h = d.history["mean_abs_log_area_ratio"]
        half = next((i for i, x in enumerate(h) if x <= 0.5 * h[0]), None)
        t_half = None if half is None else d.history["seconds"][half]
        return dict(mesh=path.name, faces=len(F), start=label, t_start=t_start,
                    before=s0["mean_abs_log_area_ratio"],
                    after=s1["mean_abs_log_area_ratio"], t_refine=t_ref,
                    flipped=s1["flipped"], collapsed=s1["collapsed"],
                    iters=d.iterations,
                    stopped=d.stopped, half=half, t_half=t_half)
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*",
                    help="names (or parts of names) of good meshes (default: all)")
    ap.add_argument("--start", default="tutte,progressive",
                    help="comma-separated start methods, first usable wins")
    ap.add_argument("--iters", type=int, default=40)
    ap.add_argument("--progressive", default="horse.ply,scorpion.obj",
                    help="comma-separated meshes that the default run (no mesh "
                         "named) also refines from the progressive map ('' for none)")
    add_arguments(ap,
                  partial="named meshes or an empty --progressive")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Flip-safe area refinement (refine_area) from a bijective "
              "start", args, argv=argv)
    starts = args.start.split(",")
    paths, note = good_meshes(args.meshes, order="size")
    extra = [] if note else [m for m in args.progressive.split(",") if m]
    runs = [(p, starts) for p in paths]
    runs += [(CORPUS / "good" / m, ["progressive"]) for m in extra]
    if note:
        doc.partial(note)
    elif not extra:
        doc.partial("no refinement from the progressive map (--progressive '')")
    last = (f" (the last {len(extra)} rows: from the progressive map)" if extra
            else "")
    doc.text(f"`refine_area(check, S=S0, iters={args.iters})` from the first "
             f"bijective map of {', '.join(starts)}{last}.  Targets per mesh: "
             "mean abs log area ratio "
             "(`distortion_summary`) at most half the start's (\"ratio\" <= 0.5), "
             "no flipped or collapsed face, refinement time at most 30 times "
             "the start map's (\"time ratio\"; the start's time includes "
             "validation).  \"steps to half\": the first step with half the "
             "start's all-face mean abs log area ratio, and its time ratio.")
    table = doc.table(
        ["mesh", "faces", "start", "start s", "start mean abs log area",
         "refined", "ratio", "refine s", "time ratio", "iterations", "flipped",
         "steps to half", "time ratio to half", "targets"], "lrlrrrrrrlrrrl")
    failed = []
    for p, starts in runs:
        row = run(p, starts, args.iters)
        if row is None:
            table.row(p.name, "", "no usable start", *[""] * 10, "MISSED")
            failed.append(p.name)
            continue
        ratio = row["after"] / row["before"]
        tratio = row["t_refine"] / row["t_start"]
        half = "never" if row["half"] is None else str(row["half"])
        thalf = ("-" if row["t_half"] is None
                 else f"{row['t_half'] / row['t_start']:.1f}")
        missed = [what for what, bad in (
            ("ratio > 0.5", ratio > 0.5),
            ("flipped or collapsed faces", row["flipped"] or row["collapsed"]),
            ("time ratio > 30", tratio > 30)) if bad]
        if missed:
            failed.append(f"{row['mesh']} from {row['start']} ({', '.join(missed)})")
        table.row(row["mesh"], row["faces"], row["start"], f"{row['t_start']:.2f}",
                  f"{row['before']:.3f}", f"{row['after']:.4f}", f"{ratio:.3f}",
                  f"{row['t_refine']:.2f}", f"{tratio:.1f}",
                  f"{row['iters']} ({row['stopped']})",
                  row["flipped"], half, thalf,
                  "MISSED: " + ", ".join(missed) if missed else "met")
    if failed:
        return doc.finish(1, f"target missed on {len(failed)} of {len(runs)}: "
                          + ", ".join(failed))
    return doc.finish(0, f"target met on all {len(runs)} runs")


if __name__ == "__main__":
    sys.exit(main())
