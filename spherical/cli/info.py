"""``spherical info MESH [--json]``: topology and validity of a mesh."""

from __future__ import annotations

import json

from .common import EXIT_OK

__all__ = ["register", "run"]

_YES = {True: "yes", False: "no", None: "n/a"}


def run(args):
    """Print what :func:`spherical.mesh.validate.diagnose` finds about
    ``args.mesh`` (as JSON with ``args.json``), and whether the mesh is
    star-shaped when it is valid; returns 0."""
    from ..maps.kernel import is_star_shaped
    from ..mesh.io import read_mesh
    from ..mesh.validate import diagnose

    diag = diagnose(*read_mesh(args.mesh))
    info = diag.info
    info["path"] = str(args.mesh)
    info["star_shaped"] = None
    info["star_margin"] = None
    if diag.valid:
        # a valid mesh: reuse its validation instead of validating again
        star, margin = is_star_shaped(diag.check)
        info["star_shaped"] = bool(star)
        info["star_margin"] = float(margin)
    if args.json:
        print(json.dumps(info, indent=2))
        return EXIT_OK
    print("\n".join(_lines(args.mesh, info)))
    return EXIT_OK


def _lines(mesh, info):
    """The text report, one fact a line."""
    lines = [
        f"mesh:          {mesh}",
        f"vertices:      {info['n_vertices']}",
        f"faces:         {info['n_faces']}",
        f"edges:         {info['n_edges']}",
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
    if info["problems"]:
        lines.append("problems:")
        lines += [f"  {p['error']}: {p['message']}" for p in info["problems"]]
    else:
        lines.append("problems:      none (a valid closed genus-0 mesh)")
    return lines


def register(sub):
    """Add the ``info`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser("info", help="topology and validity of a mesh")
    p.add_argument("mesh", help="mesh file (OBJ, PLY, OFF, STL, GLB)")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)
    return p
