"""``spherical correspond A B [--landmarks LA LB] -o OUT.npz``: point
correspondence of two meshes through their spherical maps.

The arguments and the reading of A and B are shared with ``spherical morph``
(:mod:`spherical.cli.morph`): :func:`add_pair_arguments`,
:func:`run_correspondence` and :func:`summary_line`.
"""

from __future__ import annotations

from pathlib import Path

from .common import (
    EXIT_OK,
    JSON_SUFFIXES,
    CommandError,
    about,
    add_clean,
    add_force,
    add_method,
    add_output,
    add_quiet,
    add_refine,
    add_report,
    check_outputs,
    default_output,
    print_warnings,
    read_input,
    refine_option,
    step,
    write_json,
    wrote,
)

__all__ = ["register", "run", "add_pair_arguments", "run_correspondence",
           "summary_line", "ALIGNMENTS", "pair_report"]

#: The values of ``--align`` (:data:`spherical.pairs.correspond.ALIGNMENTS`,
#: listed here so that building the parser imports no numerical module).
ALIGNMENTS = ("rotation", "mobius", "warp", "principal", "none")


def add_pair_arguments(p, job="correspond"):
    """Add the arguments of a command on two meshes A and B.

    ``A``, ``B``, ``--landmarks LA LB``, ``--align``, ``--method``,
    ``--refine``, ``--clean`` and ``-q/--quiet``.

    Parameters
    ----------
    p : argparse.ArgumentParser
        The sub-parser.
    job : str, default: "correspond"
        The job whose default map ``--method`` shows (``"morph"``).
    """
    p.add_argument("mesh_a", metavar="A",
                   help="first mesh file (OBJ, PLY, OFF, ...), or an .npz map "
                   "written by 'spherical map' (its map is used as it is)")
    p.add_argument("mesh_b", metavar="B", help="second mesh file or .npz map")
    p.add_argument("--landmarks", nargs=2, metavar=("LA", "LB"), default=None,
                   help="landmark files, one vertex index per line (line i of "
                   "LA corresponds to line i of LB)")
    p.add_argument("--align", default=None, choices=ALIGNMENTS,
                   help="alignment of A's map to B's (default: rotation with "
                   "--landmarks; without them principal: Moebius centring and "
                   "a rotation fitted to the shapes' principal axes, with a "
                   "warning; none overlays the maps as they are)")
    add_method(p, job, what="the spherical map of mesh files")
    add_refine(p, job)
    add_clean(p)
    add_quiet(p)


def _meshes(args):
    """A and B as :func:`spherical.pairs.correspond.correspond` takes them:
    ``(V, F)`` pairs (cleaned with ``--clean``), or ``(V, F, S)`` triples of
    ``.npz`` maps (``(V, F)`` without S); and the cleaning of each (None)."""
    from ..mesh.io import read_map

    for m in (args.mesh_a, args.mesh_b):
        if Path(m).is_dir():
            raise CommandError(f"cannot read {m}: it is a folder, not a mesh file")
        if not Path(m).is_file():
            raise CommandError(f"cannot read {m}: no such file")
    meshes, cleanings = [], []
    for m in (args.mesh_a, args.mesh_b):
        if Path(m).suffix.lower() == ".npz":  # a map saved by `spherical map`
            V, F, S = read_map(m)
            meshes.append((V, F) if S is None else (V, F, S))
            cleanings.append(None)
        else:
            V, F, cleaning = read_input(m, clean=getattr(args, "clean", False),
                                        quiet=args.quiet)
            meshes.append((V, F))
            cleanings.append(cleaning)
    return meshes, cleanings


def run_correspondence(args):
    """Read, map and correspond the two meshes the arguments name.

    Parameters
    ----------
    args : argparse.Namespace
        With the arguments of :func:`add_pair_arguments`.

    Returns
    -------
    spherical.pairs.correspond.Correspondence
        Its ``meshes`` attribute holds A and B as read (``(V, F)`` or
        ``(V, F, S)``) and ``cleanings`` what ``--clean`` did to each.

    Raises
    ------
    CommandError
        A file is missing, ``--align`` needs landmarks that were not given,
        or ``--method`` is unknown.

    Notes
    -----
    Without landmarks the library's warning (align by principal axes,
    landmarks do better) is printed as a ``warning:`` line.
    """
    import warnings

    from ..pairs.correspond import correspond, read_landmarks

    meshes, cleanings = _meshes(args)
    landmarks = None
    if args.landmarks is not None:
        landmarks = (read_landmarks(args.landmarks[0]),
                     read_landmarks(args.landmarks[1]))
        if args.align == "principal":
            raise CommandError("--align principal is for meshes without "
                               "--landmarks; with them use rotation, mobius or "
                               "warp")
    elif args.align not in (None, "rotation", "principal", "none"):
        raise CommandError(f"--align {args.align} needs --landmarks LA LB")
    refine = refine_option(args.refine, job=True)
    with warnings.catch_warnings(record=True) as caught, \
            step(f"mapping and corresponding {Path(args.mesh_a).name} and "
                 f"{Path(args.mesh_b).name}", quiet=args.quiet):
        warnings.simplefilter("always")
        corr = correspond(meshes[0], meshes[1], landmarks=landmarks,
                          align=args.align, method=args.method, refine=refine)
    print_warnings(w for w in caught if issubclass(w.category, UserWarning))
    corr.meshes, corr.cleanings = meshes, cleanings
    return corr


def pair_report(args, corr):
    """The report of a command on A and B: the correspondence's, the inputs
    as given and what ``--clean`` did.

    Parameters
    ----------
    args : argparse.Namespace
    corr : spherical.pairs.correspond.Correspondence
        As :func:`run_correspondence` returns it.

    Returns
    -------
    dict
    """
    rep = dict(corr.report)
    rep.update(input_a=str(args.mesh_a), input_b=str(args.mesh_b),
               residuals=[float(x) for x in corr.residuals])
    for side, c in zip("ab", getattr(corr, "cleanings", (None, None))):
        if c is not None:
            rep[f"clean_{side}"] = c
    return rep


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
    output = (args.output if args.output is not None else default_output(
        args.mesh_a, f"_{Path(args.mesh_b).stem}_correspond.npz",
        force=args.force))
    out, report_path = check_outputs(
        [("output", output, (".npz",)),
         ("--report", args.report, JSON_SUFFIXES)], inputs)
    with about(f"corresponding {Path(args.mesh_a).name} and "
               f"{Path(args.mesh_b).name}"):
        corr = run_correspondence(args)
    with output_transaction():
        corr.save(out)
        if report_path is not None:
            rep = pair_report(args, corr)
            rep.update(output=str(out), report=str(report_path))
            write_json(report_path, rep)
    if not args.quiet:
        print(summary_line(args, corr) + f" -> {out}")
    wrote([out, report_path], quiet=args.quiet)
    return EXIT_OK


def register(sub):
    """Add the ``correspond`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "correspond", help="point correspondence of two meshes by their maps",
        description="Map A and B onto the sphere, align A's map to B's by "
        "landmark pairs (without them: Moebius centring and a rotation fitted "
        "to the principal axes, with a warning) and write, for every vertex of A, the face of B, the "
        "barycentric coordinates and the 3D point on B (arrays face, bary, "
        "points), the same from B to A (reverse_*), and the landmark "
        "residuals in radians (residuals).",
    )
    add_pair_arguments(p, "correspond")
    add_output(p, what="the correspondence arrays (.npz)",
               default="A_B_correspond.npz")
    add_report(p)
    add_force(p)
    p.set_defaults(func=run)
    return p
