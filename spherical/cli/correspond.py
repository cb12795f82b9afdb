"""``spherical correspond A B [--landmarks LA LB] -o OUT.npz``: point
correspondence of two meshes through their spherical maps.

The arguments and the reading of A and B are shared with ``spherical morph``
(:mod:`spherical.cli.morph`): :func:`add_pair_arguments`,
:func:`run_correspondence` and :func:`summary_line`.
"""

from __future__ import annotations

from pathlib import Path

from ..maps.registry import JOBS, method_names
from .common import (
    EXIT_OK,
    JSON_SUFFIXES,
    CommandError,
    about,
    check_outputs,
    write_json,
)

__all__ = ["register", "run", "add_pair_arguments", "run_correspondence",
           "summary_line", "ALIGNMENTS"]

#: The values of ``--align`` (:func:`spherical.pairs.align.align_maps`).
ALIGNMENTS = ("rotation", "mobius", "warp", "none")


def add_pair_arguments(p):
    """Add the arguments of a command on two meshes A and B.

    ``A``, ``B``, ``--landmarks LA LB``, ``--align``, ``--method`` and
    ``-q/--quiet``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-parser.
    """
    p.add_argument("mesh_a", metavar="A",
                   help="first mesh file (OBJ, PLY, OFF, ...), or an .npz map "
                   "written by 'spherical map' (its map is used as it is)")
    p.add_argument("mesh_b", metavar="B", help="second mesh file or .npz map")
    p.add_argument("--landmarks", nargs=2, metavar=("LA", "LB"), default=None,
                   help="landmark files, one vertex index per line (line i of "
                   "LA corresponds to line i of LB)")
    p.add_argument("--align", default="rotation", choices=ALIGNMENTS,
                   help="alignment of A's map to B's (default: rotation; "
                   "without --landmarks: none)")
    p.add_argument("--method", default=None, choices=method_names(),
                   help=f"sphere map for mesh files (default: "
                   f"{JOBS['correspond'].method}, the correspond job's map: "
                   f"{JOBS['correspond'].why})")
    p.add_argument("-q", "--quiet", action="store_true", help="no summary line")


def _meshes(args):
    """A and B as :func:`spherical.pairs.correspond.correspond` takes them:
    paths, or ``(V, F, S)`` triples of ``.npz`` maps (``(V, F)`` without S)."""
    from ..mesh.io import read_map

    for m in (args.mesh_a, args.mesh_b):
        if Path(m).is_dir():
            raise CommandError(f"cannot read {m}: it is a folder, not a mesh file")
        if not Path(m).is_file():
            raise CommandError(f"cannot read {m}: no such file")
    meshes = []
    for m in (args.mesh_a, args.mesh_b):
        if Path(m).suffix.lower() == ".npz":  # a map saved by `spherical map`
            V, F, S = read_map(m)
            meshes.append((V, F) if S is None else (V, F, S))
        else:
            meshes.append(m)
    return meshes


def run_correspondence(args):
    """Read, map and correspond the two meshes the arguments name.

    Parameters
    ----------
    args : argparse.Namespace
        With the arguments of :func:`add_pair_arguments`.

    Returns
    -------
    spherical.pairs.correspond.Correspondence

    Raises
    ------
    CommandError
        A file is missing, ``--align`` needs landmarks that were not given,
        or ``--method`` is unknown.
    """
    from ..pairs.correspond import correspond, read_landmarks

    meshes = _meshes(args)
    landmarks = None
    if args.landmarks is not None:
        landmarks = (read_landmarks(args.landmarks[0]),
                     read_landmarks(args.landmarks[1]))
    elif args.align not in ("rotation", "none"):
        raise CommandError(f"--align {args.align} needs --landmarks LA LB")
    return correspond(meshes[0], meshes[1], landmarks=landmarks,
                      align=args.align if landmarks is not None else "none",
                      method=args.method)


def summary_line(args, corr):
    """One line on a correspondence: sizes, alignment, residuals, flips.

    Parameters
    ----------
    args : argparse.Namespace
        With ``mesh_a`` and ``mesh_b``.
    corr : spherical.pairs.correspond.Correspondence

    Returns
    -------
    str
    """
    r = corr.report
    res = corr.residuals
    text = (f"{Path(args.mesh_a).name} -> {Path(args.mesh_b).name}: "
            f"{r['vertices_a']} and {r['vertices_b']} vertices, align "
            f"{r['alignment']['method']}")
    if len(res):
        text += (f", {len(res)} landmarks, residual max {res.max():.3g} mean "
                 f"{res.mean():.3g} rad")
    text += f", flipped faces {r['flipped_a']} (A aligned) / {r['flipped_b']} (B)"
    return text


def run(args):
    """Correspond ``args.mesh_a`` and ``args.mesh_b``, write the arrays (and
    the report) and say so; returns 0.  Both outputs are checked before any
    work and written together, or not at all."""
    from ..mesh.io import output_transaction

    inputs = [args.mesh_a, args.mesh_b, *(args.landmarks or ())]
    out, report_path = check_outputs(
        [("output", args.output, (".npz",)),
         ("--report", args.report, JSON_SUFFIXES)], inputs)
    with about(f"corresponding {Path(args.mesh_a).name} and "
               f"{Path(args.mesh_b).name}"):
        corr = run_correspondence(args)
    with output_transaction():
        corr.save(out)
        if report_path is not None:
            rep = dict(corr.report)
            rep.update(a=str(args.mesh_a), b=str(args.mesh_b), output=str(out),
                       residuals=[float(x) for x in corr.residuals])
            write_json(report_path, rep)
    if not args.quiet:
        print(summary_line(args, corr) + f" -> {out}")
    return EXIT_OK


def register(sub):
    """Add the ``correspond`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "correspond", help="point correspondence of two meshes by their maps",
        description="Map A and B onto the sphere, align A's map to B's by "
        "landmark pairs and write, for every vertex of A, the face of B, the "
        "barycentric coordinates and the 3D point on B (arrays face, bary, "
        "points), the same from B to A (reverse_*), and the landmark "
        "residuals in radians (residuals).",
    )
    add_pair_arguments(p)
    p.add_argument("-o", "--output", required=True, help="output .npz")
    p.add_argument("--report", default=None, help="write a JSON report (.json)")
    p.set_defaults(func=run)
    return p
