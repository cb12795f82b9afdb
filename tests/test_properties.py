"""Property tests: random genus-0 meshes through every method, random
corruptions through validation.

The meshes are convex hulls of random points (many shapes and aspect
ratios) and manifold3d CSG unions of overlapping solids (not star-shaped in
general), then randomly rotated, scaled (1e-8 to 1e8), translated (up to a
thousand times their size), relabelled (vertex and face order) and wound
either way.  Every method of the registry must return unit vectors and,
except ``relax`` (no guarantee: its count must be right), no flipped face by
an independent count, and must leave the caller's arrays untouched; the
kernel map may refuse a mesh that is not star-shaped.  Every corruption must
raise the one MeshError subclass that names it.

The number of examples is the Hypothesis profile's (``tests/conftest.py``):
``ci`` by default, ``long`` with ``SPHERICAL_HYPOTHESIS=long`` or
``pytest --hypothesis-profile=long``.
"""

from __future__ import annotations

import numpy as np
import pytest

hypothesis = pytest.importorskip("hypothesis")
from conftest import independent_flips  # noqa: E402
from hypothesis import assume, given, note, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402
from scipy.spatial import ConvexHull, QhullError  # noqa: E402
from scipy.spatial.transform import Rotation  # noqa: E402

from spherical import errors  # noqa: E402
from spherical.maps.parameterize import parameterize  # noqa: E402
from spherical.maps.registry import METHODS  # noqa: E402
from spherical.mesh.validate import validate_mesh  # noqa: E402

METHOD_NAMES = ["auto", *METHODS]


def _outward(P, F):
    c = P.mean(axis=0)
    a, b, d = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, d - a), a - c) < 0
    F = F.copy()
    F[inward] = F[inward][:, ::-1]
    return F


@st.composite
def hull_meshes(draw):
    """The convex hull of 4 to 60 random points, in one of several shapes."""
    n = draw(st.integers(4, 60))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    shape = draw(st.sampled_from(["ball", "sphere", "box", "needle", "slab"]))
    P = rng.normal(size=(n, 3))
    if shape == "sphere":
        P /= np.linalg.norm(P, axis=1)[:, None]
    elif shape == "box":
        P = rng.uniform(-1, 1, size=(n, 3))
    elif shape == "needle":
        P *= [8.0, 1.0, 1.0]
    elif shape == "slab":
        P *= [1.0, 1.0, 0.05]
    try:
        hull = ConvexHull(P)
    except QhullError:
        assume(False)
    used = np.unique(hull.simplices)
    remap = np.full(n, -1)
    remap[used] = np.arange(len(used))
    V = P[used]
    return V, _outward(V, remap[hull.simplices])


@st.composite
def csg_meshes(draw):
    """A manifold3d union of two overlapping solids (a cube, a sphere or a
    cylinder each, stretched and turned): genus 0, often not star-shaped."""
    import manifold3d as m3d

    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))

    def solid(kind):
        if kind == "cube":
            s = m3d.Manifold.cube(rng.uniform(0.3, 2.0, 3).tolist(), True)
        elif kind == "sphere":
            s = m3d.Manifold.sphere(float(rng.uniform(0.4, 1.2)),
                                    int(rng.integers(8, 17)))
        else:
            s = m3d.Manifold.cylinder(float(rng.uniform(0.5, 3.0)),
                                      float(rng.uniform(0.2, 0.8)), -1.0,
                                      int(rng.integers(6, 14)), True)
        return s.rotate(rng.uniform(0, 360, 3).tolist())

    kinds = draw(st.lists(st.sampled_from(["cube", "sphere", "cylinder"]),
                          min_size=2, max_size=2))
    a, b = solid(kinds[0]), solid(kinds[1])
    # b's centre moves inside a's bounding box, so the two overlap
    lo, hi = np.asarray(a.bounding_box()).reshape(2, 3)
    b = b.translate((rng.uniform(0.1, 0.9, 3) * (hi - lo) + lo).tolist())
    u = a + b
    assume(u.genus() == 0 and u.num_tri() > 0)
    mesh = u.to_mesh()
    V = np.asarray(mesh.vert_properties, dtype=np.float64)[:, :3]
    F = np.asarray(mesh.tri_verts, dtype=np.int64)
    return V, F


@st.composite
def genus0_meshes(draw):
    """A valid closed genus-0 mesh, moved, scaled, relabelled and wound at
    random; returns ``(V, F, how)``."""
    V, F = draw(st.one_of(hull_meshes(), csg_meshes()))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    size = float(np.linalg.norm(V.max(axis=0) - V.min(axis=0)))
    scale = 10.0 ** draw(st.floats(-8, 8))
    shift = 10.0 ** draw(st.floats(-3, 3)) * rng.normal(size=3)
    R = Rotation.random(random_state=rng).as_matrix()
    V = (V @ R.T + shift * size) * scale
    perm = rng.permutation(len(V))
    inv = np.empty_like(perm)
    inv[perm] = np.arange(len(V))
    V, F = V[perm], inv[F][rng.permutation(len(F))]
    inward = draw(st.booleans())
    if inward:
        F = F[:, ::-1]
    F = np.ascontiguousarray(F)
    try:
        validate_mesh(V, F)
    except errors.MeshError as exc:  # e.g. a sliver that rounding made flat
        note(f"not valid after the transform: {exc}")
        assume(False)
    return V, F, {"scale": scale, "inward": inward, "n": len(V)}


@pytest.mark.parametrize("method", METHOD_NAMES)
@given(mesh=genus0_meshes())
def test_every_method_maps_random_genus0_meshes(method, mesh):
    V, F, how = mesh
    V0, F0 = V.copy(), F.copy()
    note(f"{method} on {how}")
    try:
        r = parameterize(V, F, method=method)
    except errors.NotStarShaped:
        assert method == "kernel"  # the one method that may refuse a valid mesh
        return
    assert np.array_equal(V, V0) and np.array_equal(F, F0)  # inputs untouched
    assert np.array_equal(r.V, V) and np.array_equal(r.F, F)
    assert r.S.shape == V.shape
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    assert r.orientation == (-1 if how["inward"] else 1)
    flips = independent_flips(r.S, F, r.orientation)
    assert flips == r.flipped
    if method != "relax":
        assert flips == 0 and r.bijective, r.reason


# --- corruptions ------------------------------------------------------------------


def _drop_face(V, F, rng):
    return V, np.delete(F, rng.integers(len(F)), axis=0), errors.OpenBoundaryError


def _flip_face(V, F, rng):
    F = F.copy()
    i = rng.integers(len(F))
    F[i] = F[i, ::-1]
    return V, F, errors.OrientationError


def _duplicate_face(V, F, rng):
    i = rng.integers(len(F))
    extra = F[i][rng.permutation(3)]
    return V, np.vstack([F, extra]), errors.DuplicateFaceError


def _index_out_of_range(V, F, rng):
    F = F.copy()
    F[rng.integers(len(F)), rng.integers(3)] = (
        len(V) + rng.integers(0, 10**6) if rng.random() < 0.5 else -1 - rng.integers(9))
    return V, F, errors.FaceIndexError


def _not_finite(V, F, rng):
    V = V.copy()
    V[rng.integers(len(V)), rng.integers(3)] = rng.choice([np.nan, np.inf, -np.inf])
    return V, F, errors.NonFiniteError


def _repeated_index(V, F, rng):
    F = F.copy()
    i = rng.integers(len(F))
    F[i, 1] = F[i, 0]
    return V, F, errors.DegenerateFaceError


def _zero_area(V, F, rng):
    a, b, c = F[rng.integers(len(F))]
    V = V.copy()
    V[c] = V[a] + 0.5 * (V[b] - V[a])  # onto the opposite edge: no area left
    return V, F, errors.DegenerateFaceError


def _unreferenced(V, F, rng):
    return np.vstack([V, V.mean(axis=0)]), F, errors.UnreferencedVertexError


def _second_component(V, F, rng):
    size = np.ptp(V, axis=0).max()
    return (np.vstack([V, V + 3.0 * size]), np.vstack([F, F + len(V)]),
            errors.ComponentsError)


def _non_manifold_edge(V, F, rng):
    a, b, _ = F[rng.integers(len(F))]
    fin = V[[a, b]].mean(axis=0) + 0.1 * np.ptp(V, axis=0).max()
    return (np.vstack([V, fin]), np.vstack([F, [a, b, len(V)]]),
            errors.NonManifoldEdgeError)


def _huge(V, F, rng):
    return V * 1e200, F, errors.CoordinateRangeError


def _tiny(V, F, rng):
    return V * 1e-200, F, errors.CoordinateRangeError


def _two_columns(V, F, rng):
    return V[:, :2], F, errors.ArrayShapeError


def _float_faces(V, F, rng):
    return V, F.astype(np.float64), errors.ArrayShapeError


def _empty(V, F, rng):
    return V[:0], F[:0], errors.EmptyMeshError


CORRUPTIONS = [_drop_face, _flip_face, _duplicate_face, _index_out_of_range,
               _not_finite, _repeated_index, _zero_area, _unreferenced,
               _second_component, _non_manifold_edge, _huge, _tiny, _two_columns,
               _float_faces, _empty]


# validation is cheap: four times the profile's examples
@settings(max_examples=4 * settings.default.max_examples)
@given(mesh=genus0_meshes(), corrupt=st.sampled_from(CORRUPTIONS),
       seed=st.integers(0, 2**32 - 1))
def test_random_corruptions_raise_the_error_that_names_them(mesh, corrupt, seed):
    V, F, how = mesh
    Vb, Fb, expected = corrupt(V, F, np.random.default_rng(seed))
    note(f"{corrupt.__name__} on {how}")
    V0, F0 = Vb.copy(), Fb.copy()
    with pytest.raises(errors.MeshError) as info:
        validate_mesh(Vb, Fb)
    assert type(info.value) is expected, f"{type(info.value).__name__}: {info.value}"
    assert str(info.value)
    assert np.array_equal(Vb, V0, equal_nan=Vb.dtype.kind == "f") and np.array_equal(
        Fb, F0)
    # every method refuses it the same way, before any work
    with pytest.raises(expected):
        parameterize(Vb, Fb, method="tutte")
