"""Cleaning on request: unreferenced vertices dropped, exactly coincident ones
merged, nothing else, with counts and the index map; errors point to it."""

import numpy as np
import pytest
import pyvista as pv
from conftest import independent_flips

import spherical
from spherical import errors
from spherical.mesh.clean import clean_mesh, prepare_clean
from spherical.mesh.io import read_mesh


def _with_strays(V, F, k, seed=0):
    """Like pymeshlab's airplane.obj: ``k`` vertices no face uses, after the
    surface's own (and one in between)."""
    rng = np.random.default_rng(seed)
    extra = rng.normal(size=(k, 3))
    V2 = np.vstack([V[:5], extra[:1], V[5:], extra[1:]])
    F2 = np.where(F >= 5, F + 1, F)
    return V2, F2


def test_unreferenced_vertices_are_dropped_and_counted(corpus):
    V, F = read_mesh(corpus("good/bumpy.off"))
    V2, F2 = _with_strays(V, F, 1617)
    with pytest.raises(errors.UnreferencedVertexError, match=r"1617 vertices.*clean=True"):
        spherical.parameterize(V2, F2)
    Vc, Fc = V2.copy(), F2.copy()
    r = clean_mesh(V2, F2)
    assert np.array_equal(V2, Vc) and np.array_equal(F2, Fc)  # inputs untouched
    assert (r.dropped, r.merged) == (1617, 0)
    assert np.array_equal(r.V, V) and np.array_equal(r.F, F)
    assert r.index[5] == -1 and np.count_nonzero(r.index < 0) == 1617
    kept = r.index >= 0
    assert np.array_equal(r.V[r.index[kept]], V2[kept])
    m = spherical.parameterize(V2, F2, clean=True)
    assert len(m.V) == len(V) and independent_flips(m.S, m.F) == 0
    rep = m.report()
    assert rep["options"]["clean"]["dropped"] == 1617
    assert rep["options"]["clean"]["index"] == r.index.tolist()
    assert any("dropped 1617 vertices" in w for w in rep["warnings"])


def test_coincident_seam_vertices_of_a_pyvista_cylinder_are_merged():
    cyl = pv.Cylinder(resolution=24).triangulate()
    with pytest.raises(errors.ComponentsError,
                       match=r"touch at \d+ exactly coincident vertices.*clean=True"):
        spherical.parameterize(cyl)
    m = spherical.parameterize(cyl, clean=True)
    c = m.options["clean"]
    assert c["dropped"] == 0 and c["merged"] == cyl.n_points - len(m.V) > 0
    assert m.flipped == 0
    info = spherical.mesh_info(m.V, m.F)
    assert info["components"] == 1 and info["genus"] == 0


def test_a_seam_stored_twice_points_to_clean():
    V, F = spherical.uv_sphere(8, 12)
    # open the sphere along a meridian: the vertices of one side get copies
    x = V[:, 0]
    y = V[:, 1]
    on_seam = (np.abs(y) < 1e-12) & (x > 1e-12)
    copies = np.flatnonzero(on_seam)
    new = {int(v): len(V) + i for i, v in enumerate(copies)}
    C = V[F].mean(axis=1)
    side = C[:, 1] < 0
    F2 = F.copy()
    for f in np.flatnonzero(side):
        F2[f] = [new.get(int(v), int(v)) for v in F[f]]
    V2 = np.vstack([V, V[copies]])
    with pytest.raises(errors.OpenBoundaryError, match=r"lie exactly on other vertices.*clean=True"):
        spherical.validate_mesh(V2, F2)
    check, r = prepare_clean(V2, F2)
    assert r.merged == len(copies) and r.dropped == 0
    assert len(check.V) == len(V)


def test_only_exact_coincidence_is_merged_and_faces_are_kept():
    V, F = spherical.icosphere(1)
    V2 = np.vstack([V, V[3] + 1e-12, V[7] * np.array([1, 1, 1.0])])
    F2 = F.copy()
    f = int(np.flatnonzero((F == 7).any(axis=1))[0])
    F2[f] = np.where(F[f] == 7, len(V) + 1, F[f])  # one face uses the exact twin
    r = clean_mesh(V2, F2)
    assert r.merged == 1 and r.dropped == 1  # the near twin is unused
    assert np.array_equal(r.F, F) and len(r.F) == len(F2)
    V3 = np.vstack([V, V[3] + 1e-12])
    F3 = np.where(F == 3, len(V), F)  # every face uses the near twin instead
    r3 = clean_mesh(V3, F3)
    assert r3.merged == 0 and r3.dropped == 1  # vertex 3 itself is now unused
    assert np.array_equal(r3.V[r3.index[len(V)]], V3[len(V)])  # not moved


def test_negative_zero_is_the_same_position():
    V = np.array([[0.0, 0, 1], [1, 0, 0], [0, 1, 0], [-0.0, 0, 1]])
    F = np.array([[0, 1, 2], [3, 2, 1]])
    assert clean_mesh(V, F).merged == 1


def test_clean_on_a_valid_mesh_changes_nothing():
    V, F = spherical.icosphere(2)
    check = spherical.prepare(V, F)
    same, r = prepare_clean(check)
    assert same is check and not r.changed
    m = spherical.parameterize(check, clean=True)
    assert m.options["clean"]["dropped"] == 0 and m.options["clean"]["merged"] == 0
    assert not any(w.startswith("cleaned") for w in m.warnings)
