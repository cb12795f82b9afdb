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
collapsed faces (the scorpion): that row says ``tutte->progressive`` and
counts both times.  The default run then adds the meshes of
``--progressive`` (horse, scorpion) from the progressive map alone, timed on
its own: the sliver-ridden maps that the area refinement used to stall on.
The machine is shared, so only the ratio of the two times is judged.

Run::

    /tmp/venv/bin/python benchmarks/bench_refine_area.py            # all good meshes
    /tmp/venv/bin/python benchmarks/bench_refine_area.py bumpy.off spot.obj
    /tmp/venv/bin/python benchmarks/bench_refine_area.py --start kernel,tutte
    /tmp/venv/bin/python benchmarks/bench_refine_area.py --start progressive horse.ply

Exit status 1 when a mesh misses a target (ratio > 0.5, a flip, or time
ratio > 30).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from spherical.mesh.io import read_mesh
from spherical.sphere.metrics import distortion_summary
from spherical.maps.refine_area import _refine_area_checked
from spherical.mesh.validate import validate_mesh

CORPUS = Path(__file__).resolve().parent.parent.parent / "shared" / "meshes"


def _start_map(check, name):
    """The starting map and the name of the method that made it."""
    if name == "kernel":
        from spherical.maps.kernel import _kernel_map_checked

        return _kernel_map_checked(check)[0], name
    if name == "tutte":
        from spherical.maps.tutte import _tutte_map_checked

        r = _tutte_map_checked(check)
        return r.S, ("tutte" if getattr(r, "method", "tutte") == "tutte"
                     else f"tutte->{r.method}")
    if name == "progressive":
        from spherical.maps.progressive import _progressive_map_checked

        return _progressive_map_checked(check), name
    raise SystemExit(f"unknown start method {name!r}")


def run(path, starts, iters):
    V, F = read_mesh(path)
    for start in starts:
        t0 = time.perf_counter()
        try:
            check = validate_mesh(V, F)
            S0, label = _start_map(check, start)
        except Exception as exc:  # noqa: BLE001 - report and try the next start
            print(f"  {path.name}: {start} failed ({type(exc).__name__}); next start",
                  file=sys.stderr)
            continue
        t_start = time.perf_counter() - t0
        s0 = distortion_summary(check.V, check.F, S0, orientation=check.orientation)
        if s0["flipped"] or s0["collapsed"]:
            print(f"  {path.name}: {start} map has {s0['flipped']} flipped and "
                  f"{s0['collapsed']} collapsed faces; next start", file=sys.stderr)
            continue
        t0 = time.perf_counter()
        r = _refine_area_checked(check, S0, iters=iters)
        t_ref = time.perf_counter() - t0
        s1 = distortion_summary(check.V, check.F, r.S, orientation=check.orientation)
        # first step whose all-face mean |log area ratio| is at most half the
        # start's (the history counts every face; the metric leaves out
        # collapsed ones, which the starts used here do not have)
        h = r.history["mean_abs_log_area_ratio"]
        half = next((i for i, x in enumerate(h) if x <= 0.5 * h[0]), None)
        t_half = None if half is None else r.history["seconds"][half]
        return dict(mesh=path.name, faces=len(F), start=label, t_start=t_start,
                    before=s0["mean_abs_log_area_ratio"],
                    after=s1["mean_abs_log_area_ratio"], t_refine=t_ref,
                    flips=s1["flipped"], collapsed=s1["collapsed"], iters=r.iterations,
                    stopped=r.stopped, half=half, t_half=t_half)
    return None


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*", help="file names in good/ (default: all)")
    ap.add_argument("--start", default="tutte,progressive",
                    help="comma-separated start methods, first usable wins")
    ap.add_argument("--iters", type=int, default=40)
    ap.add_argument("--progressive", default="horse.ply,scorpion.obj",
                    help="comma-separated meshes that the default run (no mesh "
                         "named) also refines from the progressive map ('' for none)")
    args = ap.parse_args(argv)
    good = CORPUS / "good"
    starts = args.start.split(",")
    if args.meshes:
        runs = [(good / m, starts) for m in args.meshes]
    else:
        runs = [(p, starts)
                for p in sorted(good.iterdir(), key=lambda p: p.stat().st_size)]
        runs += [(good / m, ["progressive"]) for m in args.progressive.split(",") if m]
    print("| mesh | faces | start | start s | start mean abs log area | refined | "
          "ratio | refine s | time ratio | iterations | flips | steps to half | "
          "time ratio to half |")
    print("|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    failed = 0
    for p, starts in runs:
        row = run(p, starts, args.iters)
        if row is None:
            print(f"| {p.name} | | no usable start | | | | | | | | | | |")
            failed += 1
            continue
        ratio = row["after"] / row["before"]
        tratio = row["t_refine"] / row["t_start"]
        half = "never" if row["half"] is None else str(row["half"])
        thalf = ("-" if row["t_half"] is None
                 else f"{row['t_half'] / row['t_start']:.1f}")
        ok = (ratio <= 0.5 and row["flips"] == 0 and row["collapsed"] == 0
              and tratio <= 30)
        failed += not ok
        print(f"| {row['mesh']} | {row['faces']} | {row['start']} | "
              f"{row['t_start']:.2f} | {row['before']:.3f} | {row['after']:.4f} | "
              f"{ratio:.3f} | {row['t_refine']:.2f} | {tratio:.1f} | "
              f"{row['iters']} ({row['stopped']}) | "
              f"{row['flips']}{'' if ok else ' MISSED'} | {half} | {thalf} |",
              flush=True)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
