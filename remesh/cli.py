"""The ``spherical remesh`` subcommand, added through the ``spherical.commands``
entry-point group (see :mod:`spherical.cli`)."""

from __future__ import annotations

import re
import sys
from argparse import ArgumentTypeError
from pathlib import Path

from spherical.cli.common import CommandError, whole_number
from spherical.cli.sphere import MAX_SUBDIVISIONS, MAX_VERTICES, uv_grid

from .defaults import TOLERANCE

__all__ = ["register", "run"]


#: The largest icosphere level of ``--grid icosphere:K``: ``spherical
#: sphere``'s bound.
MAX_LEVEL = MAX_SUBDIVISIONS
#: The values of ``--sampling`` (:data:`remesh.sample_sphere.SAMPLINGS`,
#: listed here so that building the parser imports no numerical module).
SAMPLINGS = ("fibonacci", "random", "area", "curvature")
#: The largest chart resolution of ``--chart`` (chart_remesh's bound).
MAX_RESOLUTION = 4096
#: The most points of ``--delaunay`` and vertices of ``--grid uv``: ``spherical
#: sphere``'s bound (PLY faces are int32).
MAX_POINTS = MAX_VERTICES


def _percent(text):
    """``--tolerance``: a percentage of the diagonal in [0, 100), as a fraction."""
    try:
        value = float(text)
    except ValueError:
        raise ArgumentTypeError(f"{text!r} is not a number (a percentage of "
                                "the bounding-box diagonal)") from None
    if not 0.0 <= value < 100.0:
        raise ArgumentTypeError(f"needs a percentage in [0, 100), got {text}")
    return value / 100.0


_percent.__name__ = "percentage"


def _parse_grid(text):
    m = re.fullmatch(r"icosphere:(\d+)", text)
    if m:
        level = int(m.group(1))
        if level > MAX_LEVEL:
            raise CommandError(
                f"--grid {text}: the icosphere level must be 0 to {MAX_LEVEL} "
                f"(level K has 20 * 4**K faces), got {level}")
        return {"grid": "icosphere", "level": level}
    if re.fullmatch(r"uv:(\d+)x(\d+)", text):
        try:
            rows, cols = uv_grid(text)
        except ArgumentTypeError as exc:
            raise CommandError(f"--grid {text}: {exc}") from None
        if rows * cols > MAX_POINTS:
            raise CommandError(f"--grid {text}: more than {MAX_POINTS:,} vertices; "
                               "use a coarser grid")
        return {"grid": "uv", "rows": rows, "cols": cols}
    raise CommandError(
        f"--grid {text!r} is not icosphere:K or uv:ROWSxCOLS (e.g. icosphere:5, "
        "uv:32x64)"
    )


def _parse_chart(text):
    m = re.fullmatch(r"(disk|latlong):(\d+)(?::(grid|area))?", text)
    if m:
        resolution = int(m.group(2))
        if not 2 <= resolution <= MAX_RESOLUTION:
            raise CommandError(
                f"--chart {text}: the resolution must be 2 to {MAX_RESOLUTION} "
                f"(chart spacing 1 / N), got {resolution}")
        return m.group(1), {"resolution": resolution,
                            "sampling": m.group(3) or "grid"}
    raise CommandError(
        f"--chart {text!r} is not disk:N, latlong:N, disk:N:area or "
        "latlong:N:area (N = chart resolution, e.g. disk:128)"
    )


def run(args):
    """Run ``spherical remesh`` on parsed arguments; returns 0, or raises
    :class:`spherical.cli.common.CommandError` for bad options or a map that
    is not bijective.  Every option and output is checked before any work,
    and the outputs are written together or not at all."""
    from spherical.cli.common import (
        EXIT_OK,
        JSON_SUFFIXES,
        about,
        check_format,
        check_outputs,
        mesh_output,
        print_warnings,
        read_input,
        step,
        write_json,
        wrote,
    )
    from spherical.mesh.io import (
        IMAGE_FORMATS,
        output_transaction,
        write_mesh,
    )

    mesh = Path(args.mesh)
    schemes = [x for x in (args.grid, args.delaunay, args.chart) if x is not None]
    if len(schemes) != 1:
        raise CommandError("give exactly one of --grid, --delaunay and --chart")
    grid = _parse_grid(args.grid) if args.grid is not None else None
    chart = _parse_chart(args.chart) if args.chart is not None else None
    output, suffixes = mesh_output(args.output, mesh, "_remesh", format=args.format,
                                   force=args.force)
    out, report_path, picture = check_outputs(
        [("output", output, suffixes),
         ("--report", args.report, JSON_SUFFIXES),
         ("--picture", args.picture, tuple(IMAGE_FORMATS))], [mesh])
    fmt = check_format(out, args.format)
    V, F, cleaning = read_input(mesh, clean=args.clean, quiet=args.quiet)
    with about(f"remeshing {mesh.name}"):
        if chart is not None and chart[0] == "disk":
            V0, F0, r, info = _run_disk_chart(V, F, chart[1], args)
            scheme = args.chart
        else:
            V0, F0, r, info = _run_sphere(args, (V, F), grid, chart,
                                          name=mesh.name)
            scheme = args.chart or args.grid or (
                f"delaunay:{args.delaunay}:{args.sampling}")
    S = r.sphere if out.suffix.lower() == ".npz" and fmt is None else None
    report = {"input": args.mesh, "output": str(out), **info, "scheme": scheme,
              **r.report}
    if cleaning is not None:
        report["clean"] = cleaning
    report["warnings"] = quality_warnings(r.report, info.get("map"), args)
    with output_transaction():
        write_mesh(out, r.V, r.F, S, format=fmt)
        if picture is not None:
            with step(f"drawing {picture}", quiet=args.quiet):
                _picture(V0, F0, r, picture)
            report["picture"] = str(picture)
        if report_path is not None:
            report["report"] = str(report_path)
            write_json(report_path, report)
    if info.get("map") is not None:
        print_warnings(info["map"]["warnings"])
    print_warnings(report["warnings"])
    wrote([out, picture, report_path], quiet=args.quiet)
    if not args.quiet:
        print(
            f"{mesh.name} -> {out}: {r.report['vertices']} vertices, "
            f"{r.report['faces']} faces, Hausdorff {r.report['hausdorff']:.4f} "
            f"and mean distance {r.report['mean_distance']:.5f} of the diagonal, "
            f"min angle {r.report['min_angle']:.1f} deg, "
            f"genus {r.report['genus']}"
            + (f", {r.report['normal_flips']} faces facing backwards"
               if "normal_flips" in r.report else "")
            + (f"; {r.report['surface_fit']['inserted']} points added to follow "
               f"the surface to {100 * r.report['surface_fit']['tolerance']:g}%"
               if r.report.get("surface_fit", {}).get("inserted") else "")
        )
    return EXIT_OK


#: A remesh farther than this from the surface (symmetric Hausdorff distance,
#: relative to the bounding-box diagonal) is reported with a warning.
HAUSDORFF_WARNING = 0.01


def quality_warnings(report, map_report, args):
    """The warnings of a remesh: too far from the surface, or faces facing
    backwards, each with its figure and the option that would help.

    Parameters
    ----------
    report : dict
        The remesh's quality report (``hausdorff``, ``normal_flips``).
    map_report : dict or None
        The report of the spherical map it was pulled back through.
    args : argparse.Namespace
        The command's options (to say which to change).

    Returns
    -------
    list of str
    """
    out = []
    balanced = map_report is not None and map_report.get("method") == "balanced"
    h = report.get("hausdorff")
    if h is not None and h > HAUSDORFF_WARNING:
        if not balanced and map_report is not None:
            hint = ("map through the balanced map (--method balanced), whose "
                    "areas are bounded, or sample by area (--delaunay N "
                    "--sampling area)")
        elif getattr(args, "no_repair", False):
            hint = "leave out --no-repair, which adds no points where needed"
        elif not getattr(args, "tolerance", None) and getattr(args, "chart", None) is None:
            hint = (f"set --tolerance (default {100 * TOLERANCE:g}) to add "
                    "points where needed")
        elif args.delaunay is not None and args.sampling != "area":
            hint = ("sample by area (--sampling area), take more points or "
                    "a smaller --tolerance")
        elif args.delaunay is not None:
            hint = "take more points (--delaunay with a larger N)"
        else:
            hint = ("take a finer grid or a smaller --tolerance, or Delaunay "
                    "points sampled by area (--delaunay N --sampling area)")
        out.append(f"the remesh is {100 * h:.2f}% of the bounding-box diagonal "
                   f"from the surface (more than {100 * HAUSDORFF_WARNING:g}%): "
                   f"parts of it are undersampled; {hint}")
    nb = report.get("normal_flips")
    if nb:
        hint = ("--method balanced" if not balanced and map_report is not None
                else "more samples (a finer --grid or a larger --delaunay N)")
        out.append(f"{nb} faces of the remesh face backwards (their normal opposes "
                   f"the surface's); try {hint}")
    return out


def _run_sphere(args, mesh, grid, chart, *, name):
    """Map to the sphere, then a sphere grid, Delaunay, or a latlong chart."""
    from spherical.cli.common import refine_option, step

    from .delaunay_remesh import delaunay_remesh
    from .grid_remesh import grid_remesh
    from .remeshing_map import remeshing_map

    refine = refine_option(args.refine, job=True)
    # the remesh job's map (the balanced map) unless --method names another
    with step(f"mapping {name}", quiet=args.quiet):
        result = remeshing_map(mesh, method=args.method, refine=refine,
                               progress=not args.quiet)
    if not result.bijective:
        raise CommandError(
            f"the {result.method} map of {name} is not bijective "
            f"({result.flipped} flipped faces); pull-back needs a bijective map: "
            "choose another --method"
        )
    info = {"map": result.report()}
    with step(f"remeshing {name}", quiet=args.quiet):
        if grid is not None:
            r = grid_remesh(result.V, result.F, result.S, **grid,
                            fix_normals=not args.no_repair,
                            tolerance=args.tolerance)
        elif chart is not None:
            from cutting import latlong_atlas
            from spherical.mesh.io import jsonable

            from .chart_remesh import chart_remesh

            atlas = latlong_atlas(result.V, result.F, result.S)
            info["atlas"] = jsonable(atlas.report)
            r = chart_remesh(result.V, result.F, atlas, **chart[1])
        else:
            r = delaunay_remesh(result.V, result.F, result.S, args.delaunay,
                                sampling=args.sampling, seed=args.seed,
                                fix_normals=not args.no_repair,
                                tolerance=args.tolerance)
    return result.V, result.F, r, info


def _run_disk_chart(V, F, options, args):
    """Cut to a disc, flatten (no spherical map needed), remesh the chart."""
    from cutting import disk_atlas
    from spherical.cli.common import step
    from spherical.mesh.io import jsonable

    from .chart_remesh import chart_remesh

    with step("cutting the mesh to a disc and flattening it", quiet=args.quiet):
        atlas = disk_atlas(V, F)
    with step("remeshing the disc chart", quiet=args.quiet):
        r = chart_remesh(V, F, atlas, **options)
    return V, F, r, {"atlas": jsonable(atlas.report)}


def _picture(V0, F0, r, path):
    import numpy as np

    from spherical.mesh.convert import to_polydata
    from spherical.mesh.io import write_image
    from spherical.mesh.render import offscreen_plotter

    p = offscreen_plotter(shape=(1, 2), window_size=(1200, 600))
    back = np.asarray(r.report.get("backward_faces", []), dtype=np.int64)
    for col, (V, F, label) in enumerate(((V0, F0, "original"),
                                         (r.V, r.F, "remeshed"))):
        p.subplot(0, col)
        p.add_mesh(to_polydata(V, F), color="#d9c7a0", show_edges=True,
                   edge_color="#333333", line_width=0.5)
        text = f"{label}: {len(V)} vertices"
        if col == 1 and len(back):
            # the faces that face backwards, drawn over the mesh in red
            p.add_mesh(to_polydata(V, F[back]), color="#d62728", show_edges=True,
                       edge_color="#333333", line_width=0.5)
            text += f", {len(back)} facing backwards (red)"
        p.add_text(text, font_size=10, color="black")
        p.view_isometric()
        p.reset_camera()
    p.link_views()  # the same camera for both
    image = p.screenshot(return_img=True)
    p.close()
    write_image(path, image)


def register(sub):
    """Add the ``remesh`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    from spherical.cli.common import (
        add_clean,
        add_force,
        add_format,
        add_method,
        add_output,
        add_quiet,
        add_refine,
        add_report,
    )

    p = sub.add_parser(
        "remesh", help="remesh a surface by pull-back from its spherical map",
        description="Map MESH to the sphere, triangulate the sphere (an "
        "icosphere or UV grid, or the Delaunay triangulation of N samples) "
        "and pull the triangulation back to the surface; or triangulate a "
        "(u, v) chart (--chart: a disc chart, no spherical map needed, or the "
        "latitude/longitude chart of the map) and weld its seam.",
    )
    p.add_argument("mesh", help="closed genus-0 mesh file")
    add_output(p, what="the remeshed surface (.ply, .obj, .npz with the "
               "sphere, .gii, .vtk, ...)", default="MESH_remesh.ply")
    add_format(p)
    p.add_argument("--grid", default=None,
                   help="icosphere:K or uv:ROWSxCOLS connectivity")
    p.add_argument("--delaunay", type=whole_number(4, MAX_POINTS), default=None,
                   metavar="N",
                   help="Delaunay triangulation of N points on the sphere (N >= 4)")
    p.add_argument("--chart", default=None, metavar="disk:N[:area]",
                   help="triangulate a chart at resolution N (spacing 1/N): "
                   "disk:N (cutting.disk_atlas) or latlong:N; ':area' spreads "
                   "the points by surface area instead of a chart lattice")
    p.add_argument("--sampling", choices=SAMPLINGS, default="fibonacci",
                   help="how the Delaunay points are chosen (default: fibonacci)")
    p.add_argument("--seed", type=whole_number(0), default=0,
                   help="random seed, >= 0 (default: 0)")
    p.add_argument("--tolerance", type=_percent, default=TOLERANCE,
                   metavar="PCT",
                   help="largest distance from the surface, in %% of the "
                   "bounding-box diagonal: points are added where the grid or "
                   "the samples are too coarse (--grid icosphere, --delaunay; "
                   f"default: {100 * TOLERANCE:g}; 0 adds none)")
    p.add_argument("--no-repair", action="store_true",
                   help="keep the sphere triangulation as it is: add no points "
                   "and do not repair faces whose normal opposes the surface "
                   "(--grid, --delaunay)")
    add_method(p, "remesh")
    add_refine(p, "remesh")
    add_clean(p)
    add_report(p, what="the quality report")
    p.add_argument("--picture", default=None,
                   help="write a picture (.png, .jpg, ...), with wireframes")
    add_force(p)
    add_quiet(p)
    p.set_defaults(func=run)
    return p


if __name__ == "__main__":  # pragma: no cover
    sys.exit("use: spherical remesh ...")
