"""The test corpus the benchmarks run on, and the subsets a run may ask for.

The corpus is the project's shared folder of public meshes,
``../shared/meshes`` beside the repository (``good/`` holds the closed
genus-0 ones; see its ``MANIFEST.md``).
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
#: The corpus folder (with ``good/`` and ``bad/``).
CORPUS = ROOT.parent / "shared" / "meshes"

__all__ = ["CORPUS", "good_meshes", "select", "mesh_cases", "bunny_x2"]


def _mesh_files(folder):
    from spherical.mesh.io import MESH_SUFFIXES

    return [p for p in Path(folder).iterdir() if p.suffix.lower() in MESH_SUFFIXES]


def select(items, wanted, key=lambda item: item):
    """The items whose name is one of ``wanted`` or contains one of them.

    Returns ``(chosen, note)``: ``note`` is None when nothing was asked for
    (all items kept), else the words for :meth:`doc_table.Doc.partial`.
    Raises SystemExit naming a wanted name that matches nothing.
    """
    if not wanted:
        return list(items), None
    names = [key(item) for item in items]
    unknown = [w for w in wanted if not any(w == n or w in n for n in names)]
    if unknown:
        raise SystemExit(f"no mesh matches {', '.join(unknown)} "
                         f"(there are: {', '.join(names)})")
    chosen = [item for item, n in zip(items, names)
              if any(w == n or w in n for w in wanted)]
    return chosen, f"only {', '.join(key(i) for i in chosen)} of {len(items)}"


def good_meshes(wanted=(), *, folder=None, order="name"):
    """Paths of the corpus's good meshes, sorted by name or by file size.

    Returns ``(paths, note)`` as :func:`select` does.
    """
    folder = Path(folder) if folder is not None else CORPUS / "good"
    if not folder.is_dir():
        raise SystemExit(f"no corpus at {folder}")
    paths = _mesh_files(folder)
    if order == "size":
        paths.sort(key=lambda p: p.stat().st_size)
    else:
        paths.sort(key=lambda p: p.name)
    return select(paths, wanted, key=lambda p: p.name)


def mesh_cases(corpus=CORPUS, generated=None):
    """``(name, load)`` pairs: every good corpus mesh by file name (``load()``
    reads it), then the ``generated`` ones (a dict name -> function making
    ``(V, F)``)."""
    from spherical.mesh.io import read_mesh

    paths, _ = good_meshes(folder=Path(corpus) / "good")
    cases = [(p.name, lambda p=p: read_mesh(p)) for p in paths]
    return cases + list((generated or {}).items())


def bunny_x2(corpus=CORPUS):
    """The corpus bunny subdivided twice (``trimesh.remesh.subdivide``,
    about 480k vertices): the scale mesh, cached in /tmp after its first
    build."""
    import trimesh

    from spherical.mesh.io import read_mesh

    cache = Path("/tmp") / f"bunny_x2_{os.getuid()}.npz"
    if cache.exists():
        d = np.load(cache)
        return d["V"], d["F"]
    V, F = read_mesh(Path(corpus) / "good" / "bunny_closed.obj")
    for _ in range(2):
        V, F = trimesh.remesh.subdivide(V, F)
    V, F = np.asarray(V, dtype=np.float64), np.asarray(F, dtype=np.int64)
    np.savez(cache, V=V, F=F)
    return V, F
