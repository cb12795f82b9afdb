"""Shared fixtures: the mesh corpus and small generated meshes."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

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
