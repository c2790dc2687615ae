"""`lighting-demo step`: the stages one at a time, as an HTML page and a contact sheet.

The page is driven in headless Chromium (Debian `chromium`, through Playwright): after each
arrow-key press the screenshot changes and the next step is the one shown.
"""
from __future__ import annotations

import base64
import html
import io
import re
from importlib.resources import files

import numpy as np
import pytest
from PIL import Image

from lighting_demo import Features, Renderer, default_scene, lecture
from lighting_demo.apps.step import steps
from lighting_demo.cli import main

from scenes import SPHERE, THREE_STEPS

SIZE = 96


def test_one_step_per_stage_and_each_difference_is_the_two_renders_apart(backend):
    scene = default_scene()
    with Renderer(SIZE, SIZE, backend=backend) as renderer:
        result = steps(scene, renderer=renderer)
        stages = Features.from_scene(scene).stages
        assert [s.stage for s in result] == list(stages)
        previous = renderer.render(scene, stages=())
        for k, step in enumerate(result, start=1):
            assert step.stages == stages[:k]
            image = renderer.render(scene, stages=stages[:k])
            assert np.array_equal(step.image.array, image)
            assert np.array_equal(step.difference, image - previous)
            previous = image
    assert step.image._repr_png_().startswith(b"\x89PNG"), "shown inline in a notebook"
    # the difference panel says what the term did: the default scene's attenuations
    # (a0 = 1: f ≤ 1) only take light away, the terms of the sum only add it
    said = {s.stage: s.change("en") for s in result}
    assert said == {"ambient": "what this term added", "diffuse": "what this term added",
                    "specular": "what this term added", "radial": "what this term took away",
                    "angular": "what this term took away"}
    specular = next(s for s in result if s.stage == "specular")
    assert "(V·R)^n_s" in specular.formula and any("n_s = 32" in p for p in specular.parameters)


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    folder = tmp_path_factory.mktemp("steps")
    assert main(["step", "-o", str(folder), "--size", f"{SIZE}x{SIZE}"]) == 0
    return folder


def test_the_page_is_self_contained_with_every_step(written):
    page = (written / "steps.html").read_text(encoding="utf-8")
    n = len(Features.from_scene(default_scene()).stages)
    assert page.count('class="slide"') == n
    assert page.count("data:image/png;base64,") == 2 * n   # each render and its difference
    assert page.count("data:image/svg+xml;base64,") == n    # each typeset formula
    assert not re.search(r'(src|href)="(https?:)?//', page), "nothing is fetched"
    for caption in ("环境光", "漫反射", "镜面反射", "辐射强度衰减", "角强度衰减"):
        assert caption in page
    assert page.count("本项增加的光强") == 3 and page.count("本项减少的光强") == 2
    assert "I = k_a I_a" in page and "f_radatten(d) = 1 / (a0 + a1 d + a2 d²)" in page
    assert "<span>default scene</span>" in page, "named so, not by its file deep in the package"
    sheet = Image.open(written / "contact_sheet.png")
    assert sheet.size[1] > sheet.size[0] and len(list(written.glob("step_*.png"))) == n


def test_english_captions(tmp_path):
    assert main(["step", "-o", str(tmp_path), "--size", "32x32", "--lang", "en"]) == 0
    page = (tmp_path / "steps.html").read_text(encoding="utf-8")
    assert "Diffuse reflection (Lambert)" in page and 'lang="en"' in page


def test_step_into_a_file_is_a_clear_error(tmp_path, capsys):
    target = tmp_path / "taken"
    target.write_text("keep")
    assert main(["step", "-o", str(target)]) == 2
    assert "is not a folder" in capsys.readouterr().err
    assert target.read_text() == "keep"


def test_a_second_run_into_the_folder_leaves_only_its_own_slides(tmp_path):
    """The default scene's five steps, then a scene of three into the same folder: the
    earlier run's step_4_radial.png and step_5_angular.png would sit beside the new slides
    (found by review); they go, and a file of the user's stays."""
    assert main(["step", "-o", str(tmp_path), "--size", "32x32"]) == 0
    assert (tmp_path / "step_5_angular.png").exists()
    (tmp_path / "notes.png").write_bytes(b"mine")
    scene = tmp_path / "three.toml"
    scene.write_text(THREE_STEPS)
    assert main(["step", str(scene), "-o", str(tmp_path), "--size", "32x32"]) == 0
    slides = sorted(p.name for p in tmp_path.glob("step_*.png"))
    assert slides == ["step_1_ambient.png", "step_2_diffuse.png", "step_3_specular.png"]
    assert (tmp_path / "notes.png").read_bytes() == b"mine"


def test_the_scene_file_is_never_taken_for_an_earlier_slide(tmp_path):
    """A scene of three steps saved in the output folder as step_5_angular.png (found by
    review: removed as an earlier run's slide, the run deleted its own input)."""
    scene = tmp_path / "step_5_angular.png"
    text = THREE_STEPS
    scene.write_text(text)
    assert main(["step", str(scene), "-o", str(tmp_path), "--size", "16x16"]) == 0
    assert scene.read_text() == text
    assert sorted(p.name for p in tmp_path.glob("step_*.png")) == [
        "step_1_ambient.png", "step_2_diffuse.png", "step_3_specular.png", scene.name]


def test_a_folder_named_like_a_slide_is_left_alone(tmp_path):
    (tmp_path / "step_7_refraction.png").mkdir()
    assert main(["step", "-o", str(tmp_path), "--size", "32x32"]) == 0
    assert (tmp_path / "step_7_refraction.png").is_dir()


# -- the page in a browser ------------------------------------------------------------------

@pytest.mark.browser
def test_arrow_keys_step_through_the_page_in_headless_chromium(written, chromium_page):
    page = chromium_page
    page.goto((written / "steps.html").as_uri())
    page.wait_for_function("document.body && document.body.dataset.step === '1'")
    step_shown = lambda: page.evaluate("document.body.dataset.step")
    n = len(Features.from_scene(default_scene()).stages)
    shots = [page.screenshot()]
    for k in range(2, n + 1):
        page.keyboard.press("ArrowRight")
        assert step_shown() == str(k)
        assert page.evaluate("document.querySelector('.slide:not([hidden])').id") == f"step{k}"
        shots.append(page.screenshot())
        assert shots[-1] != shots[-2], "the screenshot shows the next step"
    page.keyboard.press("ArrowRight")
    assert step_shown() == str(n), "the last step stays"
    page.keyboard.press("ArrowLeft")
    assert step_shown() == str(n - 1)
    assert page.screenshot() == shots[n - 2], "back to the step before, pixel for pixel"


FITS = """() => {
    const slide = document.querySelector(".slide:not([hidden])");
    const inside = (e) => { const r = e.getBoundingClientRect();
        return r.top >= 0 && r.left >= 0 && r.bottom <= innerHeight + 0.5
            && r.right <= innerWidth + 0.5; };
    const page = document.scrollingElement;
    return {scrolls: page.scrollHeight > innerHeight || page.scrollWidth > innerWidth,
            outside: Array.from(slide.querySelectorAll("h2, .formula, img, figcaption, li"))
                          .filter(e => !inside(e)).map(e => e.textContent || e.tagName),
            image: Math.min(...Array.from(slide.querySelectorAll("figure img"))
                                  .map(i => i.getBoundingClientRect().height)),
            formula: slide.querySelector(".formula img").naturalWidth};
}"""


@pytest.mark.browser
@pytest.mark.parametrize("width, height", [(1280, 720), (1920, 1080)])
def test_every_slide_fits_a_projectors_screen_without_scrolling(written, chromium_page, width,
                                                                 height):
    """At a projector's 1280×720 and 1920×1080 each step's heading, formula, pictures and
    parameters are on the screen, nothing scrolls, and the pictures take a good part of it."""
    page = chromium_page
    page.set_viewport_size({"width": width, "height": height})
    page.goto((written / "steps.html").as_uri())
    for k in range(1, len(Features.from_scene(default_scene()).stages) + 1):
        page.wait_for_function(f"document.body.dataset.step === '{k}'")
        fits = page.evaluate(FITS)
        assert not fits["scrolls"] and fits["outside"] == [], (k, fits)
        assert fits["image"] >= 0.4 * height, (k, fits)
        assert fits["formula"] > 0, ("the typeset formula is decoded and shown", k, fits)
        page.keyboard.press("ArrowRight")


@pytest.mark.browser
def test_home_end_full_screen_and_each_steps_link_surviving_a_reload(written, chromium_page):
    page = chromium_page
    n = len(Features.from_scene(default_scene()).stages)
    step_shown = lambda: page.evaluate("document.body.dataset.step")
    page.goto((written / "steps.html").as_uri() + "#step3")
    assert step_shown() == "3"
    page.reload()
    assert step_shown() == "3", "the link survives a reload"
    page.keyboard.press("End")
    assert step_shown() == str(n) and page.evaluate("location.hash") == f"#step{n}"
    page.keyboard.press("Control+ArrowLeft")   # the browser's, not the page's
    assert step_shown() == str(n)
    page.reload()
    assert step_shown() == str(n)
    page.keyboard.press("Home")
    assert step_shown() == "1" and page.evaluate("location.hash") == "#step1"
    page.keyboard.press("f")
    page.wait_for_function("document.fullscreenElement === document.documentElement")
    page.keyboard.press("f")
    page.wait_for_function("document.fullscreenElement === null")


def test_a_term_that_both_adds_and_takes_away_is_said_to_change_the_light():
    """f_radatten = 1/(0.5 + 0.1 d²) is above 1 near the light and below it far away."""
    from lighting_demo.apps.step import Step
    difference = np.zeros((2, 2, 3))
    difference[0, 0], difference[1, 1] = 0.2, -0.1
    step = Step("radial", ("radial",), None, difference, "", [])
    assert step.change("en") == "what this term changed" and step.change("zh") == "本项改变的光强"
    assert Step("radial", (), None, -abs(difference), "", []).change("en") == \
        "what this term took away"


def test_the_largest_allowed_light_steps_through_without_numpy_warnings(tmp_path):
    """I_a as large as the loader allows (I_a = 3·10³⁸ once was: the difference panels summed
    |ΔI| over r, g, b in float32, which overflowed to inf, and NumPy and Matplotlib each
    printed a warning); and a term that both adds and takes away light (inf against inf)
    was said only to add it."""
    import warnings

    from lighting_demo.apps.step import Step, difference_png
    from lighting_demo.scene import brightest_allowed
    default = default_scene()
    largest = brightest_allowed(default.camera.near) \
        - 2e6 * sum(max(light.intensity) for light in default.lights)
    text = (files("lighting_demo.scenes") / "default.toml").read_text(encoding="utf-8")
    scene = tmp_path / "bright.toml"
    scene.write_text(re.sub(r"(?m)^ambient = .*$", f"ambient = {largest!r}", text, count=1),
                     encoding="utf-8")
    assert f"ambient = {largest!r}" in scene.read_text(encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert main(["step", str(scene), "-o", str(tmp_path / "out"), "--size", "32x32"]) == 0
    assert (tmp_path / "out" / "contact_sheet.png").stat().st_size > 0
    # past what a scene may now hold, the panel itself: |ΔI| of 3·10³⁸ a channel, summed
    difference = np.full((2, 2, 3), 3e38, dtype=np.float32)
    difference[1] = -3e38
    step = Step("radial", ("radial",), None, difference, "", [])
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert difference_png(step, "en").startswith(b"\x89PNG")
    assert step.change("en") == "what this term changed"


@pytest.mark.parametrize("chosen, says", [
    (None, "the scene calls for none (nothing is lit)"),
    ("[]", "render.stages = [] chooses none that the scene calls for"),
    ('["angular"]', "render.stages = ['angular'] chooses none that the scene calls for"),
])
def test_a_scene_with_no_stage_to_step_through_says_why(tmp_path, capsys, chosen, says):
    """The stages the file chose are named (found by review: with lights in the scene,
    "nothing is lit" misled)."""
    text = SPHERE
    if chosen is not None:   # lit, but by no stage that was chosen
        text = (f"ambient = 0.2\n[render]\nstages = {chosen}\n[[light]]\ntype = 'point'\n"
                f"position = [0, 2, 2]\n") + text
    scene = tmp_path / "unlit.toml"
    scene.write_text(text)
    assert main(["step", str(scene), "-o", str(tmp_path / "out"), "--size", "16x16"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "no stage to step through: " + says in error, error


# -- the Chinese captions, from the pixels -----------------------------------------------------

def _glyph(character: str, font) -> np.ndarray:
    """The pixels of one character drawn alone in `font` (a FontProperties) by matplotlib."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    figure = Figure(figsize=(0.4, 0.4), dpi=100)
    figure.text(0.1, 0.2, character, fontproperties=font, fontsize=20)
    canvas = FigureCanvasAgg(figure)
    canvas.draw()
    return np.asarray(canvas.buffer_rgba())


@pytest.mark.slow
def test_the_contact_sheets_chinese_captions_are_drawn_whatever_matplotlibs_cache_holds(
        tmp_path):
    """A matplotlib font cache made before fonts-wqy-microhei was installed (a fresh
    MPLCONFIGDIR's cache with the CJK font's entry taken out) would have every caption drawn
    as empty boxes. The `step` command, run with that cache, draws the same sheet pixel for
    pixel as this process does; and the font of that sheet's captions draws "增" and "减"
    (本项增加的光强, what diffuse added; 本项减少的光强, what radial took away) as two
    different glyphs, where a font without Chinese glyphs draws the same empty box for both
    (DejaVu Sans, below)."""
    import json
    import os
    import subprocess
    import sys
    import warnings

    from matplotlib.font_manager import FontProperties

    from lighting_demo.apps import plotting
    from lighting_demo.apps import step as step_module
    assert plotting.cjk_font_file(), "CI installs Debian's fonts-wqy-microhei (.ci/run)"
    config = tmp_path / "mpl"
    env = dict(os.environ, MPLCONFIGDIR=str(config))
    subprocess.run([sys.executable, "-c", "import matplotlib.font_manager"], env=env, check=True)
    (cache,) = config.glob("fontlist-*.json")
    fonts = json.loads(cache.read_text(encoding="utf-8"))
    kept = [f for f in fonts["ttflist"]
            if os.path.basename(f["fname"]) not in plotting.CJK_FONT_FILES]
    assert len(kept) < len(fonts["ttflist"]), "the cache listed the CJK font: now it does not"
    cache.write_text(json.dumps(dict(fonts, ttflist=kept)), encoding="utf-8")
    out = tmp_path / "slides"
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "step", "-o", str(out),
                             "--size", "48x48"], env=env, capture_output=True, text=True)
    assert result.returncode == 0 and result.stderr == "", result.stderr
    sheet = np.asarray(Image.open(out / "contact_sheet.png").convert("RGB"))

    figure, axes = step_module.contact_sheet_figure(steps(default_scene(), size=(48, 48)), "zh")
    drawn = Image.open(io.BytesIO(plotting.png_bytes_of(figure))).convert("RGB")
    assert np.array_equal(sheet, np.asarray(drawn)), "the same sheet, whatever the cache holds"
    titles = (axes[1, 1].title, axes[3, 1].title)
    assert [t.get_text() for t in titles] == ["本项增加的光强", "本项减少的光强"]
    font = titles[0].get_fontproperties()
    assert not np.array_equal(_glyph("增", font), _glyph("减", font)), "real glyphs"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")   # "Glyph ... missing from font(s) DejaVu Sans"
        boxes = FontProperties(family="DejaVu Sans")
        assert np.array_equal(_glyph("增", boxes), _glyph("减", boxes)), "empty boxes are alike"


@pytest.mark.parametrize("command", [["step", "--size", "16x16"],
                                     ["figures", str(files("lighting_demo.figures")
                                                     / "02_radial_attenuation.toml")]])
def test_chinese_captions_without_a_chinese_font_are_a_clear_error(tmp_path, capsys,
                                                                    monkeypatch, command):
    from lighting_demo.apps import plotting
    monkeypatch.setattr(plotting, "cjk_font_file", lambda: None)
    assert main([*command, "-o", str(tmp_path / "out"), "--lang", "zh"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "fonts-wqy-microhei" in error and "--lang en" in error
    assert not (tmp_path / "out").exists(), "nothing written"
    assert main([*command, "-o", str(tmp_path / "en"), "--lang", "en"]) == 0


# --- in a notebook: each object shows itself, and none prints an array ------------------------

def test_the_steps_renders_show_side_by_side_each_under_its_caption():
    from lighting_demo import Images
    result = steps(default_scene(), size=(SIZE, SIZE // 2), lang="zh", encoding="srgb")
    row = result.images   # each through the steps' display
    page = row._repr_html_()
    assert page.count("<img") == len(result) and "flex-wrap: wrap" in page
    for step in result:
        assert f"<figcaption>{step.caption('zh')}</figcaption>" in page
        assert base64.b64encode(step.image.png()).decode("ascii") in page
    assert repr(row) == f"Images({len(result)}: {SIZE}x{SIZE // 2})"
    arrays = Images([np.zeros((2, 3, 3)), np.ones((4, 5, 3))])
    assert repr(arrays) == "Images(2: 3x2, 5x4)" and arrays._repr_html_().count("<img") == 2


def test_steps_show_themselves_as_slides_and_print_as_lines():
    from lighting_demo.apps.step import TEXT
    result = steps(default_scene(), size=(SIZE, SIZE // 2), lang="zh")
    n = len(result)
    page = result._repr_html_()
    assert page.count("<img") == 3 * n, "each render, its difference and formula, embedded"
    for k, step in enumerate(result, start=1):
        assert f"{TEXT['zh']['step'].format(k=k, n=n)}: {step.caption('zh')}" in page
        assert html.escape(step.formula) in page
        assert step._repr_html_().count("<img") == 3
    printed = [repr(result), repr(result[0]), repr(result[0].image), repr(default_scene())]
    assert all("\n" not in line and "array" not in line for line in printed), printed
    assert repr(result[2]).startswith("Step('specular': I = k_s I_l (V·R)^n_s")
    assert repr(result[0].image) == f"Image({SIZE}x{SIZE // 2}, float32, values in [0, " \
        f"{result[0].image.array.max():.4g}])"
    assert len(repr(default_scene())) < 120


def test_steps_refuse_a_language_they_have_no_captions_in():
    from lighting_demo import UserError
    with pytest.raises(UserError, match="--lang fr: allowed zh, en"):
        steps(default_scene(), size=(8, 8), lang="fr")


@pytest.mark.parametrize("size, shown", [((512, 512), (256, 256)), ((1000, 10), (256, 3)),
                                         ((100, 50), (100, 50)), ((4000, 1), (256, 1))])
def test_a_scene_is_previewed_at_most_256_pixels_a_side(size, shown):
    from lighting_demo.scene import preview_size
    assert preview_size(*size) == shown


def test_a_scene_shows_itself_as_its_render(backend, monkeypatch):
    """The preview is the render of the scene at the preview's size, to the 8-bit value."""
    from lighting_demo.images import to_8bit
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)
    scene = default_scene()
    shown = np.asarray(Image.open(io.BytesIO(scene._repr_png_())))
    with Renderer(256, 256, backend=backend) as renderer:
        assert np.array_equal(shown, to_8bit(renderer.render(scene)))


# --- the formulas, typeset ---------------------------------------------------------------------

def _symbols(text: str) -> str:
    """A formula's symbols in order, whether in plain text or in mathtext: what typesetting
    changes (spaces, braces, sub- and superscript marks, thin spaces, $) is left out, and a
    TeX command is its character."""
    for command, char in ((r"\mathrm", ""), (r"\cdot", "·"), (r"\eta", "η"),
                          (r"\theta", "θ"), (r"\geq", "≥"), (r"\|", "‖"), (r"\cos", "cos"),
                          (r"\sin", "sin"), (r"\,", ""), ("−", "-"), ("²", "2")):
        text = text.replace(command, char)
    return re.sub(r"[\s{}_^$]", "", text)


@pytest.mark.parametrize("stage", [s for s in lecture.STAGES if s != "specular"])
def test_each_slides_typeset_formula_has_the_plain_ones_symbols(stage):
    row = lecture.TABLE[stage]
    assert _symbols(row.tex) == _symbols(row.formula)


@pytest.mark.parametrize("model", ["phong", "blinn"])
@pytest.mark.parametrize("viewer", ["local", "infinite"])
def test_the_typeset_specular_formula_has_the_plain_ones_symbols(model, viewer):
    assert _symbols(lecture.specular_formula(model, viewer, tex=True)) == \
        _symbols(lecture.specular_formula(model, viewer))


def test_a_typeset_formula_is_drawn_in_paths_the_same_each_time():
    """Glyphs as paths: the page needs no font and fetches nothing; no date, no random id."""
    from lighting_demo.apps.plotting import formula_svg
    tex = lecture.TABLE["refraction"].tex
    first = formula_svg(tex)
    formula_svg.cache_clear()
    assert formula_svg(tex) == first
    svg = first.decode("utf-8")
    assert "<path" in svg and "<text" not in svg and "<image" not in svg
    assert not re.search(r'(href|src)="(https?:)?//', svg)
