"""Benchmark of every sphere-map method, and of the LaPy peer when it is installed.

Runs every method of :func:`spherical.parameterize` (``kernel`` where the mesh
is star-shaped, ``tutte``, ``hemispheres``, ``conformal``, ``progressive``,
``auto``) on every good mesh of ``../shared/meshes/good`` and on generated
non-star-shaped CSG shapes (manifold3d unions of balls and capsules: a
dumbbell, a hand with five fingers, a spiral of balls, an octopus), and LaPy's
``lapy.conformal.spherical_conformal_map`` (Choi, Lam and Lui's FLASH) when
``lapy`` is importable.  Every map, ours and the peer's (normalised to unit
vectors), is measured with the same functions,
:func:`spherical.sphere.metrics.distortion_summary`: flipped and collapsed faces,
conformal distortion (3D-area-weighted mean and max), mean |log area ratio|
and max area ratio.  Errors (e.g. LaPy's "triangle double area contains zero
entries") are caught and written in the table.

Prints a markdown table with wall-clock and CPU seconds: the machine may be
shared, so the load average is recorded too.  Meshes of at most 20,000 faces
are timed three times, ours and the peer's alike, and the best time is kept.

Then the scale measurement: the corpus bunny subdivided twice with
``trimesh.remesh.subdivide`` (about 480k vertices) mapped with ``auto``, and
one factorisation and solve of its cotangent Laplacian (three vertices
pinned, two right-hand sides, as in the single-triangle map) by ``pypardiso``
(MKL PARDISO, multithreaded; when installed: the ``fast`` extra),
``cholespy`` (sparse Cholesky, CHOLMOD) and ``scipy.sparse.linalg.splu``; the
ratio is taken against the fastest.  Each measurement runs in its own
subprocess, which reports its peak resident memory; the solvers and ``auto``
alternate three times and the best of each is kept (splu runs once).
``--scale`` runs only this part, ``--no-scale`` leaves it out.

The tables go to ``docs/benchmarks/bench_sphere_maps.md`` (see ``doc_table``);
``--meshes``, ``--methods``, ``--no-generated``, ``--no-peer`` (or LaPy not
installed), ``--quick``, ``--scale`` and ``--no-scale`` make the run partial.
There is no target: the exit status is 0 (the outcome line counts the
bijective maps and any report that disagrees with the recount).

Usage::

    python benchmarks/bench_sphere_maps.py [--corpus ../shared/meshes]
        [--meshes NAME ...] [--methods auto conformal ...] [--no-generated]
        [--no-peer] [--quick] [--scale | --no-scale] [--no-doc]
"""

from __future__ import annotations

import argparse
import json
import os
import resource
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
from corpus import CORPUS, bunny_x2, mesh_cases, select
from doc_table import Doc, Table, add_arguments

from spherical.mesh import shapes

METHODS = ("kernel", "tutte", "hemispheres", "conformal", "progressive", "auto", "lapy")
#: --quick skips meshes with more faces than this, and the progressive method
QUICK_MAX_FACES = 60000


# --- generated shapes -----------------------------------------------------------


def octopus():
    """A ball with six thin legs (cylinders capped by balls of the same
    radius), edges refined to 0.1: about 17k faces, on which the clamped
    cotangent Tutte map collapses in float64 (the octopus of the tests; its
    12-segment legs differ from :func:`spherical.mesh.shapes.octopus`)."""
    import manifold3d as m3d

    man = m3d.Manifold.sphere(0.8, 24)
    for i in range(6):
        a = 2 * np.pi * i / 6
        p = np.array([0.5 * np.cos(a), 0.5 * np.sin(a), -0.2])
        q = p + 3.0 * np.array([np.cos(a), np.sin(a), -0.3 + 0.2 * i])
        d = q - p
        z = d / np.linalg.norm(d)
        cyl = m3d.Manifold.cylinder(float(np.linalg.norm(d)), 0.12, 0.12, 12)
        cyl = cyl.rotate([0.0, float(np.degrees(np.arccos(z[2]))), 0.0])
        cyl = cyl.rotate([0.0, 0.0, float(np.degrees(np.arctan2(z[1], z[0])))])
        ball = m3d.Manifold.sphere(0.12, 12)
        man = (man + cyl.translate(p.tolist()) + ball.translate(p.tolist())
               + ball.translate(q.tolist()))
    mesh = man.refine_to_length(0.1).to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


GENERATED = {"gen/dumbbell": shapes.dumbbell, "gen/hand": shapes.hand,
             "gen/spiral": shapes.spiral, "gen/octopus": octopus}


# --- measurements ---------------------------------------------------------------


#: meshes up to this many faces are timed REPEATS times (best time kept, for
#: ours and the peer alike): their times are a few hundredths of a second
REPEAT_MAX_FACES = 20000
REPEATS = 3


def _repeats(F):
    return REPEATS if len(F) <= REPEAT_MAX_FACES else 1


def _row(name, method, used, n, m, sec, cpu, s, note=""):
    c = s["conformal"]
    return {
        "mesh": name, "method": method, "used": used, "vertices": n, "faces": m,
        "seconds": sec, "cpu": cpu, "flipped": s["flipped"],
        "collapsed": s["collapsed"], "conf_mean": c["mean"], "conf_max": c["max"],
        "log_area": s["mean_abs_log_area_ratio"], "max_area": s["max_area_ratio"],
        "note": note,
    }


def _error_row(name, method, n, m, sec, cpu, exc):
    msg = f"{type(exc).__name__}: {exc}".replace("|", "/").replace("\n", " ")
    return {"mesh": name, "method": method, "used": "", "vertices": n, "faces": m,
            "seconds": sec, "cpu": cpu, "flipped": None, "collapsed": None,
            "conf_mean": None, "conf_max": None, "log_area": None, "max_area": None,
            "note": "ERROR " + msg[:120]}


def run_ours(name, V, F, method):
    from spherical.maps.parameterize import parameterize
    from spherical.mesh.errors import NotStarShaped
    from spherical.sphere.metrics import distortion_summary

    sec = cpu = np.inf
    for _ in range(_repeats(F)):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            r = parameterize((V, F), method=method)
        except NotStarShaped:
            return None  # kernel does not apply
        except Exception as exc:  # record every failure in the table
            return _error_row(name, method, len(V), len(F), time.perf_counter() - t0,
                              time.process_time() - c0, exc)
        sec = min(sec, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    # recount independently of the result's own counts
    s = distortion_summary(r.V, r.F, r.S, orientation=r.orientation)
    if s["flipped"] != r.flipped or s["collapsed"] != r.collapsed:
        note = (f"REPORT MISMATCH: result says {r.flipped} flipped, "
                f"{r.collapsed} collapsed")
    else:
        note = ""
    return _row(name, method, r.method, len(V), len(F), sec, cpu, s, note)


def run_peer(name, V, F):
    """LaPy's spherical_conformal_map, measured with our metrics."""
    from lapy import TriaMesh
    from lapy.conformal import spherical_conformal_map

    from spherical.mesh.validate import validate_mesh
    from spherical.sphere.metrics import distortion_summary

    check = validate_mesh(V, F)
    Fo = check.F_outward
    sec = cpu = np.inf
    for _ in range(_repeats(F)):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            S = spherical_conformal_map(TriaMesh(check.V, Fo))
            S = np.asarray(S, dtype=np.float64)
            nrm = np.linalg.norm(S, axis=1)
            if not np.all(np.isfinite(S)) or np.any(nrm == 0):
                raise ValueError("non-finite or zero points in the map")
            S = S / nrm[:, None]
        except Exception as exc:  # the peer's failures are part of the result
            return _error_row(name, "lapy", len(V), len(F),
                              time.perf_counter() - t0, time.process_time() - c0, exc)
        sec = min(sec, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    s = distortion_summary(check.V, Fo, S)
    if s["degree"] < 0:  # the peer's map may come out mirrored: count both ways
        s = distortion_summary(check.V, Fo, S, orientation=-1)
        note = "mirrored map (measured with orientation -1)"
    else:
        note = ""
    return _row(name, "lapy", "lapy", len(V), len(F), sec, cpu, s, note)


def _fmt(x, spec):
    return "" if x is None else format(x, spec)


HEAD = ["mesh", "vertices", "faces", "method", "used", "seconds", "cpu s", "flipped",
        "collapsed", "conformal mean", "conformal max", "mean abs log area",
        "max area ratio", "note"]
ALIGN = "lrrllrrrrrrrrl"


def _secs(x):
    """Seconds: three significant digits below 1 s (small meshes are compared
    to the peer at the millisecond level), two decimals above."""
    return f"{x:.3g}" if x < 1 else f"{x:.2f}"


def row_cells(r):
    """The cells of one row of the long table."""
    return [r["mesh"], r["vertices"], r["faces"], r["method"], r["used"],
            _secs(r["seconds"]), _secs(r["cpu"]), _fmt(r["flipped"], "d"),
            _fmt(r["collapsed"], "d"), _fmt(r["conf_mean"], ".5f"),
            _fmt(r["conf_max"], ".3g"), _fmt(r["log_area"], ".3f"),
            _fmt(r["max_area"], ".3g"), r["note"]]


def compact_table(rows, methods):
    """The rows as one line per mesh and one column per method (a
    :class:`doc_table.Table`, not echoed); each cell: flipped/collapsed,
    conformal mean, mean abs log area ratio, seconds (and the map returned
    when it differs from the method asked); "n/a" where a method does not
    apply (the kernel map on a mesh that is not star-shaped)."""
    meshes = list(dict.fromkeys(r["mesh"] for r in rows))
    faces = {r["mesh"]: r["faces"] for r in rows}
    cell = {(r["mesh"], r["method"]): r for r in rows}
    table = Table(["mesh", "faces", *methods], "lr" + "l" * len(methods), echo=False)
    for name in meshes:
        cells = []
        for meth in methods:
            r = cell.get((name, meth))
            if r is None:
                cells.append("n/a")
            elif r["flipped"] is None:
                err = r["note"]
                cells.append("error (zero double area)" if "double area" in err
                             else err[:60])
            else:
                used = "" if r["used"] in (meth, "lapy") else f" ({r['used']})"
                cells.append(f"{r['flipped']}/{r['collapsed']}, {r['conf_mean']:.5f}, "
                             f"{r['log_area']:.3f}, {_secs(r['seconds'])} s{used}")
        table.row(name, faces[name], *cells)
    return table


# --- scale ------------------------------------------------------------------------


def _mkl_runtime():
    """Point pypardiso at the MKL runtime installed beside this Python
    (``PYPARDISO_MKL_RT``, pypardiso's documented setting), so that the
    baseline does not pay pypardiso's search of the whole prefix for it, as
    the library's own PARDISO path does not."""
    if os.environ.get("PYPARDISO_MKL_RT"):
        return
    found = sorted(Path(sys.prefix, "lib").glob("libmkl_rt.so*"),
                   key=lambda p: len(p.name))
    if found:
        os.environ["PYPARDISO_MKL_RT"] = str(found[0])


def _measure(kind, corpus):
    """One scale measurement in this process: prints a JSON line."""
    V, F = bunny_x2(corpus)
    out = {"kind": kind, "vertices": len(V), "faces": len(F)}
    if kind == "auto":
        from spherical.maps.parameterize import parameterize

        t0, c0 = time.perf_counter(), time.process_time()
        r = parameterize((V, F), method="auto")
        out.update(seconds=time.perf_counter() - t0, cpu=time.process_time() - c0,
                   used=r.method, flipped=r.flipped, collapsed=r.collapsed)
    else:
        import scipy.sparse as sp
        import scipy.sparse.linalg as spla

        from spherical.mesh.validate import validate_mesh
        from spherical.mesh.weights import cotangent_weights, laplacian

        check = validate_mesh(V, F)
        Fo = check.F_outward
        L = laplacian(cotangent_weights(check.V, Fo)).tocsr()
        b = Fo[0]
        free = np.ones(len(V), dtype=bool)
        free[b] = False
        idx = np.flatnonzero(free)
        A = L[idx][:, idx]
        rhs = np.ascontiguousarray(-(L[idx][:, b] @ np.eye(3)[:, :2]))
        if kind == "cholespy":
            from cholespy import CholeskySolverD, MatrixType

            Ac = sp.coo_matrix(A)
            rows = Ac.row.astype(np.int32)
            cols = Ac.col.astype(np.int32)
            data = Ac.data.astype(np.float64)
            t0, c0 = time.perf_counter(), time.process_time()
            solver = CholeskySolverD(len(idx), rows, cols, data, MatrixType.COO)
            x = np.zeros_like(rhs)
            solver.solve(rhs, x)
        elif kind == "pardiso":
            _mkl_runtime()
            from pypardiso.pardiso_wrapper import PyPardisoSolver

            U = sp.triu(A).tocsr()  # PARDISO's SPD mode reads the upper triangle
            U.sort_indices()
            t0, c0 = time.perf_counter(), time.process_time()
            solver = PyPardisoSolver(mtype=2)
            solver.factorize(U)
            # one column at a time: PARDISO's two-column solve is slower
            x = np.stack([solver.solve(U, np.ascontiguousarray(rhs[:, j]))
                          for j in range(rhs.shape[1])], axis=1)
        else:
            Acsc = sp.csc_matrix(A)
            t0, c0 = time.perf_counter(), time.process_time()
            x = spla.splu(Acsc).solve(rhs)
        out.update(seconds=time.perf_counter() - t0, cpu=time.process_time() - c0,
                   residual=float(np.abs(A @ x - rhs).max()))
    out["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    print("RESULT " + json.dumps(out), flush=True)


def run_scale(corpus, doc, repeat=3):
    """The scale table in ``doc``: each measurement in a fresh process;
    cholespy and auto alternate ``repeat`` times (the best of each is kept, so
    that a burst of load on a shared machine does not decide the ratio), splu
    runs once."""
    bunny_x2(corpus)  # build the cached mesh once, outside the measurements
    best = {}
    kinds = ["cholespy", "auto"]
    try:
        from pypardiso.pardiso_wrapper import PyPardisoSolver

        PyPardisoSolver(mtype=2)
        kinds.insert(1, "pardiso")
    except (ImportError, OSError):
        doc.partial("pypardiso is not installed: no PARDISO row")
    plan = ["splu"] + kinds * max(1, int(repeat))
    for kind in plan:
        proc = subprocess.run(
            [sys.executable, str(Path(__file__).resolve()), "--corpus", str(corpus),
             "--_measure", kind], capture_output=True, text=True)
        line = [ln for ln in proc.stdout.splitlines() if ln.startswith("RESULT ")]
        if proc.returncode != 0 or not line:
            r = {"kind": kind, "error": proc.stderr[-300:]}
        else:
            r = json.loads(line[-1][7:])
        print(r, flush=True)
        old = best.get(kind)
        if old is None or ("error" in old and "error" not in r) or (
                "error" not in r and r["seconds"] < old["seconds"]):
            best[kind] = r
    rows = [best[k] for k in ("pardiso", "cholespy", "splu", "auto") if k in best]
    ok = {r["kind"]: r for r in rows if "error" not in r}
    doc.text("## Scale: the bunny subdivided twice", "",
             "`auto` against one factorisation and solve of the mesh's cotangent "
             "Laplacian (three vertices pinned, two right-hand sides) by each "
             "solver; each measurement in its own process; the solvers and "
             f"`auto` alternate {max(1, int(repeat))} times, best of each kept; "
             "splu runs once.")
    table = doc.table(["measurement", "vertices", "seconds", "cpu s", "peak RSS MB",
                       "note"], "lrrrrl")
    for r in rows:
        if "error" in r:
            table.row(r["kind"], "", "", "", "", f"ERROR {r['error'][-100:]}")
            continue
        note = (f"method {r['used']}, {r['flipped']} flipped, {r['collapsed']} "
                "collapsed" if r["kind"] == "auto" else
                f"factor + solve, residual {r['residual']:.1e}")
        table.row(r["kind"], r["vertices"], f"{r['seconds']:.2f}", f"{r['cpu']:.2f}",
                  f"{r['peak_rss_mb']:.0f}", note)
    solvers = [ok[k] for k in ("pardiso", "cholespy", "splu") if k in ok]
    if "auto" in ok and solvers:
        best = min(solvers, key=lambda r: r["seconds"])
        doc.text(f"auto / fastest factorisation ({best['kind']}): "
                 f"{ok['auto']['seconds'] / best['seconds']:.2f} (wall), "
                 f"{ok['auto']['cpu'] / max(best['cpu'], 1e-9):.2f} (cpu).")
    return len(rows) - len(ok)


# --- main -------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=CORPUS)
    ap.add_argument("--meshes", nargs="*", default=None,
                    help="names (or parts of names) of meshes to run (default: all)")
    ap.add_argument("--methods", nargs="*", default=None, choices=METHODS,
                    help="methods to run (default: all; 'lapy' is the peer)")
    ap.add_argument("--no-generated", action="store_true")
    ap.add_argument("--no-peer", action="store_true", help="skip LaPy")
    ap.add_argument("--quick", action="store_true",
                    help=f"skip meshes over {QUICK_MAX_FACES} faces, the "
                    "progressive method and the scale measurement")
    scale = ap.add_mutually_exclusive_group()
    scale.add_argument("--scale", action="store_true",
                       help="only the scale measurement (bunny subdivided twice)")
    scale.add_argument("--no-scale", action="store_true",
                       help="no scale measurement")
    ap.add_argument("--_measure", default=None, help=argparse.SUPPRESS)
    add_arguments(ap,
                  partial="--meshes, --methods, --no-generated, --no-peer (or "
                  "LaPy not installed), --quick, --scale or --no-scale")
    args = ap.parse_args(argv)

    if args._measure:
        _measure(args._measure, args.corpus)
        return 0
    doc = Doc(__file__, "Every sphere-map method on the corpus, and LaPy", args,
              argv=argv)
    if args.scale:
        doc.partial("only the scale measurement (--scale)")
        errors = run_scale(args.corpus, doc)
        return doc.finish(0, f"no target; {errors} scale measurements failed"
                          if errors else "no target; every scale measurement ran")

    methods = list(args.methods or METHODS)
    if args.methods:
        doc.partial(f"only the methods {', '.join(methods)}")
    if args.no_peer and "lapy" in methods:
        methods.remove("lapy")
        doc.partial("no peer (--no-peer)")
    if "lapy" in methods:
        try:
            import lapy  # noqa: F401
        except ImportError:
            doc.partial("lapy is not installed: no peer")
            methods.remove("lapy")
    if args.quick:
        doc.partial(f"--quick: no mesh over {QUICK_MAX_FACES} faces, no "
                    "progressive method, no scale measurement")
        if "progressive" in methods:
            methods.remove("progressive")
    cases = mesh_cases(args.corpus, None if args.no_generated else GENERATED)
    if args.no_generated:
        doc.partial("no generated shapes (--no-generated)")
    cases, note = select(cases, args.meshes, key=lambda c: c[0])
    if note:
        doc.partial(note)
    peer = ("LaPy's `spherical_conformal_map` (normalised to unit vectors) as the "
            "peer; " if "lapy" in methods else "")
    doc.text("## Every method on every mesh", "",
             "`parameterize(mesh, method=...)` on the good corpus meshes and on "
             f"generated CSG shapes (gen/); {peer}every map measured with "
             "`distortion_summary`; flipped and collapsed faces of our results "
             "recounted (a note says when the result's own counts disagree); "
             f"meshes up to {REPEAT_MAX_FACES} faces timed {REPEATS} times, best "
             "kept.  \"used\": the map returned (after a fallback, the method "
             "that produced it).")
    table = doc.table(HEAD, ALIGN)
    rows = []
    for name, get in cases:
        V, F = get()
        if args.quick and len(F) > QUICK_MAX_FACES:
            continue
        for method in methods:
            if method == "lapy":
                r = run_peer(name, V, F)
            else:
                r = run_ours(name, V, F, method)
            if r is None:
                continue
            table.row(*row_cells(r))
            rows.append(r)
    compact = compact_table(rows, methods)
    doc.text("## One line per mesh", "",
             "Each cell: flipped/collapsed, conformal (area-weighted mean), mean "
             "abs log area ratio, wall seconds (map returned, if different); "
             "n/a: the kernel map on a mesh that is not star-shaped.")
    doc.add(compact)
    ours = [r for r in rows if r["method"] != "lapy"]
    bijective = sum(r["flipped"] == 0 and r["collapsed"] == 0 for r in ours)
    mismatches = sum(r["note"].startswith("REPORT MISMATCH") for r in ours)
    errors = 0
    if args.no_scale or args.quick:
        if args.no_scale:
            doc.partial("no scale measurement (--no-scale)")
    else:
        errors = run_scale(args.corpus, doc)
    return doc.finish(0, f"no target; {bijective} of {len(ours)} maps of ours "
                      f"bijective, {mismatches} report mismatches, {errors} failed "
                      "scale measurements")


if __name__ == "__main__":
    sys.exit(main())
