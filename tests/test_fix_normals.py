"""Repair of backward faces after pull-back (remesh.fix_normals): on a
decimated knight, coarse icosphere and Delaunay remeshes have faces whose
normals oppose the surface; the repair removes them and keeps the result a
closed genus-0 mesh pulled back exactly through the map."""

from __future__ import annotations

import importlib

import numpy as np
import pytest

import spherical
from remesh import delaunay_remesh, grid_remesh, interpolate, normal_flips, pull_back
from spherical import icosphere
from spherical.mesh.io import read_mesh
from spherical.mesh.validate import validate_mesh
from spherical.sphere.locate import SphereLocator

fix_module = importlib.import_module("remesh.fix_normals")


@pytest.fixture(scope="module")
def knight(request):
    from conftest import corpus_path

    V, F = read_mesh(corpus_path("good/decimated-knight.off"))
    m = spherical.parameterize((V, F))
    assert m.flipped == 0
    return m.V, m.F, m.S


def _sphere_dets(P, G):
    a, b, c = P[G[:, 0]], P[G[:, 1]], P[G[:, 2]]
    return np.einsum("ij,ij->i", a, np.cross(b, c))


@pytest.mark.parametrize("scheme", ["icosphere", "delaunay"])
def test_repair_removes_the_backward_faces(knight, scheme):
    V, F, S = knight
    copies = [x.copy() for x in (V, F, S)]

    def run(fix):
        # the repair alone: no points inserted for the distance to the surface
        if scheme == "icosphere":
            return grid_remesh(V, F, S, level=4, fix_normals=fix, samples=3000,
                               tolerance=None)
        return delaunay_remesh(V, F, S, 2500, fix_normals=fix, samples=3000,
                               tolerance=None)

    raw, fixed = run(False), run(True)
    # the case is real: without the repair some faces face backwards
    assert raw.report["normal_flips"] > 0
    assert "normal_fix" not in raw.report
    # the report lists them: each one's normal opposes the original face
    # under its centroid on the sphere, and no other face's does
    back = np.asarray(raw.report["backward_faces"])
    assert len(back) == raw.report["normal_flips"]
    c = raw.sphere[raw.F].sum(axis=1)
    under, _ = SphereLocator(S, F).locate(c / np.linalg.norm(c, axis=1)[:, None])
    n0 = np.cross(V[F[under, 1]] - V[F[under, 0]], V[F[under, 2]] - V[F[under, 0]])
    X = raw.V[raw.F]
    n1 = np.cross(X[:, 1] - X[:, 0], X[:, 2] - X[:, 0])
    assert np.array_equal(back, np.flatnonzero(np.einsum("ij,ij->i", n0, n1) <= 0))
    rep = fixed.report
    assert rep["normal_fix"]["initial"] == raw.report["normal_flips"]
    assert rep["normal_flips"] == rep["normal_fix"]["remaining"] == 0
    assert rep["backward_faces"] == []
    validate_mesh(fixed.V, fixed.F)  # still closed, manifold, genus 0
    assert rep["closed"] and rep["manifold"] and rep["genus"] == 0
    assert len(fixed.V) == len(raw.V) + rep["normal_fix"]["inserted"]
    # an independent count on the returned mesh agrees
    assert normal_flips(V, F, S, fixed.V, fixed.F, fixed.sphere) == 0
    # the returned sphere points are a positively wound triangulation and
    # every vertex is its sphere point pulled back through the map
    assert (_sphere_dets(fixed.sphere, fixed.F) > 0).all()
    assert np.allclose(interpolate(V, F, fixed.face, fixed.bary), fixed.V, atol=1e-12)
    assert np.allclose(pull_back(V, F, S, fixed.sphere).points, fixed.V, atol=1e-9)
    for a, b in zip((V, F, S), copies):
        assert np.array_equal(a, b)


def test_refinement_keeps_an_embedding(knight):
    # no flips and no moves: the backward faces are refined at once, which
    # exercises the edge splits; the result must stay a closed sphere
    # triangulation, pulled back exactly, whatever it leaves backward
    V, F, S = knight
    loc = SphereLocator(S, F)
    P, G = icosphere(4)
    pb = pull_back(V, F, S, P, locator=loc)
    P2, G2, X2, face2, bary2, rep = fix_module.fix_normals(
        V, F, P, G, pb.points, pb.face, pb.bary, locator=loc,
        max_rounds=3, max_flip_rounds=0, relocate=False)
    assert rep["inserted"] > 0 and rep["rounds"] >= 1
    assert len(P2) == len(P) + rep["inserted"]
    assert np.array_equal(P2[: len(P)], P)
    assert np.allclose(np.linalg.norm(P2, axis=1), 1.0)
    assert (_sphere_dets(P2, G2) > 0).all()
    validate_mesh(X2, G2)
    assert np.allclose(interpolate(V, F, face2, bary2), X2, atol=1e-12)
    assert rep["remaining"] == normal_flips(V, F, S, X2, G2, P2)
