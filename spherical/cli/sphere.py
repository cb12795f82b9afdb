"""``spherical sphere [--kind icosphere|uv] ... -o OUT``: write a generated sphere."""

from __future__ import annotations

from .common import EXIT_OK, check_output

__all__ = ["register", "run", "KINDS", "BASES"]

#: The values of ``--kind``.
KINDS = ("icosphere", "uv")

#: The values of ``--base`` (:data:`spherical.mesh.icosphere.BASES`, listed
#: here so that building the parser imports no numerical module).
BASES = ("icosahedron", "octahedron", "tetrahedron")


def run(args):
    """Write the icosphere or UV sphere ``args`` describe; returns 0."""
    from ..mesh.io import WRITE_SUFFIXES, write_mesh

    out = check_output(args.output, [], suffixes=WRITE_SUFFIXES)
    if args.kind == "icosphere":
        from ..mesh.icosphere import icosphere

        V, F = icosphere(args.subdivisions, base=args.base)
    else:
        from ..mesh.uv_sphere import uv_sphere

        V, F = uv_sphere(args.rows, args.cols)
    write_mesh(out, V, F, V if out.suffix.lower() == ".npz" else None)
    print(f"{args.kind}: {len(V)} vertices, {len(F)} faces -> {out}")
    return EXIT_OK


def register(sub):
    """Add the ``sphere`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser("sphere", help="write an icosphere or a UV sphere")
    p.add_argument("--kind", choices=KINDS, default="icosphere")
    p.add_argument("--subdivisions", type=int, default=3,
                   help="icosphere subdivisions (default: 3)")
    p.add_argument("--base", default="icosahedron", choices=BASES,
                   help="icosphere base solid (default: icosahedron)")
    p.add_argument("--rows", type=int, default=16,
                   help="UV sphere latitude bands (default: 16)")
    p.add_argument("--cols", type=int, default=32,
                   help="UV sphere longitude segments (default: 32)")
    p.add_argument("-o", "--output", required=True, help="output .ply/.obj/.npz")
    p.set_defaults(func=run)
    return p
