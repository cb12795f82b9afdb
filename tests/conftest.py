"""Shared fixtures: the mesh corpus and small generated meshes."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

try:
    from hypothesis import HealthCheck, settings
except ImportError:  # pragma: no cover - hypothesis is in the test extra
    settings = None

# Hypothesis profiles for the property and fuzz tests: "ci" (the default, a
# few minutes' budget for the whole suite on two cores; derandomized, so a
# run is reproducible and leaves no example database behind) and "long" (on
# request: SPHERICAL_HYPOTHESIS=long, or pytest --hypothesis-profile=long;
# random, with the example database so failures are replayed).
#: Examples per property test in each profile.
HYPOTHESIS_EXAMPLES = {"ci": 25, "long": 1000}
if settings is not None:
    _quiet = [HealthCheck.too_slow, HealthCheck.data_too_large,
              HealthCheck.filter_too_much]
    settings.register_profile("ci", max_examples=HYPOTHESIS_EXAMPLES["ci"],
                              deadline=None, derandomize=True, database=None,
                              suppress_health_check=_quiet, print_blob=True)
    settings.register_profile("long", max_examples=HYPOTHESIS_EXAMPLES["long"],
                              deadline=None, suppress_health_check=_quiet,
                              print_blob=True)
    settings.load_profile(os.environ.get("SPHERICAL_HYPOTHESIS", "ci"))

HERE = Path(__file__).resolve().parent
DATA = HERE / "data"
# the corpus lies beside the project (../shared/meshes) on developer and CI machines
CORPUS = HERE.parent.parent / "shared" / "meshes"


def corpus_path(name):
    """Path of a corpus mesh such as ``"good/bumpy.off"``.

    Small meshes copied into ``tests/data`` are used first; otherwise the file
    is read from ``../shared/meshes``; the test is skipped when neither exists.
    """
    local = DATA / Path(name).name
    if local.exists():
        return local
    shared = CORPUS / name
    if shared.exists():
        return shared
    pytest.skip(f"corpus mesh {name} not available")


@pytest.fixture
def corpus():
    return corpus_path


def independent_flips(S, F, orientation=1):
    """Faces of ``S`` whose orientation disagrees with ``orientation``, counted
    with plain numpy (not the package's metrics): ``det[a, b, c]``."""
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    det = np.einsum("ij,ij->i", a, np.cross(b, c))
    return int(np.sum(det * orientation <= 0))


def wait_until(condition, what, *, timeout=300.0, proc=None):
    """Wait for an event: ``condition()`` true, checked every 50 ms.

    The timeout is a safety net for a hung test, not a measurement: it is
    far beyond what any event here needs, on a loaded machine too.  With
    ``proc`` (a ``subprocess.Popen``) the wait fails as soon as that process
    has ended without the event.
    """
    import time

    deadline = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            out, err = proc.communicate()
            pytest.fail(f"the process ended (status {proc.returncode}) before "
                        f"{what}: {err[-2000:]}")
        if time.monotonic() > deadline:
            pytest.fail(f"waited {timeout:.0f} s for {what}")
        time.sleep(0.05)


def child_pids(pid):
    """The processes whose parent is ``pid`` (Linux: read from /proc)."""
    out = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            stat = (d / "stat").read_text()
        except OSError:
            continue
        # pid (comm) state ppid ...: comm may hold spaces and parentheses
        fields = stat[stat.rindex(")") + 2:].split()
        if int(fields[1]) == pid:
            out.append(int(d.name))
    return out


def alive(pid):
    """Whether process ``pid`` exists and is not a zombie (Linux)."""
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat[stat.rindex(")") + 2:].split()[0] != "Z"
