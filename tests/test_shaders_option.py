"""`--shaders DIR` and `Renderer(shaders=DIR)`: a folder's shader files in place of the
package's of the same name, every other file (and every #include not in the folder) the
package's. The commands run in this process (main() is what the console script runs), on
both backends through LIGHTING_DEMO_BACKEND; the folder is given relative, as a user types it.
The folder's bad-input cases are in test_bad_input.py with the others.
"""
from __future__ import annotations

import os
import re
import shlex
from importlib.resources import files

import numpy as np
import pytest

from lighting_demo import Renderer, load_scene
from lighting_demo.cli import main
from lighting_demo.gl import programs
from lighting_demo.gl.programs import ShaderFiles, expand, package_folder, packaged_names

from scenes import close_sphere

PACKAGED = files("lighting_demo.shaders")
# R = (N·L)N − L: the lecture's factor 2 dropped from Phong's reflection vector
REFLECTION_WITHOUT_2 = ("2.0 * dot(N, L) * N - L", "dot(N, L) * N - L")
SIZE = 48
# A sphere filling the view, its highlight in view: every pixel is compared (no silhouette),
# so the package's shaders pass at this small size and a wrong specular shows
SPECULAR_SPHERE = close_sphere(SIZE) + """
    [[light]]
    type = "point"
    position = [1.5, 1.2, 2.0]
"""


@pytest.fixture
def here(tmp_path, monkeypatch, backend):
    """tmp_path as the working folder, holding scene.toml; the commands on `backend`."""
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)
    (tmp_path / "scene.toml").write_text(SPECULAR_SPHERE, encoding="utf-8")
    return tmp_path


@pytest.fixture
def copy(tmp_path):
    """tmp_path/copy: a copy of every one of the package's shader files."""
    folder = tmp_path / "copy"
    folder.mkdir()
    for name in packaged_names():
        (folder / name).write_bytes(PACKAGED.joinpath(name).read_bytes())
    return folder


def edit(path, old: str, new: str) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text, f"{old!r} is not in {path}"
    path.write_text(text.replace(old, new), encoding="utf-8")


def line_of(text: str, part: str) -> int:
    return text[:text.index(part)].count("\n") + 1


def shaders_line(out: str) -> str:
    return next(line for line in out.splitlines() if line.startswith("shaders: "))


def test_a_copy_with_a_wrong_reflection_fails_the_check_naming_specular(here, copy, capsys):
    packaged = PACKAGED.joinpath("lighting.glsl").read_bytes()
    edit(copy / "lighting.glsl", *REFLECTION_WITHOUT_2)
    status = main(["check", "scene.toml", "--shaders", "copy", "--size", f"{SIZE}x{SIZE}"])
    out = capsys.readouterr().out
    assert status == 1, out
    assert "the difference appears when the stage `specular` is added (term specular)" in out
    assert out.endswith("NOT within the bound\n")
    assert PACKAGED.joinpath("lighting.glsl").read_bytes() == packaged
    # the explain it prints runs on the copy too: there the pixel is outside the bound
    explain = shlex.split(re.search(r"each formula there with its inputs: (.*)", out)[1])
    assert explain[-2:] == ["--shaders", "copy"]
    assert main(explain[1:]) == 0
    assert capsys.readouterr().out.endswith(": outside the bound\n")


def test_an_unmodified_copy_passes_the_check_and_every_file_is_read_from_it(here, copy,
                                                                           capsys):
    status = main(["check", "scene.toml", "--shaders", "copy", "--size", f"{SIZE}x{SIZE}"])
    out = capsys.readouterr().out
    assert status == 0, out
    assert out.endswith("\nwithin the bound\n")
    assert shaders_line(out) == ("shaders: --shaders copy: no file differs from the "
                                 f"package's; the package's, {package_folder()}")
    shaders = ShaderFiles("copy")
    assert all(shaders.own(name) for name in packaged_names())


@pytest.mark.parametrize("new, says", [("return ka * * Ia;", "syntax error, unexpected '*'"),
                                       ("return ka * Ib;", "`Ib' undeclared")])
@pytest.mark.parametrize("command", [["render", "-o", "out.png"], ["check"],
                                     ["explain", "--pixel", "1", "1"], ["step", "-o", "slides"]])
def test_a_compile_error_in_the_copy_names_the_copied_file_and_line(here, copy, capsys, command,
                                                                     new, says):
    """Every command reads the folder, and a mistake there is the user's: exit 2, one line,
    nothing written. (An undeclared name is an error Mesa gives source number 0.)"""
    line = line_of((copy / "lighting.glsl").read_text(encoding="utf-8"), "return ka * Ia;")
    edit(copy / "lighting.glsl", "return ka * Ia;", new)
    status = main([command[0], "scene.toml", "--shaders", "copy", "--size", "16x16",
                   *command[1:]])
    err = capsys.readouterr().err
    assert status == 2, err
    assert err == (f"lighting-demo: error: {os.path.join('copy', 'lighting.glsl')}: line {line}: "
                   f"GLSL compile error: {says}\n")
    assert sorted(os.listdir(here)) == ["copy", "scene.toml"]


def test_a_packaged_file_the_folder_breaks_is_the_users_error_and_ours_stays_internal(
        here, capsys, monkeypatch):
    """A folder whose lighting.glsl has no reflection_R: the packaged illuminate.glsl, which
    calls it, fails, and that is the folder's doing. Without a folder, a compile error is a
    bug of the package's: an internal error (exit 1)."""
    (here / "lab").mkdir()
    (here / "lab" / "lighting.glsl").write_text(PACKAGED.joinpath("lighting.glsl").read_text(
        encoding="utf-8").replace("vec3 reflection_R(", "vec3 reflect_R("), encoding="utf-8")
    line = line_of(PACKAGED.joinpath("illuminate.glsl").read_text(encoding="utf-8"),
                   "reflection_R(N, L)")
    status = main(["render", "scene.toml", "--shaders", "lab", "-o", "out.png"])
    err = capsys.readouterr().err
    assert (status, err) == (2, "lighting-demo: error: illuminate.glsl (the package's, built "
                                f"with --shaders lab): line {line}: GLSL compile error: no "
                                "function with name 'reflection_R'\n")
    real = programs.chunk
    monkeypatch.setattr(programs, "chunk", lambda name: real(name).replace(
        "vec3 reflection_R(", "vec3 reflect_R(") if name == "lighting.glsl" else real(name))
    status = main(["render", "scene.toml", "-o", "out.png"])
    err = capsys.readouterr().err
    assert status == 1 and err.startswith("lighting-demo: internal error: ShaderError: "), err
    assert not (here / "out.png").exists()


def test_render_explain_and_info_say_where_the_shaders_are_read(here, capsys):
    """A lab's folder: its lighting.glsl alone (changed), every other file the package's."""
    (here / "lab").mkdir()
    (here / "lab" / "lighting.glsl").write_bytes(PACKAGED.joinpath("lighting.glsl").read_bytes()
                                                 + b"\n// a student's line\n")
    for shaders, says in ((["--shaders", "lab"], f"{os.path.join('lab', 'lighting.glsl')}; "
                           "every other file as the package's"), ([], "the package's")):
        assert main(["render", "scene.toml", "--explain", "-o", "out.png", *shaders]) == 0
        assert shaders_line(capsys.readouterr().out) == f"shaders: {says}, {package_folder()}"
    assert main(["info"]) == 0
    assert f"\nshaders:     {package_folder()}\n" in capsys.readouterr().out


def test_variants_of_two_shader_texts_never_mix(backend, tmp_path, copy):
    """Each Renderer builds every variant from the text it read when it was made: the
    package's renderer is untouched by the copy's, and an edit to the copy made meanwhile
    reaches a new Renderer only. (One program on one context gives the same bits: images of
    the same text are compared exactly.)"""
    (tmp_path / "scene.toml").write_text(SPECULAR_SPHERE, encoding="utf-8")
    scene = load_scene(tmp_path / "scene.toml")
    edit(copy / "lighting.glsl", *REFLECTION_WITHOUT_2)
    with Renderer(SIZE, SIZE, backend=backend) as packaged, \
            Renderer(SIZE, SIZE, backend=backend, shaders=copy) as copied:
        right = {shading: packaged.render(scene, shading=shading) for shading in ("phong",
                                                                                 "gouraud")}
        wrong = copied.render(scene, shading="phong")
        # R = (N·L)N − L moves the highlight: where it was, the specular term is lost
        assert np.abs(wrong - right["phong"]).max() > 0.1
        assert np.array_equal(packaged.render(scene, shading="phong"), right["phong"])
        edit(copy / "lighting.glsl", *reversed(REFLECTION_WITHOUT_2))   # the copy put right
        # a variant the copy's renderer builds now is still of the text it read
        assert np.abs(copied.render(scene, shading="gouraud") - right["gouraud"]).max() > 0.1
        with Renderer(SIZE, SIZE, backend=backend, shaders=copy) as corrected:
            assert np.array_equal(corrected.render(scene, shading="gouraud"), right["gouraud"])


def test_a_folder_file_replaces_the_packages_and_its_includes_resolve_there_first(tmp_path):
    """lab/lighting.glsl includes parts/helpers.glsl (the lab's own) and
    transparency_pars.glsl (the package's: the lab has none)."""
    lab = tmp_path / "lab"
    (lab / "parts").mkdir(parents=True)
    packaged = PACKAGED.joinpath("lighting.glsl").read_text(encoding="utf-8")
    (lab / "lighting.glsl").write_text('#include "parts/helpers.glsl"\n#include '
                                       '"transparency_pars.glsl"\n' + packaged, encoding="utf-8")
    (lab / "parts" / "helpers.glsl").write_text("float helper() { return 1.0; }\n",
                                                encoding="utf-8")
    shaders = ShaderFiles(lab)
    source, names = expand("phong.frag", shaders)
    assert names[:3] == ["phong.frag", "illuminate.glsl", "lighting.glsl"]
    assert names[3:5] == ["parts/helpers.glsl", "transparency_pars.glsl"]
    assert "float helper() { return 1.0; }" in source and packaged in source
    assert [shaders.label(name) for name in names[:5]] == [
        "phong.frag", "illuminate.glsl", f"{lab}/lighting.glsl", f"{lab}/parts/helpers.glsl",
        "transparency_pars.glsl"]
    assert shaders.text("illuminate.glsl") == PACKAGED.joinpath("illuminate.glsl").read_text(
        encoding="utf-8")
    assert shaders.where == (f"{lab}/lighting.glsl, {lab}/parts/helpers.glsl; every other "
                             f"file as the package's, {package_folder()}")
