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

Prints a markdown table (and writes it with ``--out``), with wall-clock and
CPU seconds: the machine may be shared, so the load average is printed too.
Meshes of at most 20,000 faces are timed three times, ours and the peer's
alike, and the best time is kept.

``--scale`` maps the corpus bunny subdivided twice with
``trimesh.remesh.subdivide`` (about 480k vertices) with ``auto`` and times one
factorisation and solve of its cotangent Laplacian (three vertices pinned, two
right-hand sides, as in the single-triangle map) by ``pypardiso`` (MKL
PARDISO, multithreaded; when installed: the ``fast`` extra), ``cholespy``
(sparse Cholesky, CHOLMOD) and ``scipy.sparse.linalg.splu``; the ratio is
taken against the fastest.  Each measurement runs in its own subprocess,
which reports its peak resident memory; the solvers and ``auto`` alternate
three times and the best of each is kept (splu runs once).

Usage::

    python benchmarks/bench_sphere_maps.py [--corpus ../shared/meshes]
        [--meshes NAME ...] [--methods auto conformal ...] [--no-generated]
        [--no-peer] [--quick] [--scale] [--out table.md]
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

HERE = Path(__file__).resolve().parent
DEFAULT_CORPUS = HERE.parent.parent / "shared" / "meshes"
METHODS = ("kernel", "tutte", "hemispheres", "conformal", "progressive", "auto", "lapy")
#: --quick skips meshes with more faces than this, and the progressive method
QUICK_MAX_FACES = 60000


# --- generated shapes -----------------------------------------------------------


def _capsule(m3d, p, q, r, seg):
    """A cylinder from p to q with radius r, capped by slightly fatter balls."""
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = q - p
    length = float(np.linalg.norm(d))
    z = d / length
    cyl = m3d.Manifold.cylinder(length, r, r, seg)
    cyl = cyl.rotate([0.0, float(np.degrees(np.arccos(np.clip(z[2], -1, 1)))), 0.0])
    cyl = cyl.rotate([0.0, 0.0, float(np.degrees(np.arctan2(z[1], z[0])))])
    cyl = cyl.translate(p.tolist())
    # balls 4% fatter than the cylinder: no coincident circles, no slivers
    ball = m3d.Manifold.sphere(1.04 * r, seg + 4)
    return cyl + ball.translate(p.tolist()) + ball.translate(q.tolist())


def _arrays(man, edge):
    man = man.simplify(1e-4).refine_to_length(edge)
    mesh = man.to_mesh()
    return (np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
            np.asarray(mesh.tri_verts, dtype=np.int64))


def dumbbell():
    """Two balls of radius 1 joined by a bar of radius 0.25 and length 4."""
    import manifold3d as m3d

    ball = m3d.Manifold.sphere(1.0, 64)
    man = (ball.translate([-2.5, 0.0, 0.0]) + ball.translate([2.5, 0.0, 0.0])
           + _capsule(m3d, [-2.0, 0, 0], [2.0, 0, 0], 0.25, 24))
    return _arrays(man, 0.06)


def hand():
    """A flattened ball as the palm with five capsule fingers of different lengths."""
    import manifold3d as m3d

    man = m3d.Manifold.sphere(1.0, 48).scale([1.0, 1.2, 0.45])
    for ang, length in [(-55.0, 1.5), (-18.0, 2.5), (0.0, 2.8), (16.0, 2.6),
                        (32.0, 2.1)]:
        a = np.radians(90.0 + ang)
        p = np.array([0.7 * np.cos(a), 0.95 * np.sin(a), 0.0])
        q = p + length * np.array([np.cos(a), np.sin(a), 0.0])
        man = man + _capsule(m3d, p, q, 0.17, 16)
    return _arrays(man, 0.06)


def spiral():
    """A helix of 40 overlapping balls around a central ball."""
    import manifold3d as m3d

    t = np.linspace(0.0, 4.0 * np.pi, 40)
    rad = 1.0 + 0.25 * t
    pts = np.stack([rad * np.cos(t), rad * np.sin(t), 0.15 * t], axis=1)
    man = m3d.Manifold.sphere(0.9, 40)
    for p in pts:
        man = man + m3d.Manifold.sphere(0.3, 24).translate(p.tolist())
    for p, q in zip(pts[:-1], pts[1:]):
        man = man + _capsule(m3d, p, q, 0.16, 14)
    return _arrays(man, 0.095)


def octopus():
    """A ball with six thin legs (cylinders capped by balls of the same
    radius), edges refined to 0.1: about 17k faces, on which the clamped
    cotangent Tutte map collapses in float64 (the octopus of the tests)."""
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


GENERATED = {"gen/dumbbell": dumbbell, "gen/hand": hand, "gen/spiral": spiral,
             "gen/octopus": octopus}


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
    from spherical import errors
    from spherical.sphere.metrics import distortion_summary
    from spherical.maps.parameterize import parameterize

    sec = cpu = np.inf
    for _ in range(_repeats(F)):
        t0, c0 = time.perf_counter(), time.process_time()
        try:
            r = parameterize((V, F), method=method)
        except errors.NotStarShaped:
            return None  # kernel does not apply
        except Exception as exc:  # record every failure in the table
            return _error_row(name, method, len(V), len(F), time.perf_counter() - t0,
                              time.process_time() - c0, exc)
        sec = min(sec, time.perf_counter() - t0)
        cpu = min(cpu, time.process_time() - c0)
    # recount independently of the report
    ori = 1 if r.report["orientation"] == "outward" else -1
    s = distortion_summary(r.V, r.F, r.S, orientation=ori)
    if s["flipped"] != r.report["flips"] or s["collapsed"] != r.report["collapsed"]:
        note = (f"REPORT MISMATCH: report says {r.report['flips']} flipped, "
                f"{r.report['collapsed']} collapsed")
    else:
        note = ""
    used = r.method
    if method == "conformal":
        used = r.report.get("conformal", {}).get("used", used)
    return _row(name, method, used, len(V), len(F), sec, cpu, s, note)


def run_peer(name, V, F):
    """LaPy's spherical_conformal_map, measured with our metrics."""
    from lapy import TriaMesh
    from lapy.conformal import spherical_conformal_map

    from spherical.sphere.metrics import distortion_summary
    from spherical.mesh.validate import validate_mesh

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


HEAD = ("| mesh | vertices | faces | method | used | seconds | cpu s | flipped | "
        "collapsed | conformal mean | conformal max | mean abs log area | "
        "max area ratio | note |")
SEP = "|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---|"


def _secs(x):
    """Seconds: three significant digits below 1 s (small meshes are compared
    to the peer at the millisecond level), two decimals above."""
    return f"{x:.3g}" if x < 1 else f"{x:.2f}"


def format_row(r):
    return (f"| {r['mesh']} | {r['vertices']} | {r['faces']} | {r['method']} | "
            f"{r['used']} | {_secs(r['seconds'])} | {_secs(r['cpu'])} | "
            f"{_fmt(r['flipped'], 'd')} | {_fmt(r['collapsed'], 'd')} | "
            f"{_fmt(r['conf_mean'], '.5f')} | {_fmt(r['conf_max'], '.3g')} | "
            f"{_fmt(r['log_area'], '.3f')} | {_fmt(r['max_area'], '.3g')} | "
            f"{r['note']} |")


def compact_table(rows, methods):
    """The rows as one line per mesh and one column per method; each cell:
    flipped/collapsed, conformal mean, mean abs log area ratio, seconds (and
    the map returned when it differs from the method asked); "n/a" where a
    method does not apply (the kernel map on a mesh that is not star-shaped)."""
    meshes = list(dict.fromkeys(r["mesh"] for r in rows))
    faces = {r["mesh"]: r["faces"] for r in rows}
    cell = {(r["mesh"], r["method"]): r for r in rows}
    out = ["Each cell: flipped/collapsed, conformal (area-weighted mean), mean abs "
           "log area ratio, wall seconds (map returned, if different)", "",
           "| mesh | faces | " + " | ".join(methods) + " |",
           "|---|---:|" + "---|" * len(methods)]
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
        out.append(f"| {name} | {faces[name]} | " + " | ".join(cells) + " |")
    return out


# --- scale ------------------------------------------------------------------------


def _bunny_x2(corpus):
    import trimesh

    from spherical.mesh.io import read_mesh

    cache = Path("/tmp") / f"bunny_x2_{os.getuid()}.npz"
    if cache.exists():
        d = np.load(cache)
        return d["V"], d["F"]
    V, F = read_mesh(corpus / "good" / "bunny_closed.obj")
    for _ in range(2):
        V, F = trimesh.remesh.subdivide(V, F)
    V, F = np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64)
    np.savez(cache, V=V, F=F)
    return V, F


def _measure(kind, corpus):
    """One scale measurement in this process: prints a JSON line."""
    V, F = _bunny_x2(corpus)
    out = {"kind": kind, "vertices": len(V), "faces": len(F)}
    if kind == "auto":
        from spherical.maps.parameterize import parameterize

        t0, c0 = time.perf_counter(), time.process_time()
        r = parameterize((V, F), method="auto")
        out.update(seconds=time.perf_counter() - t0, cpu=time.process_time() - c0,
                   used=r.method, flipped=r.report["flips"],
                   collapsed=r.report["collapsed"])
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
            from spherical.mesh.sparse import _point_pypardiso_to_mkl

            _point_pypardiso_to_mkl()  # spares the baseline pypardiso's library search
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


def run_scale(corpus, repeat=3):
    """The scale rows: each measurement in a fresh process; cholespy and auto
    alternate ``repeat`` times (the best of each is kept, so that a burst of
    load on a shared machine does not decide the ratio), splu runs once."""
    _bunny_x2(corpus)  # build the cached mesh once, outside the measurements
    best = {}
    kinds = ["cholespy", "auto"]
    try:
        from pypardiso.pardiso_wrapper import PyPardisoSolver

        PyPardisoSolver(mtype=2)
        kinds.insert(1, "pardiso")
    except (ImportError, OSError):
        print("pypardiso is not installed: no PARDISO row", flush=True)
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
    lines = ["| measurement | vertices | seconds | cpu s | peak RSS MB | note |",
             "|---|---:|---:|---:|---:|---|"]
    for r in rows:
        if "error" in r:
            lines.append(f"| {r['kind']} | | | | | ERROR {r['error'][-100:]} |")
            continue
        note = (f"method {r['used']}, {r['flipped']} flipped, {r['collapsed']} "
                "collapsed" if r["kind"] == "auto" else
                f"factor + solve, residual {r['residual']:.1e}")
        lines.append(f"| {r['kind']} | {r['vertices']} | {r['seconds']:.2f} | "
                     f"{r['cpu']:.2f} | {r['peak_rss_mb']:.0f} | {note} |")
    solvers = [ok[k] for k in ("pardiso", "cholespy", "splu") if k in ok]
    if "auto" in ok and solvers:
        best = min(solvers, key=lambda r: r["seconds"])
        lines.append("")
        lines.append(f"auto / fastest factorisation ({best['kind']}): "
                     f"{ok['auto']['seconds'] / best['seconds']:.2f} (wall), "
                     f"{ok['auto']['cpu'] / max(best['cpu'], 1e-9):.2f} (cpu)")
    return lines


# --- main -------------------------------------------------------------------------


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS)
    ap.add_argument("--meshes", nargs="*", default=None,
                    help="substrings of mesh names to run (default: all)")
    ap.add_argument("--methods", nargs="*", default=None, choices=METHODS,
                    help="methods to run (default: all; 'lapy' is the peer)")
    ap.add_argument("--no-generated", action="store_true")
    ap.add_argument("--no-peer", action="store_true", help="skip LaPy")
    ap.add_argument("--quick", action="store_true",
                    help=f"skip meshes over {QUICK_MAX_FACES} faces and the "
                    "progressive method")
    ap.add_argument("--scale", action="store_true",
                    help="only the scale measurement (bunny subdivided twice)")
    ap.add_argument("--out", type=Path, default=None, help="write the markdown here")
    ap.add_argument("--_measure", default=None, help=argparse.SUPPRESS)
    args = ap.parse_args(argv)

    if args._measure:
        _measure(args._measure, args.corpus)
        return
    load = os.getloadavg()
    header = [f"load average at start: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} "
              f"on {os.cpu_count()} CPUs", ""]
    print(header[0], flush=True)
    if args.scale:
        lines = header + run_scale(args.corpus)
        load = os.getloadavg()
        lines += ["", f"load average at end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"]
        print("\n".join(lines))
        if args.out:
            args.out.write_text("\n".join(lines) + "\n")
        return

    from spherical.mesh.io import read_mesh

    methods = list(args.methods or METHODS)
    if args.no_peer and "lapy" in methods:
        methods.remove("lapy")
    if "lapy" in methods:
        try:
            import lapy  # noqa: F401
        except ImportError:
            print("lapy is not installed: the peer is skipped", flush=True)
            methods.remove("lapy")
    if args.quick and "progressive" in methods:
        methods.remove("progressive")
    cases = [(p.name, lambda p=p: read_mesh(p))
             for p in sorted((args.corpus / "good").glob("*"))]
    if not args.no_generated:
        cases += list(GENERATED.items())
    if args.meshes:
        cases = [c for c in cases if any(s in c[0] for s in args.meshes)]
    lines = header + [HEAD, SEP]
    print(HEAD, flush=True)
    print(SEP, flush=True)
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
            line = format_row(r)
            lines.append(line)
            rows.append(r)
            print(line, flush=True)
    compact = compact_table(rows, methods)
    lines += [""] + compact
    print("\n" + "\n".join(compact))
    load = os.getloadavg()
    lines += ["", f"load average at end: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}"]
    print(lines[-1])
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
