"""The command line as a user meets it: outputs, --explain, and clear errors with exit 2."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lighting_demo.cli import main

from scenes import SPHERE


def run(*args, env=None, cwd=None):
    return subprocess.run([sys.executable, "-m", "lighting_demo.cli", *args], capture_output=True,
                          text=True, env={**os.environ, **(env or {})}, cwd=cwd)


def test_render_writes_png_and_npy_that_agree(tmp_path, backend):
    png, npy = tmp_path / "out.png", tmp_path / "out.npy"
    result = run("render", "-o", str(png), "--npy", str(npy), "--size", "96x64",
                 env={"LIGHTING_DEMO_BACKEND": backend})
    assert result.returncode == 0, result.stderr
    image = np.load(npy)
    assert image.shape == (64, 96, 3) and image.dtype == np.float32
    pixels = np.asarray(Image.open(png))
    assert pixels.shape == (64, 96, 3)
    assert (pixels == np.rint(np.clip(image, 0, 1) * 255)).all()
    assert image.max() > 0.5 and (image == 0).any(), "the default scene has lit and empty pixels"


def test_info_names_backend_renderer_and_version(backend):
    result = run("info", env={"LIGHTING_DEMO_BACKEND": backend})
    assert result.returncode == 0, result.stderr
    assert f"backend:     {backend}" in result.stdout
    assert "GL_RENDERER:" in result.stdout and "GL_VERSION:" in result.stdout


def test_the_name_alone_prints_the_help(capsys):
    """`lighting-demo` with nothing after it: the help with every command, not an error."""
    assert main([]) == 0
    printed = capsys.readouterr()
    assert printed.out.startswith("usage: lighting-demo") and printed.err == ""
    assert all(f"    {command} " in printed.out for command in ("render", "check", "step"))


def test_a_librarys_logged_warning_is_a_note_not_standard_error(monkeypatch, capsys):
    """matplotlib logs "building the font cache" when its first run on a machine takes more
    than 5 s; with no handler of the program's, Python printed it on standard error (the
    fuzzer caught it, under load, beside a Ctrl-C's line). Logged as matplotlib does it."""
    import logging

    from lighting_demo.apps import info

    def logging_info(say):
        logging.getLogger("matplotlib.font_manager").warning(
            "Matplotlib is building the font cache; this may take a moment.")
        say("the command's line")
    monkeypatch.setattr(info, "info", logging_info)
    assert main(["info"]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out == ("note: matplotlib.font_manager: Matplotlib is building the font cache; "
                   "this may take a moment.\nthe command's line\n")
    logging.getLogger("matplotlib.font_manager").warning("after the command: not its note")
    assert "not its note" not in capsys.readouterr().out


def test_a_newline_in_an_output_name_stays_one_line_of_output(tmp_path, capsys):
    """Errors were kept one line; the success line printed the name raw, over two lines."""
    out = tmp_path / "a\nb.png"
    assert main(["render", "-o", str(out), "--size", "16x16"]) == 0
    assert out.exists()
    assert capsys.readouterr().out == f"wrote {tmp_path}/a\\nb.png (16x16, phong shading, display: linear)\n"


def test_no_stages_on_the_command_line_is_an_empty_list(tmp_path):
    """`--stages ''` is `render.stages = []`: nothing lit, every surface 0 over a grey
    background (it was refused as an unknown stage '')."""
    scene = tmp_path / "grey.toml"
    scene.write_text("[render]\nbackground = [0.5, 0.5, 0.5]\nstages = ['ambient']\n"
                     + SPHERE)
    npy = tmp_path / "none.npy"
    assert main(["render", str(scene), "--stages", "", "--npy", str(npy), "--size", "32x32"]) == 0
    image = np.load(npy)
    black = (image == 0).all(axis=2)
    assert black.any() and (image[~black] == np.float32(0.5)).all()


def test_explain_says_what_was_compiled_and_why(tmp_path, capsys):
    assert main(["render", "-o", str(tmp_path / "x.png"), "--size", "16x16",
                 "--stages", "ambient,diffuse", "--explain"]) == 0
    out = capsys.readouterr().out
    assert "specular: off (not in the chosen stages)" in out
    assert "spotlights light like point lights (angular is off)" in out
    assert "lights compiled: 2 point, 1 directional, 0 spot" in out


def test_a_bad_scene_is_one_line_exit_2_and_nothing_written(tmp_path):
    scene = tmp_path / "bad.toml"
    scene.write_text('[camera]\nfov_y = 200.0\n')
    out = tmp_path / "out.png"
    result = run("render", str(scene), "-o", str(out))
    assert result.returncode == 2
    assert result.stderr.strip().count("\n") == 0 and "Traceback" not in result.stderr
    assert f"{scene}: camera.fov_y" in result.stderr and "[0.01, 180)" in result.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [scene]


def test_no_context_names_the_packages_to_install(monkeypatch, capsys):
    """Both backends failing (as on a machine without Mesa) gives one line and exit 2."""
    from lighting_demo.gl import context

    def missing(backend):
        raise OSError(f"lib{backend}: cannot open shared object file")
    monkeypatch.setattr(context, "_create", missing)
    assert main(["info"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "libegl1 libgl1-mesa-dri" in err and "libosmesa6" in err


def test_an_unknown_backend_is_a_clear_error():
    result = run("info", env={"LIGHTING_DEMO_BACKEND": "vulkan"})
    assert result.returncode == 2 and "allowed values are egl, osmesa" in result.stderr


@pytest.mark.slow
def test_the_installed_package_renders_from_another_directory(tmp_path):
    """`pip install .` (not editable) carries shaders/ and models/ inside the package."""
    root = Path(__file__).resolve().parent.parent
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps",
                    "--target", str(target), str(root)], check=True, capture_output=True)
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    code = ("import lighting_demo, sys; print(lighting_demo.__file__); "
            "from lighting_demo.cli import main; sys.exit(main(['render', '-o', 'x.png', "
            "'--size', '32x32']))")
    result = subprocess.run([sys.executable, "-c", code], cwd=elsewhere, capture_output=True,
                            text=True, env={**os.environ, "PYTHONPATH": str(target)})
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith(str(target)), "the installed copy, not the checkout"
    assert (elsewhere / "x.png").stat().st_size > 100


def test_outputs_are_replaced_whole_and_keep_the_usual_permissions(tmp_path):
    from lighting_demo.images import write_atomically
    path = write_atomically(tmp_path / "a.png", b"first")
    umask = os.umask(0)
    os.umask(umask)
    assert path.stat().st_mode & 0o777 == 0o666 & ~umask
    path.chmod(0o640)
    write_atomically(path, b"second")
    assert path.read_bytes() == b"second" and path.stat().st_mode & 0o777 == 0o640
    assert [p.name for p in tmp_path.iterdir()] == ["a.png"], "no temporary file is left"


def test_a_mesh_path_may_not_escape_the_root_when_one_is_set(tmp_path):
    inside, outside = tmp_path / "class", tmp_path / "secret"
    inside.mkdir(), outside.mkdir()
    import trimesh
    trimesh.creation.box().export(outside / "box.ply")
    scene = inside / "scene.toml"
    scene.write_text('[material.m]\n[[object]]\nmesh = "../secret/box.ply"\nmaterial = "m"\n')
    out = inside / "out.png"
    result = run("render", str(scene), "-o", str(out), "--size", "16x16",
                 env={"LIGHTING_DEMO_ROOT": str(inside)})
    assert result.returncode == 2 and not out.exists()
    assert "object[0].mesh: '../secret/box.ply' is outside the allowed folder" in result.stderr
    assert run("render", str(scene), "-o", str(out), "--size", "16x16").returncode == 0


def test_a_renderer_releases_its_context_on_exit(backend):
    from lighting_demo import Renderer, default_scene
    with Renderer(8, 8, backend=backend) as renderer:
        renderer.render(default_scene())
    assert renderer.gl.ctx is None


def test_a_reader_that_goes_away_stops_the_output_quietly(tmp_path):
    """`lighting-demo check | head -1`: once the reader has gone, the next line is no
    "internal error" (nor check's status 1, "not within the bound"), but a quiet stop with
    the status of a tool that SIGPIPE ended, 141."""
    process = subprocess.Popen([sys.executable, "-m", "lighting_demo.cli", "render", "--explain",
                                "--size", "16x16"], stdout=subprocess.PIPE,
                               stderr=subprocess.PIPE, cwd=tmp_path)
    process.stdout.close()   # gone before the first line: every write fails
    _, errors = process.communicate(timeout=120)
    assert process.returncode == 141, errors
    assert errors == b""


def test_check_says_which_stages_it_was_asked_for_but_did_not_check(tmp_path, capsys):
    scene = tmp_path / "lesson.toml"
    scene.write_text("ambient = 0.2\n[render]\nwidth = 128\nheight = 128\n"
                     "[[light]]\ntype = 'point'\nposition = [2.0, 3.0, 4.0]\n"
                     "[material.m]\nkd = 0.8\n[[object]]\nmesh = 'sphere'\nmaterial = 'm'\n")
    assert main(["check", str(scene), "--stages", "diffuse,angular"]) == 0
    out = capsys.readouterr().out
    assert "not checked: angular: not compiled (the scene has no lit spotlight)" in out
    assert main(["render", str(scene), "--stages", "angular", "-o", str(tmp_path / "a.png")]) == 0
    assert "note: angular: not compiled (the scene has no lit spotlight)" in capsys.readouterr().out


def test_a_closed_standard_output_is_refused_before_any_work(tmp_path):
    """`lighting-demo render -o out.png >&-`: the PNG was written, then "internal error:
    AttributeError: 'NoneType' object has no attribute 'flush'". Closed, descriptor 1 would be
    the next file opened (the PNG's temporary), where a library's line on stdout would land."""
    import shlex
    out = tmp_path / "out.png"
    command = shlex.join([sys.executable, "-m", "lighting_demo.cli", "render", "-o", str(out),
                          "--size", "8x8"])
    result = subprocess.run(f"{command} >&-", shell=True, capture_output=False,
                            stderr=subprocess.PIPE, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stderr == ("lighting-demo: error: standard output is closed; give the "
                             "command one (>/dev/null to discard its lines)\n")
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("args", [["render", "-o", "{folder}/out.png", "--size", "8x8"],
                                  ["--version"], ["render", "--help"]])
def test_a_full_standard_output_is_one_line_exit_2(tmp_path, args):
    """`> /dev/full`: --version exited 0 without a word, render with "internal error: OSError".
    What was written to files stays written, whole."""
    with open("/dev/full", "w") as full:
        result = subprocess.run([sys.executable, "-m", "lighting_demo.cli",
                                 *(a.format(folder=tmp_path) for a in args)], stdout=full,
                                stderr=subprocess.PIPE, text=True, timeout=120)
    assert result.returncode == 2, result.stderr
    assert result.stderr == ("lighting-demo: error: cannot write to standard output: No space "
                             "left on device\n")
    if "-o" in args:
        assert Image.open(tmp_path / "out.png").size == (8, 8)


def test_a_warning_during_a_command_is_a_note_on_stdout_not_stderr(tmp_path, capsys,
                                                                    monkeypatch):
    """A library's warning (matplotlib's missing glyph, NumPy's overflow) is no error: it is
    one note among the command's lines, and stderr stays for errors alone."""
    import warnings

    from lighting_demo.apps import render

    def warning(*args, say, **kwargs):
        warnings.warn("Glyph 9731 (\\N{SNOWMAN}) missing from font(s) DejaVu Sans.")
        say("wrote nothing")
    monkeypatch.setattr(render, "render", warning)
    assert main(["render", "-o", str(tmp_path / "out.png")]) == 0
    out, err = capsys.readouterr()
    assert err == ""
    assert out == ("note: UserWarning: Glyph 9731 (\\N{SNOWMAN}) missing from font(s) DejaVu "
                   "Sans.\nwrote nothing\n")
