"""The reproducers of issue 19 ("Nothing lost, nothing left behind, nothing
orphaned"), each pinned: what every one gives now.

Every input or option error is exit status 2 with exactly one line
``error: ...`` on stderr and leaves no file that was not there before; every
valid input maps.  The batch reproducers are in ``test_batch.py``, the
unvalidated public functions in ``test_entry_points.py``, the tiny meshes of
every method in ``test_small_meshes.py``.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

from spherical import errors, validate_mesh
from spherical.cli import main
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh, write_mesh

TET = ("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
       "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n")
HUGE = "99999999999999999999"


def listing(folder):
    """Every path under ``folder``, relative, as a set."""
    return {str(p.relative_to(folder)) for p in Path(folder).rglob("*")}


def one_error(capsys):
    """The single stderr line of the last command, which must be one error."""
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: "), err
    return err[0]


def run(args, capsys, *, code=2, cwd=None):
    """Run ``spherical ARGS`` in-process; its status must be ``code``; with 2,
    its stderr must be one ``error:`` line and no file may have appeared."""
    folder = Path(cwd or os.getcwd())
    before = listing(folder)
    status = main([str(a) for a in args])
    assert status == code
    if code != 2:
        return capsys.readouterr()
    line = one_error(capsys)
    assert listing(folder) == before, "a failed command left files behind"
    return line


@pytest.fixture
def spot(tmp_path, corpus, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return corpus("good/spot.obj")


# --- 1. outputs left behind or overwritten when a write fails -------------------


def test_a_folder_named_as_the_report_leaves_no_map(spot, tmp_path, capsys):
    (tmp_path / "r.json").mkdir()
    line = run(["map", spot, "-o", "out.ply", "--report", "r.json", "-q"], capsys)
    assert "--report r.json is a folder" in line


def test_a_report_that_fails_to_write_takes_the_map_with_it(spot, tmp_path, capsys,
                                                            monkeypatch):
    # a read-only report folder (root may write anywhere: the failure is
    # simulated where the report is written, after the map)
    import spherical.cli.map as map_cmd

    def denied(path, data, **kw):
        raise PermissionError(13, "Permission denied", str(path))

    monkeypatch.setattr(map_cmd, "write_json", denied)
    line = run(["map", spot, "-o", "out.ply", "--report", "r.json", "-q"], capsys)
    assert line == "error: cannot write r.json: Permission denied"
    if os.geteuid() != 0:  # and, for real, a folder this user cannot write
        monkeypatch.undo()
        ro = tmp_path / "ro"
        ro.mkdir()
        ro.chmod(0o555)
        line = run(["map", spot, "-o", "out.ply", "--report", ro / "r.json", "-q"],
                   capsys)
        assert "is not writable" in line


def test_a_folder_named_as_the_output_leaves_nothing(spot, tmp_path, capsys):
    (tmp_path / "out.ply").mkdir()
    line = run(["map", spot, "-o", "out.ply", "-q"], capsys)
    assert line == "error: output out.ply is a folder; name a file"


@pytest.mark.skipif(not hasattr(os, "fork"), reason="needs setrlimit")
@pytest.mark.parametrize("suffix", [".ply", ".npz"])
def test_a_full_disk_names_the_file_and_leaves_nothing(tmp_path, corpus, suffix):
    import resource

    def limit():  # what `ulimit -f 20` does: writes past 20 KB fail
        resource.setrlimit(resource.RLIMIT_FSIZE, (20 * 1024, 20 * 1024))

    out = tmp_path / f"o{suffix}"
    proc = subprocess.run(
        [sys.executable, "-c", "import sys; from spherical.cli import main; "
         "sys.exit(main())", "map", str(corpus("good/bunny_closed.obj")), "-o",
         str(out), "-q"], capture_output=True, text=True, preexec_fn=limit,
        cwd=tmp_path)
    assert proc.returncode == 2, proc.stderr
    err = proc.stderr.strip().splitlines()
    assert err == [f"error: cannot write {out}: File too large (the file size "
                   "limit (ulimit -f) is reached)"]
    assert listing(tmp_path) == set()


def test_an_output_named_twice_is_refused_before_any_work(spot, tmp_path, capsys):
    # the report must be JSON: x.ply used to get the report over the map
    line = run(["map", spot, "-o", "x.ply", "--report", "x.ply", "-q"], capsys)
    assert line == "error: --report x.ply must end in .json"
    (tmp_path / "x.json").symlink_to(tmp_path / "x.ply")  # one file, two names
    line = run(["map", spot, "-o", "x.ply", "--report", "x.json", "-q"], capsys)
    assert "are the same file" in line
    line = run(["remesh", spot, "--grid", "icosphere:1", "-o", "r.ply",
                "--picture", "r.ply", "-q"], capsys)
    assert "--picture r.ply must end in .png" in line


def test_a_picture_that_is_not_a_picture_is_refused_before_any_work(spot, capsys):
    line = run(["map", spot, "-o", "o.ply", "--picture", "p.txt", "-q"], capsys)
    assert line.startswith("error: --picture p.txt must end in .png, .jpg")
    line = run(["uv", spot, "-o", "o.obj", "--picture", "p.txt", "-q"], capsys)
    assert line.startswith("error: --picture p.txt must end in")


def test_a_failure_while_drawing_takes_every_output_with_it(spot, tmp_path, capsys,
                                                           monkeypatch):
    def broken(*a, **kw):
        raise RuntimeError("the renderer failed")

    monkeypatch.setattr("spherical.maps.picture.render_map", broken)
    before = listing(tmp_path)
    assert main(["map", str(spot), "-o", "o.ply", "--report", "r.json",
                 "--picture", "p.png", "-q"]) == 1
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0] == "error: internal failure: RuntimeError: the renderer failed"
    assert "please report" in err[1]
    assert listing(tmp_path) == before


def test_sigterm_while_writing_leaves_nothing_and_exits_130(spot, tmp_path, capsys,
                                                           monkeypatch):
    def terminated(*a, **kw):  # the map is written (pending), then SIGTERM
        os.kill(os.getpid(), signal.SIGTERM)

    monkeypatch.setattr("spherical.maps.picture.render_map", terminated)
    before = listing(tmp_path)
    assert main(["map", str(spot), "-o", "o.ply", "--picture", "p.png", "-q"]) == 130
    assert capsys.readouterr().err.strip() == "error: interrupted"
    assert listing(tmp_path) == before
    assert signal.getsignal(signal.SIGTERM) is signal.SIG_DFL  # restored


def test_an_existing_output_stays_whole_when_the_command_fails(spot, tmp_path, capsys,
                                                              monkeypatch):
    V, F = icosphere(1)
    write_mesh(tmp_path / "o.ply", V, F)
    old = (tmp_path / "o.ply").read_bytes()
    monkeypatch.setattr("spherical.cli.map.write_json", lambda *a, **k: 1 / 0)
    assert main(["map", str(spot), "-o", "o.ply", "--report", "r.json", "-q"]) == 1
    assert (tmp_path / "o.ply").read_bytes() == old
    assert listing(tmp_path) == {"o.ply"}


def test_special_files_are_never_outputs(spot, tmp_path, capsys):
    line = run(["map", spot, "-o", "/dev/null", "-q"], capsys)
    assert "must end in" in line
    if hasattr(os, "mkfifo"):
        os.mkfifo(tmp_path / "pipe.ply")
        line = run(["sphere", "-o", "pipe.ply"], capsys)
        assert "is not a regular file" in line


def test_a_closed_pipe_ends_the_command_quietly(corpus):
    proc = subprocess.Popen(
        [sys.executable, "-c", "import sys; from spherical.cli import main; "
         "sys.exit(main())", "info", str(corpus("good/spot.obj")), "--json"],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    proc.stdout.close()  # what `| head -0` does
    err = proc.stderr.read().decode()
    assert proc.wait() == 141
    assert err == ""


# --- 2. input errors with exit 1 instead of 2 -----------------------------------


def test_a_huge_face_index_is_an_input_error_in_every_subcommand(tmp_path, capsys,
                                                                 monkeypatch):
    monkeypatch.chdir(tmp_path)
    bad = tmp_path / "big.obj"
    bad.write_text(TET.replace("f 2 3 4", f"f 2 3 {HUGE}"))
    word = f"refers to vertex {HUGE}, past the vertex list"
    for args in (["info", bad], ["map", bad, "-q"], ["uv", bad, "-o", "u.obj", "-q"],
                 ["remesh", bad, "--grid", "icosphere:1", "-o", "r.ply", "-q"],
                 ["correspond", bad, bad, "-o", "c.npz", "-q"],
                 ["morph", bad, bad, "-o", "frames", "-q"]):
        assert word in run(args, capsys)
    from spherical.cli.batch import batch

    rows = batch([bad], tmp_path / "out", workers=1)
    assert rows[0]["error"] == "MeshReadError" and word in rows[0]["message"]


def test_a_huge_landmark_is_an_input_error(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tet.obj").write_text(TET)
    (tmp_path / "la.txt").write_text(f"{HUGE}\n")
    (tmp_path / "lb.txt").write_text("0\n")
    line = run(["correspond", "tet.obj", "tet.obj", "--landmarks", "la.txt", "lb.txt",
                "-o", "c.npz", "-q"], capsys)
    assert "past any vertex list" in line


@pytest.mark.parametrize("args, word", [
    (["sphere", "--subdivisions", "-1", "-o", "s.ply"], "needs 0 to 10, got -1"),
    (["sphere", "--subdivisions", "11", "-o", "s.ply"], "needs 0 to 10, got 11"),
    (["sphere", "--kind", "uv", "--rows", "1", "-o", "s.ply"], "at least 2, got 1"),
    (["remesh", "MESH", "--grid", "icosphere:99", "-o", "r.ply"], "level must be 0 to 10"),
    (["remesh", "MESH", "--grid", "uv:0x0", "-o", "r.ply"], "at least 2 rows"),
    (["remesh", "MESH", "--delaunay", "-5", "-o", "r.ply"], "got -5"),
    (["remesh", "MESH", "--delaunay", "x", "-o", "r.ply"], "'x' is not a whole number"),
    (["remesh", "MESH", "--delaunay", "8", "--seed", "-1", "-o", "r.ply"], "got -1"),
    (["morph", "MESH", "MESH", "--common", "-2", "-o", "m"], "got -2"),
    (["batch", "MESH", "-o", "b", "--workers", "0"], "needs at least 1"),
])
def test_bad_options_are_one_error_line_and_exit_2(tmp_path, capsys, monkeypatch, args,
                                                  word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tet.obj").write_text(TET)
    line = run([("tet.obj" if a == "MESH" else a) for a in args], capsys)
    assert word in line


# --- 3. readers more lenient or stricter than the formats ----------------------


def _ply(n_faces_declared, faces):
    return ("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\n"
            "property float y\nproperty float z\n"
            f"element face {n_faces_declared}\n"
            "property list uchar int vertex_indices\nend_header\n"
            "0 0 0\n1 0 0\n0 1 0\n0 0 1\n" + "".join(f"3 {f}\n" for f in faces))


PLY_FACES = ["0 2 1", "0 1 3", "0 3 2", "1 2 3"]


@pytest.mark.parametrize("name, text, word", [
    ("lie.ply", _ply(10**12, PLY_FACES),
     "declares 1000000000000 face elements, the file holds 4"),
    ("more.ply", _ply(3, PLY_FACES), "4 values follow the last element"),
    ("frac.ply", _ply(4, PLY_FACES[:3] + ["1.5 2 3"]),
     "vertex index '1.5' is not an integer"),
    ("lie.off", "OFF\n4 10000000000 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n"
     + "".join(f"3 {f}\n" for f in PLY_FACES), "declares 4 vertices and 10000000000"),
    ("zero.obj", TET.replace("f 2 3 4", "f 2 3 0"), "OBJ indices start at 1"),
])
def test_readers_refuse_what_the_format_does_not_allow(tmp_path, capsys, monkeypatch,
                                                      name, text, word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_text(text)
    for cmd in ("info", "map"):
        assert word in run([cmd, name, "-q"] if cmd == "map" else [cmd, name], capsys)


def test_readers_take_what_the_format_allows(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tabbed = ("v\t0 0 0\n  v  1\t0  0\r\nv 0 1 0\nv 0 0 \\\n 1\n"
              "f\t1 3 2\nf 1/1 2/2 4//3\nf -4 -1 -2 # a comment\nf 2 3 4\n")
    (tmp_path / "tab.obj").write_text(tabbed)
    run(["map", "tab.obj", "-o", "t.ply", "-q"], capsys, code=0)
    S, F = read_mesh("t.ply")
    assert F.tolist() == [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]]
    (tmp_path / "a.off").write_text("OFF 4 4 0\n# comment\n0 0 0\n1 0 0\n0 1 0\n"
                                    "0 0 1\n" + "".join(f"3 {f} 255 0 0\n"
                                                        for f in PLY_FACES))
    assert read_mesh("a.off")[1].tolist() == [[int(x) for x in f.split()]
                                              for f in PLY_FACES]


# --- 4. wrong diagnoses ---------------------------------------------------------


@pytest.mark.parametrize("scale", [1e155, 1e200, 1e300])
def test_huge_coordinates_are_refused_with_the_reason_before_any_overflow(
        tmp_path, capsys, monkeypatch, scale):
    monkeypatch.chdir(tmp_path)
    V, F = icosphere(1)
    write_mesh("huge.ply", V * scale, F)
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no overflow warning on the way
        line = run(["map", "huge.ply", "-q"], capsys)
    assert "coordinates too large for float64 geometry" in line
    assert "scale the mesh down" in line and "zero area" not in line
    with pytest.raises(errors.CoordinateRangeError):
        validate_mesh(V * scale, F)


def test_out_of_memory_in_pardiso_is_said_with_the_mesh_size(tmp_path, capsys,
                                                             monkeypatch):
    pardiso = pytest.importorskip("pypardiso.pardiso_wrapper")
    import scipy.sparse as sp

    from spherical.mesh.sparse import spd_solver

    if spd_solver(sp.eye(2, format="csr"), backend="pardiso").backend != "pardiso":
        pytest.skip("pypardiso (the fast extra) not installed")

    def short_of_memory(self, A):
        self.iparm[14], self.iparm[15], self.iparm[16] = 0, 1000, 5_000_000
        raise pardiso.PyPardisoError(-2)

    monkeypatch.setattr(pardiso.PyPardisoSolver, "factorize", short_of_memory)
    monkeypatch.chdir(tmp_path)
    V, F = icosphere(5)  # 10,242 vertices: PARDISO solves the Tutte map
    V = V * [3.0, 1.0, 1.0]
    V[:, 1] += 0.5 * V[:, 0] ** 2  # a banana: not star-shaped
    write_mesh("banana.ply", V, F)
    line = run(["map", "banana.ply", "-q"], capsys)
    assert line.startswith("error: out of memory: mapping banana.ply (10,242 "
                           "vertices, 20,480 faces): ")
    assert "PARDISO could not allocate" in line and "needs about 4.8 GB" in line
    assert "not positive definite" not in line


def test_out_of_memory_elsewhere_is_said_as_such(spot, capsys, monkeypatch):
    def no_memory(*a, **kw):
        raise MemoryError("Unable to allocate 3.2 GiB for an array")

    monkeypatch.setattr("spherical.maps.parameterize.parameterize", no_memory)
    line = run(["map", spot, "-q"], capsys)
    assert line.startswith("error: out of memory: mapping spot.obj (2,930 vertices, "
                           "5,856 faces): Unable to allocate 3.2 GiB")


def test_a_flat_closed_mesh_is_mapped_and_said_to_be_flat(tmp_path, capsys,
                                                          monkeypatch):
    monkeypatch.chdir(tmp_path)
    t = np.linspace(0.0, 2.0 * np.pi, 6, endpoint=False)
    V = np.vstack([np.c_[np.cos(t), np.sin(t), 0 * t], [0, 0, 0], [0, 0, 0]])
    F = np.array([f for i in range(6) for f in
                  ([6, i, (i + 1) % 6], [7, (i + 1) % 6, i])])
    write_mesh("flat.ply", V, F)
    out = run(["map", "flat.ply", "-o", "s.ply", "--report", "r.json"], capsys,
              code=0)
    assert "encloses no volume" in out.err and "negative signed volume" not in out.err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["orientation"] == "outward" and report["flipped"] == 0
    assert main(["info", "flat.ply"]) == 0
    assert "orientation:   flat" in capsys.readouterr().out


@pytest.mark.parametrize("name, data, word", [
    ("rnd.gltf", bytes(range(256)) * 4, "not a glTF file"),
    ("rnd.glb", bytes(range(256)) * 4, "not a GLB file"),
    ("rnd.stl", bytes(range(256)) * 4, "not a complete STL file"),
    ("rnd.ply", b"ply\nformat ascii 1.0\nelement vertex 2\n", "no end_header"),
    ("bad.off", b"OFF\n3 1 0\n0 0\n", "declares 3 vertices and 1 faces, the file "
     "holds 1 vertex and 0 face lines"),
    ("bad2.off", b"OFF\n3 1 0\n0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "expected 3"),
])
def test_read_errors_say_what_is_wrong_in_the_file(tmp_path, capsys, monkeypatch, name,
                                                   data, word):
    monkeypatch.chdir(tmp_path)
    (tmp_path / name).write_bytes(data)
    line = run(["info", name], capsys)
    assert word in line
    for loader_text in ("setting an array element", "list index out of range",
                        "FileNotFoundError: model"):
        assert loader_text not in line


def test_a_folder_is_not_said_to_be_missing(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "meshes.obj").mkdir()
    (tmp_path / "tet.obj").write_text(TET)
    for args in (["correspond", "meshes.obj", "tet.obj", "-o", "c.npz"],
                 ["morph", "tet.obj", "meshes.obj", "-o", "m"],
                 ["map", "meshes.obj"], ["info", "meshes.obj"]):
        assert "is a folder" in run(args, capsys)


# --- 5. hemispheres on tiny meshes ---------------------------------------------


def test_hemispheres_on_the_tetrahedron_falls_back_and_says_so(tmp_path, capsys,
                                                               monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tet.obj").write_text(TET)
    out = run(["map", "tet.obj", "--method", "hemispheres", "-o", "t.ply", "-q",
               "--report", "r.json"], capsys, code=0)
    assert "fell back to the coarse-to-fine progressive map" in out.err
    report = json.loads((tmp_path / "r.json").read_text())
    assert report["method"] == "progressive" and report["flipped"] == 0
    assert report["requested_method"] == "hemispheres"
