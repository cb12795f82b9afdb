"""Every method on every valid mesh, the smallest ones included.

Reproducer (issue 19, 5): ``spherical map tet.obj --method hemispheres`` (4
vertices) exited 1 with ``MethodError: ... no level set ... gave two discs``;
all 91 failures of a random-mesh run had 4 to 7 vertices.  Where a method
cannot apply, it falls back as :data:`spherical.maps.policy.POLICY` says and
the warnings say so; the kernel map alone has no fallback and refuses a mesh
that is not star-shaped with :class:`spherical.NotStarShaped`.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import independent_flips
from scipy.spatial import ConvexHull

import spherical
from spherical import errors
from spherical.cli import main
from spherical.maps.parameterize import parameterize
from spherical.maps.registry import METHODS
from spherical.mesh.io import read_mesh, write_mesh

METHOD_NAMES = ["auto", *METHODS]


def bipyramid(k):
    """A k-gon bipyramid: k + 2 vertices (k = 3: 5, k = 4: the octahedron)."""
    t = np.linspace(0.0, 2.0 * np.pi, k, endpoint=False)
    V = np.vstack([np.c_[np.cos(t), np.sin(t), 0 * t], [0, 0, 1], [0, 0, -1.3]])
    F = [f for i in range(k) for f in ([i, (i + 1) % k, k], [(i + 1) % k, i, k + 1])]
    return V, np.array(F)


def hull(P):
    """The convex hull of points, faces wound outward."""
    F = ConvexHull(P).simplices.copy()
    c = P.mean(axis=0)
    a, b, d = P[F[:, 0]], P[F[:, 1]], P[F[:, 2]]
    inward = np.einsum("ij,ij->i", np.cross(b - a, d - a), a - c) < 0
    F[inward] = F[inward][:, ::-1]
    return P, F


def small_meshes():
    """Meshes of 4 to 7 vertices: the solids, random hulls, dented hulls."""
    out = {"tetrahedron": spherical.icosphere(0, base="tetrahedron"),
           "octahedron": spherical.icosphere(0, base="octahedron")}
    for k in (3, 5):
        out[f"bipyramid{k + 2}"] = bipyramid(k)
    rng = np.random.default_rng(19)
    for n in range(4, 8):
        for j in range(2):
            while True:
                P = rng.normal(size=(n, 3))
                V, F = hull(P)
                if len(np.unique(F)) == n:
                    break
            out[f"hull{n}_{j}"] = (V, F)
            if n >= 5:  # one vertex pushed in: the mesh is no longer convex
                W = V.copy()
                W[0] = 0.2 * W[0] + 0.8 * W.mean(axis=0)
                out[f"dented{n}_{j}"] = (W, F)
    return out


MESHES = small_meshes()


def _check(r, V, F, method):
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    flips = independent_flips(r.S, F, r.orientation)
    assert flips == r.flipped
    if method != "relax":  # the one method without a guarantee
        assert flips == 0 and r.bijective


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_every_method_maps_every_tiny_mesh(method):
    refused = 0
    meshes = MESHES
    if method == "relax":  # a second per mesh (fixed steps): the solids, two hulls
        meshes = {k: v for k, v in MESHES.items()
                  if not k.startswith(("hull", "dented")) or k in ("hull4_0", "dented6_0")}
    for name, (V, F) in meshes.items():
        for winding in (F, F[:, ::-1]):
            V0, W0 = V.copy(), winding.copy()
            try:
                r = parameterize(V, winding, method=method)
            except errors.NotStarShaped:
                # the kernel map has no fallback: a dented hull has no kernel
                assert method == "kernel" and name.startswith("dented"), name
                refused += 1
                continue
            _check(r, V, winding, method)
            assert np.array_equal(V, V0) and np.array_equal(winding, W0)
            if r.method != method and method != "auto":
                # a fallback outside auto is said in the warnings
                assert any("fell back to" in w for w in r.warnings), (name, r.warnings)
    assert refused < len(meshes)


@pytest.mark.parametrize("name", ["kernel_map", "tutte_map", "hemispheres_map",
                                  "conformal_map", "progressive_map", "relax_map"])
def test_the_method_functions_map_the_tetrahedron(name):
    V, F = MESHES["tetrahedron"]
    r = getattr(spherical, name)(V, F)
    _check(r, V, F, "relax" if name == "relax_map" else name)


@pytest.mark.parametrize("method", METHOD_NAMES)
def test_the_command_maps_the_tetrahedron_with_every_method(tmp_path, capsys, method):
    V, F = MESHES["tetrahedron"]
    mesh = tmp_path / "tet.obj"
    write_mesh(mesh, V, F)
    out, rep = tmp_path / "t.ply", tmp_path / "r.json"
    assert main(["map", str(mesh), "--method", method, "-o", str(out),
                 "--report", str(rep), "-q"]) == 0
    S, F2 = read_mesh(out)
    assert np.array_equal(F2, F)
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0, atol=1e-12)
    report = json.loads(rep.read_text())
    assert report["flipped"] == independent_flips(S, F) == 0
    assert report["requested_method"] == method
    if report["method"] != method and method != "auto":
        assert "fell back to" in capsys.readouterr().err


@pytest.mark.parametrize("refine", ["area", "isometric"])
def test_the_refinements_take_the_smallest_maps(refine):
    for name in ("tetrahedron", "bipyramid5", "octahedron"):
        V, F = MESHES[name]
        r = parameterize(V, F, refine=refine)
        _check(r, V, F, "auto")


def test_cutting_and_remeshing_the_tetrahedron(tmp_path):
    V, F = MESHES["tetrahedron"]
    mesh = tmp_path / "tet.obj"
    write_mesh(mesh, V, F)
    for args in (["uv", mesh, "-o", tmp_path / "u.obj", "-q"],
                 ["uv", mesh, "--layout", "disk", "-o", tmp_path / "d.obj", "-q"],
                 ["remesh", mesh, "--grid", "icosphere:1", "-o", tmp_path / "g.ply",
                  "-q"],
                 ["remesh", mesh, "--delaunay", "20", "-o", tmp_path / "l.ply", "-q"],
                 ["remesh", mesh, "--chart", "disk:8", "-o", tmp_path / "c.ply", "-q"],
                 ["correspond", mesh, mesh, "-o", tmp_path / "c.npz", "-q"],
                 ["morph", mesh, mesh, "--frames", "2", "-o", tmp_path / "m", "-q"]):
        assert main([str(a) for a in args]) == 0, args
