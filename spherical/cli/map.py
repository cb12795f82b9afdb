"""``spherical map [MESH] [--method NAME] [-o OUT] ...``: one mesh onto the sphere."""

from __future__ import annotations

import sys
from pathlib import Path

from .common import (
    EXIT_NOT_BIJECTIVE,
    EXIT_OK,
    JSON_SUFFIXES,
    REFINEMENTS,
    about,
    add_clean,
    add_force,
    add_format,
    add_method,
    add_output,
    add_quiet,
    add_refine,
    add_report,
    check_format,
    check_outputs,
    job_refine,
    mesh_output,
    print_warnings,
    refine_option,
    step,
    write_json,
    wrote,
)

__all__ = ["register", "run", "REFINEMENTS"]

#: The default output name's tail for each ``--format`` (freesurfer: no suffix).
def run(args):
    """Map ``args.mesh`` (the bundled mesh without one) and write the map, the
    report and the picture ``args`` ask for; returns 0, or 3 (nothing
    written) when ``--require-bijective`` is given and the map is not
    bijective.

    Every output is checked before any work (:func:`check_outputs`) and the
    outputs are written together (:func:`spherical.mesh.io.output_transaction`):
    a failure at any point leaves none of them.
    """
    from ..maps.parameterize import parameterize
    from ..maps.registry import JOBS
    from ..mesh.io import (
        IMAGE_FORMATS,
        bundled_mesh,
        output_transaction,
        read_mesh,
    )

    mesh = Path(args.mesh) if args.mesh is not None else bundled_mesh()
    out, suffixes = mesh_output(args.output, mesh, "_sphere", format=args.format,
                                force=args.force)
    out, report_path, picture = check_outputs(
        [("output", out, suffixes), ("--report", args.report, JSON_SUFFIXES),
         ("--picture", args.picture, tuple(IMAGE_FORMATS))], [mesh])
    fmt = check_format(out, args.format)
    with step(f"reading {mesh.name}", quiet=args.quiet):
        V, F = read_mesh(mesh)
    method = args.method or JOBS["map"].method
    refine = refine_option(args.refine or job_refine("map"))
    with about(f"mapping {mesh.name} ({len(V):,} vertices, {len(F):,} faces)"), \
            step(f"mapping {mesh.name} ({len(V):,} vertices, {len(F):,} faces)",
                 quiet=args.quiet):
        result = parameterize(V, F, method=method, progress=not args.quiet,
                              refine=refine,
                              clean=args.clean)
    report = dict(result.report())
    report["input"] = str(mesh) if args.mesh is None else args.mesh
    if args.require_bijective and not result.bijective:
        print(
            f"error: the map is not bijective ({result.flipped} flipped, "
            f"{report['collapsed']} collapsed faces); nothing written",
            file=sys.stderr,
        )
        return EXIT_NOT_BIJECTIVE
    with output_transaction():
        result.save(out, format=fmt)
        report["output"] = str(out)
        if picture is not None:
            from ..maps.picture import render_map

            with step(f"drawing {picture}", quiet=args.quiet):
                render_map(result.V, result.F, result.S, picture,
                           orientation=result.orientation, seconds=result.seconds,
                           title=f"{mesh.name}: {result.method}")
            report["picture"] = str(picture)
        if report_path is not None:
            report["report"] = str(report_path)
            write_json(report_path, report)
    print_warnings(report["warnings"])
    wrote([out, picture, report_path], quiet=args.quiet)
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


def register(sub):
    """Add the ``map`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "map", help="map a mesh onto the unit sphere",
        description="Map a closed genus-0 mesh onto the unit sphere. Without "
        "MESH, maps the small mesh bundled with the package.",
    )
    p.add_argument("mesh", nargs="?", default=None,
                   help="mesh file (default: the bundled blob)")
    add_output(p, what="the sphere mesh (.ply, .obj, .npz with V, F and S, "
               ".gii, .vtk, lh.NAME ...)", default="MESH_sphere.ply")
    add_format(p)
    add_method(p, "map")
    add_refine(p, "map")
    add_clean(p)
    add_report(p)
    add_force(p)
    p.add_argument("--picture", default=None,
                   help="write a picture of the mesh and its sphere (.png, .jpg, "
                   ".bmp or .tif)")
    p.add_argument("--require-bijective", action="store_true",
                   help="exit with status 3, writing nothing, if the map has "
                   "flipped or collapsed faces")
    add_quiet(p)
    p.set_defaults(func=run)
    return p
