"""A file fuzzer over every reader: truncations, byte flips, lying headers,
garbage tokens.

Each example takes a valid file of one format (OBJ, ASCII and binary PLY,
OFF, ASCII and binary STL, GLB, glTF, an NPZ map, a landmark file), damages
it and reads it: the reader returns a mesh whose indices are in range, or
raises :class:`spherical.MeshReadError` (nothing else: no IndexError,
OverflowError, MemoryError from a lying count ...); the command given the
damaged file exits 0 (it is still a valid mesh, and is mapped) or 2 with one
``error:`` line, and leaves no file but a complete output.

The number of examples is the Hypothesis profile's (``tests/conftest.py``).
"""

from __future__ import annotations

import re

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import given, note, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from spherical import errors  # noqa: E402
from spherical.cli import main  # noqa: E402
from spherical.mesh.icosphere import icosphere  # noqa: E402
from spherical.mesh.io import read_map, read_mesh, write_mesh  # noqa: E402
from spherical.pairs.correspond import read_landmarks  # noqa: E402

HUGE = b"99999999999999999999"


def _base_files(folder):
    """One small valid file per format and flavour: ``{name: bytes}``."""
    import trimesh

    V, F = icosphere(1)
    V = V * (1.0 + 0.05 * V[:, :1])
    folder.mkdir(parents=True, exist_ok=True)
    write_mesh(folder / "m.obj", V, F)
    write_mesh(folder / "m.ply", V, F)
    write_mesh(folder / "map.npz", V, F, V)
    m = trimesh.Trimesh(V, F, process=False)
    (folder / "a.ply").write_bytes(trimesh.exchange.ply.export_ply(m, encoding="ascii"))
    (folder / "m.off").write_text(_off(V, F))
    m.export(folder / "b.stl")
    (folder / "a.stl").write_bytes(trimesh.exchange.stl.export_stl_ascii(m).encode())
    m.export(folder / "m.glb")
    (folder / "m.gltf").write_bytes(trimesh.exchange.gltf.export_gltf(
        m, embed_buffers=True)["model.gltf"])
    (folder / "lm.txt").write_text("0\n5\n# a comment\n17\n")
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _off(V, F):
    lines = ["OFF", f"{len(V)} {len(F)} 0"]
    lines += [" ".join(f"{x:.17g}" for x in v) for v in V]
    lines += ["3 " + " ".join(str(i) for i in f) for f in F]
    return "\n".join(lines) + "\n"


BASE = None


def base_files(tmp_path_factory):
    global BASE
    if BASE is None:
        BASE = _base_files(tmp_path_factory.mktemp("fuzz_base"))
    return BASE


_NUMBER = re.compile(rb"-?\d+(\.\d+)?([eE][-+]?\d+)?")


@st.composite
def damaged(draw, names):
    """``(name, damaged bytes, what was done)``."""
    name = draw(st.sampled_from(names))
    data = bytearray(BASE[name])
    how = draw(st.sampled_from(["truncate", "flip", "header", "token", "insert",
                                "several"]))
    rounds = draw(st.integers(2, 5)) if how == "several" else 1
    done = []
    for _ in range(rounds):
        kind = draw(st.sampled_from(["truncate", "flip", "header", "token", "insert"])
                    ) if how == "several" else how
        if kind == "truncate" and len(data) > 1:
            k = draw(st.integers(0, len(data) - 1))
            data = data[:k]
            done.append(f"truncate at {k}")
        elif kind == "flip" and data:
            for _ in range(draw(st.integers(1, 8))):
                k = draw(st.integers(0, len(data) - 1))
                data[k] ^= draw(st.integers(1, 255))
                done.append(f"flip byte {k}")
        elif kind in ("header", "token"):
            # replace a number: in the first 600 bytes (counts, sizes,
            # offsets of the header) or anywhere (a coordinate, an index)
            span = bytes(data[:600]) if kind == "header" else bytes(data)
            hits = list(_NUMBER.finditer(span))
            if hits:
                m = hits[draw(st.integers(0, len(hits) - 1))]
                new = draw(st.sampled_from([
                    b"0", b"1", b"-1", b"2", b"3", b"1.5", b"nan", b"inf", b"1e400",
                    b"4294967295", b"1000000000000", HUGE, b"-" + HUGE, b"x"]))
                data[m.start():m.end()] = new
                done.append(f"{m.group().decode()!r} -> {new.decode()!r} at {m.start()}")
        elif kind == "insert":
            k = draw(st.integers(0, len(data)))
            junk = draw(st.binary(min_size=1, max_size=16))
            data[k:k] = junk
            done.append(f"insert {junk!r} at {k}")
    return name, bytes(data), done


MESH_NAMES = ["m.obj", "m.ply", "a.ply", "m.off", "b.stl", "a.stl", "m.glb", "m.gltf"]


def _check_mesh(V, F):
    assert V.dtype == np.float64 and V.ndim == 2 and V.shape[1] == 3
    assert F.dtype == np.int64 and F.ndim == 2 and F.shape[1] == 3
    assert len(V) and len(F) and F.min() >= 0 and F.max() < len(V)


@pytest.fixture(scope="module")
def base(tmp_path_factory):
    return base_files(tmp_path_factory)


def test_the_base_files_are_valid(base, tmp_path):
    for name in MESH_NAMES:
        (tmp_path / name).write_bytes(base[name])
        _check_mesh(*read_mesh(tmp_path / name))
    (tmp_path / "map.npz").write_bytes(base["map.npz"])
    assert read_map(tmp_path / "map.npz")[2].shape == (42, 3)


def test_readers_return_a_mesh_or_a_mesh_read_error(base, tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_read")

    # a read takes milliseconds: eight times the profile's examples
    @settings(max_examples=8 * settings.default.max_examples)
    @given(damaged(MESH_NAMES + ["map.npz", "lm.txt"]))
    def run(example):
        name, data, done = example
        note(f"{name}: {done}")
        path = folder / name
        path.write_bytes(data)
        try:
            if name == "map.npz":
                V, F, S = read_map(path)
                assert S is None or S.shape == V.shape
            elif name == "lm.txt":
                idx = read_landmarks(path)
                assert idx.dtype == np.int64 and (idx >= 0).all()
                return
            else:
                V, F = read_mesh(path)
                _check_mesh(V, F)
        except errors.MeshReadError as exc:
            assert str(path) in str(exc)
        except errors.MeshError as exc:  # landmarks: MeshError with the line
            assert name == "lm.txt" and str(exc)

    run()


def test_the_command_on_damaged_files_exits_0_or_2_and_leaves_no_partial_output(
        base, tmp_path_factory, capsys):
    folder = tmp_path_factory.mktemp("fuzz_cli")

    @settings(max_examples=2 * settings.default.max_examples)
    @given(damaged(MESH_NAMES), st.sampled_from(["info", "map"]))
    def run(example, command):
        name, data, done = example
        note(f"{command} {name}: {done}")
        for p in folder.iterdir():
            p.unlink()
        mesh = folder / name
        mesh.write_bytes(data)
        out = folder / "out.ply"
        args = ["info", str(mesh)] if command == "info" else [
            "map", str(mesh), "-o", str(out), "--method", "tutte", "-q"]
        code = main(args)
        err = capsys.readouterr().err.strip().splitlines()
        left = sorted(p.name for p in folder.iterdir())
        assert code in (0, 2), err  # never an internal failure
        if code == 2:
            errs = [line for line in err if not line.startswith("warning: ")]
            assert len(errs) == 1 and errs[0].startswith("error: "), err
            assert left == [name]  # nothing written
        elif command == "map":
            assert left == sorted([name, "out.ply"])
            S, F = read_mesh(out)  # the output is complete
            assert np.allclose(np.linalg.norm(S, axis=1), 1.0)

    run()
