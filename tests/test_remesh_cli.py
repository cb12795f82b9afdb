"""The ``spherical remesh`` subcommand, registered through an entry point."""

import json

import numpy as np
import pytest
from PIL import Image

from spherical.cli import main
from spherical.mesh.io import bundled_mesh, read_mesh
from spherical.mesh.validate import validate_mesh


def test_remesh_is_registered_by_entry_point(capsys):
    assert main(["--help"]) == 0
    assert "remesh" in capsys.readouterr().out


def test_remesh_grid_report_and_picture(tmp_path):
    out, rep, pic = tmp_path / "r.ply", tmp_path / "r.json", tmp_path / "r.png"
    # --tolerance 0: the grid's vertices only (no face of it faces backwards)
    assert main(["remesh", str(bundled_mesh()), "--grid", "icosphere:3", "-o",
                 str(out), "--report", str(rep), "--picture", str(pic), "-q",
                 "--tolerance", "0"]) == 0
    V, F = read_mesh(out)
    assert len(V) == 642 and len(F) == 1280
    validate_mesh(V, F)
    report = json.loads(rep.read_text())
    assert report["genus"] == 0 and report["closed"] and report["normal_flips"] == 0
    assert report["hausdorff"] < 0.02
    assert pic.stat().st_size > 10_000


def test_remesh_uv_and_delaunay(tmp_path, capsys):
    out = tmp_path / "uv.obj"
    assert main(["remesh", str(bundled_mesh()), "--grid", "uv:10x20", "-o",
                 str(out), "-q", "--tolerance", "0"]) == 0
    V, F = read_mesh(out)
    assert len(V) == 9 * 20 + 2
    out = tmp_path / "d.npz"
    assert main(["remesh", str(bundled_mesh()), "--delaunay", "800",
                 "--sampling", "area", "-o", str(out), "-q", "--tolerance", "0"]) == 0
    with np.load(out) as d:
        assert d["V"].shape == d["S"].shape == (800, 3)
        validate_mesh(d["V"], d["F"])
    # by default points are added where 800 are too few for the surface,
    # and the summary says how many
    out = tmp_path / "d2.npz"
    assert main(["remesh", str(bundled_mesh()), "--delaunay", "800",
                 "--sampling", "area", "-o", str(out)]) == 0
    assert "points added to follow the surface to 0.5%" in capsys.readouterr().out
    with np.load(out) as d:
        assert d["V"].shape == d["S"].shape and len(d["V"]) > 800
        validate_mesh(d["V"], d["F"])


def test_remesh_disk_chart(tmp_path):
    out, rep, pic = tmp_path / "c.ply", tmp_path / "c.json", tmp_path / "c.png"
    assert main(["remesh", str(bundled_mesh()), "--chart", "disk:24", "-o",
                 str(out), "--report", str(rep), "--picture", str(pic), "-q"]) == 0
    V, F = read_mesh(out)
    validate_mesh(V, F)  # closed, manifold, genus 0
    report = json.loads(rep.read_text())
    assert report["scheme"] == "disk:24" and report["sampling"] == "grid"
    assert report["atlas"]["flipped"] == 0 and "map" not in report
    assert report["closed"] and report["genus"] == 0 and report["vertices"] == len(V)
    assert report["hausdorff"] < 0.03
    assert pic.stat().st_size > 10_000


def test_remesh_chart_area_and_latlong(tmp_path):
    out = tmp_path / "a.npz"
    assert main(["remesh", str(bundled_mesh()), "--chart", "disk:16:area", "-o",
                 str(out), "-q"]) == 0
    with np.load(out) as d:
        assert "S" not in d  # a chart remesh has no spherical map
        validate_mesh(d["V"], d["F"])
    out, rep = tmp_path / "l.obj", tmp_path / "l.json"
    assert main(["remesh", str(bundled_mesh()), "--chart", "latlong:16", "-o",
                 str(out), "--report", str(rep), "-q"]) == 0
    validate_mesh(*read_mesh(out))
    report = json.loads(rep.read_text())
    assert "map" in report and report["atlas"]["flipped"] == 0


@pytest.mark.parametrize("args, word", [
    (["--grid", "hex:3"], "icosphere:K"),
    ([], "exactly one of"),
    (["--grid", "icosphere:2", "--delaunay", "100"], "exactly one of"),
    (["--grid", "icosphere:2", "--chart", "disk:8"], "exactly one of"),
    (["--chart", "disc:8"], "disk:N"),
    (["--chart", "disk:8:fibonacci"], "disk:N"),
    (["--chart", "disk:1"], "resolution must be 2 to 4096"),
    (["--grid", "icosphere:2", "--tolerance", "abc"], "not a number"),
    (["--grid", "icosphere:2", "--tolerance", "-1"], "percentage in [0, 100)"),
])
def test_remesh_bad_options_exit_2(tmp_path, capsys, args, word):
    out = tmp_path / "r.ply"
    assert main(["remesh", str(bundled_mesh()), *args, "-o", str(out), "-q"]) == 2
    assert word in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("scheme", [["--grid", "icosphere:2"], ["--chart", "disk:8"]])
def test_remesh_invalid_mesh_exit_2(tmp_path, corpus, capsys, scheme):
    out = tmp_path / "r.ply"
    assert main(["remesh", str(corpus("bad/torus_genus1.obj")), *scheme,
                 "-o", str(out), "-q"]) == 2
    assert "genus" in capsys.readouterr().err
    assert not out.exists()


def test_remesh_repairs_backward_faces_unless_told_not_to(tmp_path, corpus, capsys):
    knight = corpus("good/decimated-knight.off")
    counts = {}
    red = {}
    for flag in ([], ["--no-repair"]):
        out, rep = tmp_path / f"k{len(flag)}.ply", tmp_path / f"k{len(flag)}.json"
        pic = tmp_path / f"k{len(flag)}.png"
        assert main(["remesh", str(knight), "--grid", "icosphere:4", "-o", str(out),
                     "--report", str(rep), "--picture", str(pic)] + flag) == 0
        report = json.loads(rep.read_text())
        assert len(report["backward_faces"]) == report["normal_flips"]
        # the picture draws the backward faces red (the mesh itself is tan)
        img = np.asarray(Image.open(pic).convert("RGB")).astype(int)
        red[bool(flag)] = int(np.sum((img[..., 0] > 140) & (img[..., 1] < 90)
                                     & (img[..., 2] < 90)))
        assert report["genus"] == 0 and report["closed"]
        counts[bool(flag)] = report["normal_flips"]
        assert ("normal_fix" in report) is not bool(flag)
        assert f"{report['normal_flips']} faces facing backwards" in capsys.readouterr().out
    assert counts[True] > 0 and counts[False] == 0
    assert red[True] > 0 and red[False] == 0


def test_remesh_uses_the_balanced_map_by_default_and_says_why(tmp_path):
    # a thin-legged octopus: the remesh job's map is the balanced one (bounded
    # angles and areas), the report says so and why; a method named by the
    # user is kept as it is
    from spherical.mesh.io import write_mesh
    from spherical.mesh.shapes import octopus

    V, F = octopus(legs=6, length=3.0, r=0.12, edge=0.2)
    src = tmp_path / "octopus.ply"
    write_mesh(src, V, F)
    out, rep = tmp_path / "o.ply", tmp_path / "o.json"
    assert main(["remesh", str(src), "--grid", "icosphere:3", "-o", str(out),
                 "--report", str(rep), "-q"]) == 0
    report = json.loads(rep.read_text())
    assert report["map"]["method"] == "balanced" and report["map"]["flipped"] == 0
    assert report["map"]["reason"].startswith("remesh uses the balanced map by default")
    assert report["genus"] == 0 and report["closed"]
    from remesh import remeshing_map

    assert remeshing_map((V, F), method="progressive").method == "progressive"


def test_remesh_through_the_isometric_refinement_samples_thin_parts(tmp_path, corpus):
    # the knight's Tutte map crushes its head and legs (area ratios to 1e8):
    # an icosphere grid pulled back through it misses them; through the
    # isometric refinement of the same map it does not
    knight = corpus("good/decimated-knight.off")
    reports = {}
    for refine in ("none", "isometric"):
        out, rep = tmp_path / f"{refine}.ply", tmp_path / f"{refine}.json"
        # (no points added where the grid misses the surface: the maps alone)
        assert main(["remesh", str(knight), "--grid", "icosphere:4", "--method", "tutte",
                     "--refine", refine, "-o", str(out), "--report", str(rep),
                     "-q", "--tolerance", "0"]) == 0
        reports[refine] = json.loads(rep.read_text())
        assert reports[refine]["closed"] and reports[refine]["genus"] == 0
    iso = reports["isometric"]
    assert iso["map"]["refine"]["method"] == "isometric" and iso["map"]["flipped"] == 0
    assert "remeshing_map" not in iso["map"]
    assert iso["normal_flips"] == 0
    assert iso["hausdorff"] < 0.25 * reports["none"]["hausdorff"]
    assert iso["mean_distance"] < 0.25 * reports["none"]["mean_distance"]
