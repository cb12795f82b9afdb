"""A per-mesh job for ``spherical batch`` that misbehaves on purpose.

:func:`faulty_map` is given to the batch as ``mapper="batch_faults:faulty_map"``
(the extension point of :func:`spherical.cli.batch.batch`); worker processes
import it from this folder, which spawned workers have on their ``sys.path``
as the parent has.  By the input's file name it

- ``dies_always*``: kills its worker process (SIGKILL) on every attempt;
- ``dies_once*``: kills its worker on the batch's first attempt only
  (``attempt`` 0), as a mesh that exhausts memory only beside others would;
- ``*hang*``: sleeps ten minutes the first time it runs (in any process or
  batch: a hidden marker file beside the input, ``.NAME.tried``, never taken
  as a mesh, remembers it, and tells a test that the job is hanging), so
  that the interrupted batch can be resumed;
- ``*waits*``: writes ``.NAME.waiting`` beside the input, then waits until a
  test creates ``.NAME.release`` there (events, not wall-clock sleeps: a
  test holds a batch in the middle of its work for as long as it needs);

and otherwise runs the real job, :func:`spherical.cli.batch.map_one`.

Run as a script it is ``python -m spherical.cli.batch`` with this job:
``python tests/batch_faults.py INPUT... -o OUTDIR``.
"""

import os
import signal
import sys
import time
from pathlib import Path

from spherical.cli.batch import map_one

#: The ``mapper`` of a batch that runs :func:`faulty_map`.
MAPPER = "batch_faults:faulty_map"


def faulty_map(mesh, output, *, method="auto", attempt=0):
    """:func:`spherical.cli.batch.map_one`, except for the named files."""
    path = Path(mesh)
    if path.name.startswith("dies_always"):
        os.kill(os.getpid(), signal.SIGKILL)
    if path.name.startswith("dies_once") and attempt == 0:
        os.kill(os.getpid(), signal.SIGKILL)
    if "hang" in path.name and _first_run(path):
        time.sleep(600)
    if "waits" in path.name:
        path.with_name(f".{path.name}.waiting").touch()
        release = path.with_name(f".{path.name}.release")
        while not release.exists():
            time.sleep(0.05)
    return map_one(mesh, output, method=method, attempt=attempt)


def _first_run(path):
    """True the first time it is asked about ``path``, in any process."""
    marker = path.with_name(f".{path.name}.tried")
    try:
        marker.touch(exist_ok=False)
    except FileExistsError:
        return False
    return True


if __name__ == "__main__":
    from spherical.cli.batch import main

    sys.exit(main(mapper=MAPPER))
