"""The ``spherical`` command: the outermost layer, no library code lives here.

One module per subcommand (:mod:`~spherical.cli.info`, :mod:`~spherical.cli.map`,
:mod:`~spherical.cli.sphere`, :mod:`~spherical.cli.batch`,
:mod:`~spherical.cli.correspond`, :mod:`~spherical.cli.morph`), each with a
function ``register(sub)`` that receives the argparse sub-parsers object and
adds one sub-parser whose ``func`` default runs the command; what they share
(errors, exit codes, output checks, JSON) is :mod:`spherical.cli.common`.
Other packages add their subcommands the same way through the entry-point
group ``spherical.commands``: the core knows those commands by name, never by
import, so ``spherical`` never depends on ``cutting`` or ``remesh``.

Building the parser imports no numerical module (method names come from
:mod:`spherical.maps.registry`), so ``spherical --help`` starts fast; each
command imports what it needs when it runs.

Exit status (:mod:`spherical.cli.common`): 0 on success, 2 on invalid input
(one line ``error: ...`` on stderr, no output written), 3 when a map was
required to be bijective and is not, 4 when ``batch`` ran but some meshes
failed, 130 when interrupted, 1 on an internal failure.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import entry_points

from .common import (
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    CommandError,
)

__all__ = ["main", "build_parser"]

#: The entry-point group whose entries name plug-in ``register(sub)`` functions.
ENTRY_POINT_GROUP = "spherical.commands"

#: The core subcommands, in the order ``--help`` lists them.
COMMANDS = ("info", "map", "sphere", "batch", "correspond", "morph")


def build_parser():
    """The argument parser of ``spherical``: the core subcommands, then the plug-ins.

    Returns
    -------
    argparse.ArgumentParser
        Its sub-parsers are those of :data:`COMMANDS` (modules of this
        package) and those the ``register`` functions of the entry-point group
        :data:`ENTRY_POINT_GROUP` add.
    """
    parser = argparse.ArgumentParser(
        prog="spherical",
        description="Spherical parameterization of closed genus-0 triangle meshes.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        ep.load()(sub)
    return parser


def main(argv=None):
    """Run the ``spherical`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (see the module documentation).
    """
    from ..mesh import errors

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
        return EXIT_INTERRUPTED
    except Exception as exc:  # the last line of defence of a command
        print(f"error: internal failure: {type(exc).__name__}: {exc}",
              file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
