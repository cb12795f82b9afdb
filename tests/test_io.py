"""Mesh I/O: file order is kept, every format round-trips, bad files are named."""

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.mesh.io import read_map, read_mesh, write_mesh


@pytest.fixture
def mesh():
    m = trimesh.creation.icosphere(subdivisions=2)
    rng = np.random.default_rng(0)
    V = np.asarray(m.vertices) * (1 + 0.1 * rng.random((len(m.vertices), 1)))
    return V, np.asarray(m.faces, dtype=np.int64)


@pytest.mark.parametrize("suffix", [".ply", ".obj", ".npz"])
def test_write_read_roundtrip_exact(tmp_path, mesh, suffix):
    V, F = mesh
    path = tmp_path / f"m{suffix}"
    write_mesh(path, V, F, V if suffix == ".npz" else None)
    if suffix == ".npz":
        V2, F2, S2 = read_map(path)
        assert np.array_equal(S2, V)
    else:
        V2, F2 = read_mesh(path)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert np.array_equal(V2, V)  # float64 PLY, 17 digits in OBJ
    assert np.array_equal(F2, F)


@pytest.mark.parametrize("suffix", [".off", ".stl", ".glb", ".ply"])
def test_read_formats_written_by_trimesh(tmp_path, mesh, suffix):
    V, F = mesh
    path = tmp_path / f"m{suffix}"
    trimesh.Trimesh(V, F, process=False).export(path)
    V2, F2 = read_mesh(path)
    assert len(F2) == len(F)
    # same triangles, up to the float32 precision of STL / GLB
    assert np.allclose(V2[F2], V[F], atol=1e-6)
    if suffix in (".off", ".ply"):
        assert np.array_equal(F2, F)
    # STL has no vertex list; exact duplicates are merged into one vertex
    assert len(V2) == len(V)


def test_obj_texture_coordinates_do_not_split_vertices(tmp_path):
    text = (
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "vt 0 0\nvt 1 0\nvt 0 1\nvt 1 1\nvt 0.5 0.5\nvt 0.2 0.2\n"
        "f 1/1 3/3 2/2\nf 1/4 2/5 4/6\nf 2/1 3/2 4/3\nf 3/4 1/5 4/6\n"
    )
    path = tmp_path / "tet.obj"
    path.write_text(text)
    V, F = read_mesh(path)
    assert V.shape == (4, 3)
    assert F.tolist() == [[0, 2, 1], [0, 1, 3], [1, 2, 3], [2, 0, 3]]


def test_obj_polygons_are_fan_triangulated(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
    V, F = read_mesh(path)
    assert F.tolist() == [[0, 1, 2], [0, 2, 3]]


def test_corpus_file_order_is_kept(corpus):
    path = corpus("good/bumpy.off")
    V, F = read_mesh(path)
    assert V.shape == (1250, 3) and F.shape == (2496, 3)
    # first vertex line of the file
    lines = [ln for ln in path.read_text().splitlines() if ln.strip()]
    first = np.array(lines[2].split()[:3], dtype=float)
    assert np.array_equal(V[0], first)


def test_missing_file(tmp_path):
    with pytest.raises(errors.MeshReadError, match="no such file"):
        read_mesh(tmp_path / "nothing.obj")


def test_folder(tmp_path):
    d = tmp_path / "x.obj"
    d.mkdir()
    with pytest.raises(errors.MeshReadError, match="folder"):
        read_mesh(d)


def test_empty_file(tmp_path):
    p = tmp_path / "e.ply"
    p.write_bytes(b"")
    with pytest.raises(errors.MeshReadError, match="empty"):
        read_mesh(p)


def test_unknown_suffix(tmp_path):
    p = tmp_path / "m.xyz"
    p.write_text("1 2 3\n")
    with pytest.raises(errors.MeshReadError, match="unknown mesh format"):
        read_mesh(p)


def test_truncated_ply(tmp_path, mesh):
    V, F = mesh
    p = tmp_path / "m.ply"
    write_mesh(p, V, F)
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    with pytest.raises(errors.MeshReadError, match="cannot read"):
        read_mesh(p)


def test_not_a_mesh(tmp_path):
    p = tmp_path / "m.off"
    p.write_text("this is not a mesh at all\n")
    with pytest.raises(errors.MeshReadError, match="cannot read"):
        read_mesh(p)
    p = tmp_path / "m.obj"
    p.write_text("hello world\n")
    with pytest.raises(errors.MeshReadError, match="0 vertices"):
        read_mesh(p)


def test_face_index_past_vertex_list(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n")
    with pytest.raises(errors.MeshReadError, match="past the vertex list"):
        read_mesh(p)


def test_bad_obj_lines(tmp_path):
    p = tmp_path / "m.obj"
    p.write_text("v 0 0\n")
    with pytest.raises(errors.MeshReadError, match="line 1"):
        read_mesh(p)
    p.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")
    with pytest.raises(errors.MeshReadError, match="line 4 is not a face"):
        read_mesh(p)


def test_write_refuses_unknown_suffix_and_overwrite(tmp_path, mesh):
    V, F = mesh
    with pytest.raises(ValueError, match="unknown output format"):
        write_mesh(tmp_path / "m.nosuchformat", V, F)
    p = tmp_path / "m.ply"
    write_mesh(p, V, F)
    with pytest.raises(ValueError, match="will not overwrite"):
        write_mesh(p, V, F, overwrite=False)
    assert not list(tmp_path.glob("*.part"))
