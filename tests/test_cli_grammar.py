"""One grammar for the command line (issue 18, item 4): the same flag means
the same thing in every subcommand, every input error is exit status 2 with
one ``error:`` line, and ``--clean`` maps a mesh with unreferenced vertices."""

import argparse
import json

import numpy as np
import pytest

from spherical.cli import build_parser, main
from spherical.cli.common import REFINEMENTS
from spherical.maps.registry import JOBS, method_names
from spherical.mesh.icosphere import icosphere
from spherical.mesh.io import read_mesh, write_mesh

#: The subcommands that make a spherical map, and the job of each.
MAPPING = {"map": "map", "batch": "batch", "remesh": "remesh", "uv": "uv",
           "correspond": "correspond", "morph": "morph"}
#: The subcommands that read a mesh and can clean it first.
CLEANING = ("info", "map", "batch", "remesh", "uv", "correspond", "morph")


def _subparsers():
    parser = build_parser()
    sub = next(a for a in parser._actions
               if isinstance(a, argparse._SubParsersAction))
    return sub.choices


def _options(p):
    """The sub-parser's actions by option string."""
    return {s: a for a in p._actions for s in a.option_strings}


def test_every_subcommand_is_listed():
    assert set(_subparsers()) >= {"info", "map", "sphere", "batch", "correspond",
                                  "morph", "uv", "remesh"}


def test_shared_flags_mean_the_same_in_every_subcommand(capsys):
    subs = _subparsers()
    helps = {}
    for name, p in subs.items():
        assert main([name, "--help"]) == 0
        helps[name] = capsys.readouterr().out
        opts = _options(p)
        # -q everywhere, the same flag
        q = opts["-q"]
        assert opts["--quiet"] is q and q.nargs == 0 and q.default is False
        helps.setdefault("-q", q.help)
        assert q.help == helps["-q"], name
        if name != "info":  # every command that writes takes -o
            assert "-o" in opts, name
        if name in MAPPING:
            m = opts["--method"]
            assert tuple(m.choices) == tuple(method_names()), name
            assert m.default is None  # the job's default, shown in the help
            assert f"(default: {JOBS[MAPPING[name]].method}, the " \
                   f"{MAPPING[name]} job's map" in " ".join(m.help.split()), name
            assert "--method NAME" in " ".join(helps[name].split())
        else:
            assert "--method" not in opts, name
        if "--refine" in opts:
            r = opts["--refine"]
            assert tuple(r.choices) == REFINEMENTS, name
            assert "(default: none, the" in " ".join(r.help.split()), name
        if name in CLEANING:
            assert opts["--clean"].help == _options(subs["map"])["--clean"].help
        for flag, start in (("--report", "write "), ("--force",
                                                     "write over outputs")):
            if flag in opts:
                assert opts[flag].help.startswith(start), (name, flag)
        if "-o" in opts and opts["-o"].required is False:
            # a default output: an existing one is an error unless --force
            assert "--force" in opts, name
            assert "unless --force" in " ".join(opts["-o"].help.split()), name
    # --refine wherever a map is made from a mesh file
    for name in MAPPING:
        assert "--refine" in _options(subs[name]), name


def _bad_mesh(path):
    """An icosphere followed by 1,617 vertices that belong to no face (as
    pymeshlab's airplane.obj carries)."""
    V, F = icosphere(3)
    extra = np.random.default_rng(0).normal(size=(1617, 3)) * 2
    write_mesh(path, np.vstack([V, extra]), F)
    return V, F


def _bad_inputs(d):
    bad = d / "airplane.obj"
    _bad_mesh(bad)
    good = d / "good.ply"
    write_mesh(good, *icosphere(2))
    return {
        "info": ["info", str(bad)],
        "map": ["map", str(bad), "-o", str(d / "o.ply")],
        "sphere": ["sphere", "--subdivisions", "-1", "-o", str(d / "s.ply")],
        "batch": ["batch", str(d / "nothing" / "*.obj"), "-o", str(d / "out")],
        "correspond": ["correspond", str(bad), str(good), "-o", str(d / "c.npz")],
        "morph": ["morph", str(bad), str(good), "-o", str(d / "m")],
        "uv": ["uv", str(bad), "-o", str(d / "u.obj")],
        "remesh": ["remesh", str(bad), "--grid", "icosphere:2", "-o",
                   str(d / "r.ply")],
    }


def test_every_subcommand_exits_2_with_an_error_line_on_bad_input(tmp_path,
                                                                  capsys):
    cases = _bad_inputs(tmp_path)
    assert set(cases) >= set(_subparsers())
    for name, argv in cases.items():
        assert main(argv) == 2, name
        err = capsys.readouterr().err
        lines = [x for x in err.splitlines() if x.startswith("error:")]
        assert len(lines) == 1, (name, err)
        assert "internal failure" not in err and "Traceback" not in err, name
        if "airplane.obj" in argv[1]:
            # the command's advice names the flag, not the keyword argument
            assert "1617 vertices belong to no face" in lines[0], name
            assert "--clean" in lines[0] and "clean=True" not in lines[0], name
    for p in ("o.ply", "c.npz", "u.obj", "r.ply", "s.ply", "m"):
        assert not (tmp_path / p).exists()


def test_sphere_with_negative_subdivisions_exits_2(capsys):
    assert main(["sphere", "--subdivisions", "-1"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("error: ")
    assert "--subdivisions" in err[0] and "internal failure" not in err[0]


def test_info_exits_2_on_an_invalid_mesh_and_0_after_clean(tmp_path, capsys):
    bad = tmp_path / "airplane.obj"
    _bad_mesh(bad)
    assert main(["info", str(bad)]) == 2
    captured = capsys.readouterr()
    assert "UnreferencedVertexError" in captured.out
    assert captured.err.startswith("error: ") and "--clean" in captured.err
    assert main(["info", str(bad), "--clean", "--json"]) == 0
    info = json.loads(capsys.readouterr().out)
    assert info["valid"] and info["clean"]["dropped"] == 1617
    assert info["vertices"] == 642 and "n_vertices" not in info


def test_map_clean_maps_a_mesh_with_unreferenced_vertices(tmp_path, monkeypatch,
                                                           capsys):
    monkeypatch.chdir(tmp_path)
    V, F = _bad_mesh(tmp_path / "airplane.obj")
    assert main(["map", "airplane.obj", "--clean", "--report", "r.json"]) == 0
    err = capsys.readouterr().err
    assert "dropped 1617 vertices" in err
    assert "wrote: airplane_sphere.ply" in err and "wrote: r.json" in err
    rep = json.loads((tmp_path / "r.json").read_text())
    assert rep["options"]["clean"]["dropped"] == 1617
    assert rep["vertices"] == len(V)
    assert rep["input"] == "airplane.obj" and rep["output"] == "airplane_sphere.ply"
    S, F2 = read_mesh(tmp_path / "airplane_sphere.ply")
    assert np.array_equal(F2, F) and rep["flipped"] == 0
    assert np.allclose(np.linalg.norm(S, axis=1), 1.0)


def test_python_errors_speak_of_keyword_arguments():
    import spherical
    from spherical import errors

    V, F = icosphere(2)
    V2 = np.vstack([V, [[5.0, 5.0, 5.0]]])
    with pytest.raises(errors.UnreferencedVertexError) as info:
        spherical.parameterize(V2, F)
    assert "clean=True" in str(info.value) and "--clean" not in str(info.value)
    with pytest.raises(ValueError, match=r"unknown keyword 'smooth'.*keywords are "
                       r"method, refine, progress, clean"):
        spherical.parameterize(V, F, smooth=2)
    with pytest.raises(ValueError, match=r"unknown keyword 'smooth'.*options "
                       r"weights, face"):
        spherical.parameterize(V, F, method="tutte", smooth=2)


def test_the_output_name_follows_the_format_the_same_way_in_every_command(
        tmp_path, monkeypatch, capsys):
    # one rule (cli.common.mesh_output): a default name takes --format's
    # suffix, and a name that picks a format itself (lh.NAME) needs no suffix
    monkeypatch.chdir(tmp_path)
    write_mesh("ball.ply", *icosphere(2))
    assert main(["remesh", "ball.ply", "--grid", "icosphere:1", "--format", "obj",
                 "-q", "--tolerance", "0"]) == 0
    assert read_mesh(tmp_path / "ball_remesh.obj")[1].shape == (80, 3)
    assert main(["map", "ball.ply", "--format", "npz", "-q"]) == 0
    assert (tmp_path / "ball_sphere.npz").is_file()
    assert main(["sphere", "--subdivisions", "1", "--format", "vtk", "-q"]) == 0
    assert (tmp_path / "icosphere.vtk").is_file()
    pytest.importorskip("nibabel")
    for command in (["sphere", "--subdivisions", "1"], ["map", "ball.ply"]):
        out = f"lh.{command[0]}"
        assert main([*command, "-o", out, "-q"]) == 0, capsys.readouterr().err
        assert read_mesh(tmp_path / out)[1].shape[1] == 3
