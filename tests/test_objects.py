"""Objects in, objects out: pyvista and meshio meshes into every entry point,
results out to trimesh and pyvista."""

import numpy as np
import pytest
import pyvista as pv
from conftest import independent_flips

import spherical
from spherical import errors
from spherical.mesh.convert import mesh_arrays
from spherical.mesh.objects import cell_sizes, meshio_arrays, polydata_arrays


def test_polydata_flat_face_array_is_understood():
    V, F = spherical.icosphere(2)
    pd = pv.PolyData(V.copy(), np.hstack([np.full((len(F), 1), 3), F]).ravel())
    V2, F2 = mesh_arrays(pd)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
    V3, F3 = mesh_arrays(pd.cast_to_unstructured_grid())
    assert np.array_equal(V3, V) and np.array_equal(F3, F)


def test_a_polygon_that_is_not_a_triangle_is_named():
    V, F = spherical.icosphere(1)
    flat = np.hstack([np.full((len(F), 1), 3), F]).ravel().tolist()
    # face 12 becomes a quad
    start = 12 * 4
    flat[start:start + 4] = [4, F[12][0], F[12][1], F[12][2], F[13][0]]
    pd = pv.PolyData(V, np.asarray(flat))
    with pytest.raises(errors.ArrayShapeError,
                       match=r"face 12 has 4 vertices.*triangulate first "
                             r"\(PolyData.triangulate\(\)\)"):
        spherical.parameterize(pd)
    with pytest.raises(errors.ArrayShapeError, match="VTK type 9"):
        polydata_arrays(pv.Cube().cast_to_unstructured_grid())
    with pytest.raises(errors.ArrayShapeError, match="not a surface mesh"):
        polydata_arrays(pv.ImageData(dimensions=(3, 3, 3)))
    with pytest.raises(errors.EmptyMeshError, match="no faces"):
        polydata_arrays(pv.PolyData(np.zeros((3, 3))))


def test_cell_sizes_of_mixed_and_malformed_arrays():
    sizes, starts = cell_sizes([3, 0, 1, 2, 4, 0, 1, 2, 3, 3, 4, 5, 6])
    assert sizes.tolist() == [3, 4, 3] and starts.tolist() == [1, 5, 10]
    with pytest.raises(errors.ArrayShapeError, match="malformed"):
        cell_sizes([3, 0, 1, 2, 5, 0])


def test_meshio_mesh_triangle_blocks():
    meshio = pytest.importorskip("meshio")
    V, F = spherical.icosphere(2)
    m = meshio.Mesh(V, [("triangle", F[:100]), ("line", [[0, 1]]), ("triangle", F[100:])])
    V2, F2 = meshio_arrays(m)
    assert np.array_equal(V2, V) and np.array_equal(F2, F)
    with pytest.raises(errors.ArrayShapeError, match=r"\(1 quad\); triangulate"):
        meshio_arrays(meshio.Mesh(V, [("triangle", F), ("quad", [[0, 1, 2, 3]])]))
    with pytest.raises(errors.ArrayShapeError, match="boundary surface"):
        meshio_arrays(meshio.Mesh(V, [("tetra", [[0, 1, 2, 3]])]))


def test_parameterize_takes_polydata_and_meshio_and_gives_objects_back():
    meshio = pytest.importorskip("meshio")
    import trimesh

    src = pv.Sphere(theta_resolution=20, phi_resolution=14)
    src.points = src.points * np.array([1.0, 0.6, 1.4])
    V, F = polydata_arrays(src)
    for mesh in (src, meshio.Mesh(V, [("triangle", F)])):
        r = spherical.parameterize(mesh)
        assert np.array_equal(r.V, V) and np.array_equal(r.F, F)
        assert independent_flips(r.S, r.F) == r.flipped == 0
        t = r.to_trimesh()
        assert isinstance(t, trimesh.Trimesh)
        assert np.array_equal(t.vertices, r.S) and np.array_equal(t.faces, F)
        assert np.array_equal(t.vertex_attributes["surface"], V)
        p = r.to_pyvista()
        assert np.array_equal(p.points, r.S)
        assert np.array_equal(p.regular_faces, F)
        d = spherical.distortion(V, F, r.S)
        assert np.allclose(p.cell_data["conformal"], d.conformal)
        assert np.allclose(t.face_attributes["log_area_ratio"], d.log_area_ratio)
        assert not p.cell_data["flipped"].any()
        s = r.to_pyvista("surface")
        assert np.array_equal(s.points, V)
        assert np.array_equal(s.point_data["sphere"], r.S)
    with pytest.raises(ValueError, match="'sphere' or 'surface'"):
        r.to_trimesh("chart")


def test_other_entry_points_take_polydata():
    V, F = spherical.icosphere(2)
    pd = spherical.parameterize(V, F).to_pyvista("surface")
    check = spherical.prepare(pd)
    assert check.V.shape == V.shape
    assert spherical.kernel_map(pd).flipped == 0
