"""Every public function of cutting and remesh that takes mesh arrays checks
them, with the MeshError classes of spherical, before computing anything.

Reproducer (issue 19, 7): ``cutting.angle_defect(V, F)`` and
``remesh.area_samples(V, F, S, n)`` gave raw ``IndexError`` / ``AxisError`` on
bad indices or a 2-column ``V``, and let NaN through.
"""

import numpy as np
import pytest

import cutting
import remesh
from spherical import errors
from spherical.mesh.icosphere import icosphere

V, F = icosphere(2)
V = V * (1.0 + 0.1 * np.sin(3.0 * V[:, :1]))
S = V / np.linalg.norm(V, axis=1)[:, None]
N, M = len(V), len(F)


def _corruptions():
    """(name, V, F, the MeshError class expected)."""
    F_out = F.copy()
    F_out[3, 1] = N
    F_neg = F.copy()
    F_neg[2, 2] = -1
    V_nan = V.copy()
    V_nan[5, 0] = np.nan
    V_inf = V.copy()
    V_inf[7, 2] = np.inf
    return [
        ("2 columns", V[:, :2], F, errors.ArrayShapeError),
        ("index n", V, F_out, errors.FaceIndexError),
        ("index -1", V, F_neg, errors.FaceIndexError),
        ("NaN", V_nan, F, errors.NonFiniteError),
        ("inf", V_inf, F, errors.NonFiniteError),
        ("float faces", V, F + 0.5, errors.ArrayShapeError),
        ("quads", V, np.c_[F, F[:, 0]], errors.ArrayShapeError),
        ("strings", V.astype(str), F, errors.ArrayShapeError),
        ("huge ints", V, F.astype(object) * 10**20, errors.ArrayShapeError),
        ("huge coordinates", V * 1e200, F, errors.CoordinateRangeError),
    ]


ATLAS = None


def _atlas():
    global ATLAS
    if ATLAS is None:
        ATLAS = cutting.disk_atlas(V, F)
    return ATLAS


CALLS = {
    "cutting.angle_defect": lambda V_, F_: cutting.angle_defect(V_, F_),
    "cutting.cut": lambda V_, F_: cutting.cut(V_, F_, np.array([[0, 1]])),
    "cutting.cut_to_disk": lambda V_, F_: cutting.cut_to_disk(V_, F_),
    "cutting.disk_atlas": lambda V_, F_: cutting.disk_atlas(V_, F_, iterations=2),
    "cutting.flat_triangles": lambda V_, F_: cutting.flat_triangles(V_, F_),
    "cutting.latlong_atlas": lambda V_, F_: cutting.latlong_atlas(V_, F_, S),
    "cutting.uv_distortion": lambda V_, F_: cutting.uv_distortion(
        V_, F_, np.zeros((M, 3, 2))),
    "cutting.write_obj_with_uv": lambda V_, F_: cutting.write_obj_with_uv(
        "never_written.obj", V_, F_, np.zeros((M, 3, 2))),
    "remesh.check_map": lambda V_, F_: remesh.check_map(V_, F_, S),
    "remesh.grid_remesh": lambda V_, F_: remesh.grid_remesh(
        V_, F_, S, level=1, quality=False),
    "remesh.delaunay_remesh": lambda V_, F_: remesh.delaunay_remesh(
        V_, F_, S, 50, quality=False),
    "remesh.sphere_triangulation_remesh": lambda V_, F_:
        remesh.sphere_triangulation_remesh(V_, F_, S, *icosphere(1), quality=False),
    "remesh.chart_remesh": lambda V_, F_: remesh.chart_remesh(
        V_, F_, _atlas(), resolution=8, quality=False),
    "remesh.pull_back": lambda V_, F_: remesh.pull_back(V_, F_, S, S[:10]),
    "remesh.normal_flips": lambda V_, F_: remesh.normal_flips(V_, F_, S, V, F, S),
    "remesh.normal_flips (new mesh)": lambda V_, F_: remesh.normal_flips(
        V, F, S, V_, F_, S),
    "remesh.remesh_quality": lambda V_, F_: remesh.remesh_quality(
        V_, F_, V, F, samples=100),
    "remesh.surface_distances": lambda V_, F_: remesh.surface_distances(
        V, F, V_, F_, samples=100),
    "remesh.triangle_angles": lambda V_, F_: remesh.triangle_angles(V_, F_),
    "remesh.area_samples": lambda V_, F_: remesh.area_samples(V_, F_, S, 10),
    "remesh.remeshing_map": lambda V_, F_: remesh.remeshing_map((V_, F_)),
}

@pytest.mark.parametrize("call", sorted(CALLS))
def test_every_mesh_entry_point_raises_the_mesh_errors(call, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    V0, F0 = V.copy(), F.copy()
    for what, V_, F_, expected in _corruptions():
        if call == "remesh.remeshing_map" and what == "huge ints":
            expected = errors.MeshError  # converted from a pair: any shape error
        with pytest.raises(expected) as info:
            CALLS[call](V_, F_)
        assert isinstance(info.value, errors.MeshError), (call, what)
        assert str(info.value), (call, what)
    # the caller's arrays are untouched and nothing was written
    assert np.array_equal(V, V0) and np.array_equal(F, F0)
    assert not list(tmp_path.iterdir())


def test_angle_defect_and_area_samples_reproducers():
    Vb = V.copy()
    Vb[0, 1] = np.nan
    with pytest.raises(errors.NonFiniteError, match="vertices 0"):
        cutting.angle_defect(Vb, F)
    with pytest.raises(errors.ArrayShapeError, match=r"V must have shape \(n, 3\)"):
        cutting.angle_defect(V[:, :2], F)
    Fb = F.copy()
    Fb[4, 0] = 999
    with pytest.raises(errors.FaceIndexError, match="first at faces 4"):
        remesh.area_samples(V, Fb, S, 10)
    with pytest.raises(errors.ArrayShapeError, match=r"V must have shape"):
        remesh.area_samples(V[:, :2], F, S, 10)
    with pytest.raises(errors.NonFiniteError):
        remesh.area_samples(Vb, F, S, 10)
    with pytest.raises(errors.ArrayShapeError, match="S must have shape"):
        remesh.area_samples(V, F, S[:-1], 10)
    with pytest.raises(errors.MeshError, match="density must be one value"):
        remesh.area_samples(V, F, S, 10, density=-np.ones(M))
    with pytest.raises(ValueError, match="whole number"):
        remesh.area_samples(V, F, S, 10.5)
    # valid input still works, on an open mesh too for angle_defect
    K = cutting.angle_defect(V, F)
    assert K.sum() == pytest.approx(4 * np.pi)
    assert np.isfinite(cutting.angle_defect(V, F[:-3])).all()
    P = remesh.area_samples(V, F, S, 10)
    assert np.allclose(np.linalg.norm(P, axis=1), 1.0)


def test_planar_and_index_helpers_check_their_arrays():
    uv = np.zeros((M, 3, 2))
    with pytest.raises(errors.ArrayShapeError, match=r"uv must have shape \(k, 3, 2\)"):
        cutting.uv_signed_area(uv[:, :2])
    with pytest.raises(errors.FaceIndexError):
        cutting.uv_signed_area(np.zeros((N, 2)), F + 1)
    assert np.isnan(cutting.uv_signed_area(np.full((1, 3, 2), np.nan))).all()
    with pytest.raises(errors.FaceIndexError):
        cutting.boundary_crossings(np.zeros((N - 1, 2)), F)
    with pytest.raises(errors.ArrayShapeError):
        cutting.crossing_pairs(np.zeros((3, 2)), np.zeros((2, 2)), np.zeros((3, 2), int))
    with pytest.raises(errors.FaceIndexError):
        cutting.seam_length(V, [[0, N]])
    assert cutting.seam_length(V, []) == 0.0
    with pytest.raises(errors.ArrayShapeError, match="fixed must be"):
        cutting.untangle(np.zeros((N, 2)), F, np.zeros(N, dtype=int))
    with pytest.raises(errors.NonFiniteError):
        cutting.untangle(np.full((N, 2), np.nan), F, np.zeros(N, dtype=bool))
    from spherical.mesh.weights import uniform_weights

    with pytest.raises(errors.FaceIndexError):
        cutting.within_rings(uniform_weights(F, N), [N + 2], 1)
    with pytest.raises(ValueError, match="rings"):
        cutting.within_rings(uniform_weights(F, N), [0], -1)
    with pytest.raises(errors.FaceIndexError):
        cutting.weld(V, F, np.r_[np.arange(N - 1), -1])
    with pytest.raises(errors.ArrayShapeError, match="image must have shape"):
        cutting.sample_image(np.zeros((0, 4, 3)), [[0.5, 0.5]])
    with pytest.raises(errors.NonFiniteError):
        cutting.sample_image(np.zeros((4, 4, 3)), [[np.nan, 0.5]])
    with pytest.raises(errors.MeshError, match="needs an Atlas"):
        cutting.write_glb("never.glb", object(), np.zeros((4, 4, 3)))
    with pytest.raises(errors.FaceIndexError):
        remesh.interpolate(np.zeros(N), F, [M], [[1.0, 0.0, 0.0]])
    with pytest.raises(errors.ArrayShapeError):
        remesh.interpolate(np.zeros(N), F, [0], [[1.0, 0.0]])
    with pytest.raises(errors.NonFiniteError):
        remesh.spherical_delaunay(np.r_[S[:10], [[np.nan, 0, 0]]])
    with pytest.raises(errors.MeshError, match="the origin"):
        remesh.spherical_delaunay(np.r_[S[:10], [[0.0, 0, 0]]])
    with pytest.raises(errors.ArrayShapeError):
        remesh.along_polygon(np.array([0.5]), np.array([1]), 3)
    with pytest.raises(ValueError, match="whole number"):
        remesh.fibonacci_sphere(True)


def test_read_obj_with_uv_is_strict(tmp_path):
    good = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nf 1/1 2/2 3/3\n"
    p = tmp_path / "a.obj"
    p.write_text(good.replace("\n", "\r\n").replace("v 1", "v\t1"))
    V_, F_, uv = cutting.read_obj_with_uv(p)
    assert F_.tolist() == [[0, 1, 2]] and uv[0].tolist() == [[0, 0], [1, 0], [0, 1]]
    for bad, word in ((good.replace("f 1/1", "f 0/1"), "counted from 1"),
                      (good.replace("vt 1 0", "vt x 0"), "not a number"),
                      (good.replace("f 1/1", "f 99999999999999999999/1"),
                       "past the v or vt list"),
                      (good.replace("v 0 1 0", "v 0 1"), "with 2 values")):
        p.write_text(bad)
        with pytest.raises(errors.MeshReadError, match=word):
            cutting.read_obj_with_uv(p)
    with pytest.raises(errors.MeshReadError, match="folder"):
        cutting.read_obj_with_uv(tmp_path)
