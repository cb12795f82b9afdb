"""Formats through other libraries: GIfTI and FreeSurfer (nibabel), VTK
(pyvista), meshio's; vertex order kept, read back by the libraries
themselves, FreeSurfer recognised by its magic number, missing extras named."""

import sys

import numpy as np
import pytest
from conftest import independent_flips

from spherical import errors
from spherical.cli import main
from spherical.mesh import formats
from spherical.mesh.io import MESH_SUFFIXES, WRITE_SUFFIXES, read_mesh, write_mesh

nib = pytest.importorskip("nibabel")


@pytest.fixture
def mesh():
    """A bumpy icosphere whose vertex order is shuffled (so a reader that
    re-orders or merges would be caught)."""
    from spherical import icosphere

    V, F = icosphere(2)
    rng = np.random.default_rng(3)
    V = V * (1 + 0.2 * rng.random((len(V), 1)))
    perm = rng.permutation(len(V))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(V))
    return V[perm], inv[F]


@pytest.mark.parametrize("name", ["m.gii", "m.gii.gz", "lh.white", "rh.pial.T1",
                                  "m.vtk", "m.vtp", "m.vtu"])
def test_round_trip_keeps_vertex_order_and_faces(tmp_path, mesh, name):
    V, F = mesh
    path = tmp_path / name
    write_mesh(path, V, F)
    assert sorted(p.name for p in tmp_path.iterdir()) == [name]  # no .part left
    V2, F2 = read_mesh(path)
    assert V2.dtype == np.float64 and F2.dtype == np.int64
    assert np.array_equal(F2, F)
    # GIfTI and FreeSurfer store float32; VTK keeps float64
    tol = 0.0 if name.startswith("m.vt") else 1e-6
    assert np.max(np.abs(V2 - V)) <= tol


def test_the_libraries_read_what_is_written(tmp_path, mesh):
    import pyvista as pv

    V, F = mesh
    write_mesh(tmp_path / "s.gii.gz", V, F)
    P, T = nib.load(tmp_path / "s.gii.gz").agg_data(("pointset", "triangle"))
    assert np.array_equal(T, F) and np.allclose(P, V, atol=1e-6)
    write_mesh(tmp_path / "lh.s", V, F)
    P, T = nib.freesurfer.read_geometry(tmp_path / "lh.s")
    assert np.array_equal(T, F) and np.allclose(P, V, atol=1e-6)
    write_mesh(tmp_path / "s.vtp", V, F)
    pd = pv.read(tmp_path / "s.vtp")
    assert np.array_equal(pd.points, V)
    assert np.array_equal(pd.regular_faces, F)


def test_freesurfer_is_recognised_by_its_magic_number_whatever_the_name(tmp_path, mesh):
    V, F = mesh
    odd = tmp_path / "surface.dat"
    nib.freesurfer.write_geometry(odd, V, F)
    assert odd.read_bytes()[:3] in formats.FREESURFER_MAGIC
    assert formats.input_format(odd) == "freesurfer"
    V2, F2 = read_mesh(odd)
    assert np.array_equal(F2, F) and np.allclose(V2, V, atol=1e-6)


def test_output_names_pick_the_format():
    own = (".ply", ".obj", ".npz")
    assert formats.output_format("subj/surf/lh.sphere", builtin=own) == "freesurfer"
    assert formats.output_format("rh.sphere.reg", builtin=own) == "freesurfer"
    assert formats.output_format("lh.sphere.ply", builtin=own) is None  # a PLY file
    assert formats.output_format("left.sphere", builtin=own) is None
    assert formats.output_format("x.gii.gz") == "gifti"
    assert formats.output_format("x.ply", "freesurfer") == "freesurfer"
    with pytest.raises(ValueError, match="unknown format 'ply'"):
        formats.output_format("x.ply", "ply")


def test_explicit_format_argument(tmp_path, mesh):
    V, F = mesh
    path = tmp_path / "sphere.surf"
    write_mesh(path, V, F, format="freesurfer")
    assert path.read_bytes()[:3] == b"\xff\xff\xfe"
    assert np.array_equal(read_mesh(path)[1], F)
    with pytest.raises(ValueError, match="will not overwrite"):
        write_mesh(path, V, F, format="freesurfer", overwrite=False)


def test_gifti_of_data_arrays_only_is_refused_with_what_it_holds(tmp_path):
    data = nib.gifti.GiftiDataArray(np.zeros(10, dtype=np.float32),
                                    intent="NIFTI_INTENT_SHAPE")
    path = tmp_path / "lh.curv.shape.gii"
    nib.save(nib.gifti.GiftiImage(darrays=[data]), path)
    with pytest.raises(errors.MeshReadError, match=r"1 arrays \(shape\).*per-vertex data"):
        read_mesh(path)


def test_damaged_files_are_read_errors(tmp_path, mesh):
    V, F = mesh
    path = tmp_path / "lh.white"
    write_mesh(path, V, F)
    path.write_bytes(path.read_bytes()[:200])  # truncated
    with pytest.raises(errors.MeshReadError, match="lh.white"):
        read_mesh(path)
    bad = tmp_path / "x.gii"
    bad.write_text("<GIFTI not really")
    with pytest.raises(errors.MeshReadError, match="as GIfTI"):
        read_mesh(bad)
    (tmp_path / "e.vtp").write_bytes(b"")
    with pytest.raises(errors.MeshReadError, match="empty"):
        read_mesh(tmp_path / "e.vtp")


def test_vtk_polygons_that_are_not_triangles_say_what_was_found(tmp_path):
    import pyvista as pv

    path = tmp_path / "cube.vtk"
    pv.Cube().save(path)
    with pytest.raises(errors.MeshReadError, match=r"face 0 has 4 vertices.*triangulate"):
        read_mesh(path)


def test_missing_nibabel_names_the_extra(tmp_path, mesh, monkeypatch):
    V, F = mesh
    path = tmp_path / "m.gii"
    write_mesh(path, V, F)
    monkeypatch.setitem(sys.modules, "nibabel", None)  # import nibabel fails
    with pytest.raises(errors.MissingDependencyError, match=r"spherical\[neuro\]"):
        read_mesh(path)
    with pytest.raises(ImportError, match="nibabel"):
        write_mesh(tmp_path / "lh.out", V, F)
    assert not (tmp_path / "lh.out").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["m.gii"]


def test_meshio_formats(tmp_path, mesh):
    pytest.importorskip("meshio")
    V, F = mesh
    assert ".msh" in formats.meshio_suffixes()
    path = tmp_path / "m.msh"
    write_mesh(path, V, F)
    V2, F2 = read_mesh(path)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)


def test_suffix_lists_name_the_new_formats():
    for s in (".gii", ".vtk", ".vtp", ".vtu"):
        assert s in MESH_SUFFIXES and s in WRITE_SUFFIXES


def test_a_failing_writer_leaves_nothing(tmp_path, mesh, monkeypatch):
    V, F = mesh

    def broken(path, V, F, name):
        path.write_bytes(b"half")
        raise OSError("disk full")

    monkeypatch.setattr(formats, "_write_gifti", broken)
    with pytest.raises(OSError):
        write_mesh(tmp_path / "m.gii", V, F)
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("src, out", [("lh.pial", "lh.sphere"),
                                      ("pial_left.gii", "sphere_left.gii")])
def test_map_command_writes_spheres_nibabel_reads_back(tmp_path, corpus, src, out):
    V, F = read_mesh(corpus("good/bumpy.off"))
    write_mesh(tmp_path / src, V, F)
    assert main(["map", str(tmp_path / src), "-o", str(tmp_path / out), "-q"]) == 0
    if out.endswith(".gii"):
        S, F2 = nib.load(tmp_path / out).agg_data(("pointset", "triangle"))
    else:
        S, F2 = nib.freesurfer.read_geometry(tmp_path / out)
    S = np.asarray(S, dtype=np.float64)
    assert np.array_equal(F2, F) and len(S) == len(V)  # the input's vertex order
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-6)
    assert independent_flips(S, F2) == 0
