"""Benchmark of the balanced map, the map that remeshing, atlases and morphs use.

For every mesh: the balanced map (``spherical.balanced_map``) in this
process, its distortion and whether it is bijective; the default remeshes of
it (``grid_remesh`` on icosphere level 5 and ``delaunay_remesh`` of 10,000
points, as ``spherical remesh M --grid icosphere:5`` and ``--delaunay 10000``
make them: both use the balanced map by default); ``--refine area`` from the
``auto`` map (its mean |log area ratio| before and after); and the whole
commands ``spherical map M --method balanced`` and ``spherical map M`` run
as processes one after the other, whose time ratio is judged (in CPU
seconds of each process: on a shared machine the load inflates wall times,
which the table shows too).

The meshes: every good corpus mesh, the generated dumbbell, hand, spiral and
octopus, ten creatures with bent thin limbs (``spherical.shapes.creature``,
seeds 0-9), and the four fsaverage5 surfaces that nilearn ships (a
benchmark-only dependency: ``pip install nilearn``), each followed by a
reference row for FreeSurfer's own fsaverage5 sphere (the same vertices and
faces).

Targets per mesh (issue 17): 0 flipped and 0 collapsed faces; conformal
distortion (area-weighted mean) at most 5, mean |log area ratio| at most 1.0
and largest area ratio at most 500 (on the fsaverage5 surfaces at most 1.10
and 0.25); both remeshes closed, genus 0, with a Hausdorff distance at most
1.5% of the bounding-box diagonal and no face facing backwards (not judged
on the fsaverage5 surfaces); ``--refine area`` at least halving the mean
|log area ratio| of the ``auto`` map; the balanced command at most 4 times
the ``auto`` command.

Run::

    python benchmarks/bench_balanced.py                  # everything (~20 min)
    python benchmarks/bench_balanced.py spot.obj creature-3
    python benchmarks/bench_balanced.py --no-remesh --no-refine

Exit status 1 when a target is missed.  The table goes to
``docs/benchmarks/bench_balanced.md`` (see ``doc_table``); named meshes,
``--no-remesh``, ``--no-refine``, ``--no-command`` or a missing nilearn make
the run partial.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from corpus import mesh_cases, select
from doc_table import Doc, add_arguments

from spherical.maps.balanced import balanced_map
from spherical.maps.parameterize import parameterize
from spherical.mesh import shapes
from spherical.mesh.io import write_mesh
from spherical.mesh.validate import prepare
from spherical.sphere.metrics import distortion_summary

LIMITS = {"conformal": 5.0, "lar": 1.0, "max_ratio": 500.0}
CORTEX_LIMITS = {"conformal": 1.10, "lar": 0.25, "max_ratio": None}
HAUSDORFF, TIME_RATIO = 0.015, 4.0


def generated():
    """The generated shapes: name -> function making ``(V, F)``."""
    out = {name: getattr(shapes, name) for name in ("dumbbell", "hand", "spiral", "octopus")}
    for seed in range(10):
        out[f"creature-{seed}"] = lambda seed=seed: shapes.creature(seed)
    return out


def fsaverage5():
    """``(name, load, sphere)`` of the four fsaverage5 surfaces (nilearn's
    copy), or None without nilearn."""
    try:
        import nibabel
        from nilearn import datasets
    except ImportError:
        return None
    fs = datasets.fetch_surf_fsaverage("fsaverage5")

    def read(path):
        g = nibabel.load(path)
        return (g.darrays[0].data.astype(np.float64), g.darrays[1].data.astype(np.int64))

    cases = []
    for part in ("pial", "white"):
        for side in ("left", "right"):
            cases.append((f"fsaverage5-{part}-{side}",
                          lambda p=fs[f"{part}_{side}"]: read(p),
                          lambda s=fs[f"sphere_{side}"]: read(s)))
    return cases


def timed(fn, *args, **kw):
    t0 = time.perf_counter()
    out = fn(*args, **kw)
    return out, time.perf_counter() - t0


def command_seconds(exe, path, folder, extra):
    """``(wall, cpu)`` seconds of the whole command ``spherical map PATH -o
    OUT [extra]`` (cpu: the process's user + system time, which the load of a
    shared machine inflates less than the wall time)."""
    out = Path(folder) / f"out-{time.monotonic_ns()}.npz"
    t0 = time.perf_counter()
    proc = subprocess.Popen([exe, "map", str(path), "-o", str(out), *extra],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    err = proc.stderr.read()
    _, status, usage = os.wait4(proc.pid, 0)
    proc.returncode = os.waitstatus_to_exitcode(status)
    wall = time.perf_counter() - t0
    out.unlink(missing_ok=True)
    if proc.returncode:
        raise RuntimeError(f"spherical map {path} {' '.join(extra)} failed: "
                           + err.strip().splitlines()[-1])
    return wall, usage.ru_utime + usage.ru_stime


def remesh_figures(check, S):
    """``(hausdorff, backward, closed genus 0, vertices, seconds)`` of both
    default remeshes."""
    from remesh import delaunay_remesh, grid_remesh

    out = []
    for make in (lambda: grid_remesh(check.V, check.F, S, level=5),
                 lambda: delaunay_remesh(check.V, check.F, S, 10000)):
        r, sec = timed(make)
        rep = r.report
        ok = bool(rep["closed"]) and rep["genus"] == 0
        out.append((rep["hausdorff"], int(rep.get("normal_flips", 0)), ok,
                    len(r.V), sec))
    return out


def _fmt(x, digits=3):
    return "-" if x is None else f"{x:.{digits}g}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshes", nargs="*",
                    help="names (or parts of names) of meshes (default: all)")
    ap.add_argument("--no-remesh", action="store_true", help="skip the remeshes")
    ap.add_argument("--no-refine", action="store_true", help="skip --refine area")
    ap.add_argument("--no-command", action="store_true",
                    help="skip the whole-command timing")
    add_arguments(ap, partial="named meshes, --no-remesh, --no-refine, --no-command "
                  "or without nilearn")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "The balanced map: distortion, remeshes, cost", args, argv=argv)
    cases = [(name, load, None) for name, load in mesh_cases(generated=generated())]
    cortex = fsaverage5()
    if cortex is None:
        doc.partial("no fsaverage5 surfaces (nilearn is not installed)")
    else:
        cases += cortex
    cases, note = select(cases, args.meshes, key=lambda c: c[0])
    if note:
        doc.partial(note)
    for flag in ("no_remesh", "no_refine", "no_command"):
        if getattr(args, flag):
            doc.partial("--" + flag.replace("_", "-"))
    exe = shutil.which("spherical") or str(Path(sys.executable).parent / "spherical")
    doc.text(
        "`balanced_map(V, F)` with default options, in this process (validation "
        "included in the seconds).  conformal: area-weighted mean and max of "
        "(s1/s2 + s2/s1)/2; lar: area-weighted mean |log area ratio|; max ratio: "
        "the largest area ratio (either way).  ico5 / del10k: `grid_remesh(level=5)` "
        "and `delaunay_remesh(10000)` of the balanced map with default options "
        "(points added where the remesh would be more than 0.5% of the diagonal "
        "from the surface), Hausdorff distance in % of the bounding-box diagonal, "
        "faces facing backwards, vertices and seconds.  area x: "
        "`parameterize(M, refine='area')` mean |log area ratio| over the `auto` "
        "map's (target <= 0.5).  cmd s: the whole `spherical map M --method "
        "balanced` command (wall seconds); auto s: `spherical map M`; x: their "
        "ratio; the same in CPU seconds of each process (user + system), whose "
        f"ratio is judged (target <= {TIME_RATIO:g}): the shared machine's load "
        "inflates wall times more.  Rows 'FreeSurfer sphere': FreeSurfer's own fsaverage5 "
        "sphere of the surface above, for reference.")
    table = doc.table(
        ["mesh", "faces", "seconds", "flipped", "collapsed", "conformal", "conf max",
         "lar", "max ratio", "ico5 H %", "ico5 back", "ico5 nv", "ico5 s",
         "del10k H %", "del10k back", "del10k nv", "del10k s",
         "area x", "cmd s", "auto s", "x", "cmd cpu s", "auto cpu s", "cpu x",
         "targets"], "l" + "r" * 23 + "l")
    missed_rows = []
    with tempfile.TemporaryDirectory() as tmp:
        for name, load, sphere in cases:
            V, F = load()
            cortical = sphere is not None
            lim = CORTEX_LIMITS if cortical else LIMITS
            r, sec = timed(balanced_map, V, F)
            d = r.report()["distortion"]
            conf, lar, mx = (d["conformal"]["mean"], d["mean_abs_log_area_ratio"],
                             d["max_area_ratio"])
            missed = []
            if r.flipped or r.collapsed:
                missed.append("flipped/collapsed")
            if conf > lim["conformal"]:
                missed.append(f"conformal > {lim['conformal']:g}")
            if lar > lim["lar"]:
                missed.append(f"lar > {lim['lar']:g}")
            if lim["max_ratio"] is not None and mx > lim["max_ratio"]:
                missed.append(f"max ratio > {lim['max_ratio']:g}")
            cells = ["-"] * 8
            if not args.no_remesh:
                check = prepare(V, F)
                figs = remesh_figures(check, r.S)
                cells = []
                for label, (h, back, ok, nv, rsec) in zip(("ico5", "del10k"), figs):
                    cells += [f"{100 * h:.2f}", str(back), str(nv), f"{rsec:.1f}"]
                    if not cortical and (h > HAUSDORFF or back or not ok):
                        missed.append(f"{label} remesh")
            area_x = None
            if not args.no_refine:
                auto = parameterize(V, F)
                ref = parameterize(V, F, refine="area")
                a0 = auto.report()["distortion"]["mean_abs_log_area_ratio"]
                a1 = ref.report()["distortion"]["mean_abs_log_area_ratio"]
                area_x = a1 / a0 if a0 > 0 else 0.0
                if area_x > 0.5:
                    missed.append("refine area")
            t_cmd = t_auto = (None, None)
            if not args.no_command:
                path = Path(tmp) / f"{name}.ply"
                write_mesh(path, V, F)
                t_cmd = command_seconds(exe, path, tmp, ["--method", "balanced"])
                t_auto = command_seconds(exe, path, tmp, [])
                if t_cmd[1] > TIME_RATIO * t_auto[1]:
                    missed.append(f"time > {TIME_RATIO:g}x")
            if missed:
                missed_rows.append(f"{name} ({', '.join(missed)})")
            table.row(name, len(F), f"{sec:.2f}", r.flipped, r.collapsed, f"{conf:.3f}",
                      _fmt(d["conformal"]["max"]), f"{lar:.3f}", _fmt(mx), *cells,
                      _fmt(area_x, 2), _fmt(t_cmd[0]), _fmt(t_auto[0]),
                      "-" if t_cmd[0] is None else f"{t_cmd[0] / t_auto[0]:.2f}",
                      _fmt(t_cmd[1]), _fmt(t_auto[1]),
                      "-" if t_cmd[1] is None else f"{t_cmd[1] / t_auto[1]:.2f}",
                      "MISSED: " + ", ".join(missed) if missed else "met")
            if cortical:
                Sv, Sf = sphere()
                if not np.array_equal(Sf, np.asarray(F)):
                    raise SystemExit(f"{name}: FreeSurfer's sphere has other faces")
                Sv = Sv / np.linalg.norm(Sv, axis=1)[:, None]
                s = distortion_summary(V, F, Sv)
                table.row("FreeSurfer sphere", len(F), "-", s["flipped"], s["collapsed"],
                          f"{s['conformal']['mean']:.3f}", _fmt(s["conformal"]["max"]),
                          f"{s['mean_abs_log_area_ratio']:.3f}",
                          _fmt(s["max_area_ratio"]), *["-"] * 15, "reference")
    if missed_rows:
        return doc.finish(1, f"targets missed on {len(missed_rows)} of {len(cases)}: "
                          + "; ".join(missed_rows))
    return doc.finish(0, f"targets met on all {len(cases)} meshes")


if __name__ == "__main__":
    sys.exit(main())
