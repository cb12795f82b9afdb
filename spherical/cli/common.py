"""What every subcommand of ``spherical`` shares: errors, exit codes, outputs.

Subcommands (the core's and the plug-ins', e.g. ``cutting.cli`` and
``remesh.cli``) raise :class:`CommandError` for a bad command line, check
their output paths with :func:`check_output` or :func:`check_folder` before
doing any work, write JSON reports with :func:`write_json` and return one of
the ``EXIT_*`` codes.  Importing this module costs nothing beyond the
standard library: the parser of ``spherical --help`` is built on it.
"""

from __future__ import annotations

import argparse
import json
import os
from contextlib import contextmanager
from pathlib import Path

__all__ = [
    "CommandError",
    "EXIT_OK",
    "EXIT_INTERNAL",
    "EXIT_INPUT",
    "EXIT_NOT_BIJECTIVE",
    "EXIT_SOME_FAILED",
    "EXIT_INTERRUPTED",
    "EXIT_BROKEN_PIPE",
    "describe_os_error",
    "JSON_SUFFIXES",
    "check_output",
    "check_outputs",
    "check_folder",
    "error_line",
    "whole_number",
    "about",
    "ArgumentParser",
    "default_output",
    "mesh_output",
    "FORMAT_SUFFIXES",
    "write_json",
    "REFINEMENTS",
    "add_output",
    "add_method",
    "add_refine",
    "add_quiet",
    "add_report",
    "add_force",
    "add_clean",
    "add_format",
    "OUTPUT_FORMATS",
    "job_refine",
    "refine_option",
    "wrote",
    "read_input",
    "check_format",
    "step",
    "command_words",
    "print_warnings",
]

#: The suffixes of a JSON report (``--report``).
JSON_SUFFIXES = (".json",)

#: Success.
EXIT_OK = 0
#: An internal failure (a bug, or a method that failed numerically).
EXIT_INTERNAL = 1
#: Invalid input: a bad mesh, path or option, or not enough memory for the
#: input (one ``error: ...`` line, nothing written).
EXIT_INPUT = 2
#: ``--require-bijective`` and the map is not bijective (nothing written).
EXIT_NOT_BIJECTIVE = 3
#: ``batch`` ran but some meshes failed (see its summary).
EXIT_SOME_FAILED = 4
#: Interrupted (Ctrl-C, SIGTERM or SIGHUP): 128 + SIGINT.
EXIT_INTERRUPTED = 130
#: The reader of standard output went away (``spherical info m.obj | head``):
#: 128 + SIGPIPE, as a command killed by the signal would give.
EXIT_BROKEN_PIPE = 141


class CommandError(Exception):
    """A problem with the command line (paths, options): exit status 2.

    The message is printed as one line ``error: MESSAGE`` on stderr; it says
    what is wrong and how to put it right.
    """


def _suffix_text(suffixes):
    """``".ply, .obj or .npz"``."""
    suffixes = list(suffixes)
    if len(suffixes) == 1:
        return suffixes[0]
    return ", ".join(suffixes[:-1]) + " or " + suffixes[-1]


def _same_file(a, b):
    """Whether two paths name one file (existing or not)."""
    try:
        if os.path.lexists(a) and os.path.lexists(b):
            return os.path.samefile(a, b)
    except OSError:
        pass
    return (os.path.normcase(os.path.realpath(a))
            == os.path.normcase(os.path.realpath(b)))


def check_output(path, inputs=(), *, suffixes=None, name=None, others=()):
    """Refuse an output file before any work is done.

    Parameters
    ----------
    path : str or os.PathLike
        The output file the command will write.
    inputs : sequence of str, os.PathLike or None, default: ()
        The command's input files: the output may be none of them (``None``
        entries are skipped).
    suffixes : sequence of str, optional
        The suffixes allowed (lower case, with the dot, e.g.
        ``(".ply", ".obj", ".npz")``), compared case-insensitively; default:
        any.
    name : str, optional
        How the message names the output (default: ``"output PATH"``; e.g.
        ``"--gif PATH"``).
    others : sequence of (str, path), default: ()
        Outputs of the same command already checked, as ``(name, path)``:
        two outputs may not name one file.

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    CommandError
        The suffix is not one of ``suffixes``; the output is a folder, a
        device or another special file, a read-only file, one of the inputs
        or another output; its folder does not exist or is not writable.

    Examples
    --------
    >>> str(check_output("out.ply", suffixes=(".ply", ".obj")))
    'out.ply'
    >>> check_output("out.stl", suffixes=(".ply", ".obj"))
    Traceback (most recent call last):
    ...
    spherical.cli.common.CommandError: output out.stl must end in .ply or .obj
    """
    out = Path(path)
    label = f"output {out}" if name is None else f"{name} {out}"
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise CommandError(f"{label} must end in {_suffix_text(suffixes)}")
    if out.is_dir():
        raise CommandError(f"{label} is a folder; name a file")
    if os.path.lexists(out) and not out.is_file():
        if not out.exists():  # a dangling link: its target's folder
            target = Path(os.path.realpath(out))
            if not target.parent.is_dir():
                raise CommandError(f"cannot write {out}: it is a link to {target}, "
                                   f"whose folder does not exist")
        else:
            raise CommandError(f"{label} is not a regular file (a device, pipe or "
                               "socket); name a file")
    for p in inputs:
        if p is not None and Path(p).exists() and out.exists() and _same_file(out, p):
            raise CommandError(f"{label} is the input file; name another output")
    for other_name, other in others:
        if other is not None and _same_file(out, other):
            raise CommandError(f"{label} and {other_name} {other} are the same file; "
                               "name two different files")
    folder = Path(os.path.realpath(out)).parent
    if not folder.exists():
        raise CommandError(f"cannot write {out}: folder {out.parent} does not exist")
    if not folder.is_dir():
        raise CommandError(f"cannot write {out}: {out.parent} is not a folder")
    if not os.access(folder, os.W_OK | os.X_OK):
        raise CommandError(f"cannot write {out}: folder {out.parent} is not "
                           "writable")
    if out.exists() and not os.access(out, os.W_OK):
        raise CommandError(f"cannot write {out}: the file is read-only")
    return out


def check_outputs(outputs, inputs=()):
    """Check every output of a command at once, before any work is done.

    Parameters
    ----------
    outputs : sequence of (name, path, suffixes)
        How the message names each output (``"output"``, ``"--report"``),
        its path (None: not asked for, skipped) and its allowed suffixes
        (None: any).
    inputs : sequence of path-like, default: ()
        The command's inputs.

    Returns
    -------
    paths : list of pathlib.Path or None
        One per output, in order.

    Raises
    ------
    CommandError
        As :func:`check_output`, for the first output refused; two outputs
        naming one file are refused too.
    """
    paths, seen = [], []
    for name, path, suffixes in outputs:
        if path is None:
            paths.append(None)
            continue
        out = check_output(path, inputs, suffixes=suffixes,
                           name=None if name == "output" else name, others=seen)
        seen.append((name, out))
        paths.append(out)
    return paths


def check_folder(path, *, create=False):
    """Check (and optionally make) an output folder.

    Parameters
    ----------
    path : str or os.PathLike
        The folder the command writes into.  It may exist (as a folder) or
        not; its parent must exist.
    create : bool, default: False
        Make the folder if it does not exist.

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    NotADirectoryError
        ``path`` is a file.
    FileNotFoundError
        The parent folder does not exist.
    PermissionError
        The folder (or, to create it, its parent) is not writable.
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"output folder {folder} is a file; name a folder")
    if folder.exists():
        if not os.access(folder, os.W_OK | os.X_OK):
            raise PermissionError(f"output folder {folder} is not writable")
        return folder
    parent = folder.parent
    if not parent.exists():
        raise FileNotFoundError(
            f"cannot create output folder {folder}: folder {parent} does not exist")
    if not parent.is_dir():
        raise NotADirectoryError(
            f"cannot create output folder {folder}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise PermissionError(
            f"cannot create output folder {folder}: folder {parent} is not "
            "writable")
    if create:
        folder.mkdir()
    return folder


#: The suffix of a default output name for each ``--format`` (FreeSurfer's
#: ``lh.NAME`` files have none).
FORMAT_SUFFIXES = {None: ".ply", "ply": ".ply", "obj": ".obj", "npz": ".npz",
                   "gifti": ".gii", "vtk": ".vtk", "freesurfer": ""}


def mesh_output(output, mesh, tail, *, format=None, force=False):
    """Where a command writes its mesh, and the suffixes that name must have.

    Parameters
    ----------
    output : str or os.PathLike or None
        ``-o``: used as given; it may have any name when ``--format`` or the
        name itself (``lh.NAME``, ``.gii.gz``, meshio's suffixes) picks the
        format, else it must end in one of the suffixes the writers know.
    mesh : str or os.PathLike
        The input (or the name the default output is made from).
    tail : str
        What the default name adds to the stem (``"_sphere"``), before the
        suffix of ``format``.
    format : str, optional
        ``--format``.
    force : bool, default: False
        ``--force`` (see :func:`default_output`).

    Returns
    -------
    path : pathlib.Path
    suffixes : tuple of str or None
        For :func:`check_outputs` (None: any name).
    """
    from ..mesh.formats import output_format
    from ..mesh.io import WRITE_SUFFIXES

    if output is not None:
        known = (format is not None
                 or output_format(output, builtin=WRITE_SUFFIXES) is not None)
        return Path(output), None if known else WRITE_SUFFIXES
    return default_output(mesh, tail + FORMAT_SUFFIXES[format], force=force), None


def default_output(mesh, tail, *, folder=None, force=False):
    """The output a command writes when it is given none.

    Parameters
    ----------
    mesh : str or os.PathLike
        The input mesh.
    tail : str
        What follows the input's stem, suffix included (``"_sphere.ply"``).
    folder : str or os.PathLike, optional
        Where (default: the current folder; the name is then relative, as
        the user would type it).
    force : bool, default: False
        Name the file even when it exists (``--force``: it is written over).

    Returns
    -------
    pathlib.Path
        ``folder / (stem + tail)``.

    Raises
    ------
    CommandError
        The file exists and ``force`` is false: a default name never piles
        up ``.1``, ``.2`` copies and never writes over a file unasked.
    """
    name = f"{Path(mesh).stem}{tail}"
    path = Path(name) if folder is None else Path(folder) / name
    if not force and os.path.lexists(path):
        raise CommandError(f"the default output {path} exists; give -o OUT, or "
                           "--force to write over it")
    return path


def write_json(path, data, *, indent=2):
    """Write a JSON report atomically, numpy values turned into plain ones.

    Parameters
    ----------
    path : str or os.PathLike
        Output file (written under a temporary name and renamed when
        complete: :func:`spherical.mesh.io.atomic_output`).
    data : dict or list
        JSON-ready data; numpy scalars and arrays are converted
        (:func:`spherical.mesh.io.jsonable`).
    indent : int, default: 2

    Returns
    -------
    path : pathlib.Path
    """
    from ..mesh.io import atomic_output, jsonable

    path = Path(path)
    text = json.dumps(jsonable(data), indent=indent) + "\n"
    with atomic_output(path) as tmp:
        tmp.write_text(text)
    return path


# what an OSError of a write means, in the user's words
_ERRNO_HINTS = {
    "EFBIG": "the file size limit (ulimit -f) is reached",
    "ENOSPC": "the disk is full",
    "EDQUOT": "the disk quota is exceeded",
    "EROFS": "the file system is read-only",
    "EACCES": "permission denied",
    "EPERM": "permission denied",
    "EISDIR": "a folder is in the way",
    "ENOTDIR": "a file is in the way of a folder",
}


def describe_os_error(exc):
    """One line saying which file an OSError concerns and what it means.

    Parameters
    ----------
    exc : OSError

    Returns
    -------
    str
        ``"cannot write o.ply: File too large (the file size limit (ulimit -f)
        is reached)"``, or the error's own text when it names no file.
    """
    import errno

    if exc.filename is None or exc.strerror is None:
        return error_line(exc)
    name = errno.errorcode.get(exc.errno, "")
    hint = _ERRNO_HINTS.get(name)
    verb = "cannot read" if name == "ENOENT" else "cannot write"
    text = f"{verb} {exc.filename}: {exc.strerror}"
    if hint and hint.lower() != exc.strerror.lower():
        text += f" ({hint})"
    return error_line(text)


def whole_number(minimum, maximum=None):
    """An argparse ``type``: an integer in ``minimum..maximum``.

    Parameters
    ----------
    minimum : int
    maximum : int, optional

    Returns
    -------
    callable
        ``text -> int``, raising ``argparse.ArgumentTypeError`` (exit status
        2, one line) for anything else.

    Examples
    --------
    >>> whole_number(0, 10)("3")
    3
    """
    def parse(text):
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not a whole number") from None
        if value < minimum or (maximum is not None and value > maximum):
            allowed = (f"at least {minimum}" if maximum is None
                       else f"{minimum} to {maximum}")
            raise argparse.ArgumentTypeError(f"needs {allowed}, got {value}")
        return value

    parse.__name__ = "whole number"
    return parse


def error_line(text):
    """``text`` on one line: line breaks (a loader's two-line message) become
    ``"; "``, so a message is always the single line ``error: ...``."""
    parts = [p.strip() for p in str(text).splitlines() if p.strip()]
    return "; ".join(parts)


@contextmanager
def about(what):
    """Say what the command was doing when memory ran out.

    A ``MemoryError`` raised in the block is raised again as
    ``MemoryError("WHAT: the original message")``, e.g. ``"mapping bunny.obj
    (35,947 vertices, 69,451 faces): PARDISO could not allocate ..."``.

    Parameters
    ----------
    what : str
    """
    try:
        yield
    except MemoryError as exc:
        detail = error_line(exc) or "an allocation failed"
        raise MemoryError(f"{what}: {detail}") from exc


class ArgumentParser(argparse.ArgumentParser):
    """argparse's parser whose errors are one line, ``error: ...``, exit 2.

    argparse prints the usage and then ``PROG: error: MESSAGE``; the command
    promises one line starting with ``error:`` for every bad input or
    option, so that scripts can read it.
    """

    def error(self, message):
        self.exit(EXIT_INPUT, f"error: {self.prog}: {error_line(message)} "
                  f"(see {self.prog} --help)\n")


# --- the grammar: one definition of every flag that subcommands share --------

#: The values of ``--refine``: ``"none"`` or a ``refine`` of
#: :func:`spherical.parameterize`.
REFINEMENTS = ("none", "area", "isometric")

#: The values of ``--format`` (``format=`` of :func:`spherical.mesh.io.write_mesh`):
#: write this format whatever the output's name says.
OUTPUT_FORMATS = ("ply", "obj", "npz", "gifti", "freesurfer", "vtk")


def add_output(p, *, what, default=None, metavar="OUT"):
    """``-o/--output OUT``: where the command writes its result.

    Parameters
    ----------
    p : argparse.ArgumentParser
    what : str
        What the output is (``"output .ply, .obj or .npz"``).
    default : str, optional
        How the default name is made (``"MESH_sphere.ply"``); None: ``-o``
        is required.
    metavar : str, default: "OUT"
    """
    if default is None:
        p.add_argument("-o", "--output", required=True, metavar=metavar,
                       help=f"{what} (required)")
    else:
        p.add_argument("-o", "--output", default=None, metavar=metavar,
                       help=f"{what} (default: {default} in the current folder; "
                       "an existing file is an error unless --force)")


def add_method(p, job, *, what="the spherical map"):
    """``--method NAME``: the spherical map, checked against the method names,
    the job's default (:data:`spherical.maps.registry.JOBS`) shown.

    Parameters
    ----------
    p : argparse.ArgumentParser
    job : str
        The job (a key of :data:`spherical.maps.registry.JOBS`).
    what : str, default: "the spherical map"
        What the method makes (``"the spherical map for --layout latlong"``).
    """
    from ..maps.registry import JOBS, method_names

    spec = JOBS[job]
    p.add_argument("--method", default=None, choices=method_names(),
                   metavar="NAME",
                   help=f"{what}: one of {', '.join(method_names())} (default: "
                   f"{spec.method}, the {job} job's map: {spec.why})")


def job_refine(job):
    """The ``--refine`` value of ``job`` by default (``"none"`` or a name)."""
    from ..maps.registry import JOBS

    return JOBS[job].refine or "none"


def refine_option(value, *, job=False):
    """The library's ``refine=`` for a ``--refine`` value: None when it was
    not given or is ``none``, else the refinement's name.  With ``job`` (for
    :func:`spherical.maps.parameterize.map_for_job`), ``none`` stays
    ``"none"``: no refinement even where the job has a default one, which
    None (not given) takes."""
    if value == "none" and job:
        return "none"
    return None if value in (None, "none") else value


def add_refine(p, job):
    """``--refine none|area|isometric``: the refinement after the map, the
    job's default shown.

    Parameters
    ----------
    p : argparse.ArgumentParser
    job : str
        The job (a key of :data:`spherical.maps.registry.JOBS`).
    """
    p.add_argument("--refine", choices=REFINEMENTS, default=None,
                   help="then refine the map: 'area' moves vertices towards "
                   "equal areas, 'isometric' towards an isometry (lower "
                   "conformal and area distortion together), both with "
                   "flip-safe steps from a bijective map (default: "
                   f"{job_refine(job)}, the {job} job's refinement)")


def add_quiet(p):
    """``-q/--quiet``: no progress, summary or list of written files on
    stderr and stdout; errors and warnings still go to stderr."""
    p.add_argument("-q", "--quiet", action="store_true",
                   help="no progress, summary line or list of written files "
                   "(errors and warnings are still printed)")


def add_report(p, *, what="the report"):
    """``--report FILE.json``: write the command's report as JSON.

    Parameters
    ----------
    p : argparse.ArgumentParser
    what : str, default: "the report"
    """
    p.add_argument("--report", default=None, metavar="JSON",
                   help=f"write {what} as JSON (.json); paths in it are as "
                   "given on the command line")


def add_force(p, *, extra=""):
    """``--force``: write over outputs that exist.

    Parameters
    ----------
    p : argparse.ArgumentParser
    extra : str, default: ""
        What else it means in this command (batch: redo up-to-date meshes).
    """
    p.add_argument("--force", action="store_true",
                   help="write over outputs that exist" + (f" ({extra})"
                                                           if extra else ""))


def add_clean(p):
    """``--clean``: drop unreferenced vertices and merge exactly coincident
    ones before anything else (:func:`spherical.clean_mesh`)."""
    p.add_argument("--clean", action="store_true",
                   help="first drop vertices that belong to no face and merge "
                   "exactly coincident vertices, nothing else (the report says "
                   "how many)")


def add_format(p, *, default=None):
    """``--format NAME``: the output format whatever the output's name says.

    Parameters
    ----------
    p : argparse.ArgumentParser
    default : str, optional
        The default format (None: from the output's name).
    """
    p.add_argument("--format", default=default, choices=OUTPUT_FORMATS,
                   help="output format, whatever the output's name says, e.g. "
                   "freesurfer for lh.sphere-style files (default: "
                   + (default if default is not None else "from the output's "
                      "name") + ")")


def check_format(path, format):
    """The ``format=`` of :func:`spherical.mesh.io.write_mesh` for ``--format``.

    Parameters
    ----------
    path : path-like
        The output.
    format : str or None
        The value of ``--format``.

    Returns
    -------
    str or None
        None for ``ply``, ``obj`` and ``npz`` (picked by the suffix) and for
        no ``--format``; else ``format``.

    Raises
    ------
    CommandError
        ``--format ply``, ``obj`` or ``npz`` and the output has another suffix.
    """
    if format in ("ply", "obj", "npz"):
        if Path(path).suffix.lower() != f".{format}":
            raise CommandError(f"--format {format} writes .{format} files; name "
                               f"the output NAME.{format}, found {path}")
        return None
    return format


def read_input(path, *, clean=False, quiet=False):
    """Read a mesh the command was given, cleaned with ``--clean``.

    Parameters
    ----------
    path : str or os.PathLike
    clean : bool, default: False
        Drop unreferenced vertices and merge exactly coincident ones
        (:func:`spherical.mesh.clean.clean_mesh`); a ``warning:`` line says
        what was done.
    quiet : bool, default: False
        No progress line (``-q``).

    Returns
    -------
    V : (n, 3) numpy float64 array
    F : (m, 3) numpy int64 array
    cleaning : dict or None
        With ``clean``: ``dropped``, ``merged``, ``vertices_in`` and
        ``vertices_out`` (for the report).
    """
    import sys

    from ..mesh.io import read_mesh

    with step(f"reading {path}", quiet=quiet):
        V, F = read_mesh(path)
    if not clean:
        return V, F, None
    from ..mesh.clean import clean_mesh

    c = clean_mesh(V, F)
    if c.changed:
        print(f"warning: {path}: {c.summary()}", file=sys.stderr)
    info = {k: v for k, v in c.as_dict().items() if k != "index"}
    return c.V, c.F, info


def wrote(paths, *, quiet=False):
    """Say on stderr which files the command wrote, one ``wrote: PATH`` line
    each, the paths as the user gave them.

    Parameters
    ----------
    paths : sequence of path-like or None
        None entries (outputs not asked for) are skipped.
    quiet : bool, default: False
        Say nothing (``-q``).
    """
    import sys

    if quiet:
        return
    for path in paths:
        if path is not None:
            print(f"wrote: {path}", file=sys.stderr)


@contextmanager
def step(what, *, quiet=False, after=1.0):
    """Show that a step is running when it takes more than ``after`` seconds.

    A step that ends sooner prints nothing; a longer one prints ``WHAT ...``
    on stderr once ``after`` seconds have passed and ``WHAT: done in T s``
    when it ends.

    Parameters
    ----------
    what : str
        The step (``"mapping horse.ply (48,485 vertices)"``).
    quiet : bool, default: False
        Print nothing (``-q``).
    after : float, default: 1.0
    """
    import sys
    import threading
    import time

    if quiet:
        yield
        return
    shown = threading.Event()

    def show():
        shown.set()
        print(f"{what} ...", file=sys.stderr, flush=True)

    timer = threading.Timer(after, show)
    timer.daemon = True
    t0 = time.perf_counter()
    timer.start()
    try:
        yield
    finally:
        timer.cancel()
        if shown.is_set():
            print(f"{what}: done in {time.perf_counter() - t0:.1f} s",
                  file=sys.stderr, flush=True)


# the Python keyword arguments that messages name, and the flags that mean them
_KEYWORDS = (
    (r"parameterize\(\.\.\., clean=True\)", "--clean"),
    (r"\bclean=True", "--clean"),
    (r"method=['\"]([\w-]+)['\"]", r"--method \1"),
    (r"refine=['\"]([\w-]+)['\"]", r"--refine \1"),
    (r"landmarks=\(la, lb\)", "--landmarks LA LB"),
    (r"align=['\"]([\w-]+)['\"]", r"--align \1"),
)


def command_words(text):
    """A library message in the command line's words: keyword arguments
    (``clean=True``, ``method='tutte'``) become the flags that set them
    (``--clean``, ``--method tutte``).

    Parameters
    ----------
    text : str

    Returns
    -------
    str

    Examples
    --------
    >>> command_words("drop them (clean=True)")
    'drop them (--clean)'
    >>> command_words("use a bijective method such as method='tutte'")
    'use a bijective method such as --method tutte'
    """
    import re

    for pattern, flag in _KEYWORDS:
        text = re.sub(pattern, flag, text)
    return text


def print_warnings(messages):
    """Print warnings on stderr, one ``warning: ...`` line each, in the
    command line's words (:func:`command_words`).

    Parameters
    ----------
    messages : iterable of str or warnings.WarningMessage
    """
    import sys

    for m in messages:
        text = str(getattr(m, "message", m))
        print(f"warning: {error_line(command_words(text))}", file=sys.stderr)
