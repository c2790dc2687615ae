"""`lighting-demo figures`: the twelve figures exist, show what their captions say,
are byte-identical over two runs, are listed in the index, and pass the oracle's check."""
from __future__ import annotations

import re

import numpy as np
import pytest
from markdown_it import MarkdownIt
from PIL import Image

from lighting_demo.apps.figures import figures, load_figure, shipped
from lighting_demo.float32 import U


@pytest.fixture(scope="module")
def checked(tmp_path_factory):
    """One run with --check (the oracle confirms every panel first), kept for the tests."""
    folder = tmp_path_factory.mktemp("checked")
    return folder, {f.number: f for f in figures(folder, check=True, progress=False)}


@pytest.fixture(scope="module")
def panels(checked):
    """{figure number: [panel images]} (float, averaged from the supersampled render)."""
    return {n: [p.image for p in f.panels] for n, f in checked[1].items()}


@pytest.mark.slow
def test_twelve_figures_not_blank_and_byte_identical_over_two_runs(checked, tmp_path):
    folder, made = checked
    assert len(shipped()) == 12 == len(made)
    figures(tmp_path, progress=False)
    for figure in made.values():
        first = (folder / figure.file_name).read_bytes()
        assert first == (tmp_path / figure.file_name).read_bytes(), figure.name
        pixels = np.asarray(Image.open(folder / figure.file_name).convert("L"), dtype=float)
        assert pixels.std() > 10, f"{figure.name} looks blank"
    assert (folder / "index.md").read_bytes() == (tmp_path / "index.md").read_bytes()


@pytest.mark.slow
def test_the_index_lists_every_figure_with_caption_formula_and_parameters(checked):
    folder, made = checked
    markdown = (folder / "index.md").read_text(encoding="utf-8")
    page = (folder / "index.html").read_text(encoding="utf-8")
    cells = shown_texts(markdown, "td")
    for figure in made.values():
        assert f"## {figure.number}. {figure.title}" in markdown
        assert figure.caption in markdown and f"`{figure.formula}`" in markdown
        assert f"![{figure.title}]({figure.file_name})" in markdown
        assert f'src="{figure.file_name}"' in page
        for panel in figure.panels:   # a bar in a label (|n|) is escaped, not a cell's end
            assert panel.label in cells
        render = next(p for p in figure.panels if p.scene is not None)
        assert f"{render.features.shading} shading" in markdown
    rows = [line for line in markdown.splitlines() if line.startswith("| ")]
    assert rows and all(line.replace("\\|", "").count("|") == 3 for line in rows), \
        "every row of the panel tables has two cells"


@pytest.mark.slow
def test_each_panel_is_the_mean_of_its_4x4_samples(checked):
    """Antialiased as docs/teaching.md says: a panel's pixel is the mean of the 4 × 4 samples the
    renderer drew in its square (not one of them, nor a sum over the wrong count), so a
    silhouette pixel lies between the surface and the background."""
    from lighting_demo import Renderer
    from lighting_demo.apps.figures import SUPERSAMPLE as s
    figure = checked[1][11]   # flat, Gouraud and Phong: silhouettes against black
    w, h = figure.size
    with Renderer(w * s, h * s) as renderer:
        for panel in figure.panels:
            samples = renderer.render_features(panel.scene, panel.features).astype(np.float64)
            assert np.array_equal(panel.image, samples.reshape(h, s, w, s, 3).mean(axis=(1, 3)))
            covered = (samples.reshape(h, s, w, s, 3).max(axis=4) > 0).mean(axis=(1, 3))
            assert ((covered > 0) & (covered < 1)).any(), "some pixels are partly covered"


def lit(image, threshold=0.05):
    return image.max(axis=2) > threshold


@pytest.mark.slow
def test_1_a_distant_light_lights_a_flat_floor_evenly(panels):
    point, distant = panels[1]
    floor = distant.max(axis=2) > 0.2
    inner = floor & np.roll(floor, 3, 0) & np.roll(floor, -3, 0) & np.roll(floor, 3, 1) & np.roll(floor, -3, 1)
    # the same L everywhere: the same k_d I_l (N·L) but for the float32 roundings of the one
    # normal interpolated (b₀ + b₁ + b₂ = 1 ± 2u), made unit (2u), the dot and the product (4u)
    assert np.ptp(distant[inner]) <= 8 * U * distant[inner].max()
    assert np.ptp(point[inner][:, 0]) > 0.3            # L changes across the floor


@pytest.mark.slow
def test_2_radial_attenuation_dims_and_is_plotted(checked, panels):
    none, linear, quadratic, plot = panels[2]
    assert none.mean() > linear.mean() and none.mean() > quadratic.mean()
    assert checked[1][2].panels[3].plot == "f_radatten"


@pytest.mark.slow
def test_3_the_cone_grows_with_its_cutoff_and_darkens_toward_its_rim_with_a_l(panels):
    images = panels[3]
    areas = [lit(image).sum() for image in images[:3]]
    assert areas[0] < areas[1] < areas[2]
    centre = images[3].shape[0] // 2
    rims = [image[centre, centre + 20, 0] / image[centre, centre, 0] for image in images[3:]]
    assert rims[0] > rims[1] > rims[2]


@pytest.mark.slow
def test_4_ambient_alone_is_flat_and_rises_with_ka(panels):
    means = []
    for image in panels[4]:
        disc = lit(image, 0.01)
        core = disc & np.roll(disc, 3, 0) & np.roll(disc, -3, 0) & np.roll(disc, 3, 1) & np.roll(disc, -3, 1)
        assert np.ptp(image[core], axis=0).max() == 0   # no shape: one product k_a I_a everywhere
        means.append(image[core].mean())
    assert means == sorted(means) and len(set(means)) == 4


@pytest.mark.slow
def test_5_the_brightest_pixel_rises_with_kd(panels):
    peaks = [image.max() for image in panels[5]]
    assert peaks[0] == 0 and all(a < b for a, b in zip(peaks, peaks[1:]))


@pytest.mark.slow
def test_6_the_grid_brightens_along_both_ka_and_kd(panels):
    means = np.array([image.mean() for image in panels[6]]).reshape(3, 3)   # rows k_a, columns k_d
    assert (np.diff(means, axis=0) > 0).all() and (np.diff(means, axis=1) > 0).all()


@pytest.mark.slow
def test_7_ks_brightens_the_highlight_and_ns_shrinks_it(panels):
    images = np.array(panels[7]).reshape(3, 3, *panels[7][0].shape)       # rows n_s, columns k_s
    peaks = images.max(axis=(2, 3, 4))
    assert (np.diff(peaks, axis=1) > 0).all()
    spots = [(images[row, 2].max(axis=2) > 0.8 * peaks[row, 2]).sum() for row in range(3)]
    assert spots[0] > spots[1] > spots[2]


@pytest.mark.slow
def test_8_blinns_highlight_is_wider_with_the_same_ns(panels):
    phong, blinn, blinn_4, difference = panels[8]
    width = lambda image: (image.max(axis=2) > 0.9 * image.max()).sum()
    assert width(blinn) > width(phong)
    assert abs(width(blinn_4) - width(phong)) < abs(width(blinn) - width(phong))
    assert difference.max() > 0.05


@pytest.mark.slow
def test_9_the_fixed_viewer_moves_the_highlight(panels):
    local, fixed, difference = panels[9]
    assert difference.max() > 0.05
    where = lambda image: np.unravel_index(np.argmax(image.sum(axis=2)), image.shape[:2])
    assert where(local) != where(fixed)


@pytest.mark.slow
def test_10_each_coloured_light_lights_in_its_colour_and_they_add(panels):
    red, green, blue, every = panels[10]
    for image, channel in ((red, 0), (green, 1), (blue, 2)):
        totals = image.sum(axis=(0, 1))
        assert np.argmax(totals) == channel
    # the sum over the lights: the three panels add up to the fourth, except that each of
    # them has the ambient term k_a I_a = 0.05 (on the sphere, in proportion to its coverage)
    extra = red + green + blue - every
    sphere = every.min(axis=2) > 0.05
    # each light's term is the same float32 computation alone and in the sum: what differs is
    # the roundings of the sums of up to four terms, in each panel and in `every`
    assert np.allclose(extra[sphere], 0.1, rtol=0, atol=8 * U * every.max())


@pytest.mark.slow
def test_11_phong_keeps_the_highlight_that_gouraud_loses(panels):
    flat, gouraud, phong = panels[11]
    assert phong.max() > gouraud.max()


@pytest.mark.slow
def test_12_more_kt_shows_more_of_the_wall_and_eta_bends_the_ray(panels):
    images = panels[12]
    wall = images[0][5, 5]                                   # a corner shows only the wall
    centre = images[0].shape[0] // 2
    distances = [np.abs(image[centre, centre] - wall).sum() for image in images[:4]]
    assert all(a > b for a, b in zip(distances, distances[1:]))
    refracted = images[4:8]
    assert all(np.abs(a - b).max() > 0.1 for a, b in zip(refracted, refracted[1:]))


# -- a teacher's own figure files ---------------------------------------------------------------

def test_a_copied_and_changed_figure_renders_from_its_own_file(tmp_path):
    from lighting_demo.cli import main
    mine = tmp_path / "my spotlight#1.toml"   # a space and a # in its name, as in a URL
    mine.write_text(shipped()[2].read_text(encoding="utf-8"), encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out")]) == 0
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == \
        ["index.html", "index.md", "my spotlight#1.png"]
    # the indexes link to it by URL: a bare '#' would start a fragment, a space end the link
    assert 'src="my%20spotlight%231.png"' in (tmp_path / "out" / "index.html").read_text()
    assert "(my%20spotlight%231.png)" in (tmp_path / "out" / "index.md").read_text()
    # the same panels as the shipped figure's, bit for bit (only the heading's number
    # differs: the copy is the first figure of its run)
    [copy] = figures(tmp_path / "again", paths=[mine], progress=False, say=lambda line: None)
    [original] = figures(tmp_path / "shipped", only={3}, progress=False, say=lambda line: None)
    assert len(copy.panels) == len(original.panels) > 1
    for a, b in zip(copy.panels, original.panels):
        assert np.array_equal(a.image, b.image), a.label
    assert Image.open(tmp_path / "out" / "my spotlight#1.png").size == \
        Image.open(tmp_path / "shipped" / "03_spotlight.png").size


FIGURE_MISTAKES = {   # a mistake in a [figure] table → the field the one line names
    "panel_size = [160, 160]": ("panel_size = [160, 'x']", "figure.panel_size"),
    "columns = 3": ("columns = 0", "figure.columns"),
    "title = ": ("bogus = 1\ntitle = ", "figure.bogus"),
    'stages = ["diffuse", "angular"]': ("stages = 5", "figure.stages"),
    "columns = ": ('shading = "smooth"\ncolumns = ', "figure.shading"),
}


@pytest.mark.parametrize("old", FIGURE_MISTAKES)
def test_a_mistake_in_a_figure_table_is_one_line_naming_the_field(tmp_path, capsys, old):
    """Exit 2, nothing written; `render` of the same file reads its scene alone, and renders."""
    from lighting_demo.cli import main
    new, field = FIGURE_MISTAKES[old]
    text = shipped()[2].read_text(encoding="utf-8")
    assert old in text
    mine = tmp_path / "mine.toml"
    mine.write_text(text.replace(old, new, 1), encoding="utf-8")
    out = tmp_path / "out"
    assert main(["figures", str(mine), "-o", str(out)]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and f"mine.toml: {field}: " in error
    assert not out.exists()
    assert main(["render", str(mine), "-o", str(tmp_path / "scene.png"), "--size", "32x32"]) == 0


def test_panels_too_large_to_check_are_refused_naming_the_field(tmp_path, capsys):
    """`--check` runs the oracle on each panel supersampled 4 × 4: panel_size 1024² is 4096²
    there, past the oracle's 2048². Refused before any work, naming the file and the field the
    user wrote, and the size as written."""
    from lighting_demo.cli import main
    text = shipped()[2].read_text(encoding="utf-8")
    assert "panel_size = [160, 160]" in text
    mine = tmp_path / "big.toml"
    mine.write_text(text.replace("panel_size = [160, 160]", "panel_size = [1024, 1024]"),
                    encoding="utf-8")
    out = tmp_path / "out"
    assert main(["figures", str(mine), "-o", str(out), "--check"]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and "big.toml: figure.panel_size: " in error
    assert "at most 262144 pixels a panel" in error and "got 1024x1024" in error
    assert not out.exists()


def test_two_figure_files_of_one_name_are_refused(tmp_path, capsys):
    """Each writes NAME.png: the second would replace the first."""
    from lighting_demo.cli import main
    for folder in ("a", "b"):
        (tmp_path / folder).mkdir()
        (tmp_path / folder / "x.toml").write_text(shipped()[0].read_text(encoding="utf-8"),
                                                  encoding="utf-8")
    assert main(["figures", str(tmp_path / "a" / "x.toml"), str(tmp_path / "b" / "x.toml"),
                 "-o", str(tmp_path / "out")]) == 2
    assert "two figure files are named x.toml" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("panel, field, says", [
    ("difference = [1, 9]", "figure.panel[0].difference", "two of the panels before this one"),
    ("plot = 'radius'", "figure.panel[0].plot", "allowed: f_radatten"),
    ("set = 3", "figure.panel[0].set", "must be a table"),
    ("stages = ['glow']", "figure.panel[0].stages", "must be one of ambient"),
    ("label = { a = 1 }", "figure.panel[0].label", "must be a string"),
    ('set = { "light.x.cutoff" = 0.5 }', 'figure.panel[0].set.light.x.cutoff', "names nothing"),
    ('set = { "ambient.x.y" = 0.5 }', "figure.panel[0].set.ambient.x.y", "names nothing"),
    ('set = { "figure.title" = 5 }', "figure.panel[0].set.figure.title", "not the figure's"),
    # the display is the figure's, named once in its caption: a panel's own would contradict it
    ('set = { "render.exposure" = 3.0 }', "figure.panel[0].set.render.exposure",
     "the display is the whole figure's"),
    ('set = { "render" = { display = "srgb" } }', "figure.panel[0].set.render",
     "the display is the whole figure's"),
    # a misspelt material would be a new one, used by nothing: the panel silently unchanged
    ('set = { "material.flor.kd" = 0.1 }', "figure.panel[0].set.material.flor.kd",
     "there is no material.flor; did you mean 'floor'?"),
    # a panel that renders no scene ignored what would set one up
    ("plot = 'f_radatten'", "figure.panel[0].set", "a plot panel renders no scene"),
    ("difference = [1, 2]", "figure.panel[2].set", "takes only label, label_zh and difference"),
    ("difference = [1, 1]", "figure.panel[2].difference", "two different panels, got [1, 1]"),
])
def test_a_mistake_in_a_panel_names_the_panel(tmp_path, capsys, panel, field, says):
    from lighting_demo.cli import main
    text = shipped()[2].read_text(encoding="utf-8")
    first = text.index("[[figure.panel]]") + len("[[figure.panel]]")
    if "[2]" in field:   # the third panel, which has two before it
        first = text.index("[[figure.panel]]", text.index("[[figure.panel]]", first) + 1) \
            + len("[[figure.panel]]")
    if panel.startswith(("set", "label")):   # in place of the first panel's own
        own = text.index(panel.split()[0] + " = ", first)
        text = text[:own] + panel + text[text.index("\n", own):]
    else:   # (beside the panel's own set)
        text = text[:first] + f"\n{panel}" + text[first:]
    mine = tmp_path / "mine.toml"
    mine.write_text(text, encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert f"mine.toml: {field}: " in error and says in error, error


PLOTS_ONLY = """
[figure]
panel_size = [32, 32]
[[figure.panel]]
plot = "f_radatten"
[[light]]
type = "point"
position = [0.0, 1.0, 0.0]
attenuation = [1.0, 0.5, 0.0]
[material.m]
[[object]]
mesh = "sphere"
material = "m"
"""


@pytest.mark.parametrize("mistake, field", [
    (("[[light]]", "[[light]]\ncutoff = 30.0"), "light[0].cutoff"),
    (('material = "m"', 'material = "nope"'), "object[0].material"),
    (("[figure]", "render = 5\n[figure]"), "render"),
])
def test_a_figure_of_plots_alone_still_has_its_scene_checked(tmp_path, capsys, mistake, field):
    """No panel renders the scene, but its mistakes are found as `render` would find them
    (found by review: written without a word; `render = 5` was an internal error)."""
    from lighting_demo.cli import main
    mine = tmp_path / "plots.toml"
    mine.write_text(PLOTS_ONLY.replace(*mistake), encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out")]) == 2
    error = capsys.readouterr().err
    assert error.count("\n") == 1 and f"plots.toml: {field}" in error, error
    assert not (tmp_path / "out").exists()


def test_a_figure_of_plots_alone_plots_its_own_scenes_light(tmp_path):
    import warnings

    from lighting_demo.apps.figures import _plot_radatten
    from lighting_demo.apps import plotting
    mine = tmp_path / "plots.toml"
    mine.write_text(PLOTS_ONLY, encoding="utf-8")
    with warnings.catch_warnings():
        warnings.simplefilter("error")   # once: "No artists with labels found to put in legend"
        (figure,) = figures(tmp_path / "out", paths=[mine], progress=False)
    assert "Formula" not in (tmp_path / "out" / "index.md").read_text()   # it has none
    pyplot = plotting.pyplot()
    drawn, axis = pyplot.subplots()
    try:
        _plot_radatten(axis, figure)
        assert [line.get_label() for line in axis.get_lines()] == ["a = [1.0, 0.5, 0.0]"]
    finally:
        pyplot.close(drawn)


def shown_texts(markdown: str, within: str | None = None) -> list[str]:
    """Each heading's, paragraph's or table cell's (`within="td"`) text as a CommonMark
    reader shows it, with tables: emphasis, a link or HTML would drop their marks."""
    tokens = MarkdownIt("commonmark").enable("table").parse(markdown)
    return ["".join(c.content for c in t.children if c.type in ("text", "code_inline"))
            for before, t in zip(tokens, tokens[1:]) if t.type == "inline"
            and (within is None or before.type == f"{within}_open")]


def test_the_index_shows_a_teachers_titles_and_captions_as_written(tmp_path):
    """Markdown in a figure's own text was taken as markup: a * started emphasis, brackets a
    link, a leading "1." a list, a backtick in the formula ended its code span. Rendered by
    a CommonMark parser, the index shows each text literally; k_d's underscore stays as is."""
    title, caption, formula = "*My* [own] <b>figure</b> #2", "1. k_s * I_l, then _k_d_", "a`b"
    mine = tmp_path / "mine.toml"
    mine.write_text(f"[figure]\ntitle = {title!r}\ncaption = {caption!r}\n"
                    f"formula = {formula!r}\n" + PLOTS_ONLY.replace("[figure]\n", ""),
                    encoding="utf-8")
    figures(tmp_path / "out", paths=[mine], progress=False)
    markdown = (tmp_path / "out" / "index.md").read_text(encoding="utf-8")
    tokens = MarkdownIt("commonmark").parse(markdown)
    texts = shown_texts(markdown)
    assert f"1. {title}" in texts
    assert caption in texts
    assert f"Formula: {formula}" in texts
    assert not any(t.type in ("bullet_list_open", "ordered_list_open") for t in tokens)
    assert "k_d" in markdown and "k\\_d" not in markdown


def test_a_panel_that_computes_no_stage_says_why(tmp_path):
    """stages = ["angular"] without a spotlight: the panel shows only the background, which
    `render` would have explained (found by review: silent). The index says why."""
    mine = tmp_path / "dark.toml"
    mine.write_text(PLOTS_ONLY.replace('plot = "f_radatten"', 'stages = ["angular"]'),
                    encoding="utf-8")
    figures(tmp_path / "out", paths=[mine], progress=False)
    assert "stages none (angular: not compiled (the scene has no lit spotlight)), phong shading" in \
        (tmp_path / "out" / "index.md").read_text(encoding="utf-8")


def test_a_character_of_the_second_font_is_drawn_from_it_without_a_warning(tmp_path, capsys):
    """☃ is in DejaVu Sans, not in the CJK font before it: matplotlib drew an empty box and
    printed its UserWarning "Glyph 9731 missing from font(s)" on stderr."""
    from lighting_demo.apps.plotting import cjk_font_file, font_families, missing_glyph
    from lighting_demo.cli import main
    assert cjk_font_file(), "CI installs Debian's fonts-wqy-microhei (.ci/run): the first font"
    assert missing_glyph("☃") is None and "DejaVu Sans" in font_families()[1:]
    mine = tmp_path / "mine.toml"
    mine.write_text(PLOTS_ONLY.replace("[figure]\n", "[figure]\ntitle = 'Snow ☃'\n"),
                    encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out")]) == 0
    out, err = capsys.readouterr()
    assert err == "" and "note" not in out, (out, err)


@pytest.mark.parametrize("field, text", [
    ("figure.title", PLOTS_ONLY.replace("[figure]\n", "[figure]\ntitle = 'Snow ⛄'\n")),
    ("figure.formula", PLOTS_ONLY.replace("[figure]\n", "[figure]\nformula = 'I = ⛄'\n")),
    ("figure.panel[0].label", PLOTS_ONLY.replace('plot = "f_radatten"',
                                                 'plot = "f_radatten"\nlabel = "⛄"')),
])
def test_a_character_no_font_has_is_refused_naming_the_field(tmp_path, capsys, field, text):
    """⛄ is in none of the fonts: it would be an empty box in the figure (and matplotlib's
    warning on stderr), the run exiting 0."""
    from lighting_demo.cli import main
    mine = tmp_path / "mine.toml"
    mine.write_text(text, encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out")]) == 2
    out, err = capsys.readouterr()
    assert err.startswith(f'lighting-demo: error: {mine}: {field}: "⛄" (U+26C4 SNOWMAN WITHOUT '
                          "SNOW) is in none of the fonts (") and err.count("\n") == 1, err
    assert "DejaVu Sans" in err and "the figure would show an empty box for it" in err
    assert out == "" and not (tmp_path / "out").exists()


# --- in Chinese: --lang zh ------------------------------------------------------------------

def test_every_shipped_figure_has_its_texts_in_the_lectures_chinese():
    """A title and a caption in Chinese for each figure, and no English word of a panel's
    label left untranslated (its symbols and the shadings' names stay as the slides write
    them)."""
    for k, path in enumerate(shipped(), start=1):
        figure = load_figure(path, k, "zh")
        assert re.search(r"[\u4e00-\u9fff]", figure.title), path.name
        assert re.search(r"[\u4e00-\u9fff]", figure.caption), path.name
        for panel in figure.panels:
            assert not re.search(r"\b[a-z]{4,}\b", panel.label), (path.name, panel.label)
        english = load_figure(path, k)
        assert english.title != figure.title and english.formula == figure.formula


def test_figures_in_chinese_title_the_pictures_and_the_index(tmp_path, capsys):
    """The index's own words and each figure's title, caption and labels in Chinese; the
    formulas and the panels' parameters as the English run writes them."""
    [figure] = figures(tmp_path / "zh", only={10}, lang="zh", progress=False,
                       say=lambda line: None)
    page = (tmp_path / "zh" / "index.html").read_text(encoding="utf-8")
    assert '<html lang="zh">' in page and "<h1>讲义插图</h1>" in page
    assert "多个彩色光源" in page and "三者交汇处为白色" in page and "<td>红色光源</td>" in page
    markdown = (tmp_path / "zh" / "index.md").read_text(encoding="utf-8")
    assert markdown.startswith("# 讲义插图") and "| 面板 | 参数 |" in markdown
    assert f"公式: `{figure.formula}`" in markdown
    [english] = figures(tmp_path / "en", only={10}, progress=False, say=lambda line: None)
    for ours, theirs in zip(figure.panels, english.panels):
        assert np.array_equal(ours.image, theirs.image)   # the same renders, other words
    assert (tmp_path / "zh" / "10_coloured_lights.png").read_bytes() != \
        (tmp_path / "en" / "10_coloured_lights.png").read_bytes()


def test_a_chinese_text_in_a_figure_is_checked_as_the_english(tmp_path, capsys):
    from lighting_demo.cli import main
    mine = tmp_path / "mine.toml"
    mine.write_text(PLOTS_ONLY.replace("[figure]\n", "[figure]\ntitle_zh = 7\n"),
                    encoding="utf-8")
    assert main(["figures", str(mine), "-o", str(tmp_path / "out"), "--lang", "zh"]) == 2
    err = capsys.readouterr().err
    assert f"{mine}: figure.title_zh: must be a string, got 7" in err and err.count("\n") == 1
