"""Every kind of bad input, as the command line meets it: one line naming the file,
the field and what is allowed, exit status 2, no traceback, and the outputs already there
left exactly as they were (same bytes, same modification time, no temporary file beside them).

The loader's own tests (test_scene.py) go through every field; here each *kind* of mistake is
taken through `lighting-demo render` (in this process: main() is what the console script runs).
"""
from __future__ import annotations

import builtins
import json
import os
import subprocess
import sys
from importlib.resources import files
from pathlib import Path

import numpy as np
import PIL.Image
import pytest
import trimesh

from lighting_demo.cli import main

OLD_PNG, OLD_NPY = b"\x89PNG the previous render", b"\x93NUMPY the previous array"

LIGHT = '[[light]]\ntype = "point"\nposition = [0, 3, 3]\n'
SPOT = '[[light]]\ntype = "spot"\nposition = [0, 3, 0]\ndirection = [0, -1, 0]\n'
OBJECT = '[material.m]\n[[object]]\nmesh = "{mesh}"\nmaterial = "m"\n'

# (what is wrong, scene text, words the one line must hold: the field and what is allowed)
SCENE_MISTAKES = [
    ("invalid TOML", "ambient = 0.2\n[camera\n", ["<toml>", "invalid TOML at line 2, column"]),
    ("unknown key", "[camera]\nfovy = 40\n", ["camera.fovy", "did you mean 'fov_y'?"]),
    ("wrong type", "ambient = 'bright'\n", ["ambient", "a number or [r, g, b]"]),
    ("wrong type in a list", "[camera]\neye = [0, 1, 'z']\n", ["camera.eye", "3 numbers"]),
    ("k above 1", "[material.m]\nkd = 1.5\n", ["material.m.kd", "in [0, 1]"]),
    ("k below 0", "[material.m]\nks = [0.5, -0.1, 0]\n", ["material.m.ks", "in [0, 1]"]),
    ("n_s < 0", "[material.m]\nns = -1\n", ["material.m.ns", ">= 0"]),
    ("cutoff 0", SPOT + "cutoff = 0\n", ["light[0].cutoff", "(0, 90]"]),
    ("cutoff above 90", SPOT + "cutoff = 95\n", ["light[0].cutoff", "(0, 90]"]),
    ("attenuation negative", LIGHT + "attenuation = [1, -0.1, 0]\n",
     ["light[0].attenuation", ">= 0"]),
    ("attenuation all zero", LIGHT + "attenuation = [0, 0, 0]\n",
     ["light[0].attenuation", "must not be all zero"]),
    ("zero-length direction", '[[light]]\ntype = "directional"\ndirection = [0, 0, 0]\n',
     ["light[0].direction", "zero"]),
    ("up parallel to the view", "[camera]\neye = [0, 5, 0]\n",
     ["camera.up", "parallel to the view direction"]),
    ("field of view too narrow", "[camera]\nfov_y = 1e-7\n",
     ["camera.fov_y", "in [0.01, 180) degrees", "float32", "got 1e-07"]),
    ("near = 0", "[camera]\nnear = 0\n", ["camera.near", "> 0"]),
    ("near < 0", "[camera]\nnear = -1\n", ["camera.near", "> 0"]),
    ("near where squares underflow", "[camera]\nnear = 1e-24\nfar = 1e-20\n",
     ["camera.near", "at least 10⁻¹⁸", "got 1e-24"]),
    ("far = near", "[camera]\nnear = 1\nfar = 1\n", ["camera.far", "far must be > near"]),
    ("NaN", "ambient = nan\n", ["ambient", "finite"]),
    ("infinity", LIGHT + "intensity = [1, inf, 1]\n", ["light[0].intensity", "finite"]),
    ("no such material", '[material.red]\n[[object]]\nmesh = "sphere"\nmaterial = "rde"\n',
     ["object[0].material", "no material 'rde'", "did you mean 'red'?"]),
    ("no such mesh", OBJECT.format(mesh="spehre"),
     ["object[0].mesh", "neither a bundled model", "did you mean 'sphere'?"]),
    ("missing mesh file", OBJECT.format(mesh="gone.ply"),
     ["object[0].mesh", "'gone.ply' is neither a bundled model", "nor a file"]),
    ("empty mesh file", OBJECT.format(mesh="empty.ply"),
     ["object[0].mesh", "'empty.ply': the file is empty"]),
    ("mesh file that is not a mesh", OBJECT.format(mesh="text.stl"),
     ["object[0].mesh", "'text.stl': the file has no triangles"]),
    ("mesh with a NaN vertex", OBJECT.format(mesh="nan.obj"),
     ["object[0].mesh", "'nan.obj': has a vertex that is NaN or infinite"]),
    ("mesh with an infinite vertex", OBJECT.format(mesh="inf.obj"),
     ["object[0].mesh", "'inf.obj': has a vertex that is NaN or infinite"]),
    ("more lights than a variant holds", '[[light]]\ntype = "directional"\n'
     'direction = [0, -1, 0]\n' * 33, ["light", "at most 32 are allowed"]),
    ("more objects than allowed", OBJECT.format(mesh="sphere")
     + '[[object]]\nmesh = "sphere"\nmaterial = "m"\n' * 256, ["object", "at most 256"]),
    ("a size beyond the limit", "[render]\nwidth = 16385\n", ["render.width", "[1, 16384]"]),
    ("a size whose readback would not fit", "[render]\nwidth = 9000\nheight = 9000\n",
     ["render.width", "9000x9000", "1.2 GiB", "at most 1 GiB"]),
    ("a number beyond float32", "ambient = 1e39\n", ["ambient", "finite in float32"]),
    # within float32, but its Gouraud colour/w near the eye would not be (test_hard_cases.py)
    ("an intensity past the brightest a render may hold", "ambient = 1e37\n[camera]\n"
     "near = 1e-4\n", ["ambient", "could reach 1e+37", "at most 1.55e+22"]),
    ("eye at the target within rounding", "[camera]\neye = [0.0, 0.0, 1e-300]\n",
     ["camera.eye", "eye and target must differ"]),
    ("TOML nested too deeply", "x = " + "[" * 1000 + "]" * 1000 + "\n",
     ["<toml>", "nested too deeply"]),
    ("mesh with a face past its vertices", OBJECT.format(mesh="badface.ply"),
     ["object[0].mesh", "'badface.ply': a face refers to vertex 99, but the file has 3"]),
    ("a newline in a mesh name", OBJECT.format(mesh="bunny\\n.obj"),
     ["object[0].mesh", "'bunny\\n.obj' is neither a bundled model"]),
    ("a mesh name too long for the system", OBJECT.format(mesh="a" * 300 + ".ply"),
     ["object[0].mesh", "not a usable file name (File name too long)"]),
    ("an integer of 5000 digits", "ambient = " + "9" * 5000 + "\n",
     ["<toml>", "invalid TOML", "4300 digits"]),
    ("far / near beyond the depth buffer", "[camera]\nnear = 1e-7\nfar = 1000.0\n",
     ["camera.near", "far / near must be at most 1e+06"]),
    ("mesh vertices of 2 coordinates", OBJECT.format(mesh="flat.obj"),
     ["object[0].mesh", "'flat.obj': its vertices must have 3 coordinates, these have 2"]),
    ("mesh vertex beyond float32", OBJECT.format(mesh="huge.obj"),
     ["object[0].mesh", "'huge.obj': has a vertex that is NaN or infinite (in float32)"]),
    ("a mesh that is a folder", OBJECT.format(mesh="meshes.obj"),
     ["object[0].mesh", "'meshes.obj' is a folder, not a mesh file"]),
    ("a mesh that is a pipe", OBJECT.format(mesh="pipe.obj"),
     ["object[0].mesh", "'pipe.obj' is a pipe, socket or device, not a mesh file"]),
    ("an OBJ face counting its vertices from 0", OBJECT.format(mesh="from0.obj"),
     ["object[0].mesh", "'from0.obj': line 5: a face refers to index 0", "from 1"]),
    ("an OBJ face whose normal is numbered 0", OBJECT.format(mesh="normal0.obj"),
     ["object[0].mesh", "'normal0.obj': line 5: a face refers to index 0", "from 1"]),
    # trimesh's own message was "index 6 is out of bounds", counted from 0
    ("an OBJ face past its vertices", OBJECT.format(mesh="past.obj"),
     ["object[0].mesh", "'past.obj': a face refers to vertex (or texture coordinate, normal) 7, "
                        "but the file has 6 (numbered from 1)"]),
    ("an OBJ face counting back past its first vertex", OBJECT.format(mesh="back.obj"),
     ["object[0].mesh", "'back.obj': a face refers to vertex (or texture coordinate, normal) -4, "
                        "but the file has 3"]),
]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A scene folder with the broken mesh files the mistakes name, and old outputs."""
    (tmp_path / "empty.ply").write_bytes(b"")
    (tmp_path / "text.stl").write_text("these are not triangles\n")
    for name, value in (("nan.obj", "nan"), ("inf.obj", "inf")):
        (tmp_path / name).write_text(f"v 0 0 0\nv 1 0 0\nv {value} 1 0\nf 1 2 3\n")
    (tmp_path / "flat.obj").write_text("v 0 0\nv 1 0\nv 0 1\nf 1 2 3\n")
    (tmp_path / "huge.obj").write_text("v 0 0 0\nv 1e39 0 0\nv 0 1 0\nf 1 2 3\n")
    (tmp_path / "meshes.obj").mkdir()
    os.mkfifo(tmp_path / "pipe.obj")
    # trimesh would read these faces quietly, as other vertices or normals
    (tmp_path / "from0.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 0 1 2\n")
    (tmp_path / "past.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 0\n"
                                       "v 1 0 1\nf 1 2 7\n")
    (tmp_path / "back.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -1 -2 -4\n")
    (tmp_path / "normal0.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\n"
                                          "f 1//1 2//0 3//1\n")
    (tmp_path / "badface.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 99\n")
    (tmp_path / "out.png").write_bytes(OLD_PNG)
    (tmp_path / "out.npy").write_bytes(OLD_NPY)
    return tmp_path


def snapshot(folder: Path) -> dict[str, tuple[bytes, int]]:
    """Every file of the folder, its bytes and modification time (to the nanosecond)."""
    return {p.name: (p.read_bytes(), p.stat().st_mtime_ns) for p in sorted(folder.rglob("*"))
            if p.is_file()}


def cli_out_err(*args: str, capsys) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of `lighting-demo ARGS`; argparse's own errors exit 2 too."""
    try:
        status = main(list(args))
    except SystemExit as exit_:
        status = exit_.code
    captured = capsys.readouterr()
    return status, captured.out, captured.err


def cli(*args: str, capsys) -> tuple[int, str]:
    """(exit status, stderr) of `lighting-demo ARGS`."""
    status, _, err = cli_out_err(*args, capsys=capsys)
    return status, err


def assert_one_clear_line(status: int, err: str, words) -> None:
    assert status == 2, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert err.startswith("lighting-demo: error: "), err   # argparse's refusals too
    for word in words:
        assert word in err, f"{word!r} not in {err!r}"


@pytest.mark.parametrize("what, text, words", SCENE_MISTAKES, ids=[m[0] for m in SCENE_MISTAKES])
def test_each_kind_of_bad_scene_is_one_line_exit_2_and_no_output_changed(folder, capsys, what,
                                                                         text, words):
    scene = folder / "scene.toml"
    scene.write_text(text, encoding="utf-8")
    before = snapshot(folder)
    status, err = cli("render", str(scene), "-o", str(folder / "out.png"),
                      "--npy", str(folder / "out.npy"), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"{scene}: ", *words])
    assert snapshot(folder) == before


DEEP = "[" * 400 + "]" * 400   # tomllib reads up to about 490 levels
# (what is wrong, scene text, the field named): the line quotes the start of the value
VALUES_OF_ANY_SIZE = [
    ("nested deeply: a colour", f"ambient = {DEEP}\n", "ambient"),
    ("nested deeply: a vector", f"[camera]\neye = {DEEP}\n", "camera.eye"),
    ("nested deeply: a stage", f"[render]\nstages = {DEEP}\n", "render.stages"),
    ("nested deeply: a light's type", LIGHT + f"[[light]]\ntype = {DEEP}\n", "light[1].type"),
    ("a string of a megabyte", 'ambient = "' + "x" * 2**20 + '"\n', "ambient"),
    ("a list of a million numbers", "ambient = [" + "1, " * 10**6 + "]\n", "ambient"),
    ("a key of a megabyte", '[camera]\n"' + "x" * 2**20 + '" = 1\n', "camera.xxx"),
    ("a material name of a megabyte", '[[object]]\nmesh = "sphere"\nmaterial = "'
     + "x" * 2**20 + '"\n', "object[0].material"),
    ("a mesh name of a megabyte", OBJECT.format(mesh="x" * 2**20), "object[0].mesh"),
]


@pytest.mark.parametrize("what, text, field", VALUES_OF_ANY_SIZE,
                         ids=[v[0] for v in VALUES_OF_ANY_SIZE])
def test_a_value_of_any_nesting_or_length_is_quoted_cut_short(folder, capsys, what, text,
                                                              field):
    """The message's "got ..." recursed into the value (RecursionError: "internal error") and
    quoted every byte of it: it quotes its first characters, then "…"."""
    scene = folder / "scene.toml"
    scene.write_text(text, encoding="utf-8")
    status, err = cli("render", str(scene), "-o", str(folder / "out.png"), capsys=capsys)
    assert_one_clear_line(status, err, [f"{scene}: {field}", "…"])
    assert len(err) < len(str(scene)) + 400, f"{len(err)} characters"


def test_an_unreadable_mesh_file_is_one_line(folder, capsys, monkeypatch):
    """A mesh file the process may not read. The tests may run as root, whom file modes do not
    stop, so the system's refusal is what open() is made to return for that one file."""
    mesh = folder / "locked.ply"
    mesh.write_bytes(trimesh.creation.box().export(file_type="ply"))
    mesh.chmod(0)
    real_open = builtins.open

    def refusing(file, *args, **kwargs):
        if os.fspath(file) == str(mesh):
            raise PermissionError(13, "Permission denied", str(mesh))
        return real_open(file, *args, **kwargs)
    monkeypatch.setattr(builtins, "open", refusing)
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh="locked.ply"))
    before = snapshot(folder)
    status, err = cli("render", str(scene), "-o", str(folder / "out.png"), capsys=capsys)
    assert_one_clear_line(status, err, [f"{scene}: object[0].mesh: 'locked.ply'",
                                        "cannot read the file (Permission denied)"])
    assert snapshot(folder) == before


@pytest.mark.parametrize("args, words", [
    (["--size", "16385x16"], ["--size", "[1, 16384]"]),
    # a negative side is named as one, not taken for an option ("expected one argument")
    (["--size", "-1x5"], ["--size", "'-1x5'", "[1, 16384]"]),
    (["--size", "16384x16384"], ["size 16384x16384", "4.0 GiB", "at most 1 GiB"]),
    (["--size", "8192x8192", "--msaa", "4"], ["size 8192x8192", "4.0 GiB"]),
    (["--stages", "ambient,difuse"], ["--stages", "unknown stage 'difuse'"]),
    (["--msaa", "3"], ["--msaa 3", "allowed 0, 2, 4"]),
    # the sample count is named, not a smaller size (which no count 99999 fits)
    (["--msaa", "99999"], ["--msaa 99999", "allowed 0, 2, 4"]),
    # 1.0002 GiB, not "1.0 GiB; at most 1 GiB"
    (["--size", "8193x8193"], ["size 8193x8193", "1024.3 MiB; at most 1024 MiB"]),
    (["--shading", "smooth"], ["--shading", "invalid choice: 'smooth'", "see lighting-demo "
                                                                         "render --help"]),
    (["--stages", "ambient,ambient"], ["--stages", "'ambient' is listed twice"]),
    (["--stages", "ambient,,diffuse"], ["--stages", "unknown stage ''"]),
    (["--no-such-flag"], ["unrecognized arguments: --no-such-flag"]),
])
def test_bad_flags_are_one_line_exit_2_and_no_output_changed(folder, capsys, args, words):
    before = snapshot(folder)
    status, err = cli("render", "-o", str(folder / "out.png"), *args, capsys=capsys)
    assert_one_clear_line(status, err, words)
    assert snapshot(folder) == before


def test_the_gl_limit_on_size_is_the_contexts_own(backend):
    """Above GL_MAX_RENDERBUFFER_SIZE / GL_MAX_VIEWPORT_DIMS (the API has no 16384 cap of its
    own: the context's limit, named with the GL renderer)."""
    from lighting_demo import Renderer
    from lighting_demo.errors import UserError
    with Renderer(1, 1, backend=backend) as probe:
        limit = min(probe.ctx.info["GL_MAX_RENDERBUFFER_SIZE"],
                    *probe.ctx.info["GL_MAX_VIEWPORT_DIMS"])
        name = probe.gl.renderer
    with pytest.raises(UserError) as refused:
        Renderer(limit + 1, 1, backend=backend)
    assert str(refused.value) == f"size {limit + 1}x1: each side must be in [1, {limit}] on {name}"


@pytest.mark.parametrize("option, name", [("-o", "out.png"), ("--npy", "out.npy")])
def test_an_output_in_a_missing_folder_is_refused_before_any_work(tmp_path, capsys, option,
                                                                  name):
    target = tmp_path / "no such folder" / name
    status, err = cli("render", option, str(target), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"{option} {target}", "does not exist"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [
    ["render", "-o", "/proc/out.png"],
    ["check", "--diff", "/proc/out.png"],
    ["step", "-o", "/proc/slides"],
    ["figures", "-o", "/proc/figures"],
    ["bench", "--quick", "-o", "/proc/bench"],
])
def test_an_output_in_a_folder_that_takes_no_files_is_refused_before_any_work(capsys, command):
    """/proc exists and refuses every new file, even root's (whom permission bits do not
    stop). This was found only after all the work: every figure rendered, or every check line
    printed and then exit 2 in place of the check's verdict."""
    status, out, err = cli_out_err(*command, capsys=capsys)
    assert_one_clear_line(status, err, [f"{command[-2]} {command[-1]}: ",
                                        "cannot write in the folder /proc"])
    assert out == ""   # no check line, no progress: nothing was done


def test_an_output_with_the_longest_name_the_system_allows_is_written(tmp_path, capsys):
    """The temporary file beside it was named after it, and too long to be made."""
    target = tmp_path / ("a" * 251 + ".png")   # 255 bytes, the limit of a file name
    status, err = cli("render", "-o", str(target), "--size", "16x16", capsys=capsys)
    assert status == 0, err
    assert [p.name for p in tmp_path.iterdir()] == [target.name]


def test_an_output_that_is_a_folder_is_refused(tmp_path, capsys):
    status, err = cli("render", "-o", str(tmp_path), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"-o {tmp_path}", "is a folder"])
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", [
    ["step", "-o", "{folder}/slides"],
    ["check", "--diff", "{folder}/out.png"],
    ["explain", "--pixel", "1", "1"],
    ["view"],
    ["compare", "-o", "{folder}/out.png"],
])
def test_every_command_that_reads_a_scene_refuses_a_bad_one_and_writes_nothing(folder, capsys,
                                                                               command):
    scene = folder / "scene.toml"
    scene.write_text("[material.m]\nkd = 1.5\n")
    (folder / "slides").mkdir()
    (folder / "slides" / "steps.html").write_text("the previous slides")
    before = snapshot(folder)
    args = [part.format(folder=folder) for part in command]
    status, err = cli(args[0], str(scene), *args[1:], capsys=capsys)
    assert_one_clear_line(status, err, [f"{scene}: material.m.kd", "in [0, 1]"])
    assert snapshot(folder) == before


def test_an_output_folder_under_a_file_is_refused_before_any_work(folder, capsys):
    before = snapshot(folder)
    target = folder / "out.png" / "slides"
    status, err = cli("step", "-o", str(target), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"-o {target}", "is a file, not a folder"])
    assert snapshot(folder) == before


def test_an_internal_failure_is_one_line_and_the_traceback_is_behind_debug(folder, capsys,
                                                                          monkeypatch):
    from lighting_demo.gl import renderer

    def broken(self, scene, features, target):
        raise RuntimeError("a bug, not the user's mistake")
    monkeypatch.setattr(renderer.Renderer, "_render_features", broken)
    before = snapshot(folder)
    status, err = cli("render", "-o", str(folder / "out.png"), "--size", "8x8", capsys=capsys)
    assert status == 1 and err.count("\n") == 1, err
    assert "internal error: RuntimeError: a bug, not the user's mistake" in err
    assert "--debug shows the traceback" in err and "Traceback" not in err
    for where in ("before", "after"):   # --debug before the command or among its options
        debug = ["--debug", "render"] if where == "before" else ["render", "--debug"]
        status, err = cli(*debug, "-o", str(folder / "out.png"), "--size", "8x8", capsys=capsys)
        assert status == 1 and err.startswith("Traceback") and "def broken" not in err
        assert "in broken" in err and "RuntimeError: a bug, not the user's mistake" in err
    assert snapshot(folder) == before


def test_version(capsys):
    import importlib.metadata
    assert main(["--version"]) == 0
    assert capsys.readouterr().out == \
        f"lighting-demo {importlib.metadata.version('lighting_demo')}\n"


def test_the_png_and_the_array_may_not_be_the_same_file(folder, capsys):
    """The two names differ, but one is a link to the other: both writes would land on it."""
    (folder / "same.npy").symlink_to(folder / "out.png")
    before = snapshot(folder)
    status, err = cli("render", "-o", str(folder / "out.png"), "--npy", str(folder / "same.npy"),
                      "--size", "8x8", capsys=capsys)
    assert_one_clear_line(status, err, ["-o and --npy name the same file"])
    assert snapshot(folder) == before


@pytest.mark.parametrize("display, reason", [(None, "DISPLAY is not set"),
                                             (":97531", "cannot connect to DISPLAY=:97531")])
def test_view_without_a_display_is_one_line_naming_what_to_do(tmp_path, display, reason):
    """No X display (a terminal over ssh, a CI runner), or one that is not there: `view` says
    what it needs and which display it tried."""
    import subprocess
    import sys
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    if display:
        env["DISPLAY"] = display
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "view", "--size",
                             "16x16"], capture_output=True, text=True, env=env, cwd=tmp_path,
                            timeout=60)
    assert result.returncode == 2, result.stderr
    assert result.stderr.count("\n") == 1 and "Traceback" not in result.stderr
    assert f"view needs a display with OpenGL 3.3 ({reason})" in result.stderr
    assert "xvfb-run lighting-demo view" in result.stderr
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("option, name, words", [
    ("-o", "out.npy", ["-o", "the file is PNG; name it *.png"]),
    ("-o", ".png", ["-o", "give the file a name before .png"]),
    ("-o", "", ["-o .", "is a folder"]),
    ("--npy", "out.png", ["--npy", "the file is NPY; name it *.npy"]),
    ("-o", "scene.png", ["-o", "is an input of this run; it would be overwritten"]),
    ("-o", "fifo.png", ["-o", "is not a regular file"]),
    # a link is written where it points: there, each of these is a mistake of its own
    ("-o", "to_scene.png", ["-o", "(a link to", "scene.png)", "is an input of this run"]),
    ("-o", "dangling.png", ["-o", "(a link to", "gone/x.png)", "gone does not exist"]),
    ("-o", "to_fifo.png", ["-o", "(a link to", "fifo.png)", "is not a regular file"]),
    ("-o", "loop.png", ["-o", "loop.png: not a usable file name (Symlink loop"]),
])
def test_an_output_that_would_destroy_something_is_refused(folder, capsys, option, name, words):
    """A PNG under an .npy name (or the other way round), the scene file itself, a pipe or a
    device, or a link to one: refused before any work, nothing written, each link as it
    was (the fuzzer found a dangling one replaced by the PNG)."""
    scene = folder / "scene.png"   # a scene file may have any name
    scene.write_text(OBJECT.format(mesh="sphere"))
    os.mkfifo(folder / "fifo.png")
    links = {"to_scene.png": "scene.png", "dangling.png": "gone/x.png",
             "to_fifo.png": "fifo.png", "loop.png": "loop.png"}
    for link, target in links.items():
        (folder / link).symlink_to(target)
    before = snapshot(folder)
    target = str(folder / name) if name else ""
    status, err = cli("render", str(scene), option, target, "--size", "8x8", capsys=capsys)
    assert_one_clear_line(status, err, words)
    assert snapshot(folder) == before
    assert {link: os.readlink(folder / link) for link in links} == links


def test_an_output_that_is_a_link_is_written_where_it_points(tmp_path, capsys):
    """As the shell's `>`: the link stays a link, and the file it names is the render."""
    (tmp_path / "out.png").symlink_to("pictures/render.png")
    (tmp_path / "out.npy").symlink_to("pictures/render.npy")
    (tmp_path / "pictures").mkdir()
    status, out, err = cli_out_err("render", "-o", str(tmp_path / "out.png"), "--npy",
                                   str(tmp_path / "out.npy"), "--size", "8x8", capsys=capsys)
    assert (status, err) == (0, "")
    assert os.readlink(tmp_path / "out.png") == "pictures/render.png"
    assert os.readlink(tmp_path / "out.npy") == "pictures/render.npy"
    assert PIL.Image.open(tmp_path / "pictures/render.png").size == (8, 8)
    assert np.load(tmp_path / "pictures/render.npy").shape == (8, 8, 3)
    assert sorted(p.name for p in (tmp_path / "pictures").iterdir()) == ["render.npy",
                                                                        "render.png"]


def test_a_scene_file_that_is_a_pipe_is_refused_without_waiting(folder, capsys):
    pipe = folder / "scene.toml"
    os.mkfifo(pipe)
    status, err = cli("render", str(pipe), "-o", str(folder / "out.png"), capsys=capsys)
    assert_one_clear_line(status, err, [f"{pipe}: <file>: is not a regular file"])


def disk_full_at(monkeypatch, write: int) -> list:
    """The system refusing the `write`-th temporary file (ENOSPC, as a full disk does);
    returns the list of the outputs tried."""
    import errno

    from lighting_demo import images
    real, tried = images._temporary, []

    def refusing(path):
        tried.append(path)
        if len(tried) == write:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(path)
    monkeypatch.setattr(images, "_temporary", refusing)
    return tried


def test_a_second_output_that_cannot_be_written_leaves_the_first_unchanged(folder, capsys,
                                                                            monkeypatch):
    """The PNG and the array are written together: the disk filling up at the second leaves
    the first as it was, and no temporary."""
    tried = disk_full_at(monkeypatch, write=2)
    before = snapshot(folder)
    status, err = cli("render", "-o", str(folder / "out.png"), "--npy", str(folder / "out.npy"),
                      "--size", "8x8", capsys=capsys)
    assert_one_clear_line(status, err, [f"cannot write {folder / 'out.npy'}",
                                        "No space left on device"])
    assert snapshot(folder) == before and len(tried) == 2
    assert not [p for p in folder.iterdir() if p.name.endswith(".tmp")]


def test_a_folder_output_that_cannot_be_completed_writes_none_of_it(folder, capsys):
    """step's slides: one name of the set is taken by a folder, which no rename may replace;
    every other slide is left unwritten too (no half-updated set)."""
    slides = folder / "slides"
    (slides / "steps.html").mkdir(parents=True)
    before = snapshot(folder)
    status, err = cli("step", "-o", str(slides), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"cannot write {slides / 'steps.html'}: it is a folder"])
    assert snapshot(folder) == before
    assert sorted(p.name for p in slides.iterdir()) == ["steps.html"]


def test_a_scene_with_no_objects_is_checked_and_explained_not_an_internal_error(folder,
                                                                                  capsys):
    """Nothing to compare: check fails as it does on any empty image (exit 1, saying so);
    explain shows the background."""
    scene = folder / "empty.toml"
    scene.write_text(LIGHT)
    assert main(["check", str(scene), "--size", "16x16"]) == 1
    out = capsys.readouterr()
    assert "nothing is covered: there is nothing to compare" in out.out and not out.err
    assert main(["explain", str(scene), "--size", "16x16", "--pixel", "8", "8"]) == 0
    assert "nothing is hit: the background" in capsys.readouterr().out


def test_a_text_mesh_that_is_not_utf8_loads(folder, capsys):
    """An OBJ written on Windows with a Latin-1 comment (trimesh decodes it with
    charset-normalizer)."""
    (folder / "latin.obj").write_bytes(b"# caf\xe9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh="latin.obj"))
    assert main(["render", str(scene), "-o", str(folder / "new.png"), "--size", "8x8"]) == 0
    assert (folder / "new.png").stat().st_size > 0


def test_step_may_not_overwrite_its_own_scene_file(folder, capsys):
    """A scene file named like one of the outputs, inside the output folder."""
    slides = folder / "slides"
    slides.mkdir()
    scene = slides / "contact_sheet.png"
    scene.write_text(OBJECT.format(mesh="sphere") + LIGHT)
    before = snapshot(folder)
    status, err = cli("step", str(scene), "-o", str(slides), "--size", "16x16", capsys=capsys)
    assert_one_clear_line(status, err, [f"cannot write {scene}: it is an input of this run"])
    assert snapshot(folder) == before


def test_a_refused_write_into_a_new_folder_leaves_no_folder(folder, capsys, monkeypatch):
    """Nor the folders made above it."""
    disk_full_at(monkeypatch, write=1)
    before = snapshot(folder)
    status, err = cli("step", "-o", str(folder / "new" / "deeper"), "--size", "16x16",
                      capsys=capsys)
    assert_one_clear_line(status, err, ["No space left on device"])
    assert not (folder / "new").exists() and snapshot(folder) == before


def test_figures_check_failing_is_one_line_exit_1_and_writes_nothing(folder, capsys,
                                                                    monkeypatch):
    """The oracle not confirming a panel is not the user's mistake: exit 1 as `check`, the
    failures on stdout, one line on stderr."""
    from lighting_demo.apps import figures
    monkeypatch.setattr(figures, "check_panels", lambda figure, renderer: ["panel 1: FAIL"])
    status, err = cli("figures", "-o", str(folder / "figs"), "--check", capsys=capsys)
    assert status == 1 and err.count("\n") == 1 and "does not confirm every panel" in err
    assert not (folder / "figs").exists()


def test_a_root_that_is_not_a_folder_is_named(folder, capsys, monkeypatch):
    monkeypatch.setenv("LIGHTING_DEMO_ROOT", str(folder / "no such folder"))
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh="sphere"))
    before = snapshot(folder)
    status, err = cli("render", str(scene), "-o", str(folder / "out.png"), capsys=capsys)
    assert_one_clear_line(status, err, [f"LIGHTING_DEMO_ROOT={folder / 'no such folder'}",
                                        "must be an existing folder"])
    assert snapshot(folder) == before


@pytest.mark.parametrize("command", ["step", "figures"])
def test_an_empty_output_folder_name_is_refused(folder, capsys, command, monkeypatch):
    """`-o ''` (an unset shell variable) would write into the current folder."""
    monkeypatch.chdir(folder)
    before = snapshot(folder)
    status, err = cli(command, "-o", "", capsys=capsys)
    assert_one_clear_line(status, err, ["-o '': name a folder"])
    assert snapshot(folder) == before


@pytest.mark.parametrize("stages", [("diffuse", "difuse"), "ambient", ("ambient", "ambient")])
def test_the_python_api_refuses_stage_names_it_does_not_know(stages):
    """As the command line does: a typo is an error, not a stage silently left off (and a
    string is not a list of its letters)."""
    from lighting_demo import Features, default_scene
    from lighting_demo.errors import UserError
    with pytest.raises(UserError, match="must be a list of distinct names from ambient"):
        Features.from_scene(default_scene(), stages)


def test_stages_empty_in_the_scene_turns_every_stage_off(tmp_path):
    """`[render] stages = []`, as docs/scene-files.md says, is no stage at all (not "all")."""
    from lighting_demo import Features, load_scene
    scene = tmp_path / "scene.toml"
    scene.write_text("[render]\nstages = []\n" + OBJECT.format(mesh="sphere") + LIGHT)
    assert Features.from_scene(load_scene(scene)).stages == ()


def test_a_size_beyond_the_oracles_memory_is_refused_before_any_work(folder, capsys):
    """`check` runs the oracle on the whole image (`explain`, on a window, has no such limit)."""
    before = snapshot(folder)
    status = main(["check", "--size", "4096x4096"])
    out, err = capsys.readouterr()
    assert_one_clear_line(status, err, ["size 4096x4096: the oracle works in float64",
                                        "e.g. 2048x2048"])
    assert out == "", "nothing rendered first"
    assert snapshot(folder) == before


@pytest.mark.parametrize("width, height, msaa", [(16.0, 16, 0), (True, 16, 0), (16, 16, "4")])
def test_the_renderer_refuses_sizes_that_are_not_integers(width, height, msaa):
    from lighting_demo import Renderer
    from lighting_demo.errors import UserError
    with pytest.raises(UserError, match="must be an integer"):
        Renderer(width, height, msaa=msaa)


def _lab(folder: Path, first_lines: str) -> Path:
    """folder/lab: the package's lighting.glsl, `first_lines` before it."""
    lab = folder / "lab"
    lab.mkdir()
    packaged = files("lighting_demo.shaders").joinpath("lighting.glsl").read_text(encoding="utf-8")
    (lab / "lighting.glsl").write_text(first_lines + packaged, encoding="utf-8")
    return lab


def _leading_out(folder: Path) -> Path:
    lab = _lab(folder, "// the lab's\n\n#include \"helpers.glsl\"\n")
    (folder / "helpers.glsl").write_text("float helper() { return 1.0; }\n")
    (lab / "helpers.glsl").symlink_to(folder / "helpers.glsl")
    return lab


def _wrong_folder(folder: Path) -> Path:
    (folder / "notes").mkdir()
    (folder / "notes" / "lightning.glsl").write_text("// a misspelt name\n")
    return folder / "notes"


# (what is wrong, the --shaders folder it makes in the scene folder, words of the one line;
# {dir} is the folder, {lab} its lighting.glsl)
SHADER_FOLDER_MISTAKES = [
    ("no such folder", lambda folder: folder / "nowhere", ["--shaders {dir}: no such folder"]),
    ("a file", lambda folder: folder / "out.png", ["--shaders {dir}: is not a folder"]),
    ("none of the package's files", _wrong_folder,
     ["--shaders {dir}: holds none of the package's shader files", "expected one or more of ",
      "illuminate.glsl", "lighting.glsl", "phong.frag"]),
    ("an #include of ..", lambda folder: _lab(folder, '#include "../secret.glsl"\n'),
     ['{lab}: line 1: #include "../secret.glsl" names a file outside --shaders {dir}']),
    ("an absolute #include", lambda folder: _lab(folder, '\n#include "/etc/passwd"\n'),
     ['{lab}: line 2: #include "/etc/passwd" names a file outside --shaders {dir}']),
    ("an #include of a link leading out", _leading_out,
     ['{lab}: line 3: #include "helpers.glsl": {dir}/helpers.glsl is a link leading outside '
      "--shaders {dir}"]),
    ("an #include found nowhere", lambda folder: _lab(folder, '//\n#include "helpers.glsl"\n'),
     ['{lab}: line 2: #include "helpers.glsl": no such file in --shaders {dir}, nor among the '
      "package's shaders"]),
]


@pytest.mark.parametrize("what, make, words", SHADER_FOLDER_MISTAKES,
                         ids=[m[0] for m in SHADER_FOLDER_MISTAKES])
def test_each_kind_of_bad_shader_folder_is_one_line_exit_2_before_any_work(folder, capsys, what,
                                                                           make, words):
    shaders = make(folder)
    before = snapshot(folder)
    status, out, err = cli_out_err("render", "-o", str(folder / "out.png"), "--npy",
                                   str(folder / "out.npy"), "--explain", "--shaders",
                                   str(shaders), capsys=capsys)
    assert_one_clear_line(status, err, [word.format(dir=shaders, lab=shaders / "lighting.glsl")
                                        for word in words])
    assert out == "", "nothing explained or rendered first"
    assert snapshot(folder) == before


@pytest.mark.parametrize("command", [["render", "-o", "{folder}/out.png"], ["check"],
                                     ["explain", "--pixel", "1", "1"],
                                     ["step", "-o", "{folder}/slides"]])
def test_every_command_with_shaders_checks_the_folder_before_any_work(folder, capsys, command):
    before = snapshot(folder)
    args = [part.format(folder=folder) for part in command]
    status, out, err = cli_out_err(*args, "--shaders", str(folder / "nowhere"), capsys=capsys)
    assert_one_clear_line(status, err, [f"--shaders {folder / 'nowhere'}: no such folder"])
    assert out == ""
    assert snapshot(folder) == before


@pytest.mark.parametrize("method", ["render", "render_features", "draw", "finish",
                                    "read_depth", "render_baseline"])
def test_a_released_renderer_says_so_in_every_public_method(method):
    """After `with` (or release()), moderngl's released objects raised AttributeError:
    'InvalidObject' object has no attribute '__enter__'."""
    from lighting_demo import Features, Renderer, default_scene
    scene = default_scene()
    with Renderer(8, 8) as renderer:
        pass
    arguments = {"render": (scene,), "render_features": (scene, Features.from_scene(scene)),
                 "draw": (scene, Features.from_scene(scene), None), "finish": (),
                 "read_depth": (), "render_baseline": (scene,)}[method]
    with pytest.raises(RuntimeError, match=r"^this Renderer has been released \(by `with` "
                                           r"or release\(\)\); make a new one$"):
        getattr(renderer, method)(*arguments)


def test_a_scene_whose_objects_name_a_material_it_lacks_is_refused_where_it_is_made():
    """A scene with a material taken away failed later, in the renderer, with a bare
    KeyError: 'grey_matte'. A new scene (dataclasses.replace) is checked as it is made, and a
    loaded scene's materials cannot be changed in place."""
    import dataclasses

    from lighting_demo import default_scene
    scene = default_scene()
    kept = {name: m for name, m in scene.materials.items() if name != "grey_matte"}
    with pytest.raises(ValueError, match=r"^object\[\d+\]\.material: no material 'grey_matte' "
                                         r"in this scene \(it has: "):
        dataclasses.replace(scene, materials=kept)
    with pytest.raises(TypeError):
        del scene.materials["grey_matte"]
    with pytest.raises(TypeError):
        scene.materials["new"] = scene.materials["grey_matte"]
    assert "grey_matte" in scene.materials


def test_a_scene_pickles_deep_copies_and_becomes_a_dict():
    """Its read-only materials as well (a mappingproxy, which they were, cannot be pickled):
    for multiprocessing and notebooks, and the copy is read-only too."""
    import copy
    import dataclasses
    import pickle

    from lighting_demo import default_scene
    scene = default_scene()
    for twin in (pickle.loads(pickle.dumps(scene)), copy.deepcopy(scene)):
        assert twin == scene
        with pytest.raises(TypeError):
            twin.materials["new"] = scene.materials["grey_matte"]
    assert dataclasses.asdict(scene)["materials"].keys() == scene.materials.keys()


# -- the files a mesh names -----------------------------------------------------------------

def mesh_naming(folder: Path, kind: str, name: str) -> str:
    """A box in `folder` as a mesh file that names the side file `name` (not made: the test
    puts what it will in its place): a glTF's buffer or image, an OBJ's .mtl or the texture
    its .mtl names, a PLY's texture. Its file name."""
    box = trimesh.creation.box()
    if kind.startswith("glTF"):
        files = trimesh.exchange.gltf.export_gltf(trimesh.Scene(box))
        gltf = json.loads(files.pop("model.gltf"))
        for file, data in files.items():
            (folder / file).write_bytes(data)
        if kind == "glTF buffer":
            gltf["buffers"][0]["uri"] = name
        else:
            gltf["images"] = [{"uri": name}]
        (folder / "box.gltf").write_text(json.dumps(gltf))
        return "box.gltf"
    if kind == "PLY texture":
        ply = box.export(file_type="ply", encoding="ascii")
        (folder / "box.ply").write_bytes(ply.replace(
            b"element vertex", f"comment TextureFile {name}\nelement vertex".encode(), 1))
        return "box.ply"
    mtl = name if kind == "OBJ .mtl" else "box.mtl"
    if kind == "OBJ texture":
        (folder / "box.mtl").write_text(f"newmtl m\nKd 1 1 1\nmap_Kd {name}\n")
    (folder / "box.obj").write_text(f"mtllib {mtl}\n" + box.export(file_type="obj"))
    return "box.obj"


def cli_in_a_process(*args: str) -> subprocess.CompletedProcess:
    """`lighting-demo ARGS` in a process of its own, stopped after 60 s: for a mistake that
    could make it wait for ever, which would hang the tests in this one."""
    return subprocess.run([sys.executable, "-m", "lighting_demo.cli", *args],
                          capture_output=True, text=True, timeout=60)


# (what, the side file's kind, its name, what is in its place, words the one line must hold)
SIDE_FILE_MISTAKES = [
    ("a glTF buffer named with a NUL byte", "glTF buffer", "buf\0.bin", "nothing",
     "not a usable name: embedded null byte"),
    ("a glTF buffer that is a pipe", "glTF buffer", "buf.bin", "pipe",
     "it is a pipe, socket or device, not a file"),
    ("a glTF buffer that is a folder", "glTF buffer", "buf.bin", "folder", "it is a folder"),
    ("a glTF buffer that is empty", "glTF buffer", "buf.bin", "empty", "it is empty"),
    ("a glTF buffer that is missing", "glTF buffer", "buf.bin", "nothing",
     "there is no such file in {folder}, the mesh's folder"),
    ("a glTF buffer named by 5000 characters", "glTF buffer", "b" * 5000, "nothing",
     "File name too long"),
    ("a glTF image that is a pipe", "glTF image", "image.png", "pipe",
     "it is a pipe, socket or device, not a file"),
    ("an OBJ's .mtl that is a pipe", "OBJ .mtl", "box.mtl", "pipe",
     "it is a pipe, socket or device, not a file"),
    ("an OBJ's texture that is a pipe", "OBJ texture", "tex.png", "pipe",
     "it is a pipe, socket or device, not a file"),
    ("an OBJ's texture that is a folder", "OBJ texture", "tex.png", "folder", "it is a folder"),
    ("a PLY's texture that is a pipe", "PLY texture", "tex.png", "pipe",
     "it is a pipe, socket or device, not a file"),
    # a link in the mesh's folder is followed, and what it leads to checked (it was passed
    # over as missing, and the texture the .mtl names left open to an output: the fuzzer)
    ("an OBJ's .mtl that is a link to /dev/zero", "OBJ .mtl", "box.mtl", "/dev/zero",
     "it is a pipe, socket or device, not a file"),
    ("a glTF buffer that is a link to /dev/zero", "glTF buffer", "buf.bin", "/dev/zero",
     "it is a pipe, socket or device, not a file"),
    ("an OBJ's .mtl that is a link to itself", "OBJ .mtl", "box.mtl", "a loop", "a link loop"),
]


@pytest.mark.slow
@pytest.mark.parametrize("what, kind, name, there, reason", SIDE_FILE_MISTAKES,
                         ids=[m[0] for m in SIDE_FILE_MISTAKES])
def test_each_kind_of_bad_side_file_is_one_line_exit_2_without_waiting(folder, what, kind,
                                                                        name, there, reason):
    """A file a mesh names is checked as the mesh itself is, before trimesh reads it: a pipe
    would make trimesh wait for ever, a NUL byte in its name was an internal error."""
    mesh = mesh_naming(folder, kind, name)
    if there == "pipe":
        os.mkfifo(folder / name)
    elif there == "folder":
        (folder / name).mkdir()
    elif there == "empty":
        (folder / name).write_bytes(b"")
    elif there.startswith("/"):
        (folder / name).symlink_to(there)
    elif there == "a loop":
        (folder / name).symlink_to(name)
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh=mesh))
    before = snapshot(folder)
    result = cli_in_a_process("render", str(scene), "-o", str(folder / "out.png"),
                              "--size", "8x8")
    quoted = name if len(name) <= 100 else name[:99] + "…"   # a message quotes 100 at most
    assert_one_clear_line(result.returncode, result.stderr, [
        f"{scene}: object[0].mesh: '{mesh}': cannot read {quoted!r}, a file it refers to "
        f"({reason.format(folder=folder)})"])
    assert snapshot(folder) == before


@pytest.mark.parametrize("mtllib", ["mtllib box.mtl\n", "# mtllib\n",
                                    "# exported by a tool; no mtllib used\n"],
                         ids=["a missing .mtl", "mtllib alone in a comment",
                              "mtllib in a comment"])
@pytest.mark.slow
def test_an_obj_naming_a_material_file_that_is_not_there_loads(folder, mtllib):
    """An OBJ's materials draw nothing here, and trimesh finds `mtllib` anywhere in the file,
    comments too: a name found nowhere is left out (a glTF's missing buffer, which trimesh
    cannot do without, is the error above). One that is there is still checked."""
    (folder / "box.obj").write_text(mtllib + trimesh.creation.box().export(file_type="obj"))
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh="box.obj"))
    result = cli_in_a_process("render", str(scene), "-o", str(folder / "out.png"),
                              "--size", "8x8")
    assert (result.returncode, result.stderr) == (0, ""), result.stderr
    assert (folder / "out.png").is_file()


def test_a_mesh_with_a_nan_transform_is_one_line_without_numpys_warning(folder):
    """NumPy warned of the NaN matrix's determinant before the error (on stderr, then as a
    note on stdout): the error says what is wrong with the file, and nothing else is said."""
    box = trimesh.Scene()
    box.add_geometry(trimesh.creation.box(), transform=np.full((4, 4), np.nan))
    (folder / "nan.glb").write_bytes(box.export(file_type="glb"))
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh="nan.glb"))
    result = cli_in_a_process("render", str(scene), "-o", str(folder / "out.png"),
                              "--size", "8x8")
    assert_one_clear_line(result.returncode, result.stderr,
                          ["'nan.glb': has a vertex that is NaN or infinite"])
    assert result.stdout == ""


def test_a_texture_that_is_not_an_image_loads_without_a_word(folder):
    """The texture draws nothing here (the scene's materials do): trimesh logged its failure
    to decode it, with a traceback, to stderr."""
    mesh = mesh_naming(folder, "PLY texture", "tex.png")
    (folder / "tex.png").write_text("not an image")
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh=mesh) + LIGHT)
    result = cli_in_a_process("render", str(scene), "-o", str(folder / "new.png"),
                              "--size", "8x8")
    assert result.returncode == 0 and result.stderr == "", result.stderr
    assert result.stdout == f"wrote {folder / 'new.png'} (8x8, phong shading, display: linear)\n"


@pytest.mark.parametrize("command, output", [
    (["render", "-o", "{}"], "tex.png"),
    (["render", "--npy", "{}"], "buffer.npy"),
    (["check", "--diff", "{}"], "tex.png"),
    (["compare", "-o", "{}"], "tex.png"),
    (["step", "-o", "{folder}"], "contact_sheet.png"),
], ids=["render -o", "render --npy", "check --diff", "compare -o", "step -o"])
def test_no_output_may_be_a_file_a_mesh_names(folder, capsys, command, output):
    """An OBJ's texture (named in its .mtl) or a glTF's buffer is read by the run as much as the
    mesh is: `-o tex.png` wrote the render over the texture it had just read."""
    obj = mesh_naming(folder, "OBJ texture", "tex.png")
    (folder / "box.mtl").write_text("newmtl m\nmap_Kd tex.png\nnewmtl n\n"
                                    "map_Kd contact_sheet.png\n")
    for texture in ("tex.png", "contact_sheet.png"):
        PIL.Image.new("RGB", (2, 2)).save(folder / texture)
    gltf = mesh_naming(folder, "glTF buffer", "buffer.npy")
    (folder / "gltf_buffer_0.bin").rename(folder / "buffer.npy")
    scene = folder / "scene.toml"
    scene.write_text(OBJECT.format(mesh=obj) + f'[[object]]\nmesh = "{gltf}"\nmaterial = "m"\n'
                     + LIGHT)
    before = snapshot(folder)
    args = [part.format(folder / output, folder=folder) for part in command]
    status, err = cli(args[0], str(scene), *args[1:], "--size", "16x16", capsys=capsys)
    said = (f"cannot write {folder / output}: it is an input of this run" if args[0] == "step"
            else f"{command[1]} {folder / output}: is an input of this run")
    assert_one_clear_line(status, err, [said])
    assert snapshot(folder) == before


def test_figures_may_not_write_over_a_file_a_figures_mesh_names(folder, capsys):
    figure = files("lighting_demo.figures").joinpath("03_spotlight.toml").read_text("utf-8")
    obj = mesh_naming(folder, "OBJ texture", "index.html")
    (folder / "index.html").write_text("the texture, whatever its name")
    mine = folder / "mine.toml"
    mine.write_text(figure.replace('mesh = "plane_fine"', f'mesh = "{obj}"'), encoding="utf-8")
    before = snapshot(folder)
    status, err = cli("figures", str(mine), "-o", str(folder), capsys=capsys)
    assert_one_clear_line(status, err, [f"cannot write {folder / 'index.html'}: it is an input "
                                        "of this run"])
    assert snapshot(folder) == before
