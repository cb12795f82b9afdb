"""``spherical info MESH [--json] [--clean] [-q]``: topology and validity of a
mesh; exit status 2 when the mesh is not valid, so scripts can use it as a
check."""

from __future__ import annotations

import json

from .common import EXIT_INPUT, EXIT_OK, add_clean, add_quiet, command_words, step

__all__ = ["register", "run"]

_YES = {True: "yes", False: "no", None: "n/a"}


#: The keys of :func:`spherical.mesh.validate.diagnose` renamed to the
#: command's one vocabulary (``vertices``, ``faces``, as ``map`` reports them).
_KEYS = {"n_vertices": "vertices", "n_faces": "faces", "n_edges": "edges"}


def run(args):
    """Print what :func:`spherical.mesh.validate.diagnose` finds about
    ``args.mesh`` (as JSON with ``args.json``), and whether the mesh is
    star-shaped when it is valid; returns 0 for a valid mesh, 2 (after the
    report, with one ``error:`` line naming the first problem) otherwise."""
    import sys

    from ..maps.kernel import is_star_shaped
    from ..mesh.io import read_mesh
    from ..mesh.validate import diagnose

    quiet = getattr(args, "quiet", False)
    with step(f"reading {args.mesh}", quiet=quiet):
        V, F = read_mesh(args.mesh)
    cleaning = None
    if getattr(args, "clean", False):
        from ..mesh.clean import clean_mesh

        cleaning = clean_mesh(V, F)
        V, F = cleaning.V, cleaning.F
    with step(f"checking {args.mesh}", quiet=quiet):
        diag = diagnose(V, F)
    info = {"input": str(args.mesh)}
    info.update({_KEYS.get(k, k): v for k, v in diag.info.items()})
    for p in info["problems"]:
        p["message"] = command_words(p["message"])
    if cleaning is not None:
        info["clean"] = {k: v for k, v in cleaning.as_dict().items() if k != "index"}
    info["valid"] = bool(diag.valid)
    info["star_shaped"] = None
    info["star_margin"] = None
    if diag.valid:
        # a valid mesh: reuse its validation instead of validating again
        star, margin = is_star_shaped(diag.check)
        info["star_shaped"] = bool(star)
        info["star_margin"] = float(margin)
    if args.json:
        print(json.dumps(info, indent=2))
    elif not quiet:
        print("\n".join(_lines(args.mesh, info)))
    if not diag.valid:
        first = info["problems"][0] if info["problems"] else None
        what = (f"{first['error']}: {first['message']}" if first
                else command_words(str(diag.error)))
        print(f"error: {args.mesh} is not a valid closed genus-0 mesh: {what}",
              file=sys.stderr)
        return EXIT_INPUT
    return EXIT_OK


def _lines(mesh, info):
    """The text report, one fact a line."""
    lines = [
        f"mesh:          {mesh}",
        f"vertices:      {info['vertices']}",
        f"faces:         {info['faces']}",
        f"edges:         {info['edges']}",
        f"closed:        {_YES[info['closed']]}"
        + ("" if info["closed"] else
           f" ({info['boundary_loops']} boundary loops, "
           f"{info['boundary_edges']} edges)"),
        f"manifold:      {_YES[info['manifold']]}",
        f"components:    {info['components']}",
        f"euler:         {info['euler']}",
        f"genus:         {info['genus'] if info['genus'] is not None else 'n/a'}",
        f"orientation:   {info['orientation']}"
        + (" (faces wound inward; maps keep the winding as given)"
           if info["orientation"] == "inward" else ""),
        f"star-shaped:   {_YES[info['star_shaped']]}"
        + ("" if info["star_margin"] is None else
           f" (kernel margin {info['star_margin']:+.3g} of the bbox diagonal)"),
    ]
    if "clean" in info:
        c = info["clean"]
        lines.append(f"cleaned:       dropped {c['dropped']} unreferenced, merged "
                     f"{c['merged']} coincident vertices")
    if info["problems"]:
        lines.append("problems:")
        lines += [f"  {p['error']}: {p['message']}" for p in info["problems"]]
    else:
        lines.append("problems:      none (a valid closed genus-0 mesh)")
    return lines


def register(sub):
    """Add the ``info`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "info", help="topology and validity of a mesh",
        description="Report the topology and validity of MESH. Exit status 0 "
        "when it is a valid closed genus-0 mesh, 2 when it is not (or cannot "
        "be read): usable as a check in scripts.")
    p.add_argument("mesh", help="mesh file (OBJ, PLY, OFF, STL, GLB, ...)")
    p.add_argument("--json", action="store_true",
                   help="print the report as JSON on stdout")
    add_clean(p)
    add_quiet(p)
    p.set_defaults(func=run)
    return p
