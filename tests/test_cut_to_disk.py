"""Tests of cutting.cut_to_disk: a seam tree that opens a sphere into a disc."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh

from cutting import angle_defect, cut_to_disk, seam_length, weld
from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import boundary_edges, edge_loops, unique_edges


def _ico(k):
    m = trimesh.creation.icosphere(k)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def _assert_disc(V, F, c):
    E = unique_edges(c.F, n_vertices=len(c.V))[0]
    assert len(c.V) - len(E) + len(c.F) == 1  # Euler characteristic of a disc
    B = boundary_edges(c.F, n_vertices=len(c.V))
    assert len(edge_loops(B, len(c.V))) == 1
    # a single loop: every boundary vertex has exactly two boundary edges
    deg = np.bincount(B.ravel(), minlength=len(c.V))
    assert set(np.unique(deg[deg > 0]).tolist()) == {2}
    assert len(B) == 2 * len(c.edges)  # each seam edge gives two sides
    # the seam is a tree: edges = vertices - 1, connected
    sv = np.unique(c.edges)
    assert len(c.edges) == len(sv) - 1
    assert len(edge_loops(c.edges, len(V))) == 1
    Vw, Fw = weld(c.V, c.F, c.parent)
    assert np.array_equal(Vw, V) and np.array_equal(Fw, F)


@pytest.mark.parametrize(
    "name", ["good/decimated-knight.off", "good/bumpy.off", "good/spot.obj"]
)
def test_corpus_meshes_open_into_a_disc(corpus, name):
    V, F = read_mesh(corpus(name))
    c = cut_to_disk(V, F)
    _assert_disc(V, F, c)
    info = c.info
    assert np.isin(info["terminals"], np.unique(c.edges)).all()
    total = np.linalg.norm(np.diff(V[unique_edges(F)[0]], axis=1)[:, 0], axis=1).sum()
    assert info["edge_length_sum"] == pytest.approx(total)
    assert info["seam_length"] == pytest.approx(seam_length(V, c.edges))
    assert 0 < info["relative_seam_length"] < 0.1
    # the terminals are curvature peaks: well above the mean angle defect
    K = angle_defect(V, F)
    assert K[info["terminals"]].mean() > K.mean()


@pytest.mark.parametrize("sub", [0, 1, 3])
def test_icospheres_open_into_a_disc(sub):
    V, F = _ico(sub)
    _assert_disc(V, F, cut_to_disk(V, F))


def test_through_vertices_are_on_the_seam():
    V, F = _ico(3)
    through = [5, 100, 400]
    c = cut_to_disk(V, F, through=through, n_points=0)
    _assert_disc(V, F, c)
    assert np.isin(through, np.unique(c.edges)).all()
    # the leaves of the tree are among the through vertices
    deg = np.bincount(c.edges.ravel(), minlength=len(V))
    assert set(np.flatnonzero(deg == 1)) <= set(through)


def test_a_single_vertex_still_gets_an_edge():
    V, F = _ico(2)
    c = cut_to_disk(V, F, through=[7], n_points=0)
    _assert_disc(V, F, c)
    assert 7 in c.edges


def test_inward_winding_is_fine():
    V, F = _ico(2)
    _assert_disc(V, F[:, ::-1].copy(), cut_to_disk(V, F[:, ::-1]))


def test_angle_defect_sums_to_4_pi(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    assert angle_defect(V, F).sum() == pytest.approx(4 * np.pi)


def test_errors():
    V, F = _ico(1)
    with pytest.raises(errors.OpenBoundaryError, match="boundary"):
        cut_to_disk(V, F[1:])
    msg = r"through must hold vertex indices in 0\.\.41"
    with pytest.raises(errors.MeshError, match=msg):
        cut_to_disk(V, F, through=[3, 42])
    with pytest.raises(errors.MeshError, match="through must hold vertex indices"):
        cut_to_disk(V, F, through=[-1])


def test_genus_is_an_error(corpus):
    V, F = read_mesh(corpus("bad/torus_genus1.obj"))
    with pytest.raises(errors.GenusError, match="genus"):
        cut_to_disk(V, F)


def test_disk_atlas_cuts_along_the_same_seam(corpus):
    from cutting import disk_atlas

    V, F = read_mesh(corpus("good/bumpy.off"))
    c = cut_to_disk(V, F, through=[3], n_points=4)
    at = disk_atlas(V, F, through=[3], n_points=4, method="tutte")
    assert np.array_equal(at.seam, c.edges)
    assert np.array_equal(at.F_cut, c.F) and np.array_equal(at.parent, c.parent)
    assert at.report["seam_length"] == c.info["seam_length"]


def test_a_prepared_mesh_is_not_validated_again(monkeypatch):
    import spherical.mesh.validate as validate
    from cutting import disk_atlas, latlong_atlas

    V, F = _ico(2)
    check = validate.prepare(V, F)
    calls = []
    real = validate.validate_mesh
    monkeypatch.setattr(validate, "validate_mesh",
                        lambda *a: calls.append(1) or real(*a))
    c = cut_to_disk(check)
    assert calls == []
    assert np.array_equal(c.edges, cut_to_disk(V, F).edges) and calls == [1]
    _assert_disc(V, F, c)
    at = disk_atlas(V, F, method="tutte")  # validated once, cut without a check
    assert calls == [1, 1]
    assert np.array_equal(disk_atlas(check, method="tutte").UV_cut, at.UV_cut)
    ll = latlong_atlas(check, None, V)
    assert calls == [1, 1] and ll.report["flipped"] == 0
    with pytest.raises(errors.ArrayShapeError, match="MeshCheck already holds"):
        cut_to_disk(check, F)
