"""Batch mapping: every good mesh mapped, every bad one named, faults survived.

The runs use real worker processes (spawned), small meshes and two workers;
worker deaths are simulated inside the workers by the per-mesh job of
``tests/batch_faults.py``, given to the batch through its ``mapper``.
"""

import contextlib
import importlib
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from batch_faults import MAPPER as FAULTY_MAPPER
from conftest import alive, child_pids, wait_until

from spherical.cli.batch import (
    ClusterUnavailable,
    NoInputMatched,
    batch,
    default_workers,
    find_meshes,
    output_names,
)
from spherical.cli.folder_lock import LOCK_NAME, FolderBusy
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_map, read_mesh, write_mesh

# the package exports the function batch under the module's name
batch_mod = importlib.import_module("spherical.cli.batch")
main = batch_mod.main


def blob(path, seed, subdivisions=2):
    """A star-shaped perturbed icosphere: smooth radial bumps, fixed seed."""
    V, F = icosphere(subdivisions)
    rng = np.random.default_rng(seed)
    k = rng.normal(size=(2, 3))
    r = 1.0 + 0.12 * np.sin(V @ k[0] * 2.0) + 0.08 * np.cos(V @ k[1] * 3.0)
    write_mesh(path, V * r[:, None], F)
    return path


def independent_flips(S, F):
    a, b, c = S[F[:, 0]], S[F[:, 1]], S[F[:, 2]]
    return int(np.sum(np.einsum("ij,ij->i", a, np.cross(b, c)) <= 0))


@pytest.fixture
def mixed(tmp_path, corpus):
    """A folder of good and bad meshes; returns (folder, good names, bad)."""
    d = tmp_path / "meshes"
    (d / "sub").mkdir(parents=True)
    blob(d / "blob_a.ply", 1)
    blob(d / "sub" / "blob_b.obj", 2)
    blob(d / "sub" / "blob_a.ply", 3)  # same file name as ../blob_a.ply
    shutil.copy(corpus("good/bumpy.off"), d / "bumpy.off")
    shutil.copy(corpus("bad/torus_genus1.obj"), d / "torus.obj")
    text = Path(corpus("good/bumpy.off")).read_bytes()
    (d / "truncated.off").write_bytes(text[: len(text) // 2])
    (d / "notes.ply").write_text("these are my notes, not a mesh\n")
    (d / "readme.txt").write_text("not a mesh suffix: never taken\n")
    good = {"meshes__blob_a": d / "blob_a.ply", "sub__blob_a": d / "sub" / "blob_a.ply",
            "blob_b": d / "sub" / "blob_b.obj", "bumpy": d / "bumpy.off"}
    # a file cut short is unreadable, or reads as a mesh with holes
    bad = {"torus": {"GenusError"},
           "truncated": {"MeshReadError", "OpenBoundaryError", "ComponentsError",
                         "UnreferencedVertexError", "FaceIndexError"},
           "notes": {"MeshReadError"}}
    return d, good, bad


def by_name(rows):
    return {r["name"]: r for r in rows}


def check_good(out, good, rows):
    for name, src in good.items():
        r = rows[name]
        assert r["status"] in ("ok", "skipped"), r
        S, F = read_mesh(out / f"{name}_sphere.ply")
        V0, F0 = read_mesh(src)
        assert np.array_equal(F, F0) and S.shape == V0.shape
        assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
        assert independent_flips(S, F) == 0 == r["flipped"]
        assert r["vertices"] == len(V0) and r["faces"] == len(F0)
        report = json.loads((out / f"{name}_report.json").read_text())
        assert report["status"] == "ok" and report["input"] == str(src.resolve())
        assert report["distortion"]["conformal"]["mean"] == pytest.approx(
            r["conformal_mean"])


def check_bad(out, bad, rows):
    for name, error in bad.items():
        r = rows[name]
        assert r["status"] == "failed" and r["error"] in error, r
        assert r["message"]
        assert not (out / f"{name}_sphere.ply").exists()
        assert not (out / f"{name}_report.json").exists()
    assert "genus" in rows["torus"]["message"]
    assert "notes.ply" in rows["notes"]["message"]


def mtimes(out):
    return {p.name: p.stat().st_mtime_ns for p in out.iterdir()
            if p.name.endswith(("_sphere.ply", "_report.json"))}


def test_mixed_folder_pool_summary_and_resume(mixed, tmp_path, capsys):
    d, good, bad = mixed
    out = tmp_path / "out"
    assert main([str(d), "-o", str(out), "--workers", "2", "-q"]) == 4
    err = capsys.readouterr().err
    for name in ("torus.obj", "truncated.off", "notes.ply"):
        assert name in err
    summary = json.loads((out / "summary.json").read_text())
    rows = by_name(summary["rows"])
    assert set(rows) == set(good) | set(bad)  # readme.txt is not taken
    assert summary["counts"] == {"total": 7, "ok": 4, "failed": 3}
    check_good(out, good, rows)
    check_bad(out, bad, rows)
    # the CSV holds the same rows
    import csv

    with open(out / "summary.csv") as fh:
        csv_rows = by_name(list(csv.DictReader(fh)))
    assert set(csv_rows) == set(rows)
    assert csv_rows["torus"]["error"] == "GenusError"
    assert int(csv_rows["bumpy"]["faces"]) == rows["bumpy"]["faces"] == 2496
    assert not list(out.glob("*.part"))

    # a rerun does no work twice: finished outputs are kept untouched
    before = mtimes(out)
    rows2 = by_name(batch([d], out, workers=2))
    assert mtimes(out) == before
    assert {rows2[n]["status"] for n in good} == {"skipped"}
    assert rows2["bumpy"]["conformal_mean"] == rows["bumpy"]["conformal_mean"]
    check_bad(out, bad, rows2)  # failures are retried, and fail again

    # an input newer than its outputs is redone, the others are not
    later = time.time() + 5
    os.utime(good["blob_b"], (later, later))
    rows3 = by_name(batch([d], out, workers=1))
    after = mtimes(out)
    assert rows3["blob_b"]["status"] == "ok"
    assert rows3["bumpy"]["status"] == rows3["sub__blob_a"]["status"] == "skipped"
    assert after["blob_b_sphere.ply"] > before["blob_b_sphere.ply"]
    assert after["bumpy_sphere.ply"] == before["bumpy_sphere.ply"]

    # --force redoes them all
    assert main([str(d / "bumpy.off"), str(d / "blob_a.ply"), "-o", str(out),
                 "--force", "--workers", "2", "-q"]) == 0
    forced = mtimes(out)
    assert forced["bumpy_report.json"] > before["bumpy_report.json"]
    assert forced["blob_a_sphere.ply"]  # named by its stem when alone


def test_outputs_inside_an_input_folder_are_never_taken_as_inputs(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "one.ply", 5, subdivisions=1)
    rows = batch(d, d / "spheres", workers=1, map_format="npz")
    assert [r["status"] for r in rows] == ["ok"]
    V, F, S = read_map(d / "spheres" / "one_sphere.npz")
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    rows = batch(d, d / "spheres", workers=1, map_format="npz")
    assert [(r["name"], r["status"]) for r in rows] == [("one", "skipped")]


def test_maps_in_gifti_and_vtk_are_named_by_their_suffix(tmp_path, capsys):
    # the formats the map command writes by a suffix: the batch's maps too
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "one.ply", 3, subdivisions=1)
    rows = batch(d, tmp_path / "gii", workers=1, map_format="gifti")
    assert [(r["status"], Path(r["map"]).name) for r in rows] == [("ok", "one_sphere.gii")]
    S, F = read_mesh(tmp_path / "gii" / "one_sphere.gii")
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-6)  # float32 in GIfTI
    capsys.readouterr()
    assert main([str(d), "-o", str(tmp_path / "vtk"), "--format", "vtk", "--workers",
                 "1"]) == 0
    cap = capsys.readouterr()
    # as every command: the files it wrote on stderr (the summaries, which
    # name the maps), the counts on stdout
    summary = tmp_path / "vtk" / "summary.csv"
    assert f"wrote: {summary}" in cap.err.splitlines()
    assert "1 meshes: 1 mapped" in cap.out
    S2, F2 = read_mesh(tmp_path / "vtk" / "one_sphere.vtk")
    assert np.array_equal(F2, F) and np.allclose(S2, S, atol=1e-6)


def test_killed_worker_is_retried_once_then_recorded(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    for i, name in enumerate(("a.ply", "dies_once.ply", "dies_always.ply",
                              "b.ply", "c.ply")):
        blob(d / name, 10 + i, subdivisions=1)
    rows = by_name(batch(d, tmp_path / "out", workers=2, mapper=FAULTY_MAPPER))
    assert rows["dies_always"]["status"] == "failed"
    assert rows["dies_always"]["error"] == "WorkerDied"
    assert rows["dies_always"]["attempts"] == 2
    assert "retried" in rows["dies_always"]["message"]
    assert rows["dies_once"]["status"] == "ok" and rows["dies_once"]["attempts"] == 2
    for name in ("a", "b", "c"):  # bystanders of a death are not blamed
        assert rows[name]["status"] == "ok"
    S, F = read_mesh(tmp_path / "out" / "dies_once_sphere.ply")
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    assert not (tmp_path / "out" / "dies_always_sphere.ply").exists()


SCRIPT = Path(__file__).with_name("batch_faults.py")


def _as_from_a_terminal():
    """Start a command as a terminal does, with Ctrl-C's signal at its default.

    A shell starts background jobs with SIGINT ignored, and the batch rightly
    keeps an ignored signal ignored; so a suite run in the background (``pytest
    &``, a CI runner) would otherwise give its batches a Ctrl-C they cannot see.
    """
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _start(args, *, preexec_fn=_as_from_a_terminal, **kw):
    """The batch command with the misbehaving job (batch_faults.py), started
    in a session of its own (a terminal's Ctrl-C reaches its whole group)."""
    return subprocess.Popen([sys.executable, str(SCRIPT), *map(str, args)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, start_new_session=True,
                            preexec_fn=preexec_fn, **kw)


@contextlib.contextmanager
def ended(proc):
    """Run the block; then make sure ``proc`` and its children have ended
    (a failed test leaves no batch behind)."""
    try:
        yield proc
    finally:
        if proc.poll() is None:
            if sys.platform.startswith("linux"):
                for p in child_pids(proc.pid):
                    os.kill(p, signal.SIGKILL)
            proc.kill()
            proc.communicate()


def test_ctrl_c_keeps_finished_results_and_resumes(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    names = ["a", "b", "c"]
    for i, n in enumerate(names):
        blob(d / f"{n}.ply", 20 + i, subdivisions=1)
    blob(d / "zz_hang.ply", 30, subdivisions=1)  # sorted last: mapped last
    out = tmp_path / "out"
    # the batch command (spherical.cli.batch.main) with the job that hangs
    with ended(_start([d, "-o", out, "--workers", "1", "-q"])) as proc:
        # the event: the job has started hanging (its marker exists), so the
        # three others are done (one worker, largest first, equal sizes: the
        # order does not matter, the hanging one is the last still running)
        wait_until(lambda: (d / ".zz_hang.ply.tried").exists()
                   and all((out / f"{n}_report.json").exists() for n in names),
                   "the three meshes and the hanging one", proc=proc)
        proc.send_signal(signal.SIGINT)
        # the hanging worker is stopped, not waited for (it sleeps 600 s)
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130
    assert "interrupted" in err and "resume" in err and "Traceback" not in err
    summary = json.loads((out / "summary.json").read_text())
    status = {r["name"]: r["status"] for r in summary["rows"]}
    assert status == {"a": "ok", "b": "ok", "c": "ok", "zz_hang": "interrupted"}
    assert summary["interrupted"] is True
    assert not list(out.glob("*.part")) and not (out / LOCK_NAME).exists()
    before = mtimes(out)
    # the same batch resumed: the job hangs on its first attempt only
    rows = by_name(batch(d, out, workers=1, mapper=FAULTY_MAPPER))
    assert [rows[n]["status"] for n in names] == ["skipped"] * 3
    assert rows["zz_hang"]["status"] == "ok"
    after = mtimes(out)
    assert all(after[k] == v for k, v in before.items())
    assert "zz_hang_sphere.ply" in after


linux = pytest.mark.skipif(not sys.platform.startswith("linux"),
                           reason="reads /proc to follow the processes")


@linux
def test_kill_9_of_the_parent_ends_every_worker_and_closes_the_pipe(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "a_hang.ply", 40, subdivisions=1)
    blob(d / "b_hang.ply", 41, subdivisions=1)
    with ended(_start([d, "-o", tmp_path / "out", "--workers", "2", "-q"])) as proc:
        wait_until(lambda: (d / ".a_hang.ply.tried").exists()
                   and (d / ".b_hang.ply.tried").exists(),
                   "both workers busy", proc=proc)
        family = child_pids(proc.pid)
        workers = [p for p in family
                   if b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()]
        assert len(workers) >= 2
        proc.kill()  # SIGKILL: the parent cannot clean up anything
        proc.wait()
        # every process the batch started ends with it (workers and the
        # resource tracker), so whoever reads its output sees the end
        wait_until(lambda: not any(alive(p) for p in family),
                   "the batch's processes to end")
        assert proc.stdout.read() == ""  # end of file: no one holds the pipe


def _sig_caught(pid, sig):
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("SigCgt:"):
                return bool(int(line.split()[1], 16) >> (sig - 1) & 1)
    except OSError:
        pass
    return False


@linux
@pytest.mark.parametrize("moment", ["imports", "workers starting", "workers busy"])
def test_ctrl_c_at_any_moment_exits_130_without_a_traceback(tmp_path, moment):
    exe = Path(sys.executable).with_name("spherical")
    if not exe.exists():
        pytest.skip("the spherical console script is not installed beside python")
    d = tmp_path / "m"
    d.mkdir()
    for i in range(3):
        blob(d / f"m{i}.ply", 50 + i, subdivisions=2)
    out = tmp_path / "out"
    cmd = [str(exe), "batch", str(d), "-o", str(out), "--workers", "2", "-q"]
    if moment == "workers busy":  # the job that waits: the batch's own script
        blob(d / "w_waits.ply", 60, subdivisions=1)
        proc = _start([d, "-o", out, "--workers", "2", "-q"])
    else:
        proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                text=True, start_new_session=True,
                                preexec_fn=_as_from_a_terminal)
    with ended(proc):
        if moment == "imports":
            # the command's own code runs: its start-up handler is in place,
            # the imports of the command follow
            wait_until(lambda: _sig_caught(proc.pid, signal.SIGTERM),
                       "the command to start", proc=proc)
        elif moment == "workers starting":
            wait_until(lambda: any(
                b"spawn_main" in Path(f"/proc/{p}/cmdline").read_bytes()
                for p in child_pids(proc.pid)), "a worker process", proc=proc)
        else:
            wait_until(lambda: (d / ".w_waits.ply.waiting").exists(),
                       "a busy worker", proc=proc)
        family = child_pids(proc.pid)
        os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C in a terminal does
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 130, err
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err
    lines = err.strip().splitlines()
    assert lines and lines[-1].startswith("error: interrupted"), err
    assert all(line.startswith(("error: interrupted", "warning:")) for line in lines)
    wait_until(lambda: not any(alive(p) for p in family), "the workers to end")
    if out.exists():
        assert not list(out.glob("*.part")) and not (out / LOCK_NAME).exists()


def test_two_batches_on_one_folder_never_corrupt_it(tmp_path, capsys):
    d = tmp_path / "m"
    d.mkdir()
    for i, n in enumerate(("a", "b", "c")):
        blob(d / f"{n}.ply", 70 + i, subdivisions=1)
    blob(d / "w_waits.ply", 75, subdivisions=1)
    out = tmp_path / "out"
    with ended(_start([d, "-o", out, "--workers", "1", "-q"])) as first:
        wait_until(lambda: (d / ".w_waits.ply.waiting").exists(),
                   "the first batch in the middle of its work", proc=first)
        # the second batch, at once, on the same folder: it stops, naming the
        # first, and touches nothing
        before = {p.name: p.stat().st_mtime_ns for p in out.iterdir()}
        assert main([str(d), "-o", str(out), "--workers", "1", "--force",
                     "-q"]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and err[0].startswith("error: output folder")
        assert f"in use by another batch (process {first.pid}" in err[0]
        assert {p.name: p.stat().st_mtime_ns for p in out.iterdir()} == before
        with pytest.raises(FolderBusy, match="in use by another batch"):
            batch(d, out, workers=1)
        (d / ".w_waits.ply.release").touch()
        _, ferr = first.communicate(timeout=300)
    assert first.returncode == 0, ferr
    summary = json.loads((out / "summary.json").read_text())
    assert {r["name"]: r["status"] for r in summary["rows"]} == dict.fromkeys(
        ("a", "b", "c", "w_waits"), "ok")
    for r in summary["rows"]:  # every row's files exist and are complete
        assert json.loads(Path(r["report"]).read_text())["status"] == "ok"
        S, F = read_mesh(r["map"])
        assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    assert not list(out.glob("*.part")) and not (out / LOCK_NAME).exists()


@pytest.mark.skipif(not hasattr(signal, "SIGHUP"), reason="POSIX signals")
def test_a_batch_started_with_nohup_keeps_ignoring_sighup(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "a.ply", 85, subdivisions=1)
    blob(d / "w_waits.ply", 86, subdivisions=1)
    out = tmp_path / "out"

    def nohup():  # what `nohup spherical batch ...` does
        _as_from_a_terminal()
        signal.signal(signal.SIGHUP, signal.SIG_IGN)

    with ended(_start([d, "-o", out, "--workers", "1", "-q"],
                      preexec_fn=nohup)) as proc:
        wait_until(lambda: (d / ".w_waits.ply.waiting").exists(), "a busy worker",
                   proc=proc)
        os.killpg(proc.pid, signal.SIGHUP)  # the terminal goes away
        (d / ".w_waits.ply.release").touch()
        _, err = proc.communicate(timeout=300)
    assert proc.returncode == 0, err
    rows = json.loads((out / "summary.json").read_text())["rows"]
    assert [r["status"] for r in rows] == ["ok", "ok"]


def test_a_lock_left_by_a_dead_batch_is_taken_over(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "one.ply", 80, subdivisions=1)
    out = tmp_path / "out"
    out.mkdir()
    # what a batch killed with SIGKILL leaves: its lock file (no process holds
    # the lock any more) and a partial file of a write in flight
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True).stdout.strip()
    (out / LOCK_NAME).write_text(json.dumps({"pid": int(dead), "host": "here"}))
    part = out / f"one_sphere.ply.{dead}-0.part"
    part.write_bytes(b"ply\nhalf")
    mine = out / "notes.txt.part"  # not a batch output: never touched
    mine.write_text("mine")
    rows = batch(d, out, workers=1)
    assert [r["status"] for r in rows] == ["ok"]
    assert not part.exists() and mine.read_text() == "mine"
    assert not (out / LOCK_NAME).exists()


def test_outputs_in_the_way_fail_their_mesh_before_any_work(tmp_path, corpus, capsys):
    d = tmp_path / "m"
    d.mkdir()
    shutil.copy(corpus("good/spot.obj"), d / "spot.obj")
    shutil.copy(corpus("good/bumpy.off"), d / "bumpy.off")
    blob(d / "fine.ply", 90, subdivisions=1)
    out = tmp_path / "out"
    (out / "spot_sphere.ply").mkdir(parents=True)
    (out / "bumpy_report.json").mkdir()
    assert main([str(d), "-o", str(out), "--workers", "2", "-q"]) == 4
    rows = by_name(json.loads((out / "summary.json").read_text())["rows"])
    for name in ("spot", "bumpy"):
        assert rows[name]["status"] == "failed"
        assert rows[name]["error"] == "OutputUnwritable"
        assert "is a folder" in rows[name]["message"]
        assert rows[name]["attempts"] == 0  # not mapped at all
    assert rows["fine"]["status"] == "ok"
    assert not (out / "bumpy_sphere.ply").exists()  # no map without a report
    assert sorted(p.name for p in out.iterdir()) == [
        "bumpy_report.json", "fine_report.json", "fine_sphere.ply",
        "spot_sphere.ply", "summary.csv", "summary.json"]
    # a summary that cannot be written is refused before any work
    shutil.rmtree(out)
    (out / "summary.csv").mkdir(parents=True)
    capsys.readouterr()
    assert main([str(d), "-o", str(out), "-q"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "summary.csv is a folder" in err[0]
    assert sorted(p.name for p in out.iterdir()) == ["summary.csv"]


def test_local_dask_cluster(mixed, tmp_path, capsys):
    pytest.importorskip("distributed")
    d, good, bad = mixed
    out = tmp_path / "out"
    assert main([str(d), "-o", str(out), "--cluster", "local:2", "-q"]) == 4
    summary = json.loads((out / "summary.json").read_text())
    assert summary["cluster"] == "local:2"
    rows = by_name(summary["rows"])
    check_good(out, good, rows)
    check_bad(out, bad, rows)


def test_no_input_matched_exit_2(tmp_path, capsys):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "a.txt").write_text("x")
    out = tmp_path / "out"
    assert main([str(tmp_path / "empty"), str(tmp_path / "*.obj"),
                 str(tmp_path / "missing.ply"), "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "error: no mesh file matched" in err and "missing.ply" in err
    assert not out.exists()
    with pytest.raises(NoInputMatched, match="no mesh file matched"):
        with pytest.warns(UserWarning, match="matched no mesh"):
            batch(tmp_path / "empty", out)


def test_glob_patterns_and_folders(tmp_path):
    (tmp_path / "x" / "deep").mkdir(parents=True)
    for rel in ("x/a.ply", "x/b.OBJ", "x/deep/c.off", "x/d.txt", "y.ply"):
        (tmp_path / rel).write_text("v")
    hidden = tmp_path / "x" / ".cache"
    hidden.mkdir()
    (hidden / "h.ply").write_text("v")
    meshes, unmatched = find_meshes([str(tmp_path / "x" / "*.ply")])
    assert [m.name for m in meshes] == ["a.ply"] and unmatched == []
    meshes, _ = find_meshes([str(tmp_path / "**" / "*.off"),
                             str(tmp_path / "x" / "deep" / "c.off")])
    assert [m.name for m in meshes] == ["c.off"]  # each mesh once
    meshes, _ = find_meshes([tmp_path / "x"])
    assert sorted(m.name for m in meshes) == ["a.ply", "b.OBJ", "c.off"]
    meshes, unmatched = find_meshes([tmp_path], exclude=tmp_path / "x")
    assert [m.name for m in meshes] == ["y.ply"]
    meshes, unmatched = find_meshes([str(tmp_path / "x" / "*.stl"),
                                     tmp_path / "y.ply"])
    assert unmatched == [str(tmp_path / "x" / "*.stl")]


def test_output_names_are_unique_and_stable():
    P = Path
    paths = [P("/d/a/bumpy.off"), P("/d/b/bumpy.off"), P("/d/a/bumpy.obj"),
             P("/d/knot.obj"), P("/e/a/bumpy.off"), P("/d/a b/Knot?.ply")]
    names = output_names(paths)
    assert len({n.lower() for n in names}) == len(names)
    assert names[3] == "knot" and names[5] == "Knot_"
    assert names[1] == "b__bumpy"
    assert names[2] == "bumpy_obj"
    assert names[0] == "d__a__bumpy" and names[4] == "e__a__bumpy"
    assert all("/" not in n and "?" not in n and " " not in n for n in names)
    # a name depends on the paths it collides with, not on their order
    assert output_names(paths[::-1]) == names[::-1]
    assert output_names([P("/only/one.ply")]) == ["one"]


def test_default_workers_memory_rule(tmp_path):
    f = tmp_path / "big.ply"
    f.write_bytes(b"\0" * 2**20)  # 1 MiB file: 200 MiB + 200 MiB per worker
    per = batch_mod.WORKER_BASE_BYTES + batch_mod.WORKER_BYTES_PER_FILE_BYTE * 2**20
    assert default_workers([f] * 8, available=3 * per + 1, cpus=16) == 3
    assert default_workers([f] * 8, available=10, cpus=16) == 1
    assert default_workers([f] * 2, available=2**40, cpus=16) == 2
    assert default_workers([f] * 8, available=2**40, cpus=4) == 4
    assert 1 <= default_workers([f]) <= os.cpu_count()
    assert batch_mod._available_memory() > 0


def test_option_errors(tmp_path, monkeypatch, capsys):
    m = blob(tmp_path / "m.ply", 1, subdivisions=1)
    out = tmp_path / "out"
    with pytest.raises(ValueError, match="unknown method 'nope'"):
        batch(m, out, method="nope")
    with pytest.raises(ValueError, match="workers must be at least 1"):
        batch(m, out, workers=0)
    with pytest.raises(ValueError, match="map format 'stl'.*gifti"):
        batch(m, out, map_format="stl")
    with pytest.raises(ValueError, match="no suffix.*spherical map"):
        batch(m, out, map_format="freesurfer")
    import importlib.util

    real = importlib.util.find_spec
    with monkeypatch.context() as mp:  # nibabel not installed
        mp.setattr(importlib.util, "find_spec",
                   lambda name, *a: None if name == "nibabel" else real(name, *a))
        with pytest.raises(ImportError, match=r"spherical\[neuro\]"):
            batch(m, out, map_format="gifti")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        batch(m, tmp_path / "no" / "out")
    (tmp_path / "file.txt").write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        batch(m, tmp_path / "file.txt")
    assert main([str(m), "-o", str(out), "--workers", "0"]) == 2
    monkeypatch.setitem(sys.modules, "distributed", None)  # not installed
    with pytest.raises(ClusterUnavailable, match=r"pip install 'spherical\[cluster\]'"):
        batch(m, out, cluster="local:2")
    capsys.readouterr()
    assert main([str(m), "-o", str(out), "--cluster", "local"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "pip install 'spherical[cluster]'" in err[0]


def test_cluster_specs():
    assert batch_mod._parse_cluster("local") == ("local", None)
    assert batch_mod._parse_cluster("local:3") == ("local", 3)
    assert batch_mod._parse_cluster("tcp://10.0.0.1:8786") == (
        "address", "tcp://10.0.0.1:8786")
    with pytest.raises(ValueError, match="worker count"):
        batch_mod._parse_cluster("local:0")
    with pytest.raises(ValueError, match="neither local"):
        batch_mod._parse_cluster("mycluster")


def test_spherical_command_has_batch(tmp_path):
    from spherical import cli

    parser = cli.build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices")
               and isinstance(a.choices, dict))
    if "batch" not in sub.choices:
        pytest.skip("spherical.cli does not register the batch command yet")
    m = blob(tmp_path / "m.ply", 1, subdivisions=1)
    assert cli.main(["batch", str(m), "-o", str(tmp_path / "o"), "-q",
                     "--workers", "1"]) == 0
    assert (tmp_path / "o" / "m_sphere.ply").exists()


def test_mapper_is_checked_before_any_work(tmp_path, capsys):
    m = blob(tmp_path / "m.ply", 1, subdivisions=1)
    out = tmp_path / "out"
    for bad, word in (("no_colon", "module:function"),
                      ("no_such_module_xyz:f", "cannot import"),
                      ("spherical.cli.batch:no_such_job", "has no no_such_job"),
                      ("spherical.cli.batch:DEFAULT_MAPPER", "not a function")):
        with pytest.raises(ValueError, match=word):
            batch(m, out, mapper=bad)
    assert not out.exists()
    assert main([str(m), "-o", str(out)], mapper="no_colon") == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: mapper")


def test_outputs_of_another_mapper_are_redone(tmp_path):
    d = tmp_path / "m"
    d.mkdir()
    blob(d / "one.ply", 6, subdivisions=1)
    out = tmp_path / "out"
    first = batch(d, out, workers=1)
    assert [r["status"] for r in first] == ["ok"]
    report = json.loads((out / "one_report.json").read_text())
    assert "mapper" not in report  # the default job's report is as it was
    rows = batch(d, out, workers=1, mapper=FAULTY_MAPPER)
    assert [r["status"] for r in rows] == ["ok"]  # not taken as up to date
    report = json.loads((out / "one_report.json").read_text())
    assert report["mapper"] == FAULTY_MAPPER
    assert report["flipped"] == first[0]["flipped"] == 0
    rows = batch(d, out, workers=1, mapper=FAULTY_MAPPER)
    assert [r["status"] for r in rows] == ["skipped"]


def test_clean_and_refine_reach_the_job_and_decide_what_is_up_to_date(tmp_path, capsys):
    d = tmp_path / "m"
    d.mkdir()
    V, F = read_mesh(blob(tmp_path / "b.ply", 7, subdivisions=2))
    stray = np.random.default_rng(0).normal(size=(9, 3)) * 3  # in no face
    write_mesh(d / "stray.ply", np.vstack([V, stray]), F)
    out = tmp_path / "out"
    rows = batch(d, out, workers=1)
    assert rows[0]["status"] == "failed" and "clean" in rows[0]["message"]
    rows = batch(d, out, workers=1, clean=True)
    assert rows[0]["status"] == "ok" and rows[0]["flipped"] == 0
    report = json.loads((out / "stray_report.json").read_text())
    assert report["job_options"] == {"clean": True}
    assert report["options"]["clean"]["dropped"] == 9
    S, F2 = read_mesh(out / "stray_sphere.ply")  # the sphere as positions
    assert len(S) == len(V) and independent_flips(S, F2) == 0
    assert [r["status"] for r in batch(d, out, workers=1, clean=True)] == ["skipped"]
    # other options: not up to date
    rows = batch(d, out, workers=1, clean=True, refine="area")
    assert rows[0]["status"] == "ok"
    report = json.loads((out / "stray_report.json").read_text())
    assert report["job_options"] == {"clean": True, "refine": "area"}
    assert report["refine"]["method"] == "area"
    assert main([str(d), "-o", str(out), "--clean", "--refine", "area", "-q"]) == 0
    summary = json.loads((out / "summary.json").read_text())
    assert [r["status"] for r in summary["rows"]] == ["skipped"]
    # a custom job that takes neither option: refused before any work
    with pytest.raises(ValueError, match="takes no keyword argument clean"):
        batch(d, tmp_path / "out2", mapper=FAULTY_MAPPER, clean=True)
    assert not (tmp_path / "out2").exists()
    with pytest.raises(ValueError, match="unknown refinement"):
        batch(d, tmp_path / "out2", refine="smooth")
    capsys.readouterr()
    assert main([str(d), "-o", str(tmp_path / "out2"), "--clean"],
                mapper=FAULTY_MAPPER) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: mapper")
