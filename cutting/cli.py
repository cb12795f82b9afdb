"""The ``spherical uv`` subcommand: a (u, v) atlas of a mesh, written to a file.

Registered through the ``spherical.commands`` entry-point group (see
:mod:`spherical.cli`): ``register(sub)`` adds the sub-parser.

``spherical uv MESH [-o OUT] [--layout latlong|disk] [--method NAME]
[--refine ...] [--clean] [--texture IMAGE] [--picture PNG] [--report JSON]
[--force] [-q]`` (the shared flags: :mod:`spherical.cli.common`)

- ``OUT.obj``: positions shared, faces ``v/vt``, (u, v) per corner.
- ``OUT.glb``: the vertex-duplicated mesh with a texture image (``--texture``,
  default a checkerboard).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

__all__ = ["register", "run_uv"]


def _read_image(path):
    """The texture image as an RGB array, or a CommandError saying why not."""
    import numpy as np
    from PIL import Image, UnidentifiedImageError

    from spherical.cli.common import CommandError

    if not Path(path).is_file():
        raise CommandError(f"cannot read --texture {path}: no such file")
    try:
        with Image.open(os.fspath(path)) as im:
            return np.asarray(im.convert("RGB"))
    except (UnidentifiedImageError, OSError, ValueError) as exc:
        raise CommandError(f"cannot read --texture {path}: not an image Pillow can "
                           f"read ({type(exc).__name__}: {exc})") from exc


def run_uv(args):
    """Run ``spherical uv`` on parsed arguments; returns the exit status.

    Every output is checked before any work and all of them are written
    together (:func:`spherical.mesh.io.output_transaction`), or none.
    """
    from spherical import errors
    from spherical.cli.common import (
        JSON_SUFFIXES,
        about,
        check_outputs,
        default_output,
        print_warnings,
        read_input,
        refine_option,
        step,
        write_json,
        wrote,
    )
    from spherical.mesh.io import IMAGE_FORMATS, output_transaction

    from . import checkerboard, disk_atlas, latlong_atlas, write_glb, write_obj_with_uv

    mesh = Path(args.mesh)
    output = (args.output if args.output is not None
              else default_output(mesh, "_uv.obj", force=args.force))
    out, picture, report_path = check_outputs(
        [("output", output, (".obj", ".glb")),
         ("--picture", args.picture, tuple(IMAGE_FORMATS)),
         ("--report", args.report, JSON_SUFFIXES)], [mesh, args.texture])
    image = _read_image(args.texture) if args.texture else None

    V, F, cleaning = read_input(mesh, clean=args.clean, quiet=args.quiet)
    size = f"{mesh.name} ({len(V):,} vertices, {len(F):,} faces)"
    smap = None
    with about(f"cutting {size}"):
        if args.layout == "latlong":
            from spherical.maps.parameterize import map_for_job

            # the uv job's map (balanced) unless --method names another
            with step(f"mapping {size}", quiet=args.quiet):
                smap = map_for_job((V, F), "uv", method=args.method,
                                   refine=refine_option(args.refine, job=True),
                                   progress=not args.quiet)
            if not smap.bijective:
                raise errors.MeshError(
                    f"the {smap.method} map of {mesh.name} is not bijective "
                    f"({smap.flipped} flipped faces); a latlong atlas needs a "
                    "bijective map: try another "
                    "--method or --layout disk"
                )
            with step(f"cutting {size} along a meridian"
                      + (" (--rotate: searching the seam)" if args.rotate else ""),
                      quiet=args.quiet):
                atlas = latlong_atlas(V, F, smap.S, rotate=args.rotate)
            method = smap.method
        else:
            with step(f"cutting {size} to a disc and flattening it",
                      quiet=args.quiet):
                atlas = disk_atlas(V, F)
            method = atlas.report["init"]
    r = atlas.report
    summary = {
        "input": args.mesh,
        "output": str(out),
        "layout": atlas.layout,
        "method": method,
        "vertices": int(len(V)),
        "faces": int(len(F)),
        "cut_vertices": int(len(atlas.V_cut)),
        "flipped": int(r["flipped"]),
        "relative_seam_length": float(r["relative_seam_length"]),
        "distortion": r["distortion"],
        "seconds": float(r["seconds"]),
    }
    if smap is not None:
        summary["map"] = smap.report()
    if cleaning is not None:
        summary["clean"] = cleaning
    with output_transaction():
        if out.suffix.lower() == ".obj":
            write_obj_with_uv(out, V, F, atlas.uv)
        else:
            write_glb(out, atlas, image if image is not None else checkerboard())
        if picture is not None:
            from .picture import uv_picture

            uv_picture(atlas, picture, title=mesh.name)
            summary["picture"] = str(picture)
        if report_path is not None:
            summary["report"] = str(report_path)
            write_json(report_path, summary)
    if not args.quiet:
        print(
            f"{mesh.name}: {atlas.layout} atlas ({method}) -> {out}: "
            f"{len(atlas.V_cut)} cut vertices, {r['flipped']} flipped faces, "
            f"seam {100 * r['relative_seam_length']:.2f}% of the edge length, "
            f"conformal {r['distortion']['conformal']:.3f}"
        )
    if smap is not None:
        print_warnings(smap.warnings)
    if r["flipped"]:
        print(f"warning: {r['flipped']} flipped (u, v) faces", file=sys.stderr)
    wrote([out, picture, report_path], quiet=args.quiet)
    return 0


def register(sub):
    """Add the ``uv`` sub-parser to ``spherical``'s sub-parsers."""
    from spherical.cli.common import (
        add_clean,
        add_force,
        add_method,
        add_output,
        add_quiet,
        add_refine,
        add_report,
    )

    p = sub.add_parser(
        "uv",
        help="cut a mesh open and write a (u, v) atlas (OBJ with vt, or GLB)",
        description="Cut a closed genus-0 mesh open along a seam and write a "
        "(u, v) atlas: 'latlong' maps it to the sphere first (--method) and "
        "uses longitude / latitude with a seam along a meridian; 'disk' cuts "
        "it along a tree through its curvature peaks and flattens the disc.",
    )
    p.add_argument("mesh", help="mesh file (OBJ, PLY, OFF, STL, GLB, ...)")
    add_output(p, what="the atlas: .obj (v, vt, f v/vt) or .glb (textured)",
               default="MESH_uv.obj")
    p.add_argument("--layout", choices=("latlong", "disk"), default="latlong",
                   help="latlong: longitude/latitude of the sphere map; disk: "
                   "cut along a tree and flatten (default: latlong)")
    add_method(p, "uv", what="the spherical map for --layout latlong")
    add_refine(p, "uv")
    add_clean(p)
    p.add_argument("--rotate", action="store_true",
                   help="latlong: put the seam where the mesh has the least area")
    p.add_argument("--texture", default=None,
                   help="image for the .glb texture (default: a checkerboard)")
    p.add_argument("--picture", default=None,
                   help="write a picture (.png, .jpg, ...) of the (u, v) layout")
    add_report(p)
    add_force(p)
    add_quiet(p)
    p.set_defaults(func=run_uv)
