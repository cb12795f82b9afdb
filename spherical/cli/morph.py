"""``spherical morph A B [--landmarks LA LB] [--frames N] -o DIR [--gif G]``:
the frames of a straight-line morph between two corresponded meshes."""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import (
    EXIT_OK,
    JSON_SUFFIXES,
    CommandError,
    about,
    add_force,
    add_output,
    add_report,
    check_folder,
    check_outputs,
    step,
    whole_number,
    write_json,
    wrote,
)
from .correspond import (
    add_pair_arguments,
    pair_report,
    run_correspondence,
    summary_line,
)

__all__ = ["register", "run", "frame_count"]


def frame_count(text):
    """``--frames``: an integer of at least 2 (the first frame A, the last B).

    Parameters
    ----------
    text : str

    Returns
    -------
    int

    Raises
    ------
    argparse.ArgumentTypeError
        Not an integer, or below 2 (argparse then exits with status 2).
    """
    try:
        v = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected an integer, found {text!r}"
        ) from None
    if v < 2:
        raise argparse.ArgumentTypeError(f"needs at least 2 frames, found {v}")
    return v


def run(args):
    """Correspond ``args.mesh_a`` and ``args.mesh_b``, write the frames,
    ``morph.json`` and the GIF ``args`` ask for; returns 0.  The outputs are
    checked before any work and written together: a failure leaves none of
    them (and no output folder this run made)."""
    from ..mesh.io import output_transaction
    from ..pairs.morph import morph_frames

    inputs = [args.mesh_a, args.mesh_b, *(args.landmarks or ())]
    if args.output is None:
        folder = Path(f"{Path(args.mesh_a).stem}_{Path(args.mesh_b).stem}_morph")
        if folder.exists() and not args.force:
            raise CommandError(f"the default output folder {folder} exists; give "
                               "-o DIR, or --force to write into it")
    else:
        folder = Path(args.output)
    outdir = check_folder(folder)
    gif, report_path = check_outputs([("--gif", args.gif, (".gif",)),
                                      ("--report", args.report, JSON_SUFFIXES)],
                                     inputs)
    with about(f"morphing {Path(args.mesh_a).name} into {Path(args.mesh_b).name}"):
        corr = run_correspondence(args)
        A, B = (m[:2] for m in corr.meshes)
        level = args.common
        with step(f"making {args.frames} frames", quiet=args.quiet):
            morph = morph_frames(A, B, corr, args.frames,
                                 connectivity="source" if level is None
                                 else "common",
                                 level=4 if level is None else level)
    made = not outdir.exists()
    outdir.mkdir(exist_ok=True)
    try:
        with output_transaction():
            paths = morph.save_ply(outdir)
            report = pair_report(args, corr)
            report.update(morph.report, output=str(outdir),
                          frames_written=[p.name for p in paths])
            if gif is not None:
                with step(f"drawing {gif}", quiet=args.quiet):
                    morph.save_gif(gif)
                report["gif"] = str(gif)
            write_json(outdir / "morph.json", report)
            if report_path is not None:
                report["report"] = str(report_path)
                write_json(report_path, report)
    except BaseException:
        if made:
            try:
                outdir.rmdir()  # empty again: the transaction removed its files
            except OSError:
                pass
        raise
    if not args.quiet:
        print(summary_line(args, corr) + f"; {len(paths)} frames -> {outdir}"
              + (f", {args.gif}" if args.gif is not None else ""))
    wrote([*(outdir / p.name for p in paths), outdir / "morph.json", gif,
           report_path], quiet=args.quiet)
    return EXIT_OK


def register(sub):
    """Add the ``morph`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "morph", help="morph between two meshes along their correspondence",
        description="Correspond A and B through their spherical maps (see "
        "'spherical correspond') and write the frames of the straight-line "
        "morph from A to B as DIR/frame_000.ply ..., a JSON report "
        "DIR/morph.json and optionally an animated GIF.",
    )
    add_pair_arguments(p, "morph")
    p.add_argument("--frames", type=frame_count, default=10,
                   help="number of frames, >= 2 (default: 10)")
    p.add_argument("--common", type=whole_number(0, 10), default=None,
                   metavar="LEVEL",
                   help="interpolate in a common connectivity: an icosphere of "
                   "LEVEL subdivisions pulled back through both maps (default: "
                   "A's connectivity)")
    add_output(p, what="the output folder, created if missing", metavar="DIR",
               default="A_B_morph")
    p.add_argument("--gif", default=None, help="also write an animated GIF")
    add_report(p, what="the report (also written as DIR/morph.json)")
    add_force(p)
    p.set_defaults(func=run)
    return p
