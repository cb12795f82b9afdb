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

Exit status (:mod:`spherical.cli.common`): 0 on success, 2 on invalid input,
options or output paths and when memory runs out (one line ``error: ...`` on
stderr, no output written), 3 when a map was required to be bijective and is
not, 4 when ``batch`` ran but some meshes failed, 130 when interrupted (Ctrl-C,
SIGTERM, SIGHUP), 1 on an internal failure (a bug: the message asks for a
report).
"""

from __future__ import annotations

import os
import signal
import sys


def _interrupted_at_start(signum, frame):
    """A stop signal while the command starts: nothing is written yet, so it
    ends at once, quietly (no traceback of the import it interrupts)."""
    os.write(2, b"error: interrupted\n")
    os._exit(130)


def _starting_the_command():
    """Whether this import is the ``spherical`` command starting: its console
    script is the main module (not a worker process re-importing it, whose
    main module is ``__mp_main__`` and whose SIGINT is ignored)."""
    main = sys.modules.get("__main__")
    return (os.path.basename(sys.argv[0] if sys.argv else "")
            in ("spherical", "spherical.exe")
            and getattr(main, "__name__", None) == "__main__"
            and signal.getsignal(signal.SIGINT) is signal.default_int_handler)


# Run as the ``spherical`` command (its console script imports this module
# first), a Ctrl-C during the imports below ends the command quietly; main()
# then installs the handlers of the command proper.  Imported as a library
# (tests, notebooks) or by a worker process, nothing is changed.
if _starting_the_command():
    for _name in ("SIGINT", "SIGTERM", "SIGHUP"):
        # a signal the caller ignores (nohup, a background job) stays ignored
        if hasattr(signal, _name) and signal.getsignal(
                getattr(signal, _name)) is not signal.SIG_IGN:
            signal.signal(getattr(signal, _name), _interrupted_at_start)

import importlib  # noqa: E402

from .common import (  # noqa: E402
    EXIT_BROKEN_PIPE,
    EXIT_INPUT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    ArgumentParser,
    CommandError,
    command_words,
    describe_os_error,
    error_line,
)
from .lifetime import STOP_SIGNALS, install_handlers, restore_handlers  # noqa: E402

__all__ = ["main", "build_parser", "run_command", "STOP_SIGNALS"]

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
        :data:`ENTRY_POINT_GROUP` add.  Every parser is a
        :class:`spherical.cli.common.ArgumentParser`: a bad option is one line
        ``error: ...`` and exit status 2.
    """
    from importlib.metadata import entry_points

    parser = ArgumentParser(
        prog="spherical",
        description="Spherical parameterization of closed genus-0 triangle meshes.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        importlib.import_module(f"{__name__}.{name}").register(sub)
    for ep in entry_points(group=ENTRY_POINT_GROUP):
        ep.load()(sub)
    return parser


def _stop(signum, frame):
    """The first stop signal raises KeyboardInterrupt; later ones are ignored,
    so that the clean-up it starts (removing partial outputs, stopping
    workers) runs to its end."""
    for sig in STOP_SIGNALS:
        if signal.getsignal(sig) is _stop:
            signal.signal(sig, signal.SIG_IGN)
    raise KeyboardInterrupt


def _quiet_stdout():
    """After a broken pipe: point stdout at the null device, so that the
    interpreter's last flush does not complain."""
    try:
        fd = sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, fd)
    os.close(devnull)


def _internal(exc):
    """The two lines of an internal failure: what failed, and a request."""
    print(f"error: internal failure: {type(exc).__name__}: {error_line(exc)}",
          file=sys.stderr)
    print("this is a bug of the spherical toolkit: please report it with the "
          "command line and its input files (SPHERICAL_TRACEBACK=1 prints the "
          "traceback)", file=sys.stderr)
    if os.environ.get("SPHERICAL_TRACEBACK"):
        import traceback

        traceback.print_exception(type(exc), exc, exc.__traceback__)


def main(argv=None):
    """Run the ``spherical`` command.

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status (see the module documentation): 2, with one line
        ``error: ...``, for every bad input, option or output path and when
        memory runs out; 1, with a request to report it, only for an internal
        failure; 130 when Ctrl-C, SIGTERM or SIGHUP stops it (no traceback,
        no partial output).
    """
    return run_command(build_parser, argv)


def run_command(build, argv=None):
    """Parse ``argv`` with the parser ``build()`` makes and run its command.

    The one place where a command's errors become exit statuses and
    messages (see :func:`main`); stop signals (:data:`STOP_SIGNALS`) raise
    ``KeyboardInterrupt`` while it runs, and the handlers in place before are
    restored at the end.

    Parameters
    ----------
    build : callable
        ``build() -> argparse.ArgumentParser`` whose sub-parsers set ``func``.
    argv : list of str, optional
        The arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status.
    """
    previous = install_handlers(STOP_SIGNALS, _stop)
    try:
        return _run(build, argv)
    finally:
        restore_handlers(previous)


def _run(build, argv):
    from ..mesh import errors

    try:
        try:
            parser = build()
            try:
                args = parser.parse_args(argv)
            except SystemExit as exc:  # --help (0), or a bad option (2, one line)
                return exc.code if isinstance(exc.code, int) else EXIT_INPUT
            args.argv = list(sys.argv[1:] if argv is None else argv)
            if getattr(args, "func", None) is None:
                parser.print_help(sys.stderr)
                return EXIT_INPUT
            return int(args.func(args) or EXIT_OK)
        except (errors.MeshError, CommandError) as exc:
            # a library message names keyword arguments: say the flags
            print(f"error: {error_line(command_words(str(exc)))}", file=sys.stderr)
            return EXIT_INPUT
        except MemoryError as exc:
            text = error_line(exc) or "an allocation failed"
            print(f"error: out of memory: {text}; free memory, or use a smaller "
                  "mesh", file=sys.stderr)
            return EXIT_INPUT
        except BrokenPipeError:
            _quiet_stdout()  # the reader has gone (``| head``): nothing to say
            return EXIT_BROKEN_PIPE
        except OSError as exc:
            print(f"error: {describe_os_error(exc)}", file=sys.stderr)
            return EXIT_INPUT
        except KeyboardInterrupt:
            print("error: interrupted", file=sys.stderr)
            return EXIT_INTERRUPTED
        except Exception as exc:  # the last line of defence of a command
            _internal(exc)
            return EXIT_INTERNAL
    except KeyboardInterrupt:  # a stop signal while an error was reported
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
