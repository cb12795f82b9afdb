"""``spherical sphere [--kind icosphere|uv] ... -o OUT``: write a generated sphere."""

from __future__ import annotations

from .common import EXIT_OK, check_output, whole_number

__all__ = ["register", "run", "KINDS", "BASES", "MAX_SUBDIVISIONS", "MAX_VERTICES"]

#: The values of ``--kind``.
KINDS = ("icosphere", "uv")

#: The values of ``--base`` (:data:`spherical.mesh.icosphere.BASES`, listed
#: here so that building the parser imports no numerical module).
BASES = ("icosahedron", "octahedron", "tetrahedron")

#: The largest ``--subdivisions`` (:data:`spherical.mesh.icosphere.MAX_SUBDIVISIONS`).
MAX_SUBDIVISIONS = 10

#: The most vertices a written sphere may have (PLY faces are int32).
MAX_VERTICES = 2**31 - 1


def run(args):
    """Write the icosphere or UV sphere ``args`` describe; returns 0."""
    from ..mesh.io import WRITE_SUFFIXES, write_mesh
    from .common import CommandError, about

    out = check_output(args.output, [], suffixes=WRITE_SUFFIXES)
    if args.kind == "uv" and args.rows * args.cols > MAX_VERTICES:
        raise CommandError(f"--rows {args.rows} --cols {args.cols} give more than "
                           f"{MAX_VERTICES:,} vertices; use fewer")
    with about(f"making the {args.kind} sphere"):
        V, F = _sphere(args)
    write_mesh(out, V, F, V if out.suffix.lower() == ".npz" else None)
    print(f"{args.kind}: {len(V)} vertices, {len(F)} faces -> {out}")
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
    p.add_argument("--kind", choices=KINDS, default="icosphere")
    p.add_argument("--subdivisions", type=whole_number(0, MAX_SUBDIVISIONS),
                   default=3, help=f"icosphere subdivisions, 0 to {MAX_SUBDIVISIONS} "
                   "(default: 3)")
    p.add_argument("--base", default="icosahedron", choices=BASES,
                   help="icosphere base solid (default: icosahedron)")
    p.add_argument("--rows", type=whole_number(2), default=16,
                   help="UV sphere latitude bands, at least 2 (default: 16)")
    p.add_argument("--cols", type=whole_number(3), default=32,
                   help="UV sphere longitude segments, at least 3 (default: 32)")
    p.add_argument("-o", "--output", required=True, help="output .ply/.obj/.npz")
    p.set_defaults(func=run)
    return p
