"""Where every benchmark writes its results: ``docs/benchmarks/<script stem>.md``.

Each script in ``benchmarks/`` makes one :class:`Doc` at its start and writes
it at its end; the file is created or replaced as a whole, so the measured
tables in ``docs/`` are always those of the last run and cannot drift from
the code that measured them.  Its head says which command wrote it, when, at
which git commit (and whether the work tree had changes outside ``docs/``),
the machine's CPU count and load average at the start and at the end,
whether the run was *partial* (a subset of what the script measures by
default: a few meshes, ``--quick``, a missing peer) and the outcome (the exit
status and, for a script with a target, whether it was met).

A subset run still writes its file, marked partial, so that what was run is
always on record; ``--no-doc`` writes nothing and ``--doc PATH`` writes
elsewhere (both added to every script's ``--help`` by :func:`add_arguments`).
Tables are echoed on standard output row by row as they are measured
(:meth:`Doc.table`, :meth:`Table.row`).

Usage in a script::

    doc = Doc(__file__, "What it measures", args)
    if args.names:
        doc.partial(f"only {', '.join(args.names)}")
    table = doc.table(["mesh", "faces", "seconds"], align="lrr")
    table.row(name, len(F), f"{t:.2f}")
    return doc.finish(status, "target met" if status == 0 else "target missed")
"""

from __future__ import annotations

import datetime
import os
import platform
import shlex
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "benchmarks"

__all__ = ["Doc", "Table", "add_arguments", "markdown_row", "load_average"]


def add_arguments(parser, partial=None):
    """Add ``--no-doc`` and ``--doc PATH`` to a script's parser.

    ``partial`` says, for the script's ``--help``, which options make a run
    partial (None: every run is a full one).  The script's own file name
    gives the default path, ``docs/benchmarks/<stem>.md``.
    """
    name = f"docs/benchmarks/{Path(parser.prog).stem}.md"
    scope = (f"A run with {partial} is partial: it still writes the file, marked "
             "partial (or give --no-doc)." if partial
             else "Every run is a full one.")
    group = parser.add_argument_group(
        "result file",
        f"The run writes its tables to {name} (replaced as a whole), with the "
        "command, date, git commit, CPU count, load average and outcome. "
        + scope)
    group.add_argument("--no-doc", action="store_true",
                       help="write no result file (tables on standard output only)")
    group.add_argument("--doc", type=Path, default=None, metavar="PATH",
                       help=f"write the result file here instead of {name}")
    return group


def load_average():
    """The 1, 5 and 15 minute load averages as text ("unknown" where the
    platform has none)."""
    try:
        return "%.2f %.2f %.2f" % os.getloadavg()
    except OSError:
        return "unknown"


def _git(*args):
    try:
        out = subprocess.run(["git", *args], cwd=ROOT, capture_output=True,
                             text=True, timeout=20)
    except (OSError, subprocess.SubprocessError):
        return None
    return out.stdout.strip() if out.returncode == 0 else None


def _commit():
    """``abc1234 (branch name)``, with a note when files outside ``docs/``
    differ from that commit."""
    sha = _git("rev-parse", "--short", "HEAD")
    if sha is None:
        return "unknown (not a git checkout)"
    branch = _git("rev-parse", "--abbrev-ref", "HEAD") or "?"
    dirty = _git("status", "--porcelain", "--untracked-files=no", "--", ".",
                 ":(exclude)docs")
    text = f"`{sha}` (branch {branch})"
    if dirty:
        text += ", with uncommitted changes"
    return text


def _command(script, argv):
    rel = Path(script).resolve()
    try:
        rel = rel.relative_to(ROOT)
    except ValueError:
        pass
    return shlex.join(["python", str(rel), *argv])


def _cell(x):
    """A table cell: text with no line break and no bare ``|``."""
    return str(x).replace("\n", " ").replace("|", "/")


def markdown_row(cells):
    """One Markdown table row of ``cells``."""
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


class Table:
    """A Markdown table that echoes each row on standard output as it comes.

    Parameters
    ----------
    header : sequence of str
        Column names.
    align : str, optional
        One letter per column, ``l`` (left) or ``r`` (right, for numbers);
        default all left.
    echo : bool, default: True
        Print the header and each row as they are added.
    """

    def __init__(self, header, align=None, *, echo=True):
        self.header = list(header)
        align = align or "l" * len(self.header)
        if len(align) != len(self.header) or set(align) - {"l", "r"}:
            raise ValueError(f"align {align!r} does not fit {len(self.header)} columns")
        self.lines = [markdown_row(self.header),
                      "|" + "".join("---:|" if a == "r" else "---|" for a in align)]
        self.rows = []
        self.echo = echo
        if echo:
            print("\n".join(self.lines), flush=True)

    def row(self, *cells):
        """Add a row (one cell per column); returns its Markdown line."""
        if len(cells) != len(self.header):
            raise ValueError(f"{len(cells)} cells for {len(self.header)} columns")
        line = markdown_row(cells)
        self.rows.append(list(cells))
        self.lines.append(line)
        if self.echo:
            print(line, flush=True)
        return line


class Doc:
    """The result file of one benchmark run.

    Parameters
    ----------
    script : str or Path
        The script's ``__file__``: its stem names the file.
    title : str
        What the script measures, one line.
    args : argparse.Namespace, optional
        The parsed arguments, with the ``no_doc`` and ``doc`` of
        :func:`add_arguments`.
    argv : sequence of str, optional
        The arguments as given (default ``sys.argv[1:]``), for the command.
    """

    def __init__(self, script, title, args=None, *, argv=None):
        self.stem = Path(script).stem
        self.title = title
        self.enabled = not getattr(args, "no_doc", False)
        self.path = getattr(args, "doc", None) or DOCS / f"{self.stem}.md"
        self.command = _command(script, sys.argv[1:] if argv is None else argv)
        self.started = time.perf_counter()
        self.date = datetime.datetime.now(datetime.timezone.utc)
        self.load_start = load_average()
        self.commit = _commit()
        self.partial_notes = []
        self.blocks = []
        print(f"{self.stem}: {os.cpu_count()} CPUs, load average "
              f"{self.load_start} at the start", flush=True)

    def partial(self, note):
        """Mark the run partial, saying what it left out."""
        if note not in self.partial_notes:
            self.partial_notes.append(note)

    def text(self, *lines, echo=True):
        """Add a block of Markdown lines (a paragraph, a heading: blocks are
        set apart by one blank line), echoed unless told."""
        lines = list(lines)
        while lines and not lines[0].strip():
            lines.pop(0)
        while lines and not lines[-1].strip():
            lines.pop()
        self.blocks.append(lines)
        if echo:
            print("\n" + "\n".join(lines), flush=True)

    def table(self, header, align=None, *, echo=True):
        """Add a :class:`Table` at this place of the file and return it."""
        if echo:
            print(flush=True)
        table = Table(header, align, echo=echo)
        self.blocks.append(table)
        return table

    def add(self, table):
        """Add a :class:`Table` built apart (e.g. from rows measured earlier)
        at this place of the file, echoing it."""
        self.blocks.append(table)
        print("\n" + "\n".join(table.lines), flush=True)
        return table

    def markdown(self, status=0, outcome=""):
        """The whole file as text."""
        load_end = load_average()
        seconds = time.perf_counter() - self.started
        run = ("partial: " + "; ".join(self.partial_notes) if self.partial_notes
               else "full (everything the script measures by default)")
        ended = f"exit status {status}" + (f": {outcome}" if outcome else "")
        head = [
            f"# {self.title}",
            "",
            f"Generated by `benchmarks/{self.stem}.py`: run the command again to "
            "replace this file; do not edit it by hand (the index is "
            "[../benchmarks.md](../benchmarks.md)).",
            "",
            "| run | |",
            "|---|---|",
            f"| command | `{self.command}` |",
            f"| date | {self.date:%Y-%m-%d %H:%M} UTC |",
            f"| commit | {self.commit} |",
            f"| machine | {os.cpu_count()} CPUs, {platform.system()} "
            f"{platform.machine()}, Python {platform.python_version()} |",
            f"| load average at the start | {self.load_start} (1, 5, 15 min) |",
            f"| load average at the end | {load_end} |",
            f"| wall time of the run | {seconds:.0f} s |",
            f"| scope | {_cell(run)} |",
            f"| outcome | {_cell(ended)} |",
        ]
        body = []
        for block in self.blocks:
            body.append("")
            body.extend(block.lines if isinstance(block, Table) else block)
        return "\n".join(head + body) + "\n"

    def finish(self, status=0, outcome=""):
        """Write the file (unless ``--no-doc``) and return ``status``.

        ``outcome`` says in words what the status means (e.g. "target met",
        "target missed: ratio 0.62 > 0.5").
        """
        if not self.enabled:
            return status
        text = self.markdown(status, outcome)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        tmp = self.path.with_name(self.path.name + ".part")
        tmp.write_text(text)
        tmp.replace(self.path)
        print(f"wrote {self.path}", flush=True)
        if Path(self.path).resolve().parent == DOCS.resolve():
            # the README's summary of the result files follows them
            from readme_summary import main as write_summary

            write_summary([])
        return status
