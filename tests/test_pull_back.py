"""The barycentric pull-back core (spherical.sphere.pull_back): exact on the
vertices and on linear attributes, points on the surface, inputs untouched,
every error path; remesh and morphing use this one core."""

import numpy as np
import pytest

from remesh import fibonacci_sphere
from spherical import errors, icosphere
from spherical.sphere.locate import SphereLocator
from spherical.sphere.pull_back import (
    PullBack,
    check_attributes,
    interpolate,
    pull_back,
)


@pytest.fixture(scope="module")
def blob():
    # a bumpy sphere, star-shaped about the origin: the icosphere it was
    # made from is a bijective spherical map of it
    S, F = icosphere(3)
    V = S * (1.0 + 0.3 * np.sin(3 * S[:, :1]) * np.cos(2 * S[:, 1:2]))
    return V, F, S


def diag(V):
    return float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))


def test_pull_back_of_the_vertices_reproduces_them(blob):
    V, F, S = blob
    pb = pull_back(V, F, S, S)
    assert np.abs(pb.points - V).max() < 1e-9 * diag(V)
    assert (pb.bary >= 0).all() and np.allclose(pb.bary.sum(axis=1), 1.0)


def test_linear_attribute_is_reproduced_exactly(blob):
    V, F, S = blob
    A = np.array([[1.0, -2.0, 0.5], [0.3, 0.0, 4.0]])
    f = V @ A.T + np.array([7.0, -1.0])
    P = fibonacci_sphere(3000)
    pb = pull_back(V, F, S, P, attributes={"f": f, "x": V[:, 0]})
    assert np.allclose(pb.attributes["f"], pb.points @ A.T + [7.0, -1.0],
                       rtol=0, atol=1e-12)
    assert np.allclose(pb.attributes["x"], pb.points[:, 0], atol=1e-13)
    # every pulled-back point lies on its face's 3D triangle
    assert np.allclose(np.einsum("qc,qcj->qj", pb.bary, V[F[pb.face]]), pb.points)


def test_pull_back_does_not_modify_inputs(blob):
    V, F, S = blob
    copies = [x.copy() for x in (V, F, S)]
    P = fibonacci_sphere(100)
    Pc = P.copy()
    pull_back(V, F, S, P)
    for a, b in zip((V, F, S, P), copies + [Pc]):
        assert np.array_equal(a, b)


def test_pull_back_identity():
    S, F = icosphere(2)
    V = S * 2.0 + 1.0
    pb = pull_back(V, F, S, S)
    assert isinstance(pb, PullBack) and pb.attributes == {}
    assert np.allclose(pb.points, V)


def test_inward_winding_and_a_reused_locator(blob):
    V, F, S = blob
    P = fibonacci_sphere(500)
    out = pull_back(V, F, S, P)
    Fi = F[:, ::-1].copy()
    inward = pull_back(V, Fi, S, P, orientation=-1)
    assert np.allclose(inward.points, out.points, atol=1e-12)
    loc = SphereLocator(S, F)
    again = pull_back(V, F, S, P, locator=loc)
    assert np.array_equal(again.face, out.face)
    assert np.array_equal(again.points, out.points)


def test_interpolate_scalars_and_vectors():
    F = np.array([[0, 1, 2], [0, 2, 3]])
    values = np.array([[0.0, 1.0], [1.0, 3.0], [2.0, 5.0], [3.0, 7.0]])
    bary = np.array([[1.0, 0.0, 0.0], [0.2, 0.3, 0.5], [0.0, 0.5, 0.5]])
    face = np.array([0, 0, 1])
    out = interpolate(values, F, face, bary)
    assert out.shape == (3, 2)
    assert np.allclose(out[:, 0], [0.0, 0.3 + 1.0, 2.5])
    assert np.allclose(out[:, 1], 2 * out[:, 0] + 1)  # affine values stay affine
    assert np.allclose(interpolate(values[:, 0], F, face, bary), out[:, 0])


def test_errors(blob):
    V, F, S = blob
    P = fibonacci_sphere(10)
    with pytest.raises(errors.ArrayShapeError, match="S must have the shape of V"):
        pull_back(V, F, S[:-1], P)
    with pytest.raises(errors.ArrayShapeError, match=r"Q must have shape \(q, 3\)"):
        pull_back(V, F, S, P[:, :2])
    Q = P.copy()
    Q[[3, 7]] = np.nan
    with pytest.raises(errors.NonFiniteError, match="2 query points are not finite, "
                       "first at rows 3, 7") as info:
        pull_back(V, F, S, Q)
    assert info.value.indices.tolist() == [3, 7]
    with pytest.raises(errors.ArrayShapeError, match="attribute 'c' has 3 rows"):
        pull_back(V, F, S, P, attributes={"c": np.zeros(3)})
    with pytest.raises(errors.FaceIndexError):
        pull_back(V, F + len(V), S, P)


def test_check_attributes_copies_the_dict():
    a = {"x": np.arange(4.0)}
    out = check_attributes(a, 4)
    assert out == a and out is not a
    assert check_attributes(None, 4) == {}


def test_one_core_for_remesh_and_the_sphere_floor():
    import importlib

    import remesh
    import spherical

    core = importlib.import_module("spherical.sphere.pull_back")

    for name in ("PullBack", "pull_back", "interpolate"):
        assert getattr(remesh, name) is getattr(core, name) is getattr(spherical, name)
