"""The second repair of backward faces: flips, longest-edge bisection and
conforming to the original's vertices and edges (remesh.conform_repair)."""

import numpy as np
import pytest

from remesh import normal_flips
from remesh.conform_repair import conforming_repair
from spherical import icosphere
from spherical.mesh.validate import validate_mesh
from spherical.sphere.locate import SphereLocator
from spherical.sphere.pull_back import pull_back


def _sphere_dets(P, G):
    a, b, c = P[G[:, 0]], P[G[:, 1]], P[G[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c))


@pytest.fixture(scope="module")
def creature():
    # a ball with bent thin limbs, coarse enough to map in a second
    from remesh import remeshing_map
    from spherical.mesh import shapes

    m = remeshing_map(shapes.creature(1, edge=0.3))
    return m.V, m.F, m.S


@pytest.fixture(scope="module")
def pulled(creature):
    V, F, S = creature
    loc = SphereLocator(S, F)
    P, G = icosphere(4)
    pb = pull_back(V, F, S, P, locator=loc)
    return loc, P, G, pb


def test_the_repair_leaves_no_backward_face_on_bent_thin_limbs(creature, pulled):
    V, F, S = creature
    loc, P, G, pb = pulled
    before = normal_flips(V, F, S, pb.points, G, P)
    assert before > 0                                   # the case is real
    P2, G2, X2, face2, bary2, rep = conforming_repair(
        V, F, P, G, pb.points, pb.face, pb.bary, locator=loc, S=S)
    assert rep["initial"] == before
    assert rep["remaining"] == normal_flips(V, F, S, X2, G2, P2) == 0
    validate_mesh(X2, G2)                               # closed, manifold, genus 0
    assert (_sphere_dets(P2, G2) > 0).all()
    # the grid's points first, unchanged but for the corners it moved
    assert np.sum(np.any(P2[: len(P)] != P, axis=1)) <= rep["moved"]
    assert np.allclose(pull_back(V, F, S, P2).points, X2, atol=1e-9)


@pytest.mark.parametrize("kw", [{"max_rounds": 0}, {"max_rounds": 1, "relocate": False},
                                {"max_rounds": 2, "max_flip_rounds": 0}])
def test_the_repair_never_adds_backward_faces(creature, pulled, kw):
    # however little the repair may do, it leaves at most the backward faces
    # it was given and keeps a closed genus-0 embedding
    V, F, S = creature
    loc, P, G, pb = pulled
    before = normal_flips(V, F, S, pb.points, G, P)
    P2, G2, X2, face2, bary2, rep = conforming_repair(
        V, F, P, G, pb.points, pb.face, pb.bary, locator=loc, S=S, **kw)
    after = normal_flips(V, F, S, X2, G2, P2)
    assert rep["initial"] == before and rep["remaining"] == after <= before
    assert (_sphere_dets(P2, G2) > 0).all()
    validate_mesh(X2, G2)


def test_an_open_triangulation_is_left_alone(creature, pulled):
    V, F, S = creature
    loc, P, G, pb = pulled
    out = conforming_repair(V, F, P, G[1:], pb.points, pb.face, pb.bary,
                            locator=loc, S=S)
    rep = out[-1]
    assert rep["skipped"] == "the triangulation is not closed: 3 boundary edges"
    assert np.array_equal(out[1], G[1:]) and np.array_equal(out[0], P)


def test_conform_to_original_inserts_the_original_vertices_and_edges():
    from remesh.conform_original import conform_to_original
    from remesh.pulled_triangulation import PulledTriangulation, half_edge_twins

    S, F = icosphere(1)
    loc = SphereLocator(S, F)
    # the coarse icosphere's vertices are original ones, its edges are not:
    # each is cut where an original edge crosses it
    P, G = icosphere(0)
    pb = pull_back(S, F, S, P, locator=loc)
    T = PulledTriangulation(S, F, P, G, pb.points, pb.face, pb.bary, locator=loc, S=S)
    known = np.full(len(S), -1)
    added, finished = conform_to_original(T, np.arange(len(F)), known)
    assert finished and added > 0 and (known >= 0).all()
    assert len(T.P) < 2 * len(S)                      # bounded work
    assert np.allclose(T.P[known], S)                # each at its sphere point
    assert (_sphere_dets(T.P, T.G) > 0).all()
    half_edge_twins(T.G)                              # closed and manifold
    # every original edge is now a chain of new edges, so every new edge
    # lies in one original face: both its ends are in the closed face under
    # its midpoint
    E = np.concatenate([T.G[:, [0, 1]], T.G[:, [1, 2]], T.G[:, [2, 0]]])
    mid = T.P[E].sum(axis=1)
    under, _ = loc.locate(mid / np.linalg.norm(mid, axis=1)[:, None])
    for j in range(2):
        for k in range(3):
            u, w = S[F[under, k]], S[F[under, (k + 1) % 3]]
            assert (np.einsum("ij,ij->i", T.P[E[:, j]], np.cross(u, w)) > -1e-12).all()
    assert len(T.backward()) == 0
    # a budget of nothing gives up, leaving an embedding
    T2 = PulledTriangulation(S, F, P, G, pb.points, pb.face, pb.bary, locator=loc, S=S)
    _, finished = conform_to_original(T2, np.arange(len(F)), budget=0)
    assert not finished
    assert (_sphere_dets(T2.P, T2.G) > 0).all()
    half_edge_twins(T2.G)


def test_cavities_around_backward_faces_are_triangulated_again(creature, pulled):
    from remesh.cavity import retriangulate_backward

    V, F, S = creature
    loc, P, G, pb = pulled
    before = normal_flips(V, F, S, pb.points, G, P)
    args = [x.copy() for x in (P, G, pb.points, pb.face, pb.bary)]
    P2, G2, X2, face2, bary2, rep = retriangulate_backward(
        V, F, S, P, G, pb.points, pb.face, pb.bary, locator=loc)
    for a, b in zip(args, (P, G, pb.points, pb.face, pb.bary)):
        assert np.array_equal(a, b)                     # inputs untouched
    assert rep["initial"] == before > 0
    assert rep["replaced"] > 0
    assert rep["remaining"] == normal_flips(V, F, S, X2, G2, P2) < before
    # the inner vertices of the cavities are gone, every other one is used
    assert len(P2) == len(P) + rep["added"] - rep["removed"] and rep["removed"] > 0
    assert np.array_equal(np.unique(G2), np.arange(len(P2)))
    validate_mesh(X2, G2)                               # closed, manifold, genus 0
    assert len(G2) == 2 * len(P2) - 4
    assert (_sphere_dets(P2, G2) > 0).all()
    assert np.allclose(pull_back(V, F, S, P2).points, X2, atol=1e-9)


def test_polygon_triangulation_keeps_to_the_allowed_triangles():
    from remesh.cavity import _triangulate_polygon

    tri = np.array([(i, m, j) for i in range(5) for m in range(i + 1, 5)
                    for j in range(m + 1, 5)])
    score = np.ones(len(tri))
    score[0] = 5.0                                   # (0, 1, 2)
    value, out = _triangulate_polygon(np.arange(5), np.ones(len(tri), bool), score, tri)
    assert len(out) == 3 and value == 1.0
    # the three triangles tile the pentagon: their diagonals are two, distinct
    edges = {frozenset(e) for t in out for e in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
    assert len(edges) == 5 + 2
    # only the fan from vertex 1 allowed: it is found
    fan1 = {(0, 1, 4), (1, 2, 3), (1, 3, 4)}
    ok = np.array([tuple(t) in fan1 for t in tri.tolist()])
    value, out = _triangulate_polygon(np.arange(5), ok, score, tri)
    assert {tuple(sorted(t)) for t in out} == fan1
    assert _triangulate_polygon(np.arange(5), np.zeros(len(tri), bool), score, tri) is None


def test_a_vertex_inside_is_kept_when_the_polygon_alone_cannot_be_filled():
    from remesh.cavity import _chain_table, _triangulate_around, _triple_tables

    # a square whose two diagonals are both forbidden: only a fan around a
    # point inside fills it
    k = 4
    tri = np.array([(i, m, j) for i in range(k) for m in range(i + 1, k)
                    for j in range(m + 1, k)])
    _, sc3 = _triple_tables(k, np.zeros(len(tri), bool), np.ones(len(tri)), tri)
    W, C = _chain_table(k, sc3)
    assert W[0, k - 1] == -np.inf
    okq = np.zeros((k, k), bool)
    scq = np.full((k, k), -np.inf)
    for b in range(k):
        okq[b, (b + 1) % k] = True
        scq[b, (b + 1) % k] = 0.5
    value, tris, fan = _triangulate_around(k, W, C, okq, scq)
    assert value == 0.5 and tris == []
    assert sorted(fan) == [(0, 1), (1, 2), (2, 3), (3, 0)]


def test_a_cavity_with_a_hole_or_a_pinch_is_grown_into_a_disc():
    from remesh.cavity import _as_disc, _boundary_cycle

    _, G = icosphere(3)
    star = np.flatnonzero((G == 0).any(axis=1))             # faces round vertex 0
    ring = np.unique(G[star])
    two = np.flatnonzero(np.isin(G, ring).any(axis=1))      # two rings round it
    annulus = np.setdiff1d(two, star)
    assert _boundary_cycle(G, annulus) is None              # two boundary loops
    disc = _as_disc(G, annulus)
    assert np.array_equal(disc, two) and _boundary_cycle(G, disc) is not None
    # two faces sharing only a vertex: the boundary pinches there
    f0 = star[0]
    shares = (np.isin(G, G[f0]).sum(axis=1) == 1)
    f1 = int(np.flatnonzero(shares)[0])
    pinched = np.array([f0, f1])
    assert _boundary_cycle(G, pinched) is None
    grown = _as_disc(G, pinched)
    assert _boundary_cycle(G, grown) is not None and np.isin(pinched, grown).all()


def test_the_cavity_step_reads_an_inward_wound_original_the_same_way(creature, pulled):
    # the sphere triangulation is wound outward on the sphere whatever the
    # original's winding: the same repair must come out of the reversed mesh
    from remesh.cavity import retriangulate_backward

    V, F, S = creature
    loc, P, G, pb = pulled
    ref = retriangulate_backward(V, F, S, P, G, pb.points, pb.face, pb.bary,
                                 locator=loc)
    Fi = F[:, ::-1].copy()
    loci = SphereLocator(S, Fi, orientation=-1)
    pbi = pull_back(V, Fi, S, P, locator=loci, orientation=-1)
    inv = retriangulate_backward(V, Fi, S, P, G, pbi.points, pbi.face, pbi.bary,
                                 locator=loci, orientation=-1)
    assert inv[-1] == ref[-1] and inv[-1]["initial"] > 0
    assert np.array_equal(inv[1], ref[1])
