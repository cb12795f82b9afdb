"""``spherical sphere [--kind icosphere|uv] ... [-o OUT]``: write a generated sphere."""

from __future__ import annotations

import argparse
import re

from .common import (
    EXIT_OK,
    add_force,
    add_format,
    add_output,
    add_quiet,
    check_format,
    check_output,
    whole_number,
    wrote,
)

__all__ = ["register", "run", "KINDS", "BASES", "MAX_SUBDIVISIONS", "MAX_VERTICES",
           "uv_grid"]

#: The values of ``--kind``.
KINDS = ("icosphere", "uv")

#: The values of ``--base`` (:data:`spherical.mesh.icosphere.BASES`, listed
#: here so that building the parser imports no numerical module).
BASES = ("icosahedron", "octahedron", "tetrahedron")

#: The largest ``--subdivisions`` (:data:`spherical.mesh.icosphere.MAX_SUBDIVISIONS`).
MAX_SUBDIVISIONS = 10

#: The most vertices a written sphere may have (PLY faces are int32).
MAX_VERTICES = 2**31 - 1


def uv_grid(text):
    """``--grid uv:ROWSxCOLS`` (the spelling ``remesh --grid`` takes too).

    Parameters
    ----------
    text : str

    Returns
    -------
    (rows, cols) : tuple of int

    Raises
    ------
    argparse.ArgumentTypeError
        Not ``uv:ROWSxCOLS`` with at least 2 rows and 3 columns.

    Examples
    --------
    >>> uv_grid("uv:16x32")
    (16, 32)
    """
    m = re.fullmatch(r"uv:(\d+)x(\d+)", text)
    if not m:
        raise argparse.ArgumentTypeError(
            f"{text!r} is not uv:ROWSxCOLS (e.g. uv:16x32)")
    rows, cols = int(m.group(1)), int(m.group(2))
    if rows < 2 or cols < 3:
        raise argparse.ArgumentTypeError(
            f"a UV grid needs at least 2 rows (latitude bands) and 3 columns "
            f"(longitude segments), got {rows}x{cols}")
    return rows, cols


def run(args):
    """Write the icosphere or UV sphere ``args`` describe; returns 0."""
    from ..mesh.io import write_mesh
    from .common import CommandError, about, mesh_output

    if args.grid is not None:
        if args.rows is not None or args.cols is not None:
            raise CommandError("give --grid uv:ROWSxCOLS or --rows/--cols, not both")
        args.kind = "uv"
        args.rows, args.cols = args.grid
    args.rows = 16 if args.rows is None else args.rows
    args.cols = 32 if args.cols is None else args.cols
    out, suffixes = mesh_output(args.output,
                                "uv_sphere" if args.kind == "uv" else "icosphere",
                                "", format=args.format, force=args.force)
    out = check_output(out, [], suffixes=suffixes)
    fmt = check_format(out, args.format)
    if args.kind == "uv" and args.rows * args.cols > MAX_VERTICES:
        raise CommandError(f"--grid uv:{args.rows}x{args.cols} gives more than "
                           f"{MAX_VERTICES:,} vertices; use fewer")
    with about(f"making the {args.kind} sphere"):
        V, F = _sphere(args)
    write_mesh(out, V, F, V if out.suffix.lower() == ".npz" and fmt is None
               else None, format=fmt)
    if not args.quiet:
        print(f"{args.kind}: {len(V)} vertices, {len(F)} faces -> {out}")
    wrote([out], quiet=args.quiet)
    return EXIT_OK


def _sphere(args):
    if args.kind == "icosphere":
        from ..mesh.icosphere import icosphere

        return icosphere(args.subdivisions, base=args.base)
    from ..mesh.uv_sphere import uv_sphere

    return uv_sphere(args.rows, args.cols)


def register(sub):
    """Add the ``sphere`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser("sphere", help="write an icosphere or a UV sphere")
    p.add_argument("--kind", choices=KINDS, default="icosphere",
                   help="icosphere (subdivided solid) or uv (latitude/longitude "
                   "grid) (default: icosphere; --grid uv:... implies uv)")
    p.add_argument("--subdivisions", type=whole_number(0, MAX_SUBDIVISIONS),
                   default=3, help=f"icosphere subdivisions, 0 to {MAX_SUBDIVISIONS} "
                   "(default: 3)")
    p.add_argument("--base", default="icosahedron", choices=BASES,
                   help="icosphere base solid (default: icosahedron)")
    p.add_argument("--grid", type=uv_grid, default=None, metavar="uv:ROWSxCOLS",
                   help="UV sphere of ROWS latitude bands (at least 2) and COLS "
                   "longitude segments (at least 3), as remesh --grid spells it "
                   "(default: uv:16x32)")
    # the old spelling of --grid, kept working
    p.add_argument("--rows", type=whole_number(2), default=None,
                   help=argparse.SUPPRESS)
    p.add_argument("--cols", type=whole_number(3), default=None,
                   help=argparse.SUPPRESS)
    add_output(p, what="the sphere mesh (.ply, .obj, .npz, .gii, .vtk, ...)",
               default="icosphere.ply or uv_sphere.ply")
    add_format(p)
    add_force(p)
    add_quiet(p)
    p.set_defaults(func=run)
    return p
