"""The command as a layer of its own: shared parts, atomic outputs, light start.

What every subcommand shares (:mod:`spherical.cli.common`), the one atomic
write of the project (:func:`spherical.mesh.io.atomic_output`), the picture
helper :func:`spherical.mesh.convert.to_polydata`, and the import rules: no
library module imports the command, building the parser imports no numerical
module, ``import cutting`` / ``import remesh`` load nothing until a name is
used.
"""

import ast
import errno
import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import spherical.mesh.io as io_mod
from spherical.cli import common
from spherical.cli.common import (
    CommandError,
    check_folder,
    check_output,
    default_output,
    write_json,
)
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import atomic_output, read_mesh, write_mesh

ROOT = Path(__file__).resolve().parent.parent


# --- output checks ----------------------------------------------------------------


def test_check_output_refuses_the_input_a_missing_folder_and_a_bad_suffix(tmp_path):
    src = tmp_path / "in.ply"
    src.write_text("x")
    with pytest.raises(CommandError, match="is the input file"):
        check_output(src, [None, src])
    link = tmp_path / "same.ply"
    link.symlink_to(src)  # another name of the same file is refused too
    with pytest.raises(CommandError, match=f"output {link} is the input"):
        check_output(link, [src])
    with pytest.raises(CommandError, match="folder .*nope does not exist"):
        check_output(tmp_path / "nope" / "o.ply", [src])
    with pytest.raises(CommandError, match=r"must end in \.ply, \.obj or \.npz"):
        check_output(tmp_path / "o.stl", [src], suffixes=(".ply", ".obj", ".npz"))
    with pytest.raises(CommandError, match=r"^--gif .*m\.mp4 must end in \.gif$"):
        check_output(tmp_path / "m.mp4", suffixes=(".gif",), name="--gif")
    out = check_output(str(tmp_path / "O.PLY"), [src], suffixes=(".ply",))
    assert out == tmp_path / "O.PLY" and isinstance(out, Path)
    assert not out.exists()  # a check writes nothing


def test_check_folder(tmp_path):
    (tmp_path / "file").write_text("x")
    with pytest.raises(NotADirectoryError, match="is a file"):
        check_folder(tmp_path / "file")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        check_folder(tmp_path / "no" / "out", create=True)
    assert check_folder(tmp_path / "out") == tmp_path / "out"
    assert not (tmp_path / "out").exists()
    assert check_folder(tmp_path / "out", create=True).is_dir()
    assert check_folder(tmp_path / "out", create=True).is_dir()  # exists: fine


def test_default_output_is_relative_and_an_existing_one_is_an_error(tmp_path,
                                                                     monkeypatch):
    monkeypatch.chdir(tmp_path)
    first = default_output("meshes/blob.off", "_sphere.ply")
    assert first == Path("blob_sphere.ply")  # as the user would type it
    first.write_text("x")
    with pytest.raises(CommandError, match="blob_sphere.ply exists.*--force"):
        default_output("blob.off", "_sphere.ply")
    assert default_output("blob.off", "_sphere.ply", force=True) == first
    assert default_output("b.obj", ".json", folder=tmp_path / "x") == (
        tmp_path / "x" / "b.json")


def test_write_json_is_atomic_and_converts_numpy(tmp_path):
    p = tmp_path / "r.json"
    write_json(p, {"n": np.int64(3), "a": np.arange(3), "x": np.float64(0.5),
                   "t": (1, 2)})
    assert json.loads(p.read_text()) == {"n": 3, "a": [0, 1, 2], "x": 0.5,
                                         "t": [1, 2]}
    assert p.read_text().endswith("}\n")
    before = p.read_text()
    with pytest.raises(TypeError):
        write_json(p, {"bad": object()})
    assert p.read_text() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["r.json"]


def test_exit_codes_are_defined_once():
    from spherical.cli import batch

    assert (common.EXIT_OK, common.EXIT_INTERNAL, common.EXIT_INPUT,
            common.EXIT_NOT_BIJECTIVE, common.EXIT_SOME_FAILED,
            common.EXIT_INTERRUPTED) == (0, 1, 2, 3, 4, 130)
    for name in ("EXIT_OK", "EXIT_INPUT", "EXIT_SOME_FAILED", "EXIT_INTERRUPTED"):
        assert getattr(batch, name) is getattr(common, name)
    for path in (ROOT / "spherical" / "cli").glob("*.py"):
        if path.name == "common.py":
            continue
        tree = ast.parse(path.read_text())
        assigned = {t.id for node in ast.walk(tree) if isinstance(node, ast.Assign)
                    for t in node.targets if isinstance(t, ast.Name)}
        assert not {n for n in assigned if n.startswith("EXIT_")}, path


# --- the one atomic write -----------------------------------------------------------


def test_atomic_output_renames_when_complete(tmp_path):
    p = tmp_path / "a.txt"
    p.write_text("old")
    with atomic_output(p) as tmp:
        assert tmp.parent == tmp_path and tmp != p
        tmp.write_text("new")
        assert p.read_text() == "old"  # the old file is whole until the end
    assert p.read_text() == "new"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.txt"]


@pytest.mark.parametrize("exc", [ValueError("bad data"), KeyboardInterrupt()])
def test_atomic_output_removes_the_temporary_file_on_failure(tmp_path, exc):
    p = tmp_path / "a.txt"
    p.write_text("old")
    with pytest.raises(type(exc)):
        with atomic_output(p) as tmp:
            tmp.write_text("half")
            raise exc
    assert p.read_text() == "old"
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.txt"]
    with pytest.raises(type(exc)):
        with atomic_output(tmp_path / "b.txt"):
            raise exc  # nothing written yet: nothing to remove
    assert sorted(x.name for x in tmp_path.iterdir()) == ["a.txt"]


def test_atomic_output_names_the_file_in_os_errors(tmp_path):
    p = tmp_path / "a.bin"
    with pytest.raises(OSError) as info:
        with atomic_output(p) as tmp:
            tmp.write_bytes(b"x")
            raise OSError(errno.ENOSPC, "No space left on device", str(tmp))
    assert info.value.errno == errno.ENOSPC and info.value.filename == str(p)
    assert str(p) in str(info.value) and ".part" not in str(info.value)
    assert not list(tmp_path.iterdir())
    with pytest.raises(PermissionError, match="cannot write .*a.bin: denied"):
        with atomic_output(p):
            raise PermissionError("denied")


def test_write_mesh_interrupted_leaves_nothing(tmp_path, monkeypatch):
    V, F = icosphere(1)
    p = tmp_path / "m.ply"
    write_mesh(p, V, F)
    before = p.read_bytes()

    def half_then_interrupt(path, V, F):
        Path(path).write_bytes(b"ply\n")
        raise KeyboardInterrupt

    monkeypatch.setattr(io_mod, "_write_ply", half_then_interrupt)
    with pytest.raises(KeyboardInterrupt):
        write_mesh(p, 2 * V, F)
    assert p.read_bytes() == before
    assert sorted(x.name for x in tmp_path.iterdir()) == ["m.ply"]
    V2, F2 = read_mesh(p)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_no_hand_written_part_files_left():
    # every output goes through atomic_output: no other module builds a
    # ".part" name or renames one into place
    for pkg in ("spherical", "cutting", "remesh"):
        for path in (ROOT / pkg).rglob("*.py"):
            if path == ROOT / "spherical" / "mesh" / "io.py":
                continue
            text = path.read_text()
            assert '".part"' not in text and "os.replace(" not in text, path


# --- pictures -------------------------------------------------------------------------


def test_to_polydata_keeps_the_mesh_and_the_callers_arrays():
    pytest.importorskip("pyvista")
    from spherical.mesh.convert import to_polydata

    V, F = icosphere(1)
    V0, F0 = V.copy(), F.copy()
    mesh = to_polydata(V, F.astype(np.int32))
    assert mesh.n_points == len(V) and mesh.n_cells == len(F)
    assert np.array_equal(np.asarray(mesh.points), V)
    assert np.array_equal(np.asarray(mesh.faces).reshape(-1, 4)[:, 1:], F)
    mesh.points[0] = 5.0
    assert np.array_equal(V, V0) and np.array_equal(F, F0)


# --- layers and a light start -------------------------------------------------------


def _imports(path):
    """(module, names) of every import in a file, relative ones resolved."""
    package = ".".join(path.relative_to(ROOT).with_suffix("").parts[:-1])
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            out += [(a.name, []) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                parts = package.split(".")
                parts = parts[: len(parts) - node.level + 1]
                base = ".".join(parts + ([node.module] if node.module else []))
            out.append((base, [a.name for a in node.names]))
    return out


def test_library_modules_never_import_the_command():
    for floor in ("mesh", "sphere", "maps", "pairs"):
        for path in (ROOT / "spherical" / floor).rglob("*.py"):
            for module, names in _imports(path):
                assert not module.startswith("spherical.cli"), (path, module)
                if module == "spherical":
                    assert "cli" not in names, path


def test_plugins_use_only_public_names_of_the_command():
    for path in (ROOT / "cutting" / "cli.py", ROOT / "remesh" / "cli.py"):
        for module, names in _imports(path):
            if module.startswith("spherical"):
                assert not any(n.startswith("_") for n in names), (path, names)
                assert not any(p.startswith("_") for p in module.split(".")), path


def _fresh(code):
    """stdout of ``code`` run by a new interpreter."""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True,
                          text=True, cwd=ROOT)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout


HEAVY = ("numpy", "scipy", "trimesh", "pyvista", "igl", "manifold3d", "PIL", "tqdm",
         "distributed", "spherical.maps.parameterize", "spherical.mesh.validate",
         "cutting.cut", "remesh.grid_remesh")


def test_building_the_parser_imports_no_numerical_module():
    out = _fresh(
        "import sys\n"
        "from spherical.cli import build_parser\n"
        "sub = build_parser()._subparsers._group_actions[0].choices\n"
        f"heavy = {HEAVY!r}\n"
        "print(sorted(sub))\n"
        "print(sorted(m for m in sys.modules if any(m == h or m.startswith(h + '.')"
        " for h in heavy)))\n")
    commands, loaded = out.splitlines()
    for name in ("info", "map", "sphere", "batch", "correspond", "morph", "uv",
                 "remesh"):
        assert repr(name) in commands
    assert loaded == "[]"


def test_cutting_and_remesh_load_names_on_first_use():
    out = _fresh(
        "import sys, cutting, remesh\n"
        "print(sorted(m for m in sys.modules if m.startswith(('cutting.', "
        "'remesh.'))))\n"
        # a submodule imported first must not hide the function of its name
        "import cutting.disk_atlas, remesh.grid_remesh\n"
        "from cutting import cut, disk_atlas, Cut\n"
        "from remesh import pull_back, grid_remesh, Remesh\n"
        "print(all(callable(f) and not isinstance(f, type(sys)) for f in "
        "(cut, disk_atlas, pull_back, grid_remesh)))\n"
        "print(sorted(set(cutting.__all__) - set(dir(cutting))), "
        "sorted(set(remesh.__all__) - set(dir(remesh))))\n")
    loaded, functions, missing = out.splitlines()
    assert loaded == "[]"
    assert functions == "True"
    assert missing == "[] []"


def test_every_exported_name_of_cutting_and_remesh_resolves():
    import cutting
    import remesh

    for pkg in (cutting, remesh):
        for name in pkg.__all__:
            value = getattr(pkg, name)
            assert not isinstance(value, type(sys)), (pkg.__name__, name)


def test_sphere_command_bases_are_the_icosphere_bases():
    from spherical.cli.sphere import BASES
    from spherical.mesh.icosphere import BASES as ICOSPHERE_BASES

    assert set(BASES) == set(ICOSPHERE_BASES)


def test_remesh_command_samplings_are_the_sampler_s():
    from remesh.cli import SAMPLINGS
    from remesh.sample_sphere import SAMPLINGS as SAMPLER

    assert SAMPLINGS == SAMPLER


@pytest.mark.parametrize("module", ["spherical.mesh.io", "spherical.mesh.validate",
                                    "spherical.cli.common",
                                    "spherical.cli.folder_lock"])
def test_the_examples_of_the_write_path_run(module):
    import doctest
    import importlib

    result = doctest.testmod(importlib.import_module(module),
                             optionflags=doctest.ELLIPSIS)
    assert result.attempted and not result.failed


def test_a_transaction_commits_in_order_and_rolls_back_on_failure(tmp_path):
    from spherical.mesh.io import output_transaction, remove_pending, temporary_name

    a, b = tmp_path / "a.txt", tmp_path / "b.txt"
    b.write_text("old")
    with output_transaction():
        with atomic_output(a) as tmp:
            tmp.write_text("A")
        with output_transaction():  # nested: commits into the outer one
            with atomic_output(b) as tmp:
                tmp.write_text("B")
        assert not a.exists() and b.read_text() == "old"  # nothing renamed yet
        assert len(list(tmp_path.glob("*.part"))) == 2
    assert a.read_text() == "A" and b.read_text() == "B"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
    with pytest.raises(KeyboardInterrupt):
        with output_transaction():
            with atomic_output(tmp_path / "c.txt") as tmp:
                tmp.write_text("C")
            raise KeyboardInterrupt
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt"]
    # a rename that fails at the end takes the transaction's new files with it
    (tmp_path / "d.txt").mkdir()
    with pytest.raises(OSError) as info:
        with output_transaction():
            with atomic_output(tmp_path / "new.txt") as tmp:
                tmp.write_text("N")
            with atomic_output(tmp_path / "d.txt") as tmp:
                tmp.write_text("D")
    assert info.value.filename == str(tmp_path / "d.txt")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.txt", "b.txt", "d.txt"]
    # what a signal handler removes: the temporaries being written
    with atomic_output(tmp_path / "e.txt") as tmp:
        tmp.write_text("E")
        assert remove_pending() == 1 and not tmp.exists()
        tmp.write_text("E again")
    assert (tmp_path / "e.txt").read_text() == "E again"
    assert temporary_name(a) != temporary_name(a)  # never shared


def test_writes_go_through_a_symbolic_link(tmp_path):
    target = tmp_path / "real" / "m.ply"
    target.parent.mkdir()
    link = tmp_path / "m.ply"
    link.symlink_to(target)
    V, F = icosphere(1)
    write_mesh(link, V, F)
    assert link.is_symlink() and np.array_equal(read_mesh(target)[1], F)


@pytest.mark.skipif(not hasattr(__import__("signal"), "pthread_sigmask"),
                    reason="POSIX signal masks")
def test_processes_created_with_signals_blocked_never_see_ctrl_c():
    import signal

    from spherical.cli.lifetime import StopFlag, signals_blocked

    code = ("import signal; print(signal.SIGINT in "
            "signal.pthread_sigmask(signal.SIG_BLOCK, []))")
    # as in a terminal: a suite run in the background starts with SIGINT
    # ignored, which StopFlag rightly keeps ignored
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with StopFlag([signal.SIGINT]) as stop:
            with signals_blocked():
                child = subprocess.run([sys.executable, "-c", code],
                                       capture_output=True, text=True)
                signal.raise_signal(signal.SIGINT)  # a Ctrl-C meanwhile: kept
                assert not stop.is_set()
            assert stop.is_set()  # delivered when the block ends, to the handler
            with pytest.raises(KeyboardInterrupt):
                stop.check()
        assert child.stdout.strip() == "True"  # the child started with it blocked
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler
    finally:
        signal.signal(signal.SIGINT, before)


@pytest.mark.skipif(not hasattr(__import__("signal"), "SIGTERM"), reason="POSIX")
def test_a_worker_stopped_during_an_import_exits_quietly():
    # the worker's SIGTERM handler imports nothing: it can run while an
    # import is under way (a worker stopped while it imports numpy), where
    # importing the write path failed with a traceback; here that import
    # cannot succeed at all
    code = ("import os, signal, sys, time\n"
            "from spherical.cli import lifetime\n"
            "sys.modules['spherical.mesh.io'] = None\n"
            "signal.signal(signal.SIGTERM, lifetime.on_terminate)\n"
            "os.kill(os.getpid(), signal.SIGTERM)\n"
            "time.sleep(30)\n")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 128 + 15 and proc.stderr == "", proc.stderr
