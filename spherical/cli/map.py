"""``spherical map [MESH] [--method NAME] [-o OUT] ...``: one mesh onto the sphere."""

from __future__ import annotations

import sys
from pathlib import Path

from ..maps.registry import method_names
from .common import (
    EXIT_NOT_BIJECTIVE,
    EXIT_OK,
    JSON_SUFFIXES,
    about,
    check_outputs,
    default_output,
    write_json,
)

__all__ = ["register", "run", "REFINEMENTS"]

#: The values of ``--refine`` (``"none"`` or a ``refine`` of
#: :func:`spherical.parameterize`); ``remesh`` takes the same.
REFINEMENTS = ("none", "area", "isometric")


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
    from ..mesh.formats import output_format
    from ..mesh.io import (
        IMAGE_FORMATS,
        WRITE_SUFFIXES,
        bundled_mesh,
        output_transaction,
        read_mesh,
    )

    mesh = Path(args.mesh) if args.mesh is not None else bundled_mesh()
    if args.output is not None:
        # lh.NAME (FreeSurfer), .gii.gz and meshio's formats: no plain suffix
        known = output_format(args.output, builtin=WRITE_SUFFIXES) is not None
        out, suffixes = Path(args.output), None if known else WRITE_SUFFIXES
    else:
        out, suffixes = default_output(mesh, "_sphere.ply"), WRITE_SUFFIXES
    out, report_path, picture = check_outputs(
        [("output", out, suffixes), ("--report", args.report, JSON_SUFFIXES),
         ("--picture", args.picture, tuple(IMAGE_FORMATS))], [mesh])
    V, F = read_mesh(mesh)
    with about(f"mapping {mesh.name} ({len(V):,} vertices, {len(F):,} faces)"):
        result = parameterize(V, F, method=args.method, progress=not args.quiet,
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
    with output_transaction():
        result.save(out)
        report["output"] = str(out)
        if picture is not None:
            from ..maps.picture import render_map

            render_map(result.V, result.F, result.S, picture,
                       orientation=result.orientation, seconds=result.seconds,
                       title=f"{mesh.name}: {result.method}")
            report["picture"] = str(picture)
        if report_path is not None:
            write_json(report_path, report)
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
    p.add_argument("--method", default="auto", choices=method_names(),
                   help="method (default: auto)")
    p.add_argument("-o", "--output", default=None,
                   help="output .ply, .obj or .npz (default: MESH_sphere.ply "
                   "in the current folder, never overwriting a file)")
    p.add_argument("--refine", choices=REFINEMENTS, default="none",
                   help="'area': then move vertices towards equal areas with "
                   "flip-safe steps; 'isometric': towards an isometry (lower "
                   "conformal and area distortion together); both need a "
                   "bijective map")
    p.add_argument("--report", default=None, help="write the report as JSON (.json)")
    p.add_argument("--picture", default=None,
                   help="write a picture of the mesh and its sphere (.png, .jpg, "
                   ".bmp or .tif)")
    p.add_argument("--require-bijective", action="store_true",
                   help="exit with status 3, writing nothing, if the map has "
                   "flipped or collapsed faces")
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress bar or summary line")
    p.set_defaults(func=run)
    return p
