"""Benchmark of the coarse-to-fine bijective sphere map (spherical.progressive).

Maps every good corpus mesh and a few generated CSG shapes with long thin
protrusions, and prints a markdown table: seconds, flipped faces, collapsed
faces, smallest chordal area relative to 4 pi / m, the mean
|log(normalised chordal area / normalised 3D area)| and the area-weighted
mean conformal distortion 0.5 (s1/s2 + s2/s1) of the 3D -> chordal triangle
maps.  Flips and collapses are
recounted here, independently of the module's own check.

Usage::

    python benchmarks/bench_progressive.py [--corpus ../shared/meshes] [--only NAME ...]
        [--smooth 3] [--no-generated] [--baseline] [--scale] [--no-doc]

``--scale`` adds the corpus bunny subdivided twice (about 480k vertices) and
prints the peak resident memory at the end.  The table goes to
``docs/benchmarks/bench_progressive.md`` (see ``doc_table``); ``--only`` and
``--no-generated`` make the run partial.  Exit status 0: the table is the
result (its outcome line counts the meshes mapped without a flipped or
collapsed face).
"""

from __future__ import annotations

import argparse
import resource
import sys
import time
from pathlib import Path

import manifold3d as m3d
import numpy as np
from corpus import CORPUS, bunny_x2, mesh_cases, select
from doc_table import Doc, add_arguments

from spherical.maps.progressive import progressive_map
from spherical.mesh.validate import prepare


def _capsule(p, q, r, seg, start_cap=True):
    p, q = np.asarray(p, float), np.asarray(q, float)
    d = q - p
    length = np.linalg.norm(d)
    z = d / length
    cyl = m3d.Manifold.cylinder(length, r, r, seg)
    cyl = cyl.rotate([0, np.degrees(np.arccos(z[2])), 0])
    cyl = cyl.rotate([0, 0, np.degrees(np.arctan2(z[1], z[0]))]).translate(p)
    # caps slightly fatter than the cylinder: no coincident circles, no slivers
    out = cyl + m3d.Manifold.sphere(1.04 * r, seg + 3).translate(q)
    if start_cap:
        out = out + m3d.Manifold.sphere(1.04 * r, seg + 3).translate(p)
    return out


def _arrays(man, edge=None):
    """Arrays of a manifold, slivers removed and, optionally, refined."""
    man = man.simplify(1e-4)
    if edge is not None:
        man = man.refine_to_length(edge)
    mesh = man.to_mesh()
    return (
        np.asarray(mesh.vert_properties[:, :3], dtype=np.float64),
        np.asarray(mesh.tri_verts, dtype=np.int64),
    )


def octopus(legs=8, length=4.0, r=0.1, seg=16):
    body = m3d.Manifold.sphere(0.8, 32)
    for i in range(legs):
        a = 2 * np.pi * i / legs
        p = np.array([0.5 * np.cos(a), 0.5 * np.sin(a), -0.2])
        q = p + length * np.array([np.cos(a), np.sin(a), -0.4 + 0.1 * i])
        body = body + _capsule(p, q, r, seg)
    return _arrays(body, edge=0.08)


def hand(seg=16):
    palm = m3d.Manifold.sphere(1.0, 32).scale([1.0, 1.2, 0.4])
    for i, (ang, length) in enumerate([(-50, 1.6), (-15, 2.6), (0, 2.9),
                                      (15, 2.7), (30, 2.2)]):
        a = np.radians(90 + ang)
        p = np.array([0.7 * np.cos(a), 0.9 * np.sin(a), 0.0])
        q = p + length * np.array([np.cos(a), np.sin(a), 0.0])
        palm = palm + _capsule(p, q, 0.18, seg)
    return _arrays(palm, edge=0.06)


def spiral(turns=3.0, pieces=60, r=0.15, seg=12):
    t = np.linspace(0, 2 * np.pi * turns, pieces + 1)
    rad = 0.5 + 0.5 * t
    pts = np.stack([rad * np.cos(t), rad * np.sin(t), 0.1 * t], axis=1)
    man = m3d.Manifold.sphere(0.6, 32)
    for i, (p, q) in enumerate(zip(pts[:-1], pts[1:])):
        man = man + _capsule(p, q, r, seg, start_cap=i == 0)
    return _arrays(man, edge=0.1)


GENERATED = {"gen/octopus": octopus, "gen/hand": hand, "gen/spiral": spiral}


def tutte_baseline(V, F):
    """Flipped/collapsed faces of the textbook map, for comparison.

    Uniform (Tutte) weights, the face of largest area removed and its corners
    pinned to an equilateral triangle, then inverse stereographic projection
    scaled so that half the vertices lie in each hemisphere.  Orientation
    (a reflection) is chosen to minimise the flip count.
    """
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    n, m = len(V), len(F)
    area = 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1
    )
    f0 = int(np.argmax(area))
    b = F[f0]
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    A = sp.csr_matrix((np.ones(len(E)), (E[:, 0], E[:, 1])), shape=(n, n))
    A = ((A + A.T) > 0).astype(float)
    L = sp.diags(np.asarray(A.sum(axis=1)).ravel()) - A
    inner = np.setdiff1d(np.arange(n), b)
    ang = 2 * np.pi * np.arange(3) / 3
    ub = np.stack([np.cos(ang), np.sin(ang)], axis=1)
    rhs = -L[inner][:, b] @ ub
    lu = spla.splu(L[inner][:, inner].tocsc())
    U = np.zeros((n, 2))
    U[b] = ub
    U[inner] = lu.solve(np.asarray(rhs))
    r = np.linalg.norm(U, axis=1)
    s = 1.0 / max(np.median(r), 1e-300)
    U = U * s
    q = (U**2).sum(axis=1)
    S = np.stack([2 * U[:, 0], 2 * U[:, 1], q - 1], axis=1) / (1 + q)[:, None]
    keep = np.ones(m, dtype=bool)
    keep[f0] = False
    Fk = F[keep]
    a, bb, c = S[Fk[:, 0]], S[Fk[:, 1]], S[Fk[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(bb - a, c - a))
    area_s = 0.5 * np.linalg.norm(np.cross(bb - a, c - a), axis=1)
    flipped = int(min((det <= 0).sum(), (det >= 0).sum()))
    collapsed = int((area_s / (4 * np.pi / m) <= 1e-14).sum())
    return flipped, collapsed


def _frames(P, F):
    """Each triangle in its own 2D frame: (m, 2, 2) edge matrices."""
    a, b, c = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    e1, e2 = b - a, c - a
    l1 = np.linalg.norm(e1, axis=1)
    x = e1 / l1[:, None]
    nrm = np.cross(e1, e2)
    y = np.cross(nrm / np.linalg.norm(nrm, axis=1)[:, None], x)
    M = np.empty((len(F), 2, 2))
    M[:, 0, 0], M[:, 1, 0] = l1, 0.0
    M[:, 0, 1] = np.einsum("ij,ij->i", e2, x)
    M[:, 1, 1] = np.einsum("ij,ij->i", e2, y)
    return M


def conformal_distortion(V, F, S):
    """Area-weighted mean of 0.5 (s1 / s2 + s2 / s1) of the 3D -> chordal map."""
    J = _frames(S, F) @ np.linalg.inv(_frames(V, F))
    sv = np.linalg.svd(J, compute_uv=False)
    q = 0.5 * (sv[:, 0] / sv[:, 1] + sv[:, 1] / sv[:, 0])
    area = 0.5 * np.linalg.norm(
        np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1
    )
    return float((q * area).sum() / area.sum())


def measure(V, F, check, S):
    Fo = check.F_outward
    a, b, c = S[Fo[:, 0]], S[Fo[:, 1]], S[Fo[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1)
    a3 = 0.5 * np.linalg.norm(
        np.cross(V[Fo[:, 1]] - V[Fo[:, 0]], V[Fo[:, 2]] - V[Fo[:, 0]]), axis=1
    )
    rel = area / (4 * np.pi / len(Fo))
    ratio = (area / area.sum()) / (a3 / a3.sum())
    return dict(
        flipped=int((det <= 0).sum()),
        collapsed=int((rel <= 1e-14).sum()),
        min_area=float(rel.min()),
        mean_abs_log_area=float(np.abs(np.log(ratio)).mean()),
        conformal=conformal_distortion(V, Fo, S),
    )


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--corpus", type=Path, default=CORPUS)
    ap.add_argument("--only", nargs="*", default=None,
                    help="names (or parts of names) of the meshes to run")
    ap.add_argument("--smooth", type=int, default=3)
    ap.add_argument("--no-generated", action="store_true")
    ap.add_argument("--scale", action="store_true",
                    help="also map the corpus bunny subdivided twice (~480k vertices)")
    ap.add_argument("--baseline", action="store_true",
                    help="also count flips of a uniform Tutte + stereographic map")
    add_arguments(ap,
                  partial="--only or --no-generated (--scale and --baseline "
                  "add to a full run)")
    args = ap.parse_args(argv)
    doc = Doc(__file__, "Coarse-to-fine bijective sphere map (progressive_map)",
              args, argv=argv)

    cases = mesh_cases(args.corpus, None if args.no_generated else GENERATED)
    if args.no_generated:
        doc.partial("no generated shapes (--no-generated)")
    if args.scale:
        cases.append(("bunny_closed x2 subdivided",
                      lambda: bunny_x2(args.corpus)))
    cases, note = select(cases, args.only, key=lambda c: c[0])
    if note:
        doc.partial(note)

    doc.text(f"`progressive_map(check, smooth={args.smooth})` on every good corpus "
             "mesh and on generated CSG shapes with long thin protrusions (gen/), "
             "validation not timed.  Flipped and collapsed faces are recounted "
             "here; \"min area\" is the smallest chordal area relative to "
             "4 pi / m; conformal is 0.5 (s1/s2 + s2/s1) of the 3D -> chordal "
             "triangle maps, area-weighted.  The Tutte columns (with "
             "`--baseline`) count the faces of the textbook map (uniform "
             "weights, inverse stereographic projection) that flip or collapse "
             "in float64.")
    header = ["mesh", "vertices", "faces", "levels", "setting", "seconds",
              "cpu seconds", "flipped", "collapsed", "min area / (4pi/m)",
              "mean abs log area ratio", "conformal (area-weighted)"]
    align = "lrrrrrrrrrrr"
    if args.baseline:
        header += ["Tutte flipped", "Tutte collapsed"]
        align += "rr"
    table = doc.table(header, align)
    good = 0
    for name, load in cases:
        V, F = load()
        check = prepare(V, F)
        t0 = time.perf_counter()
        c0 = time.process_time()
        try:
            r = progressive_map(check, smooth=args.smooth)
        except Exception as exc:  # report the failure in the table
            cells = [name, len(V), len(F), "", "",
                     f"{time.perf_counter() - t0:.2f}", "", f"FAILED: {exc}",
                     "", "", "", ""]
        else:
            sec = time.perf_counter() - t0
            cpu = time.process_time() - c0
            m = measure(check.V, F, check, r.S)
            good += m["flipped"] == 0 and m["collapsed"] == 0
            cells = [name, len(V), len(F), r.details.levels, r.details.attempt,
                     f"{sec:.2f}", f"{cpu:.2f}", m["flipped"], m["collapsed"],
                     f"{m['min_area']:.2e}", f"{m['mean_abs_log_area']:.3f}",
                     f"{m['conformal']:.3f}"]
        if args.baseline:
            cells += list(tutte_baseline(check.V, check.F_outward))
        table.row(*cells)
    if args.scale:
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        doc.text(f"Peak resident memory of the run: {peak:.0f} MB.")
    return doc.finish(0, f"{good} of {len(cases)} meshes mapped with no flipped "
                      "and no collapsed face")


if __name__ == "__main__":
    sys.exit(main())
