"""The ``spherical`` command.

Subcommands that need only this package live here (``info``, ``map``,
``sphere``, and ``batch``, ``correspond`` and ``morph`` from their modules); other packages add theirs through the entry-point group
``spherical.commands``: each entry point names a function ``register(sub)``
that receives the argparse sub-parsers object and adds one sub-parser whose
``func`` default runs it.  The core knows those commands by name, never by
import, so ``spherical`` never depends on ``cutting`` or ``remesh``.

Exit status: 0 on success, 2 on invalid input (one line ``error: ...`` on
stderr, no output written), 3 when a map was required to be bijective and is
not, 4 when ``batch`` ran but some meshes failed, 130 when interrupted, 1 on an
internal failure.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
from importlib.metadata import entry_points
from pathlib import Path

from ..mesh import errors

__all__ = ["main", "build_parser", "CommandError"]

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_INPUT = 2
EXIT_NOT_BIJECTIVE = 3

ENTRY_POINT_GROUP = "spherical.commands"


class CommandError(Exception):
    """A problem with the command line (bad paths, options): exit status 2."""


def _fresh_output(path):
    """``path`` if it does not exist, else the first free ``stem.N.suffix``."""
    path = Path(path)
    if not path.exists():
        return path
    k = 1
    while True:
        cand = path.with_name(f"{path.stem}.{k}{path.suffix}")
        if not cand.exists():
            return cand
        k += 1


def _check_output(out, inputs):
    """Refuse an output that is one of the inputs, or a bad suffix."""
    out = Path(out)
    for p in inputs:
        if p is not None and Path(p).exists() and out.exists():
            if os.path.samefile(out, p):
                raise CommandError(
                    f"output {out} is the input file; name another output"
                )
    if out.parent and not out.parent.exists():
        raise CommandError(f"cannot write {out}: folder {out.parent} does not exist")
    return out


def _write_json(path, data):
    path = Path(path)
    tmp = path.with_name(path.name + ".part")
    tmp.write_text(json.dumps(data, indent=2) + "\n")
    os.replace(tmp, path)


# --- info ---------------------------------------------------------------------


def _cmd_info(args):
    from ..mesh.io import read_mesh
    from ..mesh.validate import diagnose

    diag = diagnose(*read_mesh(args.mesh))
    info = diag.info
    info["path"] = str(args.mesh)
    info["star_shaped"] = None
    info["star_margin"] = None
    if diag.valid:
        # a valid mesh: reuse its validation instead of validating again
        from ..maps.kernel import is_star_shaped

        star, margin = is_star_shaped(diag.check)
        info["star_shaped"] = bool(star)
        info["star_margin"] = float(margin)
    if args.json:
        print(json.dumps(info, indent=2))
        return EXIT_OK
    yes = {True: "yes", False: "no", None: "n/a"}
    lines = [
        f"mesh:          {args.mesh}",
        f"vertices:      {info['n_vertices']}",
        f"faces:         {info['n_faces']}",
        f"edges:         {info['n_edges']}",
        f"closed:        {yes[info['closed']]}"
        + ("" if info["closed"] else
           f" ({info['boundary_loops']} boundary loops, "
           f"{info['boundary_edges']} edges)"),
        f"manifold:      {yes[info['manifold']]}",
        f"components:    {info['components']}",
        f"euler:         {info['euler']}",
        f"genus:         {info['genus'] if info['genus'] is not None else 'n/a'}",
        f"orientation:   {info['orientation']}"
        + (" (faces wound inward; maps keep the winding as given)"
           if info["orientation"] == "inward" else ""),
        f"star-shaped:   {yes[info['star_shaped']]}"
        + ("" if info["star_margin"] is None else
           f" (kernel margin {info['star_margin']:+.3g} of the bbox diagonal)"),
    ]
    if info["problems"]:
        lines.append("problems:")
        lines += [f"  {p['error']}: {p['message']}" for p in info["problems"]]
    else:
        lines.append("problems:      none (a valid closed genus-0 mesh)")
    print("\n".join(lines))
    return EXIT_OK


# --- map ----------------------------------------------------------------------


def _cmd_map(args):
    from ..maps.parameterize import parameterize
    from ..mesh.io import bundled_mesh

    mesh = Path(args.mesh) if args.mesh is not None else bundled_mesh()
    if args.output is not None:
        out = _check_output(args.output, [mesh])
    else:
        out = _fresh_output(Path.cwd() / f"{mesh.stem}_sphere.ply")
    if out.suffix.lower() not in (".ply", ".obj", ".npz"):
        raise CommandError(f"output {out} must end in .ply, .obj or .npz")
    for extra in (args.report, args.picture):
        if extra is not None:
            _check_output(extra, [mesh])
    result = parameterize(mesh, method=args.method, progress=not args.quiet,
                          refine=None if args.refine == "none" else args.refine)
    report = dict(result.report())
    report["input"] = str(mesh)
    if args.require_bijective and not result.bijective:
        print(
            f"error: the map is not bijective ({result.flipped} flipped, "
            f"{report['collapsed']} collapsed faces); nothing written",
            file=sys.stderr,
        )
        return EXIT_NOT_BIJECTIVE
    result.save(out)
    report["output"] = str(out)
    if args.picture is not None:
        from ..maps.picture import render_map

        render_map(result.V, result.F, result.S, args.picture,
                   orientation=result.orientation,
                   title=f"{mesh.name}: {result.method}")
        report["picture"] = str(args.picture)
    if args.report is not None:
        _write_json(args.report, report)
    for w in report["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    if not args.quiet:
        d = report["distortion"]
        print(
            f"{mesh.name}: {report['vertices']} vertices, {report['faces']} "
            f"faces -> {out} ({result.method}, {report['seconds']:.3f} s, "
            f"{report['flipped']} flipped faces, conformal "
            f"{d['conformal']['mean']:.4f}, mean |log area ratio| "
            f"{d['mean_abs_log_area_ratio']:.4f})"
        )
    return EXIT_OK


# --- sphere -------------------------------------------------------------------


def _cmd_sphere(args):
    from ..mesh.io import write_mesh

    out = _check_output(args.output, [])
    if out.suffix.lower() not in (".ply", ".obj", ".npz"):
        raise CommandError(f"output {out} must end in .ply, .obj or .npz")
    if args.kind == "icosphere":
        from ..mesh.icosphere import icosphere

        V, F = icosphere(args.subdivisions, base=args.base)
    else:
        from ..mesh.uv_sphere import uv_sphere

        V, F = uv_sphere(args.rows, args.cols)
    write_mesh(out, V, F, V if out.suffix.lower() == ".npz" else None)
    print(f"{args.kind}: {len(V)} vertices, {len(F)} faces -> {out}")
    return EXIT_OK


# --- parser -------------------------------------------------------------------


def _method_names():
    from ..maps.parameterize import available_methods

    return list(available_methods())


def build_parser():
    """The argument parser with the core subcommands and the plug-ins."""
    parser = argparse.ArgumentParser(
        prog="spherical",
        description="Spherical parameterization of closed genus-0 triangle meshes.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")

    p = sub.add_parser("info", help="topology and validity of a mesh")
    p.add_argument("mesh", help="mesh file (OBJ, PLY, OFF, STL, GLB)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=_cmd_info)

    p = sub.add_parser(
        "map", help="map a mesh onto the unit sphere",
        description="Map a closed genus-0 mesh onto the unit sphere. Without "
        "MESH, maps the small mesh bundled with the package.",
    )
    p.add_argument("mesh", nargs="?", default=None,
                   help="mesh file (default: the bundled blob)")
    p.add_argument("--method", default="auto", choices=_method_names(),
                   help="method (default: auto)")
    p.add_argument("-o", "--output", default=None,
                   help="output .ply, .obj or .npz (default: MESH_sphere.ply "
                   "in the current folder, never overwriting a file)")
    p.add_argument("--refine", choices=("none", "area", "isometric"), default="none",
                   help="'area': then move vertices towards equal areas with "
                   "flip-safe steps; 'isometric': towards an isometry (lower "
                   "conformal and area distortion together); both need a "
                   "bijective map")
    p.add_argument("--report", default=None, help="write the report as JSON")
    p.add_argument("--picture", default=None,
                   help="write a PNG of the mesh and its sphere")
    p.add_argument("--require-bijective", action="store_true",
                   help="exit with status 3, writing nothing, if the map has "
                   "flipped or collapsed faces")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar or summary line")
    p.set_defaults(func=_cmd_map)

    p = sub.add_parser("sphere", help="write an icosphere or a UV sphere")
    p.add_argument("--kind", choices=("icosphere", "uv"), default="icosphere")
    p.add_argument("--subdivisions", type=int, default=3,
                   help="icosphere subdivisions (default: 3)")
    p.add_argument("--base", default="icosahedron",
                   choices=("icosahedron", "octahedron", "tetrahedron"),
                   help="icosphere base solid (default: icosahedron)")
    p.add_argument("--rows", type=int, default=16,
                   help="UV sphere latitude bands (default: 16)")
    p.add_argument("--cols", type=int, default=32,
                   help="UV sphere longitude segments (default: 32)")
    p.add_argument("-o", "--output", required=True, help="output .ply/.obj/.npz")
    p.set_defaults(func=_cmd_sphere)

    from .batch import register_batch
    from ..pairs.correspond import register_correspond
    from ..pairs.morph import register_morph

    register_batch(sub)
    register_correspond(sub)
    register_morph(sub)

    for ep in entry_points(group=ENTRY_POINT_GROUP):
        register = ep.load()
        register(sub)
    return parser


def main(argv=None):
    """Run the ``spherical`` command; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    if getattr(args, "func", None) is None:
        parser.print_help(sys.stderr)
        return EXIT_INPUT
    try:
        return int(args.func(args) or EXIT_OK)
    except (errors.MeshError, CommandError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except OSError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_INPUT
    except errors.MethodError as exc:
        print(f"error: internal failure: {exc}", file=sys.stderr)
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        print("error: interrupted", file=sys.stderr)
        return 130
    except Exception as exc:  # the last line of defence of a command
        print(f"error: internal failure: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
