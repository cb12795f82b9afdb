"""What every subcommand of ``spherical`` shares: errors, exit codes, outputs.

Subcommands (the core's and the plug-ins', e.g. ``cutting.cli`` and
``remesh.cli``) raise :class:`CommandError` for a bad command line, check
their output paths with :func:`check_output` or :func:`check_folder` before
doing any work, write JSON reports with :func:`write_json` and return one of
the ``EXIT_*`` codes.  Importing this module costs nothing beyond the
standard library: the parser of ``spherical --help`` is built on it.
"""

from __future__ import annotations

import json
import os
from pathlib import Path

__all__ = [
    "CommandError",
    "EXIT_OK",
    "EXIT_INTERNAL",
    "EXIT_INPUT",
    "EXIT_NOT_BIJECTIVE",
    "EXIT_SOME_FAILED",
    "EXIT_INTERRUPTED",
    "check_output",
    "check_folder",
    "fresh_output",
    "default_output",
    "write_json",
]

#: Success.
EXIT_OK = 0
#: An internal failure (a bug, or a method that failed numerically).
EXIT_INTERNAL = 1
#: Invalid input: a bad mesh, path or option (one ``error: ...`` line, nothing
#: written).
EXIT_INPUT = 2
#: ``--require-bijective`` and the map is not bijective (nothing written).
EXIT_NOT_BIJECTIVE = 3
#: ``batch`` ran but some meshes failed (see its summary).
EXIT_SOME_FAILED = 4
#: Interrupted (Ctrl-C, or SIGTERM for ``batch``): 128 + SIGINT.
EXIT_INTERRUPTED = 130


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


def check_output(path, inputs=(), *, suffixes=None, name=None):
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

    Returns
    -------
    path : pathlib.Path

    Raises
    ------
    CommandError
        The output is one of the inputs, its folder does not exist, or its
        suffix is not one of ``suffixes``.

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
    if out.exists():
        for p in inputs:
            if p is not None and Path(p).exists() and os.path.samefile(out, p):
                raise CommandError(f"{label} is the input file; name another output")
    if out.parent and not out.parent.exists():
        raise CommandError(f"cannot write {out}: folder {out.parent} does not exist")
    if suffixes is not None and out.suffix.lower() not in suffixes:
        raise CommandError(f"{label} must end in {_suffix_text(suffixes)}")
    return out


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
    """
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise NotADirectoryError(f"output folder {folder} is a file; name a folder")
    if not folder.exists():
        if not folder.parent.exists():
            raise FileNotFoundError(
                f"cannot create output folder {folder}: folder {folder.parent} "
                "does not exist")
        if create:
            folder.mkdir()
    return folder


def fresh_output(path):
    """``path`` if no file has that name yet, else the first free ``STEM.N.SUFFIX``.

    Parameters
    ----------
    path : str or os.PathLike

    Returns
    -------
    pathlib.Path
        A name that does not exist (``blob_sphere.ply``, then
        ``blob_sphere.1.ply``, ``blob_sphere.2.ply``, ...).
    """
    path = Path(path)
    if not path.exists():
        return path
    k = 1
    while True:
        cand = path.with_name(f"{path.stem}.{k}{path.suffix}")
        if not cand.exists():
            return cand
        k += 1


def default_output(mesh, tail, *, folder=None):
    """The output a command writes when it is given none: never an existing file.

    Parameters
    ----------
    mesh : str or os.PathLike
        The input mesh.
    tail : str
        What follows the input's stem, suffix included (``"_sphere.ply"``).
    folder : str or os.PathLike, optional
        Where (default: the current folder).

    Returns
    -------
    pathlib.Path
        ``folder / (stem + tail)``, or the first free name after it (see
        :func:`fresh_output`).
    """
    folder = Path.cwd() if folder is None else Path(folder)
    return fresh_output(folder / f"{Path(mesh).stem}{tail}")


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
