"""Validation: every error class, on corpus meshes and meshes built in code."""

import numpy as np
import pytest
import trimesh

from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import check_arrays, mesh_info, validate_mesh


def ico(k=2):
    m = trimesh.creation.icosphere(subdivisions=k)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def test_icosphere_is_valid_and_outward():
    V, F = ico()
    check = validate_mesh(V, F)
    assert check.orientation == 1
    assert check.signed_volume > 0
    assert check.n_edges == 3 * len(F) // 2
    assert check.warnings == []
    assert np.array_equal(check.F_outward, F)


def test_inward_winding_is_not_an_error_and_is_reported():
    V, F = ico()
    check = validate_mesh(V, F[:, ::-1])
    assert check.orientation == -1
    assert check.signed_volume < 0
    assert any("inward" in w for w in check.warnings)
    assert np.array_equal(check.F_outward, F)


def test_inputs_are_not_modified_and_copies_returned():
    V, F = ico(1)
    V32, F32 = V.astype(np.float32), F.astype(np.int32)
    before = (V32.copy(), F32.copy())
    check = validate_mesh(V32, F32)
    assert check.V.dtype == np.float64 and check.F.dtype == np.int64
    check.V[0] = 99.0
    check.F[0] = 0
    assert np.array_equal(V32, before[0]) and np.array_equal(F32, before[1])


@pytest.mark.parametrize(
    "V, F, match",
    [
        (np.zeros((0, 3)), np.zeros((0, 3), dtype=int), "empty"),
        (np.zeros((4, 3)), np.zeros((0, 3), dtype=int), "empty"),
    ],
)
def test_empty(V, F, match):
    with pytest.raises(errors.EmptyMeshError, match=match):
        check_arrays(V, F)


def test_wrong_shape_and_dtype():
    V, F = ico(1)
    with pytest.raises(errors.ArrayShapeError, match=r"V must have shape \(n, 3\)"):
        validate_mesh(V[:, :2], F)
    with pytest.raises(errors.ArrayShapeError, match="triangles"):
        validate_mesh(V, np.hstack([F, F[:, :1]]))
    with pytest.raises(errors.ArrayShapeError, match="F must hold integers"):
        validate_mesh(V, F.astype(float))
    with pytest.raises(errors.ArrayShapeError, match="V must hold real numbers"):
        validate_mesh(V.astype(str), F)
    with pytest.raises(errors.ArrayShapeError, match="could not convert"):
        validate_mesh([[0, 0, 0], [1, 2]], F)


def test_face_index_out_of_range_names_the_face():
    V, F = ico(1)
    F = F.copy()
    F[7, 1] = len(V)
    with pytest.raises(errors.FaceIndexError, match=r"1 faces .* first at faces 7"):
        validate_mesh(V, F)
    F[7, 1] = -1
    with pytest.raises(errors.FaceIndexError, match="0-based"):
        validate_mesh(V, F)


def test_non_finite():
    V, F = ico(1)
    V = V.copy()
    V[5, 2] = np.nan
    V[9, 0] = np.inf
    with pytest.raises(errors.NonFiniteError, match=r"2 vertices .* vertices 5, 9"):
        validate_mesh(V, F)


def test_repeated_index():
    V, F = ico(1)
    F = F.copy()
    F[3, 2] = F[3, 0]
    with pytest.raises(errors.DegenerateFaceError, match="repeat a vertex index"):
        validate_mesh(V, F)


def test_zero_area_face():
    V, F = ico(2)
    V = V.copy()
    a, b, c = F[10]
    V[a] = 0.5 * (V[b] + V[c])
    with pytest.raises(errors.DegenerateFaceError, match=r"zero area, first at faces 10"):
        validate_mesh(V, F)


def test_duplicate_face():
    V, F = ico(1)
    F2 = np.vstack([F, F[4][::-1]])
    with pytest.raises(errors.DuplicateFaceError, match="duplicate faces: 1 faces"):
        validate_mesh(V, F2)


def test_unreferenced_vertex():
    V, F = ico(1)
    V2 = np.vstack([V, [[5.0, 5.0, 5.0]]])
    with pytest.raises(errors.UnreferencedVertexError, match=f"vertices {len(V)}"):
        validate_mesh(V2, F)


def test_non_manifold_edge():
    # three triangles on one edge: a closed sphere with a fin
    V, F = ico(1)
    e = F[0, :2]
    V2 = np.vstack([V, [[3.0, 0.0, 0.0]]])
    F2 = np.vstack([F, [[e[0], e[1], len(V)]]])
    with pytest.raises(errors.NonManifoldEdgeError, match="more than two faces"):
        validate_mesh(V2, F2)


def test_non_manifold_vertex_pinched_sphere():
    # merge two far-apart vertices of a sphere: one component, two fans
    V, F = ico(2)
    i = 0
    j = int(np.argmin(V @ V[i]))  # the antipode
    F2 = np.where(F == j, i, F)
    keep = np.setdiff1d(np.arange(len(V)), [j])
    remap = -np.ones(len(V), dtype=np.int64)
    remap[keep] = np.arange(len(keep))
    with pytest.raises(errors.NonManifoldVertexError, match=r"vertex 0 .* 2 fans"):
        validate_mesh(V[keep], remap[F2])


def test_open_boundary_counts_loops():
    V, F = ico(2)
    # remove two faces far apart: two holes
    far = int(np.argmin(V[F].mean(axis=1) @ V[F[0]].mean(axis=0)))
    F2 = np.delete(F, [0, far], axis=0)
    with pytest.raises(errors.OpenBoundaryError, match=r"2 boundary loops \(6 edges\)"):
        validate_mesh(V, F2)


def test_components():
    V, F = ico(1)
    V2 = np.vstack([V, V + 5.0])
    F2 = np.vstack([F, F + len(V)])
    with pytest.raises(errors.ComponentsError, match="2 connected pieces"):
        validate_mesh(V2, F2)


def test_genus():
    m = trimesh.creation.torus(major_radius=2.0, minor_radius=0.5)
    with pytest.raises(errors.GenusError, match="genus 1"):
        validate_mesh(m.vertices, m.faces)


def test_inconsistent_orientation():
    V, F = ico(1)
    F2 = F.copy()
    F2[5] = F2[5, ::-1]
    with pytest.raises(errors.OrientationError, match="same direction"):
        validate_mesh(V, F2)


def test_every_error_is_a_value_error():
    for name in errors.EXCEPTIONS:
        cls = getattr(errors, name)
        if name == "MethodError":
            assert issubclass(cls, RuntimeError)
        else:
            assert issubclass(cls, errors.MeshError)
            assert issubclass(cls, ValueError)


BAD = [
    ("bad/stanford-bunny_open.obj", errors.OpenBoundaryError, "5 boundary loops"),
    ("bad/torus_genus1.obj", errors.GenusError, "genus 1"),
    ("bad/fertility_genus4.off", errors.GenusError, "genus 4"),
    ("bad/cow_nonmanifold-vertex.obj", errors.NonManifoldVertexError, "vertex 253"),
    ("bad/beast_duplicate-faces.obj", errors.DuplicateFaceError, "duplicate faces"),
    ("bad/ogre_components.obj", errors.ComponentsError, "45 connected pieces"),
]


@pytest.mark.parametrize("name, cls, match", BAD)
def test_corpus_bad_meshes(corpus, name, cls, match):
    V, F = read_mesh(corpus(name))
    with pytest.raises(cls, match=match):
        validate_mesh(V, F)


def test_mesh_info_reports_without_raising(corpus):
    V, F = read_mesh(corpus("bad/ogre_components.obj"))
    info = mesh_info(V, F)
    assert info["components"] == 45
    assert info["closed"] is False
    assert info["boundary_edges"] == 236
    assert info["non_manifold_vertices"] == 3
    names = {p["error"] for p in info["problems"]}
    assert {"ComponentsError", "OpenBoundaryError", "NonManifoldVertexError"} <= names


def test_mesh_info_horse_is_inward(corpus):
    V, F = read_mesh(corpus("good/horse.ply"))
    info = mesh_info(V, F)
    assert info["orientation"] == "inward"
    assert info["genus"] == 0 and info["problems"] == []


@pytest.mark.parametrize("name", ["good/bumpy.off", "good/decimated-knight.off",
                                  "good/spot.obj"])
def test_corpus_good_meshes_validate(corpus, name):
    V, F = read_mesh(corpus(name))
    check = validate_mesh(V, F)
    assert check.orientation == 1
    assert len(check.V) - check.n_edges + len(check.F) == 2


# --- the fast path for valid spheres ------------------------------------------


def _two_spheres_sharing_two_vertices():
    # closed, edge-manifold, consistently oriented, vertex-connected and of
    # Euler characteristic 2 (two spheres, 4, minus two merged vertices), but
    # two face components: the fast path must not take it
    V, F = ico(1)
    V2 = np.vstack([V, V[2:] + [3.0, 0.0, 0.0]])
    F2 = np.vstack([F, np.where(F >= 2, F - 2 + len(V), F)])
    return V2, F2


def _pillow():
    # two triangles on the same three vertices, opposite windings
    return np.eye(3), np.array([[0, 1, 2], [0, 2, 1]])


def _analyses(V, F, monkeypatch):
    import importlib

    val = importlib.import_module("spherical.mesh.validate")
    V, F = check_arrays(V, F)
    fast = val._analyse(V, F)
    with monkeypatch.context() as mp:
        mp.setattr(val, "_sphere_fast_path", lambda *a, **k: None)
        full = val._analyse(V, F)
    return fast, full


def _same(fast, full):
    def plain(info):
        out = {k: v for k, v in info.items()
               if k != "problems" and not k.startswith("_")}
        out["problems"] = [(c.__name__, m) for c, m, _ in info["problems"]]
        return out

    assert plain(fast) == plain(full)


GENERATED_BAD = [_two_spheres_sharing_two_vertices, _pillow]


@pytest.mark.parametrize("make", GENERATED_BAD, ids=lambda f: f.__name__)
def test_fast_path_declines_lookalikes_of_a_sphere(make, monkeypatch):
    fast, full = _analyses(*make(), monkeypatch)
    _same(fast, full)
    assert fast["problems"], "these meshes are not valid spheres"


@pytest.mark.parametrize("name", [n for n, _, _ in BAD] + [
    "good/bumpy.off", "good/spot.obj", "good/horse.ply", "good/decimated-knight.off"])
def test_fast_path_agrees_with_the_full_analysis_on_the_corpus(corpus, name, monkeypatch):
    V, F = read_mesh(corpus(name))
    fast, full = _analyses(V, F, monkeypatch)
    _same(fast, full)
    assert (not fast["problems"]) == name.startswith("good/")


def test_fast_path_agrees_on_the_built_problems(monkeypatch):
    # the hand-built problems of the tests above, and inward winding
    V, F = ico(2)
    cases = [(V, F), (V, F[:, ::-1])]
    F2 = F.copy()
    F2[5] = F2[5, ::-1]
    cases.append((V, F2))  # inconsistent orientation
    cases.append((V, np.delete(F, [0, 7], axis=0)))  # open
    cases.append((np.vstack([V, V + 5.0]), np.vstack([F, F + len(V)])))  # components
    Vz = V.copy()
    Vz[F[3, 2]] = 0.5 * (Vz[F[3, 0]] + Vz[F[3, 1]])  # a zero-area face
    cases.append((Vz, F))
    for V_, F_ in cases:
        _same(*_analyses(V_, F_, monkeypatch))


def _corruptions(V, F, rng):
    """Small random edits of a valid sphere, most of them invalid."""
    n, m = len(V), len(F)
    f, g = (int(x) for x in rng.choice(m, 2, replace=False))
    i, j = (int(x) for x in rng.choice(n, 2, replace=False))
    F_rot = np.roll(F, int(rng.integers(1, 3)), axis=1)  # same faces, other corners
    perm = rng.permutation(n)
    inv = np.empty(n, dtype=np.int64)
    inv[perm] = np.arange(n)
    merged = np.where(F == j, i, F)
    yield "valid, rotated corners", V, F_rot
    yield "valid, vertices renumbered", V[perm], inv[F]
    yield "valid, faces shuffled", V, F[rng.permutation(m)]
    yield "one face removed", V, np.delete(F, f, axis=0)
    yield "one face repeated", V, np.vstack([F, F[f]])
    yield "one face repeated reversed", V, np.vstack([F, F[f, ::-1]])
    yield "one face reversed", V, np.vstack([np.delete(F, f, axis=0), F[f, ::-1]])
    yield "two vertices merged", V, merged
    yield "an extra vertex", np.vstack([V, V[:1] + 1.0]), F
    yield "two faces swapped a corner", V, np.vstack([
        np.delete(F, [f, g], axis=0), [F[f, 0], F[g, 1], F[f, 2]], [F[g, 0], F[f, 1], F[g, 2]]])


@pytest.mark.parametrize("seed", range(6))
def test_fast_path_agrees_on_random_edits(seed, monkeypatch):
    rng = np.random.default_rng(seed)
    V, F = ico(int(rng.integers(1, 4)))
    for what, V_, F_ in _corruptions(V, F, rng):
        try:
            fast, full = _analyses(V_, F_, monkeypatch)
        except errors.MeshError:
            continue  # an array-level problem (check_arrays) raises before either
        _same(fast, full)
        if what.startswith("valid"):
            assert not fast["problems"], what
            assert "_halfedges" in fast, f"{what}: the fast path was not taken"
        else:
            assert fast["problems"], what
