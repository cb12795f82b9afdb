"""Benchmark of start-up: ``import spherical`` and ``spherical --help`` against
``import numpy, scipy.sparse``.

The targets (from the issue "One contract and one house"): ``import spherical``
at most 1.5 times, and ``spherical --help`` at most 2 times, the time of
``python -c "import numpy, scipy.sparse"``.  Every figure is the wall time of
a whole new process (interpreter start-up included), the best of ``--repeat``
runs; the three commands are run in turn, round after round, so that a change
in the machine's load touches them alike.  ``--help`` runs the console script
beside the interpreter when it is installed there, else
``python -m spherical.cli``; it builds the parser with every subcommand,
the plug-ins of the entry-point group ``spherical.commands`` included.

Run::

    python benchmarks/bench_import.py             # exit 1 if a target is missed
    python benchmarks/bench_import.py --repeat 9

The table goes to ``docs/benchmarks/bench_import.md`` (see ``doc_table``);
every run is a full one.

For what a slow start imports, see
``python -X importtime -m spherical.cli --help 2>&1 | sort -t'|' -k2 -n | tail``.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from pathlib import Path

from doc_table import Doc, add_arguments

#: Target ratios to the baseline.
TARGETS = {"import spherical": 1.5, "spherical --help": 2.0}


def help_command():
    """``spherical --help`` as a command line: the console script next to the
    interpreter, else ``python -m spherical.cli``."""
    script = Path(sys.executable).with_name("spherical")
    if script.is_file() and os.access(script, os.X_OK):
        return [str(script), "--help"]
    return [sys.executable, "-m", "spherical.cli", "--help"]


def commands():
    """Name -> command line of the three processes timed."""
    return {
        "import numpy, scipy.sparse": [sys.executable, "-c",
                                       "import numpy, scipy.sparse"],
        "import spherical": [sys.executable, "-c", "import spherical"],
        "spherical --help": help_command(),
    }


def wall_time(cmd):
    """Seconds of wall time of one run of ``cmd`` (which must succeed)."""
    t = time.perf_counter()
    subprocess.run(cmd, check=True, stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return time.perf_counter() - t


def best_times(cmds, repeat):
    """The best of ``repeat`` runs of each command, run in turn."""
    best = dict.fromkeys(cmds, float("inf"))
    for _ in range(repeat):
        for name, cmd in cmds.items():
            best[name] = min(best[name], wall_time(cmd))
    return best


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5,
                        help="runs of each command; the best counts (default: 5)")
    add_arguments(parser)
    args = parser.parse_args(argv)
    doc = Doc(__file__, "Start-up: import spherical and spherical --help", args,
              argv=argv)
    cmds = commands()
    for cmd in cmds.values():  # warm the file cache, check that each runs
        wall_time(cmd)
    repeat = max(1, args.repeat)
    best = best_times(cmds, repeat)
    base_name = "import numpy, scipy.sparse"
    base = best[base_name]
    doc.text(f"Wall time of a whole new process, best of {repeat} runs of each, "
             "the commands run in turn; the ratio is to the baseline "
             f"`python -c \"{base_name}\"`.  `spherical --help` runs "
             f"`{' '.join(Path(c).name for c in cmds['spherical --help'])}`.")
    table = doc.table(["command", "seconds", "ratio to baseline", "target",
                       "verdict"], "lrrrl")
    table.row(base_name, f"{base:.3f}", "1.00", "", "baseline")
    missed = []
    for name, target in TARGETS.items():
        ratio = best[name] / base
        ok = ratio <= target
        if not ok:
            missed.append(name)
        table.row(name, f"{best[name]:.3f}", f"{ratio:.2f}", f"<= {target}",
                  "met" if ok else "MISSED")
    if missed:
        print("missed: " + ", ".join(missed), file=sys.stderr)
        return doc.finish(1, "target missed: " + ", ".join(missed))
    return doc.finish(0, "both targets met")


if __name__ == "__main__":
    sys.exit(main())
