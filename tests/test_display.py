"""The display transform (display.py): linear or sRGB after an exposure, in every PNG, slide and
figure that shows a render, and never in the .npy or in what `check` compares."""
from __future__ import annotations

import io
import os
import subprocess
import sys

import numpy as np
import PIL.Image
import pytest

from lighting_demo.display import Display
from lighting_demo.images import png_bytes, to_8bit

from scenes import SPHERE


def run(*args, backend):
    return subprocess.run([sys.executable, "-m", "lighting_demo.cli", *args], text=True,
                          capture_output=True, env={**os.environ, "LIGHTING_DEMO_BACKEND": backend})


# IEC 61966-2-1's own values (its curve is given to four decimals there): 18 % grey is 46.1 %,
# a half is 73.5 %; the two pieces meet at 0.0031308 (0.04045 encoded); 0 and 1 stay.
@pytest.mark.parametrize("linear, encoded", [(0.0, 0.0), (0.0031308, 0.04045), (0.18, 0.4614),
                                             (0.5, 0.7354), (1.0, 1.0)])
def test_srgb_encodes_as_the_standard_says(linear, encoded):
    value = Display("srgb").encode(np.full((1, 1, 3), linear, dtype=np.float32))
    assert value == pytest.approx(encoded, abs=1e-4)   # the standard's four decimals


def test_the_dark_ambient_step_is_brighter_in_srgb():
    ambient = np.full((1, 1, 3), 0.15 * 0.5, dtype=np.float32)   # the default floor's k_a I_a
    assert to_8bit(ambient)[0, 0, 0] == 19 and to_8bit(ambient, Display("srgb"))[0, 0, 0] == 77


def test_linear_at_exposure_zero_writes_the_8bit_values_it_always_wrote():
    """clip(I) · 255 rounded in the render's own float32: at each half-way value k + ½ the
    float32 and float64 products round apart, so any other arithmetic shows here."""
    halves = (np.arange(255, dtype=np.float32) + np.float32(0.5)) / np.float32(255)
    values = np.concatenate([np.nextafter(halves, 0), halves, np.nextafter(halves, 1),
                             [-1.0, 0.0, 1.0, 2.0, 3e38, np.nan]]).astype(np.float32)
    image = np.repeat(values[:, None, None], 3, axis=2)
    old = np.rint(np.clip(np.nan_to_num(image, nan=0.0), 0.0, 1.0) * 255.0).astype(np.uint8)
    assert np.array_equal(to_8bit(image), old)


@pytest.mark.parametrize("stops", [1.0, -2.0, 0.5])
def test_exposure_scales_the_intensities_by_two_to_its_stops(stops):
    image = np.linspace(0.0, 1.0, 300, dtype=np.float32).reshape(10, 10, 3)
    shown = Display("linear", stops).encode(image)
    assert shown == pytest.approx(np.clip(image.astype(np.float64) * 2.0 ** stops, 0, 1),
                                  rel=2**-23)   # one float32 rounding of the product


def test_a_png_names_its_display_and_an_srgb_one_carries_the_srgb_chunk():
    image = np.full((2, 2, 3), 0.25, dtype=np.float32)
    linear = PIL.Image.open(io.BytesIO(png_bytes(image)))
    srgb = PIL.Image.open(io.BytesIO(png_bytes(image, Display("srgb", 1.0))))
    assert linear.info["Display"] == "display: linear"
    assert "srgb" not in linear.info and "gamma" not in linear.info   # shown as it is
    assert srgb.info["Display"] == "display: sRGB, exposure +1 EV"
    assert srgb.info["srgb"] == 0 and srgb.info["gamma"] == pytest.approx(0.45455)
    heat = PIL.Image.open(io.BytesIO(png_bytes(image, display=None)))   # a false-colour map
    assert not {"Display", "srgb", "gamma"} & set(heat.info)


def test_render_encodes_the_png_and_leaves_the_npy_linear(tmp_path, backend):
    outputs = {}
    for display in ("linear", "srgb"):
        png, npy = tmp_path / f"{display}.png", tmp_path / f"{display}.npy"
        result = run("render", "-o", str(png), "--npy", str(npy), "--size", "48x32",
                     "--display", display, "--exposure", "1", backend=backend)
        assert result.returncode == 0, result.stderr
        label = "sRGB" if display == "srgb" else "linear"
        assert f"display: {label}, exposure +1 EV)" in result.stdout
        outputs[display] = np.load(npy), np.asarray(PIL.Image.open(png))
    (linear_npy, linear_png), (srgb_npy, srgb_png) = outputs["linear"], outputs["srgb"]
    assert np.array_equal(linear_npy, srgb_npy)   # the .npy is the render, whatever the display
    assert np.array_equal(linear_png, to_8bit(linear_npy, Display("linear", 1.0)))
    assert np.array_equal(srgb_png, to_8bit(srgb_npy, Display("srgb", 1.0)))
    assert (srgb_png >= linear_png).all() and (srgb_png > linear_png).any()


def test_the_scenes_display_is_used_and_the_options_override_it(tmp_path, scene_from, backend):
    scene = scene_from(SPHERE + '\n[render]\nwidth = 24\nheight = 24\ndisplay = "srgb"\n'
                                'exposure = -1.5\n')
    assert Display.of(scene.render) == Display("srgb", -1.5)
    assert Display.of(scene.render, "linear") == Display("linear", -1.5)
    assert Display.of(scene.render, exposure=0.0) == Display("srgb", 0.0)
    png = tmp_path / "out.png"
    result = run("render", str(tmp_path / "scene.toml"), "-o", str(png), backend=backend)
    assert result.returncode == 0, result.stderr
    assert PIL.Image.open(png).info["Display"] == "display: sRGB, exposure -1.5 EV"


@pytest.mark.parametrize("line, field, says", [
    ('display = "gamma"', "render.display", "must be one of linear, srgb"),
    ("exposure = 17", "render.exposure", "in [-16, 16] stops"),
    ('exposure = "1"', "render.exposure", "a number in [-16, 16]"),
])
def test_a_wrong_display_in_a_scene_names_its_field(tmp_path, line, field, says, capsys):
    from lighting_demo.cli import main
    path = tmp_path / "scene.toml"
    path.write_text(SPHERE + f"\n[render]\n{line}\n", encoding="utf-8")
    assert main(["render", str(path), "-o", str(tmp_path / "out.png")]) == 2
    error = capsys.readouterr().err
    assert error.startswith(f"lighting-demo: error: {path}: {field}: ") and says in error
    assert not (tmp_path / "out.png").exists()


@pytest.mark.parametrize("value, says", [("17", "must be in [-16, 16] stops"),
                                         ("nan", "must be in [-16, 16] stops"),
                                         ("bright", "is not a number of stops")])
def test_a_wrong_exposure_option_is_one_line(tmp_path, value, says, capsys):
    from lighting_demo.cli import main
    assert main(["render", "-o", str(tmp_path / "out.png"), f"--exposure={value}"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and says in error and "lighting-demo: error:" in error
    assert not (tmp_path / "out.png").exists()


def test_each_slide_shows_its_render_through_the_display_and_says_which(renderer_of):
    from lighting_demo import default_scene
    from lighting_demo.apps.step import page_html, steps
    scene = default_scene()
    shown = steps(scene, renderer=renderer_of(32, 32), encoding="srgb", exposure=0.5, lang="zh")
    for step in shown:
        assert step.image.display == Display("srgb", 0.5)
        png = PIL.Image.open(io.BytesIO(step.image.png()))
        assert np.array_equal(np.asarray(png), to_8bit(step.image.array, Display("srgb", 0.5)))
    page = page_html(shown, scene, "zh")
    assert page.count("(显示：sRGB 编码，曝光 +0.5 EV)") == len(shown)


def test_each_figure_says_its_display_in_its_caption(tmp_path):
    from lighting_demo.apps.figures import shipped
    from lighting_demo.cli import main
    assert main(["figures", str(shipped()[3]), "-o", str(tmp_path), "--display", "srgb",
                 "--exposure", "1"]) == 0
    assert "display: sRGB, exposure +1 EV" in (tmp_path / "index.md").read_text(encoding="utf-8")
    assert '<p class="display">display: sRGB, exposure +1 EV</p>' in \
        (tmp_path / "index.html").read_text(encoding="utf-8")


@pytest.fixture
def shown(monkeypatch):
    """What matplotlib is asked to show: every array given to imshow, in order."""
    import matplotlib.axes
    arrays, imshow = [], matplotlib.axes.Axes.imshow

    def record(axes, data, *args, **options):
        arrays.append(np.asarray(data))
        return imshow(axes, data, *args, **options)
    monkeypatch.setattr(matplotlib.axes.Axes, "imshow", record)
    return arrays


def test_a_figures_render_panels_are_drawn_through_its_display(shown):
    from lighting_demo import Renderer
    from lighting_demo.apps.figures import (SUPERSAMPLE, figure_png, load_figure,
                                            render_panels, shipped)
    figure = load_figure(shipped()[3], 4, encoding="srgb", exposure=1.0)   # ambient's k_a row
    with Renderer(*(side * SUPERSAMPLE for side in figure.size)) as renderer:
        render_panels(figure, renderer)
    figure_png(figure)
    panels = [p for p in figure.panels if p.scene is not None]
    assert len(shown) == len(panels) > 1
    for array, panel in zip(shown, panels):
        assert np.array_equal(array, Display("srgb", 1.0).encode(panel.image))


def test_the_contact_sheets_renders_are_drawn_through_the_display(shown, renderer_of):
    from lighting_demo import default_scene
    from lighting_demo.apps.step import contact_sheet_figure, steps
    result = steps(default_scene(), renderer=renderer_of(24, 24), encoding="srgb")
    contact_sheet_figure(result, "en")
    renders = shown[0::2]   # each row: the render, then its difference
    assert len(renders) == len(result)
    for array, step in zip(renders, result):
        assert np.array_equal(array, Display("srgb").encode(step.image.array))


def test_step_and_view_take_the_display_options(tmp_path, monkeypatch, backend):
    from lighting_demo import Renderer, default_scene
    from lighting_demo.apps import view
    from lighting_demo.cli import main
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)   # step renders where the test does
    assert main(["step", "-o", str(tmp_path), "--size", "24x24", "--lang", "en",
                 "--display", "srgb", "--exposure", "1"]) == 0
    with Renderer(24, 24, backend=backend) as renderer:
        ambient = renderer.render(default_scene(), stages=("ambient",))
    slide = np.asarray(PIL.Image.open(tmp_path / "step_1_ambient.png"))
    assert np.array_equal(slide, to_8bit(ambient, Display("srgb", 1.0)))
    assert "(display: sRGB, exposure +1 EV)" in (tmp_path / "steps.html").read_text("utf-8")
    opened = {}
    monkeypatch.setattr(view, "view", lambda scene, **options: opened.update(options))
    assert main(["view", "--display", "srgb", "--exposure", "-1.5"]) == 0
    assert (opened["encoding"], opened["exposure"]) == ("srgb", -1.5)


@pytest.mark.parametrize("display", [Display("linear", 0.5), Display("srgb"),
                                     Display("srgb", -8.0)])   # -8: both pieces of the curve
def test_the_windows_display_pass_shows_what_display_py_computes(renderer_of, display):
    """shaders/display.frag against display.py, both from the same float32 render: I · 2^EV
    rounds alike on both sides (float32(2^EV) times a float32, correctly rounded, as GLSL
    requires), so only the sRGB curve differs: pow(x, 1/2.4) by pow_relative_error (GLSL's
    exp2(y log2 x), with 1/2.4 rounded to float32: u·|z| more), 12.92 x and 1.055 p − 0.055
    by their constants' and results' roundings (4 u relative, 2 u absolute), and where the
    two sides pick different pieces of the curve at 0.0031308 (float32's threshold is 10⁻¹⁰
    off), by the gap between the pieces there, 2.9·10⁻⁸."""
    from lighting_demo import Features, default_scene
    from lighting_demo.float32 import U, pow_relative_error
    renderer = renderer_of(48, 32)
    scene = default_scene()
    features = Features.from_scene(scene)
    linear = renderer.render_features(scene, features)
    with renderer.ctx:
        target = renderer.ctx.framebuffer([renderer.ctx.texture((48, 32), 4, dtype="f4")])
    renderer.draw(scene, features, target, display)
    with renderer.ctx:
        shown = np.frombuffer(target.read(components=3, dtype="f4"), np.float32)
        target.color_attachments[0].release()
        target.release()
    shown = shown.reshape(32, 48, 3)[::-1]
    expected = display.encode(linear)
    x = np.clip(linear * np.float32(2.0 ** display.exposure), 0, 1).astype(np.float64)
    if display.encoding == "srgb":
        power = x ** (1 / 2.4)
        z = np.abs(np.log2(np.where(x > 0, x, 1.0)) / 2.4)
        bound = 1.055 * power * (pow_relative_error(x, 1 / 2.4) + U * z + 4 * U) + 2 * U \
            + 2.9e-8
    else:
        bound = np.zeros_like(x)   # clamp(I · s): the same float32 operations, exact alike
    assert (np.abs(shown - expected) <= bound).all(), np.abs(shown - expected).max()
    assert (x == 0).any() and (x > 0.0031308).any()   # the background, and lit pixels
    if display.exposure == -8.0:                       # some on the curve's linear piece
        assert ((x > 0) & (x <= 0.0031308)).any()
