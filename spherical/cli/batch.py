"""Map a whole collection of meshes: a process pool here, a Dask cluster beyond.

:func:`batch` (and the ``spherical batch`` command) takes files, folders
(searched recursively for the suffixes of :data:`spherical.mesh.io.MESH_SUFFIXES`)
and glob patterns, maps every mesh with :func:`spherical.parameterize` and
writes, in the output folder,

- ``NAME_sphere.ply`` (or ``.obj``, ``.npz``, ``.gii``, ``.vtk``): the map, and
  ``NAME_report.json``: its report plus ``input``, ``map`` and ``status``;
- ``summary.csv`` and ``summary.json``: one row per mesh (mesh, vertices,
  faces, method, seconds, flipped and collapsed faces, the distortion summary, status, error class
  and message), rewritten atomically as results arrive.

``NAME`` is derived from the input's path: its stem, then, only when two
inputs of the batch would share it, its suffix and as many parent folders as
make it unique (``a/bumpy.off`` and ``b/bumpy.off`` give ``a__bumpy`` and
``b__bumpy``).

Workers read their own input and write their own outputs; only the small
summary row travels back, so the per-mesh overhead is a few milliseconds.
Meshes are handed out largest file first, so that the last to finish are small.
Every output is written under a temporary name (``.part``) and renamed when
complete; the report is written after the map, so a report that exists marks a
complete result.  A rerun skips every mesh whose map and report exist, are
newer than the input and were made with the same ``method`` (unless
``force``): an interrupted batch resumes where it stopped.

Faults never stop a batch.  A mesh that fails to read, validate or map is
recorded with its error class and message.  A worker process that dies
(killed, out of memory) breaks the pool: the pool is rebuilt, the meshes that
were in flight are retried one at a time (so the culprit is known), and a mesh
that kills its worker again is recorded as ``WorkerDied``.  On a Dask cluster
the scheduler does the same with its ``allowed-failures`` setting (set to 1 for
``cluster="local"``) and a mesh given up is recorded as ``KilledWorker``.
Ctrl-C (and, for the command, SIGTERM and SIGHUP) stops the workers at once,
keeps the finished results and writes the summary, where the unfinished
meshes have status ``interrupted``; the signal is a flag the batch looks at
between waits (:class:`spherical.cli.lifetime.StopFlag`), so it may come at
any moment, worker start-up included, without a traceback.

Lifetimes: workers end with the batch, however it ends (``kill -9``
included: :func:`spherical.cli.lifetime.die_with_parent`), so none is left
holding memory or the batch's standard output.  One batch at a time writes an
output folder: it holds the folder's lock
(:class:`spherical.cli.folder_lock.FolderLock`) while it runs, a second batch
on that folder stops at once naming the first, and a lock left by a batch
that died is taken over (its partial files removed).  Every per-mesh output
is checked before the mesh is mapped (a folder where ``NAME_sphere.ply``
should go fails that mesh, ``OutputUnwritable``), and a mesh's map and report
are written together or not at all.

The default number of workers is :func:`default_workers`: the usable CPUs,
fewer when ``MemAvailable`` cannot hold 200 MB plus 200 times the largest
input file per worker.

What a worker does with one mesh is a function named by ``mapper``
(``"module:function"``, imported in the worker): by default :func:`map_one`,
which maps the mesh with :func:`spherical.parameterize` and writes the map.
Any importable function with the same signature can take its place, for a
custom per-mesh job (another map, a refinement, a remesh) with the batch's
inputs, names, resume, fault handling and summary.
"""

from __future__ import annotations

import csv
import glob
import hashlib
import importlib
import io
import json
import os
import signal
import sys
import time
import warnings
from collections import deque
from pathlib import Path
from typing import NamedTuple

from ..maps.registry import method_names
from ..mesh import errors
from .common import (
    EXIT_INPUT,
    EXIT_INTERRUPTED,
    EXIT_OK,
    EXIT_SOME_FAILED,
    ArgumentParser,
    CommandError,
    add_clean,
    add_force,
    add_method,
    add_quiet,
    add_refine,
    check_folder,
    describe_os_error,
    error_line,
    job_refine,
    whole_number,
    write_json,
    wrote,
)
from .folder_lock import FolderLock
from .lifetime import STOP_SIGNALS, StopFlag, die_with_parent, signals_blocked

__all__ = [
    "batch",
    "job_options",
    "map_one",
    "find_meshes",
    "output_names",
    "MAP_FORMATS",
    "default_workers",
    "register",
    "run",
    "main",
    "check_options",
    "output_problem",
    "NoInputMatched",
    "ClusterUnavailable",
    "OutputUnwritable",
    "SUMMARY_FIELDS",
    "DEFAULT_MAPPER",
]

#: Memory rule of the default worker count: a worker is estimated to need
#: ``WORKER_BASE_BYTES + WORKER_BYTES_PER_FILE_BYTE * size`` for the largest
#: input file (the interpreter with numpy/scipy/trimesh loaded is about 100 MB;
#: mapping a 30k-face mesh, a 0.7-1 MB file, peaks 40-70 MB above that with
#: the kernel, Tutte and progressive methods: these constants leave a margin
#: of about two).
WORKER_BASE_BYTES = 200 * 2**20
WORKER_BYTES_PER_FILE_BYTE = 200

SUMMARY_NAME = "summary"

#: The per-mesh job of a batch unless it is given another (see :func:`map_one`).
DEFAULT_MAPPER = "spherical.cli.batch:map_one"

_DISTORTION_FIELDS = [
    "conformal_mean", "conformal_max", "conformal_p99",
    "area_symmetric_mean", "area_symmetric_max", "area_symmetric_p99",
    "isometric_mean", "isometric_max", "isometric_p99",
    "abs_log_area_ratio_mean", "abs_log_area_ratio_max", "abs_log_area_ratio_p99",
    "max_area_ratio", "stretch_l2", "stretch_linf", "degree", "overlap",
]

#: Columns of ``summary.csv`` (and keys of each row of ``summary.json``).
SUMMARY_FIELDS = [
    "mesh", "name", "status", "error", "message", "method", "requested_method",
    "vertices", "faces", "seconds", "flipped", "collapsed",
] + _DISTORTION_FIELDS + ["attempts", "map", "report"]


class NoInputMatched(errors.MeshError):
    """None of the inputs named or matched a mesh file."""


class ClusterUnavailable(ImportError):
    """``cluster`` was given but ``dask.distributed`` is not installed."""


class _Task(NamedTuple):
    """What a worker needs: paths and names only, never arrays."""

    index: int
    mesh: str
    name: str
    map: str
    report: str
    method: str
    mapper: str = DEFAULT_MAPPER
    attempt: int = 0
    #: the job's further options, only those the user set (``clean``,
    #: ``refine``): ``((name, value), ...)``
    options: tuple = ()


# --- finding the inputs -------------------------------------------------------


def _has_magic(text):
    return any(ch in text for ch in "*?[")


def _inside(path, folder):
    try:
        path.relative_to(folder)
    except ValueError:
        return False
    return True


def _scan_folder(folder, exclude):
    from ..mesh.io import MESH_SUFFIXES

    found = []
    for root, dirs, files in os.walk(folder):
        rootp = Path(root)
        if exclude is not None and _inside(rootp.resolve(), exclude):
            dirs[:] = []
            continue
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        for name in sorted(files):
            if Path(name).suffix.lower() in MESH_SUFFIXES and not name.startswith("."):
                found.append(rootp / name)
    return found


def find_meshes(inputs, *, exclude=None):
    """The mesh files named by files, folders and glob patterns.

    Parameters
    ----------
    inputs : str, os.PathLike or a sequence of them
        A file is taken as it is (whatever its suffix: a file that is not a
        mesh is reported by the batch, not dropped); a folder is searched
        recursively for files whose suffix is in
        :data:`spherical.mesh.io.MESH_SUFFIXES` (hidden files and folders skipped);
        a pattern with ``*``, ``?`` or ``[`` is expanded by :func:`glob.glob`
        (``**`` recursive), matched folders are searched as above.
    exclude : str or os.PathLike, optional
        A folder whose contents are never taken (the batch's output folder).

    Returns
    -------
    meshes : list of pathlib.Path
        Absolute paths, each once, in input order (sorted within a folder or
        pattern).
    unmatched : list of str
        The inputs that named or matched no mesh.
    """
    from ..mesh.io import MESH_SUFFIXES

    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    exclude = Path(exclude).resolve() if exclude is not None else None
    meshes, seen, unmatched = [], set(), []
    for item in inputs:
        text = os.fspath(item)
        p = Path(text)
        if p.is_dir():
            cands = _scan_folder(p, exclude)
        elif p.is_file():
            cands = [p]
        elif _has_magic(text):
            cands = []
            for hit in sorted(glob.glob(text, recursive=True)):
                hp = Path(hit)
                if hp.is_dir():
                    cands += _scan_folder(hp, exclude)
                elif hp.is_file() and hp.suffix.lower() in MESH_SUFFIXES:
                    cands.append(hp)
        else:
            cands = []
        added = 0
        for c in cands:
            r = c.resolve()
            if exclude is not None and _inside(r, exclude):
                continue
            added += 1
            if r not in seen:
                seen.add(r)
                meshes.append(r)
        if not added:
            unmatched.append(text)
    return meshes, unmatched


def _clean(part):
    out = "".join(ch if ch.isalnum() or ch in "-_.+" else "_" for ch in part)
    return out.strip(".") or "_"


def _candidate(path, level):
    """Name of ``path`` at a level of detail: stem, stem_ext, parent__stem..."""
    parents = [_clean(x) for x in path.parent.parts if x not in ("/", path.anchor)]
    stem = _clean(path.stem)
    ext = _clean(path.suffix.lstrip(".").lower())
    depth, with_ext = divmod(level, 2)
    base = f"{stem}_{ext}" if with_ext and ext else stem
    if depth:
        base = "__".join(parents[-depth:] + [base])
    return base, depth >= len(parents) and with_ext


def output_names(paths):
    """Unique output names derived from input paths.

    Each path gets its stem; where stems collide, the colliding paths add
    their suffix, then parent folders one at a time, until every name is
    unique (``a/bumpy.off`` -> ``a__bumpy``); a name that is still not unique
    at the full path gets a short hash of the path.

    Parameters
    ----------
    paths : sequence of pathlib.Path
        Distinct absolute paths.

    Returns
    -------
    names : list of str
        One per path, unique case-insensitively (safe on any file system).

    Examples
    --------
    >>> from pathlib import Path
    >>> output_names([Path("/d/a/bumpy.off"), Path("/d/b/bumpy.off"),
    ...               Path("/d/a/knot.obj")])
    ['a__bumpy', 'b__bumpy', 'knot']
    """
    paths = [Path(p) for p in paths]
    level = [0] * len(paths)
    names = [_candidate(p, 0)[0] for p in paths]
    while True:
        groups = {}
        for i, n in enumerate(names):
            groups.setdefault(n.lower(), []).append(i)
        clashes = [g for g in groups.values() if len(g) > 1]
        if not clashes:
            return names
        progressed = False
        for g in clashes:
            for i in g:
                name, exhausted = _candidate(paths[i], level[i])
                if exhausted:
                    digest = hashlib.sha1(str(paths[i]).encode()).hexdigest()[:8]
                    new = f"{name}-{digest}"
                else:
                    level[i] += 1
                    new = _candidate(paths[i], level[i])[0]
                progressed = progressed or new != names[i]
                names[i] = new
        if not progressed:  # pragma: no cover - distinct paths, distinct hashes
            return names


# --- the worker count ---------------------------------------------------------


def _cpu_count():
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _available_memory():
    """Available memory in bytes (``MemAvailable``), or None if unknown."""
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, ValueError, OSError):
        return None


def default_workers(paths=(), *, available=None, cpus=None):
    """Number of worker processes: as many as CPUs, fewer if memory is short.

    ``min(cpus, available // per_worker, len(paths))``, at least 1, where
    ``per_worker = WORKER_BASE_BYTES + WORKER_BYTES_PER_FILE_BYTE *
    (largest input file size)`` (200 MB + 200 times the file size) and
    ``available`` is ``MemAvailable`` of ``/proc/meminfo`` (or
    ``os.sysconf``'s available pages).

    Parameters
    ----------
    paths : sequence of path-like
        The inputs (their sizes are read).
    available : int, optional
        Available memory in bytes (default: read from the system).
    cpus : int, optional
        Usable CPUs (default: the process's CPU affinity).

    Returns
    -------
    int

    Examples
    --------
    >>> default_workers([], available=2**40, cpus=8)
    8
    >>> default_workers([], available=450 * 2**20, cpus=8)
    2
    """
    cpus = _cpu_count() if cpus is None else int(cpus)
    available = _available_memory() if available is None else int(available)
    largest = 0
    for p in paths:
        try:
            largest = max(largest, os.path.getsize(p))
        except OSError:
            pass
    n = cpus
    if available is not None:
        per = WORKER_BASE_BYTES + WORKER_BYTES_PER_FILE_BYTE * largest
        n = min(n, available // per)
    if paths:
        n = min(n, len(paths))
    return max(1, int(n))


# --- rows, reports, the summary -----------------------------------------------


def _empty_row(task, status):
    row = dict.fromkeys(SUMMARY_FIELDS)
    row.update(mesh=task.mesh, name=task.name, status=status,
               requested_method=task.method, map=task.map, report=task.report,
               attempts=0)
    return row


def _row_from_report(task, report, status):
    row = _empty_row(task, status)
    for key in ("method", "requested_method", "vertices", "faces", "seconds",
                "flipped", "collapsed"):
        row[key] = report.get(key)
    d = report.get("distortion") or {}
    for key in _DISTORTION_FIELDS:
        stem, _, stat = key.rpartition("_")
        if isinstance(d.get(stem), dict) and stat in d[stem]:
            row[key] = d[stem][stat]
        else:
            row[key] = d.get(key)
    return row


def _failed_row(task, error, message, attempts):
    row = _empty_row(task, "failed")
    row.update(error=error, message=message, attempts=attempts, map=None,
               report=None)
    return row


def _write_text(path, text):
    """Write ``text`` atomically, line ends as given (the CSV's ``\\n``)."""
    from ..mesh.io import atomic_output

    with atomic_output(path) as tmp, open(tmp, "w", newline="") as fh:
        fh.write(text)


def _counts(rows):
    out = {"total": len(rows)}
    for r in rows:
        out[r["status"]] = out.get(r["status"], 0) + 1
    return out


def _write_summary(outdir, rows, meta):
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=SUMMARY_FIELDS, lineterminator="\n")
    writer.writeheader()
    for r in rows:
        writer.writerow({k: ("" if r.get(k) is None else r.get(k))
                         for k in SUMMARY_FIELDS})
    _write_text(outdir / f"{SUMMARY_NAME}.csv", buf.getvalue())
    data = dict(meta)
    data["counts"] = _counts(rows)
    data["rows"] = rows
    write_json(outdir / f"{SUMMARY_NAME}.json", data, indent=1)


def _complete(task):
    """The report of a finished result for this input and method, else None."""
    try:
        t_in = os.stat(task.mesh).st_mtime_ns
        t_map = os.stat(task.map).st_mtime_ns
        t_rep = os.stat(task.report).st_mtime_ns
    except OSError:
        return None
    if t_map < t_in or t_rep < t_in:
        return None
    try:
        with open(task.report) as fh:
            report = json.load(fh)
    except (OSError, ValueError):
        return None
    if not isinstance(report, dict) or report.get("status") != "ok":
        return None
    if report.get("requested_method") != task.method:
        return None
    if report.get("mapper", DEFAULT_MAPPER) != task.mapper:
        return None
    if report.get("job_options", {}) != dict(task.options):
        return None
    return report


# --- the worker ---------------------------------------------------------------


def map_one(mesh, output, *, method="auto", attempt=0, clean=False, refine=None):
    """Map one mesh file and write its map: the default per-mesh job of a batch.

    A custom job given to :func:`batch` as ``mapper="module:function"`` has
    this signature and contract.  It runs in a worker process (spawned, or a
    Dask worker), so it must be importable there by that name.

    Parameters
    ----------
    mesh : str
        The input file.
    output : str
        Where the map goes; its suffix (``.ply``, ``.obj``, ``.npz``, ``.gii``
        or ``.vtk``) picks the format.  The job writes it (atomically, as
        :func:`spherical.mesh.io.write_mesh` does).
    method : str, default: "auto"
        The batch's method (a name of :func:`spherical.available_methods`).
    attempt : int, default: 0
        0, or 1 when the mesh is tried again, alone, after a worker process
        died while it was in flight (a job may then take a leaner way; this
        one does the same).
    clean : bool, default: False
        Drop unreferenced vertices and merge exactly coincident ones first
        (:func:`spherical.clean_mesh`).  Passed to a custom job only when
        the batch is given ``clean=True``.
    refine : {None, "area", "isometric"}, default: None
        Refine the map (as :func:`spherical.parameterize`).  Passed to a
        custom job only when the batch is given a refinement.

    Returns
    -------
    report : dict
        JSON-ready; the batch adds ``input``, ``name``, ``map`` and
        ``status`` and writes it as ``NAME_report.json``.  The summary row
        takes ``method``, ``requested_method``, ``vertices``, ``faces``,
        ``seconds``, ``flipped``, ``collapsed`` and the ``distortion`` summary
        from it (a key the report lacks is left empty).

    Raises
    ------
    MeshError, MethodError, OSError, MemoryError
        Recorded in the summary with the class name and message; any other
        exception is recorded as an internal failure.
    """
    from ..maps.parameterize import parameterize

    result = parameterize(mesh, method=method, clean=clean, refine=refine)
    result.save(output)
    return result.report()


def _load_mapper(target):
    """The function ``"module:function"`` names, or a ValueError saying why not."""
    module, sep, name = str(target).partition(":")
    if not sep or not module or not name:
        raise ValueError(f"mapper {target!r} is not of the form 'module:function', "
                         f"e.g. {DEFAULT_MAPPER!r}")
    try:
        fn = getattr(importlib.import_module(module), name)
    except ImportError as exc:
        raise ValueError(f"mapper {target!r}: cannot import {module}: {exc}") from exc
    except AttributeError:
        raise ValueError(f"mapper {target!r}: {module} has no {name}") from None
    if not callable(fn):
        raise ValueError(f"mapper {target!r} is not a function")
    return fn


def _init_worker(mapper, parent_pid=None):
    """Pool initializer: end with the parent, leave Ctrl-C to the parent,
    import the methods once."""
    if parent_pid is not None:
        die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # the imports are the point: every mesh of this worker reuses them
    for name in ("trimesh", "spherical.mesh.io", "spherical.maps.kernel",
                 "spherical.sphere.metrics", "spherical.maps.parameterize"):
        importlib.import_module(name)
    _load_mapper(mapper)


def _remove(path):
    try:
        os.remove(path)
    except OSError:
        pass


class OutputUnwritable(OSError):
    """A per-mesh output of a batch cannot be written (a folder is in the
    way, the file is read-only or not a regular file)."""


def output_problem(path):
    """Why a batch could not write ``path``, or None.

    Parameters
    ----------
    path : str or os.PathLike
        An output file inside an existing, writable folder.

    Returns
    -------
    str or None
        E.g. ``"output out/spot_sphere.ply is a folder; move it away or give
        another output folder"``.
    """
    path = Path(path)
    if path.is_dir():
        return (f"output {path} is a folder; move it away or give another output "
                "folder")
    if os.path.lexists(path) and not path.is_file():
        return (f"output {path} is not a regular file (a device, pipe, socket or "
                "broken link); move it away or give another output folder")
    if path.exists() and not os.access(path, os.W_OK):
        return f"output {path} is read-only; make it writable or remove it"
    return None


def _run_task(task):
    """Run the mapper on one mesh, write its report, return its summary row.

    The map and the report are written together
    (:func:`spherical.mesh.io.output_transaction`, the report last): a
    failure leaves neither.
    """
    from ..mesh.io import output_transaction

    try:
        for path in (task.map, task.report):
            problem = output_problem(path)
            if problem is not None:
                raise OutputUnwritable(problem)
        job = _load_mapper(task.mapper)
        with output_transaction():
            report = dict(job(task.mesh, task.map, method=task.method,
                              attempt=task.attempt, **dict(task.options)))
            report.update(input=task.mesh, name=task.name, map=task.map,
                          status="ok")
            if task.options:
                report["job_options"] = dict(task.options)
            if task.mapper != DEFAULT_MAPPER:
                report["mapper"] = task.mapper
            write_json(task.report, report, indent=1)
    except OutputUnwritable as exc:
        return _failed_row(task, type(exc).__name__, str(exc), task.attempt + 1)
    except OSError as exc:
        _remove(task.report)
        return _failed_row(task, type(exc).__name__, describe_os_error(exc),
                           task.attempt + 1)
    except MemoryError as exc:
        _remove(task.report)
        return _failed_row(task, "MemoryError",
                           f"out of memory: {error_line(exc) or 'an allocation failed'}",
                           task.attempt + 1)
    except (errors.MeshError, errors.MethodError) as exc:
        _remove(task.report)
        return _failed_row(task, type(exc).__name__, error_line(exc),
                           task.attempt + 1)
    except Exception as exc:  # a batch records every failure and goes on
        _remove(task.report)
        return _failed_row(task, type(exc).__name__,
                           f"internal failure: {error_line(exc)}", task.attempt + 1)
    row = _row_from_report(task, report, "ok")
    row["attempts"] = task.attempt + 1
    return row


# --- running on a process pool ------------------------------------------------


_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def _wait(futures, stop, *, every=False):
    """Wait until one (``every``: all) of ``futures`` is done, looking at the
    stop flag every tenth of a second; the done futures."""
    from concurrent.futures import ALL_COMPLETED, FIRST_COMPLETED, wait

    mode = ALL_COMPLETED if every else FIRST_COMPLETED
    while True:
        if stop is not None:
            stop.check()
        done, pending = wait(list(futures), timeout=0.1, return_when=mode)
        if not pending or (done and not every):
            return done


def _new_pool(workers, mapper, stop=None):
    """A spawn pool whose workers share the CPUs instead of fighting over them.

    Each worker's BLAS / OpenMP thread count is capped at ``cpus // workers``
    (unless the user set it): two workers that each start one thread per core
    slow each other down.  The variables must be in the environment before a
    worker imports numpy, so they are set around the pool's creation.  The
    workers are created with the terminal's signals blocked (they never see
    a Ctrl-C; :func:`spherical.cli.lifetime.signals_blocked`) and end with
    this process (:func:`spherical.cli.lifetime.die_with_parent`).
    """
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    ctx = multiprocessing.get_context("spawn")
    threads = str(max(1, (os.cpu_count() or 1) // max(1, workers)))
    saved = {k: os.environ.get(k) for k in _THREAD_VARS}
    for k in _THREAD_VARS:
        os.environ.setdefault(k, threads)
    pool = None
    try:
        with signals_blocked():
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx,
                                       initializer=_init_worker,
                                       initargs=(mapper, os.getpid()))
            # spawn starts the workers lazily: start them now, while the
            # variables are set and the signals blocked
            started = [pool.submit(os.getpid) for _ in range(workers)]
        _wait(started, stop, every=True)
        for f in started:
            f.result()
    except BaseException:
        _stop_pool(pool)
        raise
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    return pool


def _stop_pool(executor, *, now=True):
    """Shut a pool down: at once (cancel what waits, terminate what runs) or,
    with ``now=False``, letting idle workers exit by themselves."""
    if executor is None:
        return
    if not now:
        executor.shutdown(wait=True)
        return
    # ProcessPoolExecutor has no public way to stop running workers before
    # Python 3.14 (terminate_workers); its process table is the only handle
    procs = list((getattr(executor, "_processes", None) or {}).values())
    executor.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(timeout=5)
        if p.is_alive():
            p.kill()
            p.join(timeout=5)


def _died_row(task):
    return _failed_row(
        task, "WorkerDied",
        "the worker process died while mapping this mesh (killed, or out of "
        "memory), also when retried alone; map it with `spherical map` to see "
        "why, or give the batch fewer --workers (if every mesh fails so, the "
        "workers cannot start: a script must call batch() under "
        "`if __name__ == \"__main__\":`)", task.attempt + 1)


def _future_row(fut, task):
    """The row a finished future holds; a failure to deliver it is recorded."""
    exc = fut.exception()
    if exc is None:
        return fut.result()
    return _failed_row(task, type(exc).__name__,
                       f"the worker could not return its result: {exc}",
                       task.attempt + 1)


def _run_pool(tasks, workers, on_result, stop=None):
    """Run tasks on a spawn process pool, surviving dying workers.

    When the pool breaks, the tasks in flight are suspects: they are retried
    one at a time, so a second death has a certain culprit, which is then
    recorded as failed.  ``stop`` (a :class:`~spherical.cli.lifetime.StopFlag`)
    is looked at between waits: when it is set the workers are stopped and
    ``KeyboardInterrupt`` is raised.
    """
    from concurrent.futures.process import BrokenProcessPool

    queue = deque(tasks)
    suspects = deque()
    inflight = {}
    executor = None
    try:
        while queue or suspects or inflight:
            if stop is not None:
                stop.check()
            if executor is None:
                executor = _new_pool(workers, tasks[0].mapper, stop)
            broken = False
            try:
                if suspects:
                    if not inflight:
                        t = suspects.popleft()
                        inflight[executor.submit(_run_task, t)] = t
                else:
                    while queue and len(inflight) < workers:
                        t = queue[0]
                        inflight[executor.submit(_run_task, t)] = t
                        queue.popleft()
            except BrokenProcessPool:
                broken = True
            if not broken:
                done = _wait(inflight, stop)
                for fut in done:
                    if isinstance(fut.exception(), BrokenProcessPool):
                        broken = True
                        continue
                    t = inflight.pop(fut)
                    on_result(t, _future_row(fut, t))
            if broken:
                # every future of a broken pool fails soon: collect them all
                _wait(inflight, stop, every=True)
                lost = []
                for fut, t in list(inflight.items()):
                    if isinstance(fut.exception(), BrokenProcessPool):
                        lost.append(t)
                    else:
                        on_result(t, _future_row(fut, t))
                inflight.clear()
                _stop_pool(executor)
                executor = None
                for t in lost:
                    if t.attempt >= 1:
                        on_result(t, _died_row(t))
                    else:
                        suspects.append(t._replace(attempt=t.attempt + 1))
    except BaseException:  # Ctrl-C or a failure of ours: stop the workers now
        _stop_pool(executor)
        raise
    _stop_pool(executor, now=False)


# --- running on a Dask cluster ------------------------------------------------

_CLUSTER_HINT = ("--cluster needs dask.distributed, which is not installed; "
                 "install it with: pip install 'spherical[cluster]'")


def _import_distributed():
    try:
        import distributed
    except ImportError as exc:
        raise ClusterUnavailable(_CLUSTER_HINT) from exc
    return distributed


def _parse_cluster(cluster):
    """('local', n or None) or ('address', address)."""
    text = str(cluster).strip()
    if text == "local" or text.startswith("local:"):
        _, _, n = text.partition(":")
        if not n:
            return "local", None
        try:
            count = int(n)
        except ValueError:
            count = 0
        if count < 1:
            raise ValueError(f"cluster {text!r}: local:N needs a worker count "
                             "N >= 1, e.g. local:2")
        return "local", count
    if "://" not in text and ":" not in text:
        raise ValueError(f"cluster {text!r} is neither local[:N] nor a "
                         "scheduler address such as tcp://HOST:8786")
    return "address", text


def _dask_completed(distributed, futures, stop):
    """The futures as they complete, looking at the stop flag in between."""
    pending = list(futures)
    while pending:
        if stop is not None:
            stop.check()
        try:
            result = distributed.wait(pending, timeout=0.2,
                                      return_when="FIRST_COMPLETED")
        except (TimeoutError, distributed.TimeoutError):
            continue
        done = set(result.done)
        pending = [f for f in pending if f not in done]
        yield from (f for f in futures if f in done)


def _run_dask(tasks, cluster, workers, on_result, stop=None):
    distributed = _import_distributed()
    import logging

    import dask

    kind, value = _parse_cluster(cluster)
    local = None
    if kind == "local":
        n = value or workers
        with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
            local = distributed.LocalCluster(
                n_workers=n, threads_per_worker=1, processes=True,
                host="127.0.0.1", dashboard_address=None,
                silence_logs=logging.CRITICAL,
            )
        client = distributed.Client(local)
    else:
        client = distributed.Client(value, timeout="30s")
    futures = {}
    try:
        tag = hashlib.sha1(f"{os.getpid()}-{time.time()}".encode()).hexdigest()[:8]
        for t in tasks:
            fut = client.submit(_run_task, t, key=f"spherical-batch-{tag}-{t.index}",
                                pure=False)
            futures[fut] = t
        for fut in _dask_completed(distributed, futures, stop):
            t = futures[fut]
            try:
                row = fut.result()
            except distributed.KilledWorker:
                row = _failed_row(
                    t, "KilledWorker",
                    "the Dask worker died while mapping this mesh (killed, or "
                    "out of memory) each time the scheduler retried it", 2)
            except Exception as exc:  # the cluster's failure, not the mesh's
                row = _failed_row(t, type(exc).__name__,
                                  f"cluster failure: {exc}", 1)
            on_result(t, row)
    finally:
        if futures:
            try:
                client.cancel(list(futures))
            except Exception:  # closing anyway; the scheduler may be gone
                pass
        client.close()
        if local is not None:
            local.close()


# --- the batch ----------------------------------------------------------------


def _check_method(method):
    if method not in method_names():
        raise ValueError(f"unknown method {method!r}; choose one of "
                         + ", ".join(method_names()))


def _size(path):
    try:
        return os.path.getsize(path)
    except OSError:
        return 0


def job_options(*, clean=False, refine=None):
    """The per-mesh job's further options that differ from its defaults.

    Parameters
    ----------
    clean : bool, default: False
    refine : {None, "none", "area", "isometric"}, default: None

    Returns
    -------
    tuple of (str, object)
        ``(("clean", True), ("refine", "area"))`` or a part of it: what the
        job is called with, and what a report must record to be up to date.

    Raises
    ------
    ValueError
        An unknown refinement.
    """
    from ..maps.parameterize import check_refinement

    options = []
    if not isinstance(clean, bool):
        raise ValueError(f"clean must be True or False, got {clean!r}")
    if clean:
        options.append(("clean", True))
    if refine not in (None, "none"):
        options.append(("refine", check_refinement(refine)))
    return tuple(options)


def _check_takes(fn, mapper, options):
    """Refuse a custom job that cannot take the options given."""
    import inspect

    try:
        params = inspect.signature(fn).parameters.values()
    except (TypeError, ValueError):  # pragma: no cover - builtins
        return
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return
    names = {p.name for p in params}
    missing = [name for name, _ in options if name not in names]
    if missing:
        raise ValueError(
            f"mapper {mapper!r} takes no keyword argument "
            f"{', '.join(missing)}; give it one (as spherical.cli.batch.map_one "
            "does) or leave the option out")


#: The map formats of a batch, by ``--format`` name: their suffix names the
#: map files and picks the writer (FreeSurfer files have no suffix).
MAP_FORMATS = {"ply": ".ply", "obj": ".obj", "npz": ".npz", "gifti": ".gii",
               "vtk": ".vtk"}


def check_options(*, method, workers, cluster, map_format, mapper, options=()):
    """Check a batch's options before any work; the map suffix.

    Returns
    -------
    str
        The map files' suffix (``".ply"``, ``".obj"``, ``".npz"``, ``".gii"``
        or ``".vtk"``).

    Raises
    ------
    ValueError
        Unknown method, a bad ``workers``, ``cluster`` or ``map_format``
        (``gifti`` without nibabel: a ``MissingDependencyError``), or a
        ``mapper`` that cannot be imported.
    ClusterUnavailable
        ``cluster`` was given and ``dask.distributed`` is not installed.
    """
    key = str(map_format).lstrip(".").lower()
    if key == "freesurfer":
        raise ValueError("map format 'freesurfer': FreeSurfer files carry no suffix "
                         "to name a batch's maps by; map them one at a time with "
                         "`spherical map MESH -o lh.NAME` (or --format freesurfer)")
    if key not in MAP_FORMATS:
        raise ValueError(f"map format {map_format!r}: use " + ", ".join(MAP_FORMATS))
    map_format = MAP_FORMATS[key]
    if map_format == ".gii":
        import importlib.util

        from ..mesh.errors import MissingDependencyError

        if importlib.util.find_spec("nibabel") is None:
            # every mesh would fail alike: say so before any work
            raise MissingDependencyError(
                "map format gifti needs the package nibabel, which is not "
                "installed; install it with pip install 'spherical[neuro]'")
    _check_method(method)
    fn = _load_mapper(mapper)
    if options:
        _check_takes(fn, mapper, options)
    if cluster is not None:
        _import_distributed()
        _parse_cluster(cluster)
    if workers is not None and int(workers) < 1:
        raise ValueError(f"workers must be at least 1, got {workers}")
    return map_format


def _check_summary(outdir):
    """Refuse summary files that cannot be written (before any work)."""
    for suffix in (".csv", ".json"):
        problem = output_problem(outdir / f"{SUMMARY_NAME}{suffix}")
        if problem is not None:
            raise OutputUnwritable(problem)


def _remove_stale_parts(outdir, tasks):
    """Remove the partial files a batch that died left for these outputs.

    Only called with the folder's lock held, after a lock whose holder died:
    no other batch writes these names now.
    """
    names = [Path(t.map).name for t in tasks] + [Path(t.report).name for t in tasks]
    names += [f"{SUMMARY_NAME}.csv", f"{SUMMARY_NAME}.json"]
    for name in names:
        for part in outdir.glob(glob.escape(name) + ".*.part"):
            _remove(part)


def _run(meshes, outdir, *, method, workers, cluster, force, progress,
         map_format, mapper, stop_signals=None, command=None, options=()):
    if stop_signals is None:
        stop_signals = (signal.SIGINT,)
    map_format = check_options(method=method, workers=workers, cluster=cluster,
                               map_format=map_format, mapper=mapper,
                               options=options)
    outdir = check_folder(outdir)
    if outdir.is_dir():
        _check_summary(outdir)
    outdir = check_folder(outdir, create=True)
    with FolderLock(outdir, command=command) as lock:
        return _run_locked(meshes, outdir, lock, method=method, workers=workers,
                           cluster=cluster, force=force, progress=progress,
                           map_format=map_format, mapper=mapper,
                           stop_signals=stop_signals, options=options)


def _run_locked(meshes, outdir, lock, *, method, workers, cluster, force, progress,
                map_format, mapper, stop_signals, options=()):
    names = output_names(meshes)
    tasks = [
        _Task(i, str(m), n, str(outdir / f"{n}_sphere{map_format}"),
              str(outdir / f"{n}_report.json"), method, mapper, 0, tuple(options))
        for i, (m, n) in enumerate(zip(meshes, names))
    ]
    if lock.stale is not None:
        _remove_stale_parts(outdir, tasks)
    rows = [_empty_row(t, "pending") for t in tasks]
    todo = []
    for t in tasks:
        problem = output_problem(t.map) or output_problem(t.report)
        if problem is not None:  # checked before any work: nothing to map
            rows[t.index] = _failed_row(t, "OutputUnwritable", problem, 0)
            continue
        report = None if force else _complete(t)
        if report is None:
            todo.append(t)
        else:
            rows[t.index] = _row_from_report(t, report, "skipped")
    meta = {"outdir": str(outdir), "method": method,
            "cluster": None if cluster is None else str(cluster),
            "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    n_workers = int(workers) if workers is not None else default_workers(
        [t.mesh for t in todo])
    meta["workers"] = n_workers
    _write_summary(outdir, rows, meta)

    from tqdm.auto import tqdm

    bar = tqdm(total=len(todo), unit="mesh", disable=not (progress and todo),
               desc=f"batch ({len(tasks) - len(todo)} skipped)" if
               len(todo) < len(tasks) else "batch")
    state = {"done": 0, "failed": 0, "last": time.monotonic()}

    def on_result(task, row):
        rows[task.index] = row
        state["failed" if row["status"] == "failed" else "done"] += 1
        bar.set_postfix_str(
            f"done {state['done']}, failed {state['failed']}, remaining "
            f"{len(todo) - state['done'] - state['failed']}", refresh=False)
        bar.update(1)
        now = time.monotonic()
        if now - state["last"] >= 1.0:
            state["last"] = now
            _write_summary(outdir, rows, meta)

    # largest files first, so that no big mesh is left alone at the end
    todo.sort(key=lambda t: -_size(t.mesh))
    try:
        with StopFlag(stop_signals) as stop:
            if todo:
                if cluster is not None:
                    _run_dask(todo, cluster, n_workers, on_result, stop)
                else:
                    _run_pool(todo, min(n_workers, len(todo)), on_result, stop)
            stop.check()
    except KeyboardInterrupt:
        for r in rows:
            if r["status"] == "pending":
                r["status"] = "interrupted"
        meta["interrupted"] = True
        raise
    finally:
        bar.close()
        meta["finished"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        _write_summary(outdir, rows, meta)
    return rows


def batch(inputs, outdir, *, method="auto", workers=None, cluster=None,
          force=False, progress=False, map_format="ply", mapper=DEFAULT_MAPPER,
          clean=False, refine=None):
    """Map every mesh of a collection onto the sphere, in parallel.

    Parameters
    ----------
    inputs : str, os.PathLike or a sequence of them
        Mesh files, folders (searched recursively) and glob patterns, as in
        :func:`find_meshes`.
    outdir : str or os.PathLike
        Output folder (created if missing; its parent must exist).  Gets
        ``NAME_sphere.ply`` and ``NAME_report.json`` per mesh (names from
        :func:`output_names`) and ``summary.csv`` / ``summary.json``.
    method : str, default: "auto"
        A name of :func:`spherical.available_methods`.
    workers : int, optional
        Worker processes (default: :func:`default_workers`, CPUs limited by
        memory); for ``cluster="local"`` the number of Dask workers.
    cluster : str, optional
        ``"tcp://HOST:PORT"``: run on the existing Dask scheduler there (its
        workers must have this package installed and see the same paths);
        ``"local"`` or ``"local:N"``: start a Dask ``LocalCluster`` of N
        worker processes on 127.0.0.1 for this batch.  Needs the ``cluster``
        extra (``pip install 'spherical[cluster]'``).
    force : bool, default: False
        Redo meshes whose outputs are complete and newer than the input.
    progress : bool, default: False
        Show a tqdm bar (meshes done / failed / remaining).
    map_format : {"ply", "obj", "npz", "gifti", "vtk"}, default: "ply"
        Format of the maps (PLY/OBJ/GIfTI/VTK: the sphere as vertex
        positions; NPZ: arrays ``V``, ``F``, ``S``).  FreeSurfer surfaces,
        which have no suffix, are written by ``spherical map`` one at a time.
    mapper : str, default: :data:`DEFAULT_MAPPER`
        The per-mesh job, ``"module:function"``: the extension point for
        custom jobs.  The function is imported in every worker and called as
        ``function(mesh, output, method=method, attempt=attempt)``; it writes
        the map to
        ``output`` and returns its report (the contract of :func:`map_one`,
        the default).  Outputs made by another mapper are not taken as up to
        date.
    clean : bool, default: False
        Drop unreferenced vertices and merge exactly coincident ones before
        mapping each mesh (:func:`spherical.clean_mesh`; each report says
        how many).
    refine : {None, "area", "isometric"}, default: None
        Refine each map (as :func:`spherical.parameterize`).  ``clean`` and
        ``refine`` reach the job as keyword arguments only when given (a
        custom job that takes neither still works without them), and are
        recorded in each report (``job_options``): outputs made with other
        options are not taken as up to date.

    Returns
    -------
    rows : list of dict
        One per mesh, in input order, keys :data:`SUMMARY_FIELDS`;
        ``status`` is ``"ok"``, ``"skipped"`` (complete outputs kept) or
        ``"failed"`` (``error`` is the exception class, e.g. ``GenusError``,
        ``MeshReadError``, ``WorkerDied``, and ``message`` says what).

    Raises
    ------
    NoInputMatched
        No input named or matched a mesh file.
    ClusterUnavailable
        ``cluster`` was given and ``dask.distributed`` is not installed.
    ValueError
        Unknown method, bad ``cluster``, ``workers`` or ``map_format``, or a
        ``mapper`` that cannot be imported.
    OSError
        The output folder cannot be made or written, a summary file cannot be
        written (``OutputUnwritable``), or another batch is writing the folder
        (:class:`~spherical.cli.folder_lock.FolderBusy`, naming it).
    KeyboardInterrupt
        Re-raised after the workers are stopped and the summary is written
        (the meshes not finished have status ``"interrupted"``).

    Notes
    -----
    Inputs matching nothing are warned about (``UserWarning``).  Faults never
    stop the batch (see the module documentation); a rerun with the same
    arguments resumes.  In a script run with the process pool, call
    :func:`batch` under ``if __name__ == "__main__":`` (worker processes are
    spawned and import the main module).

    Examples
    --------
    >>> import tempfile, spherical
    >>> from spherical.cli.batch import batch
    >>> out = tempfile.mkdtemp()
    >>> rows = batch([spherical.bundled_mesh()], out, workers=1)  # doctest: +SKIP
    >>> rows[0]["status"], rows[0]["flipped"]  # doctest: +SKIP
    ('ok', 0)
    """
    meshes, unmatched = find_meshes(inputs, exclude=outdir)
    for text in unmatched:
        warnings.warn(f"input {text} matched no mesh file", stacklevel=2)
    if not meshes:
        raise NoInputMatched(_no_input_message(inputs))
    return _run(meshes, outdir, method=method, workers=workers, cluster=cluster,
                force=force, progress=progress, map_format=map_format,
                mapper=mapper, options=job_options(clean=clean, refine=refine))


def _no_input_message(inputs):
    from ..mesh.io import MESH_SUFFIXES

    if isinstance(inputs, (str, os.PathLike)):
        inputs = [inputs]
    shown = ", ".join(os.fspath(x) for x in list(inputs)[:5])
    return (f"no mesh file matched the inputs ({shown}); give mesh files "
            "(" + ", ".join(MESH_SUFFIXES) + "), folders holding them or glob "
            "patterns")


# --- the command --------------------------------------------------------------


def run(args):
    """Run ``spherical batch`` on parsed arguments.

    Parameters
    ----------
    args : argparse.Namespace
        As parsed by the sub-parser :func:`register` adds (its ``mapper``
        default is :data:`DEFAULT_MAPPER`; :func:`main` can set another).

    Returns
    -------
    int
        :data:`~spherical.cli.common.EXIT_OK` when every mesh is mapped or
        up to date, :data:`~spherical.cli.common.EXIT_SOME_FAILED` when some
        failed, :data:`~spherical.cli.common.EXIT_INPUT` when no input
        matched, an option or the output folder is bad, or another batch
        holds the output folder,
        :data:`~spherical.cli.common.EXIT_INTERRUPTED` on Ctrl-C, SIGTERM or
        SIGHUP.
    """
    from ..maps.registry import JOBS

    mapper = getattr(args, "mapper", DEFAULT_MAPPER)
    if args.method is None:  # the batch job's map
        args.method = JOBS["batch"].method
    try:
        options = job_options(clean=getattr(args, "clean", False),
                              refine=getattr(args, "refine", None)
                              or job_refine("batch"))
        check_options(method=args.method, workers=args.workers,
                      cluster=args.cluster, map_format=args.format, mapper=mapper,
                      options=options)
    except (ClusterUnavailable, ValueError) as exc:
        raise CommandError(str(exc)) from None
    meshes, unmatched = find_meshes(args.inputs, exclude=args.outdir)
    for text in unmatched:
        print(f"warning: input {text} matched no mesh file", file=sys.stderr)
    if not meshes:
        print(f"error: {_no_input_message(args.inputs)}", file=sys.stderr)
        return EXIT_INPUT
    try:
        rows = _run(meshes, args.outdir, method=args.method,
                    workers=args.workers, cluster=args.cluster,
                    force=args.force, progress=not args.quiet,
                    map_format=args.format, mapper=mapper,
                    stop_signals=STOP_SIGNALS, options=options,
                    command=" ".join(["spherical", *map(str, getattr(
                        args, "argv", None) or ["batch"])]))
    except KeyboardInterrupt:
        summary = Path(args.outdir) / f"{SUMMARY_NAME}.csv"
        print(f"error: interrupted; finished results kept, summary in {summary}; "
              "run the same command again to resume", file=sys.stderr)
        return EXIT_INTERRUPTED
    counts = _counts(rows)
    for r in rows:
        if r["status"] == "failed":
            print(f"failed: {r['mesh']}: {r['error']}: {r['message']}",
                  file=sys.stderr)
    # the maps and reports are named in the summary; these two name them all
    out = Path(args.outdir)
    wrote([out / f"{SUMMARY_NAME}.csv", out / f"{SUMMARY_NAME}.json"], quiet=args.quiet)
    if not args.quiet:
        print(f"{counts['total']} meshes: {counts.get('ok', 0)} mapped, "
              f"{counts.get('skipped', 0)} skipped (up to date), "
              f"{counts.get('failed', 0)} failed -> "
              f"{Path(args.outdir) / (SUMMARY_NAME + '.csv')}")
    return EXIT_SOME_FAILED if counts.get("failed", 0) else EXIT_OK


def register(sub):
    """Add the ``batch`` sub-parser to ``sub`` (the sub-parsers of
    :func:`spherical.cli.build_parser`) and return it."""
    p = sub.add_parser(
        "batch", help="map every mesh of files, folders and glob patterns",
        description="Map every mesh of INPUTS (files, folders searched "
        "recursively, glob patterns) onto the unit sphere in parallel. Writes "
        "NAME_sphere.ply and NAME_report.json per mesh and summary.csv/.json "
        "in OUTDIR; a rerun skips meshes whose outputs are up to date. Exit "
        "status: 0 all mapped, 4 some failed (see the summary), 2 no input "
        "matched or bad options, 130 interrupted.",
    )
    p.add_argument("inputs", nargs="+", metavar="INPUT",
                   help="mesh file, folder or quoted glob pattern")
    p.add_argument("-o", "--outdir", required=True, metavar="OUTDIR",
                   help="output folder (created if missing)")
    add_method(p, "batch")
    p.add_argument("--workers", type=whole_number(1), default=None, metavar="N",
                   help="worker processes (default: CPUs, fewer if memory is "
                   "short)")
    p.add_argument("--cluster", default=None, metavar="ADDRESS|local[:N]",
                   help="run on a Dask cluster: a scheduler address "
                   "(tcp://HOST:PORT) or local[:N] for a local cluster of N "
                   "workers; needs pip install 'spherical[cluster]'")
    add_refine(p, "batch")
    add_clean(p)
    add_force(p, extra="redo meshes whose outputs are up to date")
    p.add_argument("--format", default="ply", choices=tuple(MAP_FORMATS),
                   help="map file format (default: ply; gifti writes NAME_sphere.gii)")
    add_quiet(p)
    p.set_defaults(func=run, mapper=DEFAULT_MAPPER)
    return p


def main(argv=None, *, mapper=DEFAULT_MAPPER):
    """``python -m spherical.cli.batch ARGS``: the same as ``spherical batch ARGS``.

    Parameters
    ----------
    argv : list of str, optional
        The arguments after ``batch`` (default: ``sys.argv[1:]``).
    mapper : str, default: :data:`DEFAULT_MAPPER`
        The per-mesh job (see :func:`batch`): a script can run the batch
        command with its own job, ``sys.exit(main(mapper="mymod:myjob"))``.

    Returns
    -------
    int
        The exit status (see :func:`run`; errors are handled as
        :func:`spherical.cli.main` handles them).
    """
    from . import run_command  # the command's error handling, shared

    def build():
        parser = ArgumentParser(prog="spherical batch")
        sub = parser.add_subparsers(dest="command")
        register(sub).set_defaults(mapper=mapper)
        return parser

    return run_command(build, ["batch", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    # run the importable module's main, so that workers find its functions
    from spherical.cli.batch import main as _main

    sys.exit(_main())
