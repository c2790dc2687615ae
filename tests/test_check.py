"""Whole renders against the oracle: every stage, shading, light type, specular
model and viewer, on EGL and OSMesa; and deliberately wrong shaders are caught and named.

The bound is the oracle's interval [lo, hi], derived in lighting_demo/oracle/error.py from
float32 rounding and the rasteriser's sub-pixel precision: nothing here is tuned. The scenes
fill the frame (a sphere seen from close by, a floor seen from above), so almost no pixel is
excluded at silhouettes and a small image is a strict test.
"""
from __future__ import annotations

import itertools
import re
import shlex
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from lighting_demo import Features, Renderer, default_scene, load_scene, oracle
from lighting_demo.cli import main
from lighting_demo.apps.check import check_scene, stage_sets
from lighting_demo.compare import MAX_EXCLUDED, Comparison
from lighting_demo.lecture import TABLE
from lighting_demo.scene import SHADINGS, SPECULAR_MODELS, STAGES, VIEWERS

from scenes import close_sphere

SIZE = 64
LIGHTS = {
    "point": """
        [[light]]
        type = "point"
        position = [1.5, 1.2, 2.0]
        intensity = [1.0, 0.9, 0.8]
        attenuation = [1.0, 0.2, 0.1]
    """,
    # from the left and behind: the terminator N·L = 0 crosses the image
    "directional": """
        [[light]]
        type = "directional"
        direction = [1.0, -0.3, -0.2]
        intensity = [0.9, 0.9, 1.0]
    """,
    # aimed across the sphere so the cone's edge crosses the image
    "spot": """
        [[light]]
        type = "spot"
        position = [0.6, 0.8, 2.5]
        direction = [-0.3, -0.4, -1.0]
        cutoff = 14.0
        exponent = 6.0
        intensity = [1.0, 1.0, 0.7]
        attenuation = [1.0, 0.0, 0.05]
    """,
}
CLOSE_SPHERE = close_sphere(SIZE)


def assert_passes(report):
    failing = [c.summary() for c in report.comparisons if not c.passed]
    assert not failing, "\n".join(failing + report.findings)


def stages_alone(features: Features):
    return [(stage,) for stage in STAGES if stage in features.stages]


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("light", LIGHTS)
def test_each_stage_alone_and_accumulated(renderer_of, scene_from, shading, light):
    scene = scene_from(CLOSE_SPHERE + LIGHTS[light])
    renderer = renderer_of(SIZE, SIZE)
    report = check_scene(renderer, scene, shading=shading)
    expected = ["ambient", "diffuse", "specular"] + (["radial"] if light != "directional" else []) \
        + (["angular"] if light == "spot" else [])
    assert [c.label for c in report.comparisons] == ["+".join(expected[:k])
                                                     for k in range(1, len(expected) + 1)]
    assert_passes(report)
    for alone in stages_alone(Features.from_scene(scene, shading=shading)):
        assert_passes(check_scene(renderer, scene, shading=shading, stages=alone))


@pytest.mark.slow
@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("specular, viewer", list(itertools.product(SPECULAR_MODELS, VIEWERS)))
def test_specular_models_and_viewers_with_every_light_type(renderer_of, scene_from, shading,
                                                           specular, viewer):
    scene = scene_from(CLOSE_SPHERE + "".join(LIGHTS.values()))
    report = check_scene(renderer_of(SIZE, SIZE), scene, shading=shading, specular=specular,
                         viewer=viewer, stages=("diffuse", "specular", "radial", "angular"))
    assert_passes(report)
    features = report.comparisons[-1].expected.features   # (a check keeps no terms of a pass)
    spec = oracle.render(scene, features, SIZE, SIZE)
    assert np.nanmax(spec.term("light[0] (point).specular")) > 0.05, "a visible highlight"


@pytest.mark.parametrize("width, height", [(80, 48), (48, 80)])
def test_a_wide_and_a_tall_image(renderer_of, scene_from, width, height):
    """Every other scene here is square, where an aspect ratio taken upside down (h/w for
    w/h) or a viewport with its sides swapped draws the same picture."""
    scene = scene_from(CLOSE_SPHERE.replace(f"width = {SIZE}", f"width = {width}")
                       .replace(f"height = {SIZE}", f"height = {height}")
                       + "".join(LIGHTS.values()))
    assert_passes(check_scene(renderer_of(width, height), scene))


FLOOR = f"""
    ambient = 0.1
    [render]
    width = {SIZE}
    height = {SIZE}
    [camera]
    eye = [0.0, 2.0, 1.0]
    target = [0.0, 0.0, -0.3]
    fov_y = 50.0
    [material.tiles]
    kd = 0.6
    ks = 0.4
    ns = 60.0
    [[object]]
    mesh = "plane_fine"
    material = "tiles"
    scale = 6.0
"""


@pytest.mark.parametrize("shading", SHADINGS)
def test_floor_with_all_light_types(renderer_of, scene_from, shading):
    """A flat floor filling the frame: flat, Gouraud and Phong differ only by interpolation."""
    assert_passes(check_scene(renderer_of(SIZE, SIZE), scene_from(FLOOR + "".join(LIGHTS.values())),
                              shading=shading))


@pytest.mark.slow
@pytest.mark.parametrize("kind", ["point", "directional", "spot"])
@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_every_light_of_the_most_a_scene_may_have_is_summed(renderer_of, scene_from, kind,
                                                           shading):
    """32 lights of one kind (the most a scene may have), each its own colour and place: a
    light the shaders' loop leaves out, or counts twice, fails against the oracle's sum."""
    angles = np.linspace(0.0, 2 * np.pi, 32, endpoint=False)
    lights = ""
    for k, a in enumerate(angles):
        where = [float(2.0 * np.cos(a)), float(2.0 * np.sin(a)), 1.5]
        colour = [0.01 + 0.03 * (k % 3 == c) for c in range(3)]
        if kind == "point":
            place = f"position = {where!r}"
        elif kind == "directional":
            place = f"direction = {[-x for x in where]!r}"
        else:
            place = f"position = {where!r}\ndirection = {[-x for x in where]!r}\ncutoff = 30.0"
        lights += f'[[light]]\ntype = "{kind}"\n{place}\nintensity = {colour!r}\n'
    scene = scene_from(CLOSE_SPHERE + lights)
    features = Features.from_scene(scene)
    assert getattr(features, f"num_{kind}_lights") == 32
    report = check_scene(renderer_of(SIZE, SIZE), scene, shading=shading)
    assert_passes(report)


def test_default_scene_passes_at_its_own_size(renderer_of):
    """The built-in scene: silhouettes of a sphere and a torus over a floor at 512²."""
    scene = default_scene()
    report = check_scene(renderer_of(512, 512), scene, stages=scene.render.stages)
    assert_passes(report)
    # its silhouettes (a sphere, a torus, the floor's far edge) were 1.4 % of the covered
    # pixels when this was written: the exclusions have not grown
    assert all(c.excluded_share < 0.02 for c in report.comparisons)


def test_the_documented_example_passes_at_its_own_size(renderer_of, tmp_path):
    """The example of docs/scene-files.md: one sphere of radius ~120 pixels at 512², whose
    silhouette band is about 2 % of its pixels (a cap that counted the band over the
    background too would fail it)."""
    page = (Path(__file__).parent.parent / "docs" / "scene-files.md").read_text(encoding="utf-8")
    example = page.split("```toml\n", 1)[1].split("```", 1)[0]
    (tmp_path / "example.toml").write_text(example, encoding="utf-8")
    scene = load_scene(tmp_path / "example.toml")
    assert (scene.render.width, scene.render.height, len(scene.objects)) == (512, 512, 1)
    report = check_scene(renderer_of(512, 512), scene)
    assert_passes(report)
    assert all(0.01 < c.excluded_share < MAX_EXCLUDED for c in report.comparisons), \
        "the silhouette band is excluded, and counted"


# -- the check can fail, and says which term -------------------------------------------------

WRONG = {   # a mistake a student might make → the stage and term the check must name
    "R = (N·L)N − L": (("2.0 * dot(N, L) * N - L", "dot(N, L) * N - L"), "specular"),
    "n_s off by one": (("power(VoR, ns)", "power(VoR, ns + 1.0)"), "specular"),
    "no d² term": (("a.z * d * d", "0.0"), "f_radatten"),
    "Lambert without the gate": (("NoL > 0.0 ? kd * Il * NoL : vec3(0.0)", "kd * Il * abs(NoL)"),
                                 "diffuse"),
    "cone exponent halved": (("power(VobjoVlight, a_l)", "power(VobjoVlight, 0.5 * a_l)"),
                             "f_angatten"),
}


def test_the_builtin_scene_is_named_so_and_its_explain_needs_no_file(capsys, broken_shaders):
    """The report's first line and the explain command of its worst pixel: the built-in
    scene's file is deep in the installed package, and explain reads it without one."""
    from lighting_demo.cli import main
    broken_shaders("return NoL > 0.0 ? kd * Il * NoL : vec3(0.0);",
                   "return NoL > 0.0 ? kd * Il : vec3(0.0);")   # N·L left out
    assert main(["check", "--size", "64x64", "--stages", "ambient,diffuse"]) == 1
    lines = capsys.readouterr().out.splitlines()
    assert lines[0].startswith("default scene: 64x64 on ")
    explain = next(line for line in lines if "each formula there" in line)
    assert re.search(r"lighting-demo explain --pixel \d+ \d+ --stages ambient,diffuse "
                     r"--size 64x64$", explain), explain


@pytest.mark.parametrize("mistake", WRONG)
def test_a_wrong_formula_fails_the_check_and_is_named(backend, scene_from, broken_shaders,
                                                      mistake):
    (old, new), term = WRONG[mistake]
    broken_shaders(old, new)
    scene = scene_from(CLOSE_SPHERE + "".join(LIGHTS.values()))   # the terminator is in view
    with Renderer(SIZE, SIZE, backend=backend) as renderer:   # its own program cache
        report = check_scene(renderer, scene)
    assert not report.passed, f"{mistake} was not caught"
    first = report.first_failure
    assert first.outside.any()
    assert f"(term {term})" in report.findings[0], report.findings
    first_used = TABLE[first.label.rsplit("+", 1)[-1]].first_used
    assert (report.findings[1] == first_used) == (first_used is not None), report.findings
    # the last line is the `explain` of the pixel shown, in the render that failed
    pixel = re.search(r"^at pixel \((\d+), (\d+)\)", "\n".join(report.findings), re.M)
    assert report.findings[-1] == ("each formula there with its inputs: lighting-demo explain "
                                   f"{scene.source} --pixel {pixel[1]} {pixel[2]} --stages "
                                   f"{first.label.replace('+', ',')}"), report.findings
    # the stages before the one that is wrong still pass
    assert all(c.passed for c in report.comparisons[:report.comparisons.index(first)])
    # only the render explained keeps its terms (a check's memory)
    assert [c for c in report.comparisons if c.expected.term_names] == [first]


# (V·R)^n_s or (N·H)^n_s with the exponent off by one: the highlight moves by about
# x^n_s |ln x|, up to 7·10⁻³ (two levels of an 8-bit image) at n_s = 32, and less as n_s
# grows (0.39 of the bound at n_s = 100 when the cosines' bound was not flat near x = 1)
EXPONENT_OFF_BY_ONE = list(itertools.product(SPECULAR_MODELS, (8.0, 32.0, 100.0), (-1.0, 1.0)))
SPECULAR_POWER = {"phong": "power(VoR, ns)", "blinn": "power(NoH, ns)"}


def check_exponent_off_by_one(backend, scene_from, broken_shaders, size, specular, ns, off):
    old = SPECULAR_POWER[specular]
    broken_shaders(old, old.replace("ns)", f"(ns + {off}))"))
    scene = scene_from(close_sphere(size).replace("ns = 24.0", f"ns = {ns}") + LIGHTS["point"])
    with Renderer(size, size, backend=backend) as renderer:   # its own program cache
        report = check_scene(renderer, scene, specular=specular)
    assert not report.passed, f"{specular} with n_s {off:+} at n_s = {ns} was not caught"
    assert report.findings[0] == "the difference appears when the stage `specular` is added " \
        "(term specular)", report.findings


@pytest.mark.parametrize("specular, ns, off", EXPONENT_OFF_BY_ONE)
def test_the_specular_exponent_off_by_one_fails_and_is_named(backend, scene_from,
                                                             broken_shaders, specular, ns, off):
    check_exponent_off_by_one(backend, scene_from, broken_shaders, 96, specular, ns, off)


@pytest.mark.slow
@pytest.mark.parametrize("size", [256, 512])
@pytest.mark.parametrize("specular, ns, off", EXPONENT_OFF_BY_ONE)
def test_the_specular_exponent_off_by_one_fails_at_larger_sizes(backend, scene_from,
                                                                broken_shaders, size, specular,
                                                                ns, off):
    check_exponent_off_by_one(backend, scene_from, broken_shaders, size, specular, ns, off)


@pytest.mark.parametrize("specular", SPECULAR_MODELS)
@pytest.mark.parametrize("ns", [8.0, 32.0, 100.0])
def test_the_sphere_of_the_exponent_tests_passes_with_the_right_exponent(renderer_of, scene_from,
                                                                         specular, ns):
    """The control for the tests above: the scene and its sharp highlights are not what fails."""
    scene = scene_from(close_sphere(96).replace("ns = 24.0", f"ns = {ns}") + LIGHTS["point"])
    assert_passes(check_scene(renderer_of(96, 96), scene, specular=specular))


def _without_perspective(folder: Path) -> Path:
    """A copy of the shaders in `folder` with Phong's normal interpolated linearly in the
    window (`noperspective`), not as the lecture's perspective-correct attribute."""
    from importlib.resources import files
    copy = folder / "shaders"
    copy.mkdir()
    for name, declaration in (("phong.vert", "out vec3 v_normal;"),
                              ("phong.frag", "in vec3 v_normal;")):
        text = files("lighting_demo.shaders").joinpath(name).read_text(encoding="utf-8")
        assert declaration in text
        (copy / name).write_text(text.replace(declaration, f"noperspective {declaration}"),
                                 encoding="utf-8")
    return copy


def test_phongs_normal_interpolated_without_perspective_fails(backend, scene_from, tmp_path):
    """On the close sphere at 96²: the normal first shows where diffuse is added."""
    scene = scene_from(close_sphere(96) + "".join(LIGHTS.values()))
    with Renderer(96, 96, backend=backend, shaders=str(_without_perspective(tmp_path))) as renderer:
        report = check_scene(renderer, scene, shading="phong")
    assert not report.passed, "a normal interpolated without perspective was not caught"
    assert "the stage `diffuse` is added (term diffuse)" in report.findings[0], report.findings


@pytest.mark.slow
def test_phongs_normal_interpolated_without_perspective_fails_on_the_default_scene(backend,
                                                                                   tmp_path):
    """At 512², where the mistake moves a pixel by 1.9·10⁻³ and the torus's fine mesh turns
    its normal fast: it passed while the planes' rounding at the framebuffer's origin was
    bounded for any vertex values rather than for the normal's own slopes."""
    scene = default_scene()
    width, height = scene.render.width, scene.render.height
    with Renderer(width, height, backend=backend,
                  shaders=str(_without_perspective(tmp_path))) as renderer:
        report = check_scene(renderer, scene, shading="phong")
    assert not report.passed, "a normal interpolated without perspective was not caught"
    assert "the stage `diffuse` is added (term diffuse)" in report.findings[0], report.findings


def _upside_down(a):
    return a[::-1]


def _moved_right(a):
    """The image one pixel to the right, its first column black (a readback that starts a
    pixel early)."""
    return np.concatenate([np.zeros_like(a[:, :1]), a[:, :-1]], axis=1)


# A readback laid out wrongly, in the colour image, the depth buffer or both, and the name
# check must give it (the default scene is asymmetric: its objects, lights and floor)
READBACK_MISTAKES = {
    "colour upside down": (_upside_down, None, "the colour image is upside down"),
    "colour mirrored": (lambda a: a[:, ::-1], None, "the colour image is mirrored left to right"),
    "colour BGR": (lambda a: a[..., ::-1], None, "the colour image is in BGR order"),
    "colour one pixel right": (_moved_right, None, "the colour image is shifted one pixel right"),
    "depth upside down": (None, _upside_down, "the depth buffer is upside down"),
    "both upside down": (_upside_down, _upside_down,
                         "the colour image and the depth buffer are upside down"),
}


@pytest.mark.parametrize("mistake", READBACK_MISTAKES)
def test_a_readback_laid_out_wrongly_is_named_as_such_not_as_a_formula(backend, monkeypatch,
                                                                       mistake):
    """Flipped, mirrored, BGR or shifted, the image failed as a mistake of the ambient stage."""
    colour, depth, named = READBACK_MISTAKES[mistake]
    if colour is not None:
        read = Renderer._read
        monkeypatch.setattr(Renderer, "_read", lambda self: np.ascontiguousarray(colour(read(self))))
    if depth is not None:
        read_depth = Renderer.read_depth
        monkeypatch.setattr(Renderer, "read_depth",
                            lambda self: np.ascontiguousarray(depth(read_depth(self))))
    with Renderer(128, 128, backend=backend) as renderer:   # (its own: not one shared)
        report = check_scene(renderer, default_scene())
    assert not report.passed
    assert len(report.findings) == 1, report.findings
    assert report.findings[0].startswith(f"not a formula: the readback's layout: {named}"), \
        report.findings


# Single-line mistakes in the formulas and their pipeline (file, line, the mistake), each
# checked on the close sphere at 96² under all three light types, Phong and Gouraud, with
# Blinn's highlight for the halfway vector. Each that moves a pixel by more than 1/255 must
# fail; the last three cannot move one on this scene, and why is said beside them.
SINGLE_LINE_MISTAKES = {
    "ambient without I_a": ("lighting.glsl", "ka * Ia", "ka"),
    "f_radatten without d": ("lighting.glsl", "a.y * d + a.z", "a.y + a.z"),
    "f_radatten with d for d²": ("lighting.glsl", "a.z * d * d", "a.z * d"),
    "diffuse without I_l": ("lighting.glsl", "NoL > 0.0 ? kd * Il * NoL", "NoL > 0.0 ? kd * NoL"),
    "R = 2(N·L)N + L": ("lighting.glsl", "2.0 * dot(N, L) * N - L", "2.0 * dot(N, L) * N + L"),
    "specular without I_l": ("lighting.glsl", "ks * Il * power(VoR, ns)", "ks * power(VoR, ns)"),
    "H not normalised": ("lighting.glsl", "s * inversesqrt(s2)", "s * 0.5"),
    "Phong's normal not renormalised": ("lighting.glsl", "n2 >= 1e-6 ? n * inversesqrt(n2)",
                                        "n2 >= 1e-6 ? n"),
    "V away from the viewer": ("illuminate.glsl", "normalize(-P)", "normalize(P)"),
    "L not normalised": ("illuminate.glsl", "to_light / d", "to_light"),
    "V_obj taken as L": ("illuminate.glsl", "dot(-L, u_spot_direction[i])",
                         "dot(L, u_spot_direction[i])"),
    "a light's attenuation dropped": ("illuminate.glsl", "return f * I;", "return I;"),
    # a centre exactly on the cone's edge in float32: no pixel of the scene is
    "the cone's edge left out": ("lighting.glsl", "VobjoVlight >= cos_cutoff",
                                 "VobjoVlight > cos_cutoff"),
    # a cosine past 1 only by rounding, which pow(x, 24) turns into 10⁻⁶ at most
    "power's cap at 1 dropped": ("lighting.glsl", "pow(min(x, 1.0), n)", "pow(x, n)"),
    # no surface point lies within 10⁻³ of a light
    "L's guard at d = 10⁻³": ("illuminate.glsl", "d > 1e-15 ? to_light", "d > 1e-3 ? to_light"),
}
CANNOT_SHOW = ("the cone's edge left out", "power's cap at 1 dropped", "L's guard at d = 10⁻³")


@pytest.mark.slow
@pytest.mark.parametrize("shading", ["phong", "gouraud"])
@pytest.mark.parametrize("mistake", SINGLE_LINE_MISTAKES)
def test_every_single_line_mistake_that_shows_fails(backend, scene_from, broken_shaders,
                                                    mistake, shading):
    file, old, new = SINGLE_LINE_MISTAKES[mistake]
    scene = scene_from(close_sphere(96) + "".join(LIGHTS.values()))
    specular = "blinn" if "H " in mistake else "phong"
    with Renderer(96, 96, backend=backend) as renderer:
        right = renderer.render_features(scene, Features.from_scene(scene, None, shading, specular))
    broken_shaders(old, new, file)
    with Renderer(96, 96, backend=backend) as renderer:
        wrong = renderer.render_features(scene, Features.from_scene(scene, None, shading,
                                                                    specular))
        report = check_scene(renderer, scene, shading=shading, specular=specular)
    moved = np.abs(wrong.astype(np.float64) - right).max()
    if mistake in CANNOT_SHOW or (mistake == "Phong's normal not renormalised"
                                  and shading == "gouraud"):   # (Gouraud does not call it)
        assert moved <= 1 / 255
    else:
        assert moved > 1 / 255, "the mistake shows"
        assert not report.passed, f"{mistake} moves a pixel by {moved * 255:.3g}/255 and passed"


# A floor seen at a grazing angle, its one light under the far side and travelling toward the
# eye: N·L < 0 at every pixel, while V·R and N·H come near 1 (by the oracle: V·R > 0.9 on
# three quarters of the floor, N·H > 0.8 on more than a quarter). Only the gate N·L > 0
# keeps the highlight off; no other scene here has a large cosine where N·L ≤ 0.
LIT_FROM_BEHIND = f"""
    ambient = 0.1
    [render]
    width = {SIZE}
    height = {SIZE}
    [camera]
    eye = [0.0, 0.25, 2.0]
    target = [0.0, 0.0, -2.0]
    fov_y = 40.0
    [material.tiles]
    kd = 0.6
    ks = 0.8
    ns = 24.0
    [[object]]
    mesh = "plane_fine"
    material = "tiles"
    scale = 12.0
    [[light]]
    type = "directional"
    direction = [0.0, 0.08, 1.0]
"""
WITHOUT_THE_GATE = {"phong": ("NoL > 0.0 && VoR > 0.0", "VoR > 0.0"),
                    "blinn": ("NoL > 0.0 && NoH > 0.0", "NoH > 0.0")}


@pytest.mark.parametrize("specular", WITHOUT_THE_GATE)
def test_a_highlight_on_a_surface_lit_from_behind_fails_and_is_named(backend, scene_from,
                                                                     broken_shaders, specular):
    scene = scene_from(LIT_FROM_BEHIND)
    with Renderer(SIZE, SIZE, backend=backend) as renderer:   # the control: the gate kept
        assert_passes(check_scene(renderer, scene, specular=specular))
    broken_shaders(*WITHOUT_THE_GATE[specular])
    with Renderer(SIZE, SIZE, backend=backend) as renderer:
        report = check_scene(renderer, scene, specular=specular)
    assert not report.passed, f"{specular} specular without its N·L gate was not caught"
    assert "the stage `specular` is added (term specular)" in report.findings[0], report.findings


def test_the_explain_a_failing_check_prints_runs_on_the_pixel_and_render_that_failed(
        backend, scene_from, broken_shaders, capsys):
    broken_shaders("2.0 * dot(N, L) * N - L", "dot(N, L) * N - L")
    scene = scene_from(CLOSE_SPHERE.replace(f"width = {SIZE}", "width = 80")
                       + "".join(LIGHTS.values()))
    with Renderer(SIZE, SIZE, backend=backend) as renderer:   # not the scene's own size
        report = check_scene(renderer, scene, shading="gouraud", viewer="infinite")
    command = shlex.split(report.findings[-1].split(": ", 1)[1])
    assert command[:2] == ["lighting-demo", "explain"]
    assert command[-6:] == ["--size", f"{SIZE}x{SIZE}", "--shading", "gouraud", "--viewer",
                            "infinite"]
    column, row = command[command.index("--pixel") + 1:][:2]
    assert main(command[1:]) == 0   # (on the default backend, with the same broken shaders)
    shown = capsys.readouterr().out.splitlines()[0]
    assert shown == (f"pixel ({column}, {row}) of {SIZE}x{SIZE}, gouraud shading, stages: "
                     "ambient, diffuse, specular"), shown


def test_a_set_too_small_to_check_does_not_hide_a_wrong_formula(backend, broken_shaders):
    """The default scene at 64²: every set excludes too many pixels (a reason to render
    larger, and no formula's fault), and the first such was explained, so the mistake in
    specular, with pixels outside the bound, was never named."""
    broken_shaders("2.0 * dot(N, L) * N - L", "dot(N, L) * N - L")
    with Renderer(64, 64, backend=backend) as renderer:
        report = check_scene(renderer, default_scene())
    assert report.comparisons[0].too_few_compared and not report.comparisons[0].passed
    assert "(term specular)" in report.findings[0], report.findings


def test_correct_shaders_pass_the_same_scene(renderer_of, scene_from):
    """The control for the test above: the scene itself is not what fails."""
    assert_passes(check_scene(renderer_of(SIZE, SIZE),
                              scene_from(CLOSE_SPHERE + "".join(LIGHTS.values()))))


# -- the comparison's own rules --------------------------------------------------------------

def test_an_empty_image_cannot_pass(renderer_of, scene_from):
    scene = scene_from(CLOSE_SPHERE.replace('eye = [0.0, 0.0, 1.6]', 'eye = [0.0, 0.0, -30.0]')
                       .replace('target = [0.0, 0.0, 0.0]', 'target = [0.0, 0.0, -60.0]')
                       + LIGHTS["point"])
    report = check_scene(renderer_of(SIZE, SIZE), scene)
    assert not report.passed
    assert "nothing is covered" in report.comparisons[0].summary()


def test_too_many_silhouette_pixels_fail(renderer_of, scene_from):
    """A far, small sphere: most of its pixels touch the silhouette, so nothing is trusted."""
    scene = scene_from(CLOSE_SPHERE.replace("1.6]", "12.0]") + LIGHTS["point"])
    report = check_scene(renderer_of(SIZE, SIZE), scene)
    comparison = report.comparisons[0]
    assert comparison.excluded_share > MAX_EXCLUDED and not comparison.passed
    assert "too small at this size" in comparison.summary()
    assert not comparison.outside.any(), "the pixels that are compared still agree"
    assert report.findings[0].startswith("not a formula")


def test_coincident_surfaces_fail_for_their_depth_ties_not_their_size(renderer_of, scene_from):
    """Two planes in the same place: which one the depth test keeps is open everywhere, so
    nothing can be compared; the reason given is the tie (rendering larger would not help)."""
    two = FLOOR + FLOOR[FLOOR.index("[[object]]"):] + LIGHTS["point"]
    comparison = check_scene(renderer_of(SIZE, SIZE), scene_from(two)).comparisons[0]
    assert comparison.excluded_share > MAX_EXCLUDED and not comparison.passed
    assert "depths tie within the depth buffer's precision" in comparison.summary()
    assert "too small" not in comparison.summary()


def test_a_two_sided_card_fails_for_its_depth_ties_not_a_formula(renderer_of, scene_from,
                                                                    tmp_path):
    """One mesh: a square facing up and the same square facing down. The oracle chose
    between them by float64 rounding and blamed diffuse for the GPU's choice."""
    import trimesh
    top = [[-1, 0, -1], [-1, 0, 1], [1, 0, 1], [1, 0, -1]]
    card = trimesh.Trimesh(top + top, [[0, 1, 2], [0, 2, 3], [4, 6, 5], [4, 7, 6]],
                           vertex_normals=[[0, 1, 0]] * 4 + [[0, -1, 0]] * 4, process=False)
    card.export(tmp_path / "card.ply", vertex_normal=True)
    card_scene = FLOOR.replace('"plane_fine"', f'"{tmp_path / "card.ply"}"')
    scene = scene_from(card_scene + LIGHTS["point"])
    report = check_scene(renderer_of(SIZE, SIZE), scene)
    assert not report.passed
    assert all("depths tie within the depth buffer's precision" in c.summary()
               for c in report.comparisons)
    assert report.findings[0].startswith("not a formula")


def test_a_wall_at_the_far_plane_is_named_as_such(renderer_of, scene_from):
    """Within the depth buffer's precision of the far plane the GPU may or may not draw a
    surface (it ties with the cleared depth, 1.0): the reason given was coincident surfaces."""
    scene = scene_from("""
        ambient = 0.5
        [camera]
        eye = [0.0, 0.0, 0.0]
        target = [0.0, 0.0, -1.0]
        near = 0.01
        far = 1000.0
        [material.m]
        ka = 1.0
        [[object]]
        mesh = "plane"
        material = "m"
        translate = [0.0, 0.0, -998.0]
        rotate = [90.0, 0.0, 0.0]
        scale = 300.0
    """)
    comparison = check_scene(renderer_of(SIZE, SIZE), scene).comparisons[0]
    assert not comparison.passed
    assert "most lie at the far plane" in comparison.summary() and "coincident" not in \
        comparison.summary()


def test_glass_at_the_far_plane_with_nothing_behind_is_named_as_such(renderer_of, scene_from):
    """A pane at the far plane seen through another, nothing opaque behind them: the GPU's
    depth there rounds to the cleared 1.0, and the peeling drops it as drawn. The oracle
    took "nothing behind" for the depth of ∞, f/(f − n), past 1.0, saw no tie, and blamed
    transmit (error/bound 479349; found by review)."""
    scene = scene_from("""
        ambient = 1.0
        [camera]
        eye = [0.0, 0.0, 5.0]
        far = 5.0000001
        [material.glass]
        ka = 1.0
        kt = 0.5
        [material.far_glass]
        ka = [1.0, 0.0, 0.0]
        kt = 0.5
        [[object]]
        mesh = "plane"
        material = "glass"
        translate = [0.0, 0.0, 1.0]
        rotate = [90.0, 0.0, 0.0]
        scale = 3.0
        [[object]]
        mesh = "plane"
        material = "far_glass"
        rotate = [90.0, 0.0, 0.0]
        scale = 3.0
    """)
    report = check_scene(renderer_of(SIZE, SIZE), scene, stages=("ambient", "transparency"))
    assert not report.passed
    assert not report.comparisons[-1].outside.any()
    assert "most lie at the far plane" in report.comparisons[-1].summary()
    assert report.findings[0].startswith("not a formula")


def test_the_excluded_share_counts_covered_pixels_only():
    """An 8×8 square of coverage in a 16² image, its border ring excluded along with the ring
    of background outside it: 28 of 64 covered pixels are excluded, the background's are not
    counted."""
    covered = np.zeros((16, 16), dtype=bool)
    covered[4:12, 4:12] = True
    excluded = np.zeros_like(covered)
    excluded[3:13, 3:13] = True
    excluded[5:11, 5:11] = False
    zeros, nowhere = np.zeros((16, 16, 3)), np.zeros_like(covered)
    comparison = Comparison("", zeros, None, zeros, zeros + 1, excluded, outside=nowhere,
                            coverage_mismatch=nowhere, covered=covered, finite=True)
    assert comparison.excluded_share == 28 / 64
    assert comparison.too_few_compared and not comparison.passed
    excluded[3:13, 3:13] = False
    excluded[3, 3:13] = True   # only the background row above it
    assert comparison.excluded_share == 0 and comparison.passed


def test_stage_sets_follow_the_lecture():
    features = Features.from_scene(default_scene())
    assert stage_sets(features) == [
        ("ambient",), ("ambient", "diffuse"), ("ambient", "diffuse", "specular"),
        ("ambient", "diffuse", "specular", "radial"),
        ("ambient", "diffuse", "specular", "radial", "angular")]


# -- the command ---------------------------------------------------------------------------

def run(*args, env=None):
    import os
    return subprocess.run([sys.executable, "-m", "lighting_demo.cli", *args], capture_output=True,
                          text=True, env={**os.environ, **(env or {})})


def test_check_command_prints_one_line_per_stage_set_and_writes_a_heat_map(tmp_path, backend,
                                                                           scene_from):
    path = tmp_path / "scene.toml"
    path.write_text(CLOSE_SPHERE + LIGHTS["spot"], encoding="utf-8")
    heat = tmp_path / "diff.png"
    result = run("check", str(path), "--shading", "gouraud", "--diff", str(heat),
                 env={"LIGHTING_DEMO_BACKEND": backend})
    assert result.returncode == 0, result.stdout + result.stderr
    lines = [line for line in result.stdout.splitlines() if line.startswith("ambient")]
    assert len(lines) == 5 and all(line.endswith("ok") for line in lines)
    assert "within the bound" in result.stdout
    assert Image.open(heat).size == (SIZE, SIZE)


def test_check_command_exits_1_when_not_within_the_bound(tmp_path):
    path = tmp_path / "scene.toml"
    path.write_text(CLOSE_SPHERE.replace("1.6]", "12.0]") + LIGHTS["point"], encoding="utf-8")
    result = run("check", str(path))
    assert result.returncode == 1
    assert "NOT within the bound" in result.stdout and "excluded" in result.stdout


def test_check_command_rejects_a_heat_map_that_is_not_png(tmp_path):
    result = run("check", "--size", "8x8", "--diff", str(tmp_path / "diff.jpg"))
    assert result.returncode == 2 and "png" in result.stderr
    assert not (tmp_path / "diff.jpg").exists()


def test_coverage_must_agree_away_from_silhouettes(renderer_of, scene_from):
    """A hole in the GPU's image (depth cleared, background colour) inside the sphere: its
    rim is a silhouette in the GPU image and is excluded, its inside is a coverage mismatch."""
    from lighting_demo import oracle
    from lighting_demo.compare import compare_with_oracle

    scene = scene_from(CLOSE_SPHERE + LIGHTS["point"])
    renderer = renderer_of(SIZE, SIZE)
    features = Features.from_scene(scene)
    gpu, depth = renderer.render_features(scene, features), renderer.read_depth()
    expected = oracle.render(scene, features, SIZE, SIZE)
    assert compare_with_oracle(gpu, depth, expected).passed
    hole = (slice(20, 30), slice(20, 30))
    gpu, depth = gpu.copy(), depth.copy()
    gpu[hole], depth[hole] = 0.0, 1.0
    comparison = compare_with_oracle(gpu, depth, expected)
    assert not comparison.passed
    assert np.count_nonzero(comparison.coverage_mismatch) == 8 * 8   # the rim of 36 is excluded
    assert "coverage differs at 64 pixels" in comparison.summary()


def test_an_image_shifted_by_one_pixel_fails(renderer_of, scene_from):
    from lighting_demo import oracle
    from lighting_demo.compare import compare_with_oracle

    scene = scene_from(CLOSE_SPHERE + LIGHTS["spot"])
    renderer = renderer_of(SIZE, SIZE)
    features = Features.from_scene(scene)
    gpu, depth = renderer.render_features(scene, features), renderer.read_depth()
    expected = oracle.render(scene, features, SIZE, SIZE)
    shifted = compare_with_oracle(np.roll(gpu, 1, axis=1), depth, expected)
    assert np.count_nonzero(shifted.outside) > SIZE * SIZE // 4


@pytest.mark.parametrize("stages", [("ambient", "diffuse"), None])
def test_the_uber_shader_renders_what_the_variant_does(renderer_of, scene_from, stages):
    """The benchmark's uber-shader (switches and light counts as uniforms) passes the same
    check as the specialised variant."""
    from dataclasses import replace
    from lighting_demo.apps.check import compare_render
    scene = scene_from(CLOSE_SPHERE + "".join(LIGHTS.values()))
    renderer = renderer_of(SIZE, SIZE)
    features = Features.from_scene(scene, stages)
    uber = replace(features, uber=True)
    comparison = compare_render(renderer, scene, uber)
    assert comparison.passed, comparison.summary()
    with renderer.ctx:
        assert renderer.programs.get(uber)[0] is not renderer.programs.get(features)[0]


def test_a_huge_error_over_its_bound_is_written_short():
    """A squashed sphere's tie once printed 10748241459717651989286314644858732544.00."""
    from lighting_demo.compare import ratio_text
    assert [ratio_text(r) for r in (0.2449, 13.081, 9999.0, 1.0748e37, 5.69e-5, 0.0)] == \
        ["0.24", "13.08", "9999.00", "1.1e+37", "5.7e-05", "0.00"]


def test_the_summary_says_how_much_of_its_bound_the_median_pixel_used():
    """Four compared pixels using 0, 10⁻⁴, 3·10⁻⁴ and half of their bounds (the largest of
    their channels), one excluded using 40 times its bound: the median is 2·10⁻⁴, the
    worst 0.5; the excluded pixel (over the background) counts in neither."""
    from types import SimpleNamespace
    error = np.zeros((1, 5, 3))
    error[0, :, 1] = [0.0, 1e-4, 3e-4, 0.5, 40.0]
    excluded = np.array([[False, False, False, False, True]])
    nowhere = np.zeros_like(excluded)
    bounds = SimpleNamespace(lo=-np.ones_like(error), hi=np.ones_like(error))
    comparison = Comparison("", error, bounds, error, np.ones_like(error), excluded,
                            outside=nowhere, coverage_mismatch=nowhere, covered=~excluded,
                            finite=True)
    assert comparison.median_ratio == pytest.approx(2e-4, rel=1e-12)
    assert "error/bound median 2.0e-04 worst 0.50 at (3, 0)" in comparison.summary()


def test_a_light_too_small_to_check_alone_is_not_the_one_explained(backend, scene_from,
                                                                    broken_shaders):
    """Diffuse 10 % too dim, seen at 48²: every set excludes too many pixels, and light[0],
    behind the sphere, lights none of them. Alone it failed only for want of pixels, yet it
    was taken as the light to explain, at a pixel inside the bound (found by review). light[2]
    is behind too: the one explained is not the last looked at."""
    broken_shaders("NoL > 0.0 ? kd * Il * NoL : vec3(0.0)", "NoL > 0.0 ? 0.9 * kd * Il * NoL : vec3(0.0)")
    scene = scene_from("""
        [render]
        width = 48
        height = 48
        [[light]]
        type = "directional"
        direction = [0.0, 0.0, 1.0]
        [[light]]
        type = "directional"
        direction = [0.0, -0.5, -1.0]
        [[light]]
        type = "directional"
        direction = [0.0, 0.0, 1.0]
        intensity = 0.5
        [material.m]
        kd = 0.8
        ks = 0.0
        [[object]]
        mesh = "sphere"
        material = "m"
    """)
    with Renderer(48, 48, backend=backend) as renderer:
        report = check_scene(renderer, scene)
    findings = "\n".join(report.findings)
    assert "light[0] (directional) alone cannot be checked" in findings, findings
    assert "light[2] (directional) alone cannot be checked" in findings, findings
    assert "light[1] (directional) alone fails: term light[1] (directional).diffuse" in findings
    pixel = re.search(r"at pixel \((\d+), (\d+)\)", findings)
    column, row = int(pixel[1]), int(pixel[2])
    lit = report.comparisons[-1].gpu[row, column]
    assert lit.max() > 0, "the pixel explained is lit by the light that is wrong"
    # its terms under the scene's name for it (alone, it was its own scene's light[0])
    terms = report.findings[-2]
    assert terms.startswith("oracle terms there: ") and "light[1] (directional).NoL" in terms
    assert "light[0]" not in terms, terms
