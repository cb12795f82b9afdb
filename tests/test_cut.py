"""Tests of cutting.cut: wedges, k-way splits, boundaries, errors, exact weld."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import trimesh
from scipy.sparse.csgraph import breadth_first_order, minimum_spanning_tree

from cutting import Cut, CutError, cut, weld
from spherical import errors
from spherical.mesh.io import read_mesh
from spherical.mesh.topology import (
    boundary_edges,
    edge_loops,
    face_components,
    unique_edges,
)


def _ico(k):
    m = trimesh.creation.icosphere(k)
    return np.asarray(m.vertices, dtype=np.float64), np.asarray(m.faces, dtype=np.int64)


def _grid(k):
    """A flat (k+1) x (k+1) grid of vertices, 2 k^2 triangles, CCW from +z."""
    x, y = np.meshgrid(np.arange(k + 1.0), np.arange(k + 1.0), indexing="xy")
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], axis=1)
    idx = np.arange((k + 1) ** 2).reshape(k + 1, k + 1)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return V, F.astype(np.int64), idx


def _torus(p, q):
    """A p x q grid torus, closed, genus 1."""
    i, j = np.meshgrid(np.arange(p), np.arange(q), indexing="ij")
    t, s = 2 * np.pi * i / p, 2 * np.pi * j / q
    V = np.stack([(2 + np.cos(s)) * np.cos(t), (2 + np.cos(s)) * np.sin(t), np.sin(s)],
                 axis=-1).reshape(-1, 3)
    idx = np.arange(p * q).reshape(p, q)
    a = idx.ravel()
    b = np.roll(idx, -1, axis=0).ravel()
    c = np.roll(idx, -1, axis=1).ravel()
    d = np.roll(np.roll(idx, -1, axis=0), -1, axis=1).ravel()
    F = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return V, F.astype(np.int64), idx


def _random_tree(V, F, n_edges, seed):
    """A random subtree of a random spanning tree of the edge graph."""
    rng = np.random.default_rng(seed)
    n = len(V)
    E = unique_edges(F, n_vertices=n)[0]
    w = rng.random(len(E)) + 0.1
    T = minimum_spanning_tree(
        sp.coo_matrix((w, (E[:, 0], E[:, 1])), shape=(n, n)).tocsr()
    ).tocoo()
    T = T + T.T
    root = int(rng.integers(n))
    order, pred = breadth_first_order(T, root, directed=False)
    kids = order[1 : n_edges + 1]
    return np.stack([pred[kids], kids], axis=1)


def _check_cut(V, F, c, edges):
    """Invariants of every cut: copies, re-indexing, exact weld."""
    n = len(V)
    assert isinstance(c, Cut)
    assert c.V.dtype == np.float64 and c.F.dtype == np.int64
    assert np.array_equal(c.parent[:n], np.arange(n))
    assert np.array_equal(c.V, V[c.parent])
    assert np.array_equal(c.parent[c.F], F)
    Vw, Fw = weld(c.V, c.F, c.parent)
    assert Vw.dtype == V.dtype and Fw.dtype == np.int64
    assert np.array_equal(Vw, V) and np.array_equal(Fw, F)
    Vw2, Fw2 = c.weld()
    assert np.array_equal(Vw2, V) and np.array_equal(Fw2, F)
    # the cut edges became boundary: each original cut edge twice
    B = boundary_edges(c.F, n_vertices=len(c.V))
    Bp = np.sort(c.parent[B], axis=1)
    B0 = np.sort(boundary_edges(F, n_vertices=n), axis=1)
    expect = np.concatenate([np.sort(np.asarray(edges), axis=1)] * 2 + [B0])
    assert np.array_equal(np.unique(Bp, axis=0), np.unique(expect, axis=0))
    assert len(B) == 2 * len(np.unique(np.sort(edges, axis=1), axis=0)) + len(B0)


@pytest.mark.parametrize("seed", [0, 1, 2])
@pytest.mark.parametrize("sub", [1, 3])
def test_random_trees_on_icospheres_round_trip(sub, seed):
    V, F = _ico(sub)
    T = _random_tree(V, F, 5 + 17 * seed, seed)
    c = cut(V, F, T)
    _check_cut(V, F, c, T)
    # a tree on a sphere gives a disc: one boundary loop, Euler characteristic 1
    E = unique_edges(c.F, n_vertices=len(c.V))[0]
    assert len(c.V) - len(E) + len(c.F) == 1
    assert len(edge_loops(boundary_edges(c.F), len(c.V))) == 1
    # an interior vertex of cut degree k >= 1 has max(k, 1) copies
    deg = np.bincount(T.ravel(), minlength=len(V))
    copies = np.bincount(c.parent, minlength=len(V))
    assert np.array_equal(copies, np.maximum(deg, 1))


@pytest.mark.parametrize("name", ["good/decimated-knight.off", "good/bumpy.off"])
def test_random_trees_on_corpus_round_trip(corpus, name):
    V, F = read_mesh(corpus(name))
    for seed in (3, 4):
        T = _random_tree(V, F, 60, seed)
        c = cut(V, F, T)
        _check_cut(V, F, c, T)
        deg = np.bincount(T.ravel(), minlength=len(V))
        assert np.array_equal(np.bincount(c.parent, minlength=len(V)),
                              np.maximum(deg, 1))


def test_k_way_split_at_a_branch_vertex():
    V, F = _ico(2)
    E = unique_edges(F)[0]
    v = 0
    nbrs = np.concatenate([E[E[:, 0] == v, 1], E[E[:, 1] == v, 0]])
    for k in (2, 3, 4, 5):
        star = np.stack([np.full(k, v), nbrs[:k]], axis=1)
        c = cut(V, F, star)
        _check_cut(V, F, c, star)
        assert (c.parent == v).sum() == k
        assert all((c.parent == w).sum() == 1 for w in nbrs[:k])
        # every copy of v sits on a wedge of faces between two cut edges
        fans = [np.flatnonzero((c.F == i).any(axis=1))
                for i in np.flatnonzero(c.parent == v)]
        assert sum(len(f) for f in fans) == len(np.flatnonzero((F == v).any(axis=1)))


def test_single_edge_and_path_ends_keep_one_copy():
    V, F = _ico(1)
    E = unique_edges(F)[0]
    c = cut(V, F, E[:1])
    # one edge of a closed mesh: both ends have cut degree 1, so no vertex is
    # copied and an indexed mesh cannot show the slit: nothing changes
    assert len(c.V) == len(V) and np.array_equal(c.F, F)
    assert len(boundary_edges(c.F)) == 0
    # a path of two edges: the middle vertex splits, the ends do not
    v = E[0, 1]
    w = E[(E[:, 0] == v) & (E[:, 1] != E[0, 0])][0, 1]
    path = np.array([[E[0, 0], v], [v, w]])
    c = cut(V, F, path)
    _check_cut(V, F, c, path)
    assert (c.parent == v).sum() == 2
    assert (c.parent == E[0, 0]).sum() == 1 and (c.parent == w).sum() == 1


def test_cut_ending_at_a_boundary_splits_the_boundary_vertex():
    V, F, idx = _grid(4)
    # path from the middle of the bottom side up to the centre
    path = idx[:3, 2]
    edges = np.stack([path[:-1], path[1:]], axis=1)
    c = cut(V, F, edges)
    _check_cut(V, F, c, edges)
    assert (c.parent == path[0]).sum() == 2  # boundary vertex: 1 + 1 copies
    assert (c.parent == path[1]).sum() == 2  # interior, cut degree 2
    assert (c.parent == path[2]).sum() == 1  # interior end
    assert face_components(c.F)[0] == 1
    # a branch ending on the boundary from two sides: boundary vertex k+1 copies
    star = np.array([[idx[0, 2], idx[1, 2]], [idx[0, 2], idx[1, 3]]])
    c2 = cut(V, F, star)
    assert (c2.parent == idx[0, 2]).sum() == 3


def test_boundary_edge_cut_changes_nothing():
    V, F, idx = _grid(3)
    c = cut(V, F, [[idx[0, 0], idx[0, 1]]])
    assert np.array_equal(c.F, F) and len(c.V) == len(V)


def test_empty_and_repeated_edges():
    V, F = _ico(1)
    c = cut(V, F, np.zeros((0, 2), dtype=np.int64))
    assert np.array_equal(c.F, F) and np.array_equal(c.V, V)
    e = unique_edges(F)[0][[3, 7]]
    c1 = cut(V, F, e)
    c2 = cut(V, F, np.concatenate([e, e[:, ::-1], e]))
    assert np.array_equal(c1.F, c2.F) and np.array_equal(c1.parent, c2.parent)
    assert c2.edges.shape == (2, 2)


def test_non_separating_loops_on_a_torus_are_allowed():
    V, F, idx = _torus(8, 6)
    ring = idx[:, 0]  # around the big circle
    loop1 = np.stack([ring, np.roll(ring, -1)], axis=1)
    c = cut(V, F, loop1)
    _check_cut(V, F, c, loop1)
    assert len(c.V) == len(V) + len(ring)
    # and a second, crossing loop: the torus opens into a disc
    ring2 = idx[0, :]
    loop2 = np.stack([ring2, np.roll(ring2, -1)], axis=1)
    both = np.concatenate([loop1, loop2])
    c2 = cut(V, F, both)
    _check_cut(V, F, c2, both)
    E = unique_edges(c2.F)[0]
    assert len(c2.V) - len(E) + len(c2.F) == 1
    assert (c2.parent == idx[0, 0]).sum() == 4


def test_not_a_mesh_edge_is_an_error():
    V, F = _ico(1)
    E = unique_edges(F)[0]
    # 0 and the vertex farthest from it are not adjacent
    far = int(np.argmin(V @ V[0]))
    msg = rf"not a mesh edge: 1 of the 3 .* first at edge 2 = \[0, {far}\]"
    with pytest.raises(CutError, match=msg):
        cut(V, F, np.array([E[0], E[1], [0, far]]))
    with pytest.raises(CutError, match="not a mesh edge"):
        cut(V, F, [[5, 5]])
    with pytest.raises(CutError, match="out of range"):
        cut(V, F, [[0, len(V)]])
    with pytest.raises(errors.ArrayShapeError, match=r"shape \(k, 2\)"):
        cut(V, F, [0, 1, 2])
    with pytest.raises(errors.ArrayShapeError, match="integer"):
        cut(V, F, [[0.0, 1.0]])


def test_a_closed_loop_disconnects_and_is_an_error():
    V, F = _ico(2)
    f = F[10]
    tri = np.array([[f[0], f[1]], [f[1], f[2]], [f[2], f[0]]])
    msg = r"disconnects the mesh: .* 1 component\(s\) into 2"
    with pytest.raises(CutError, match=msg):
        cut(V, F, tri)
    # the error names one of the loop's edges
    try:
        cut(V, F, tri)
    except CutError as exc:
        assert sorted(exc.indices[0].tolist()) in [sorted(e) for e in tri.tolist()]
    # a path across a grid from one side to the other disconnects it too
    Vg, Fg, idx = _grid(3)
    col = idx[:, 1]
    with pytest.raises(CutError, match="into 2"):
        cut(Vg, Fg, np.stack([col[:-1], col[1:]], axis=1))


def test_non_manifold_input_is_an_error():
    # two tetrahedra sharing one vertex: vertex 0 has two fans
    V = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1],
                  [-1, 0, 0], [0, -1, 0], [0, 0, -1.0]])
    T = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]])
    F = np.concatenate([T, np.where(T == 0, 0, T + 3)])
    with pytest.raises(errors.NonManifoldVertexError, match="vertex 0"):
        cut(V, F, [[1, 2]])
    # three faces on one edge
    V2 = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1.0]])
    F2 = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4]])
    with pytest.raises(errors.NonManifoldEdgeError, match=r"edge \[0, 1\]"):
        cut(V2, F2, [[0, 2]])


def test_weld_errors():
    V, F = _ico(1)
    c = cut(V, F, unique_edges(F)[0][:2])
    with pytest.raises(CutError, match="parent has"):
        weld(c.V, c.F, c.parent[:-1])
    bad = c.parent.copy()
    bad[bad == 3] = 0
    with pytest.raises(CutError, match="no copy"):
        weld(c.V, c.F, bad)


def test_inputs_not_modified():
    V, F = _ico(1)
    V0, F0 = V.copy(), F.copy()
    T = _random_tree(V, F, 10, 0)
    T0 = T.copy()
    cut(V, F, T)
    assert np.array_equal(V, V0) and np.array_equal(F, F0) and np.array_equal(T, T0)
