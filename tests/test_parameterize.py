"""parameterize(): every input form, method choice, and a report checked by hand."""

import json

import numpy as np
import pytest
import trimesh

from spherical import (
    MeshError,
    available_methods,
    bundled_mesh,
    errors,
    icosphere,
    parameterize,
)
from spherical.mesh.io import read_mesh


def independent_flips(S, F, orientation=1):
    det = np.linalg.det(S[F])  # rows a, b, c
    return int(np.sum(det * orientation <= 0))


def test_input_forms_give_the_same_map():
    V, F = read_mesh(bundled_mesh())
    a = parameterize(bundled_mesh(), method="kernel")
    b = parameterize((V, F), method="kernel")
    c = parameterize(V, F, method="kernel")
    d = parameterize(trimesh.Trimesh(V, F, process=False), method="kernel")
    for r in (b, c, d):
        assert np.array_equal(r.S, a.S)
    assert a.method == "kernel" and a.bijective


def test_auto_star_shaped_uses_kernel_with_reason():
    r = parameterize(bundled_mesh())
    assert r.method == "kernel" and r.report()["requested_method"] == "auto"
    assert "star-shaped" in r.report()["reason"]
    json.dumps(r.report(), allow_nan=False)


def test_auto_non_star_shaped_is_bijective(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    r = parameterize((V, F))
    assert r.method != "kernel" and "not star-shaped" in r.report()["reason"]
    assert np.allclose(np.linalg.norm(r.S, axis=1), 1.0, atol=1e-12)
    assert r.report()["flipped"] == independent_flips(r.S, F) == 0
    assert r.report()["collapsed"] == 0
    json.dumps(r.report(), allow_nan=False)


def test_inward_non_star_shaped_maps_relative_to_own_winding(corpus):
    V, F = read_mesh(corpus("good/decimated-knight.off"))
    r = parameterize((V, F[:, ::-1]))
    assert r.report()["orientation"] == "inward"
    assert independent_flips(r.S, F[:, ::-1], orientation=-1) == 0 == r.flips


def test_report_flip_count_is_independent(monkeypatch):
    from spherical.maps.result import finish

    def folding(check, **options):
        S = check.V / np.linalg.norm(check.V, axis=1)[:, None]
        S[3] = -S[3]
        return finish(check, S, method="kernel")

    monkeypatch.setattr("spherical.maps.kernel.kernel_map", folding)
    V, F = icosphere(2)
    r = parameterize(V * 2.0, F, method="kernel")
    assert r.report()["flipped"] == independent_flips(r.S, F) > 0
    assert not r.bijective
    assert any("not bijective" in w for w in r.report()["warnings"])


def test_method_returning_non_unit_vectors_is_an_internal_error(monkeypatch):
    from spherical.maps.result import finish

    monkeypatch.setattr("spherical.maps.kernel.kernel_map",
                        lambda check, **options: finish(check, 2 * check.V,
                                                        method="kernel"))
    V, F = icosphere(1)
    with pytest.raises(errors.MethodError, match="not unit vectors"):
        parameterize(V, F, method="kernel")


def test_errors():
    V, F = icosphere(1)
    with pytest.raises(ValueError, match="unknown method"):
        parameterize(V, F, method="nope")
    with pytest.raises(ValueError, match="takes no options"):
        parameterize(V, F, smooth=2)
    with pytest.raises(errors.ArrayShapeError, match="file path, a trimesh"):
        parameterize(42)
    with pytest.raises(MeshError, match="not closed"):
        parameterize(V, F[1:])
    assert "auto" in available_methods() and "kernel" in available_methods()


def test_save_formats(tmp_path):
    r = parameterize(bundled_mesh(), method="kernel")
    r.save(tmp_path / "m.npz")
    with np.load(tmp_path / "m.npz") as d:
        assert np.array_equal(d["S"], r.S) and np.array_equal(d["V"], r.V)
    r.save(tmp_path / "m.ply")
    S, F = read_mesh(tmp_path / "m.ply")
    assert np.array_equal(S, r.S) and np.array_equal(F, r.F)


def test_refine_area_halves_area_distortion_and_stays_bijective(corpus):
    V, F = read_mesh(corpus("good/spot.obj"))
    base = parameterize((V, F), method="tutte")
    ref = parameterize((V, F), method="tutte", refine="area")
    d0 = base.report()["distortion"]["mean_abs_log_area_ratio"]
    d1 = ref.report()["distortion"]["mean_abs_log_area_ratio"]
    assert ref.report()["refine"]["method"] == "area" and base.report()["refine"] is None
    assert d1 <= 0.5 * d0
    assert ref.report()["flipped"] == independent_flips(ref.S, F) == 0
    with pytest.raises(ValueError, match="unknown refinement"):
        parameterize((V, F), refine="angle")


def test_relax_method_reports_its_sweeps():
    V, F = icosphere(2)
    r = parameterize(V * [1.4, 1.0, 0.8], F, method="relax")
    assert r.report()["details"]["sweeps"] >= 1
    assert r.report()["flipped"] == independent_flips(r.S, F)


def test_auto_takes_the_two_hemisphere_map_where_the_tutte_map_collapses():
    from test_progressive import _octopus

    # refined to short edges (17k faces): the dense legs collapse in float64
    # under the clamped cotangent Tutte map
    V, F = _octopus(edge=0.1)
    r = parameterize((V, F))
    reason = r.report()["reason"]
    assert r.method == "hemispheres", reason
    assert "clamped cotangent Tutte map had 0 flipped and" in reason
    assert "two-hemisphere map is bijective" in reason
    assert r.report()["flipped"] == independent_flips(r.S, F) == 0
    a, b, c = (r.S[F[:, k]] for k in range(3))
    rel = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1) / (4 * np.pi / len(F))
    assert r.report()["collapsed"] == 0 and rel.min() > 1e-12
    # what auto used to return here: bijective too, but far more distorted
    p = parameterize((V, F), method="progressive")
    conf = r.report()["distortion"]["conformal"]["mean"]
    assert conf < 0.1 * p.report()["distortion"]["conformal"]["mean"]


def test_refine_none_means_none_even_for_a_job_with_a_default_refinement(monkeypatch):
    # no job has a default refinement today; one that had would still let
    # --refine none (refine="none") ask for none, while None takes its own
    from spherical.cli.common import refine_option
    from spherical.maps import registry
    from spherical.maps.parameterize import map_for_job

    monkeypatch.setitem(registry.JOBS, "map", registry.Job("tutte", "area", "test"))
    from spherical import icosphere

    mesh = icosphere(2)
    assert map_for_job(mesh, "map").refinement is not None
    assert map_for_job(mesh, "map", refine="none").refinement is None
    assert refine_option("none", job=True) == "none"
    assert refine_option("none") is None and refine_option(None, job=True) is None
