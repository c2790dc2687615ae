"""`lighting-demo figures -o DIR`: the lecture's classic figures, from shipped scene files.

Each figure is a scene file in lighting_demo/figures/ (a teacher can copy one, change it and
render it with `lighting-demo render` too) with a [figure] table: its title, caption and
formula, the stages and shading it uses, and its panels. A panel changes the scene through
`set = { "material.m.kd" = 0.5, "light[0].cutoff" = 30.0, ... }` (the change is validated
like the file itself), or shows the `difference` of two other panels, or a `plot` of
f_radatten(d). Panels are rendered supersampled (SUPERSAMPLE² samples a pixel, averaged in
float) so edges are antialiased, and the same bytes come out on every run.
"""
from __future__ import annotations

import copy
import html
import math
import re
import unicodedata
import urllib.parse
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np

from ..display import LINEAR, Display
from ..errors import CheckFailed, SceneError, UserError, clipped, shown
from ..features import Features, decide, idle_stages
from ..gl.renderer import Renderer
from ..images import output_folder, write_files
from ..scene import (RENDER_CHOICES, Scene, did_you_mean, environment_root, parse_scene,
                     read_render_choices, read_toml)

SUPERSAMPLE = 4
MAX_PANEL_SIDE = 2048   # supersampled 4 × 4: 8192², the largest float readback
PLOTS = ("f_radatten",)
_PANEL_KEYS = {"label", "label_zh", "set", "stages", "shading", "specular", "viewer",
               "difference", "plot"}
_FIGURE_KEYS = {"title", "title_zh", "caption", "caption_zh", "formula", "columns",
                "panel_size", "stages", "shading", "specular", "viewer", "panel"}
WORDS = {   # the index's own words; a figure's are in its file (title and title_zh, ...)
    "en": {"heading": "The lecture's figures", "formula": "Formula", "scene": "Scene file",
           "panel": "panel", "parameters": "parameters",
           "made": "Rendered by `lighting-demo figures`, each from the scene file named "
                   "under it."},
    "zh": {"heading": "讲义插图", "formula": "公式", "scene": "场景文件", "panel": "面板",
           "parameters": "参数",
           "made": "由 `lighting-demo figures` 绘制，每幅图来自其下所列的场景文件。"},
}


def _in(lang: str, table: dict, key: str, default: str):
    """The text of `key` in `lang`: KEY_zh for Chinese where the file has it, else KEY."""
    return table.get(f"{key}_zh", table.get(key, default)) if lang == "zh" \
        else table.get(key, default)


@dataclass
class Panel:
    label: str
    scene: Scene | None = None         # a render panel
    features: Features | None = None
    settings: dict = field(default_factory=dict)   # the values it sets, for the index
    difference: tuple[int, int] | None = None     # 0-based panels
    plot: str | None = None
    image: np.ndarray | None = None
    idle: list[str] = field(default_factory=list)  # why it shows only the background


@dataclass
class Figure:
    number: int
    name: str
    source: Path
    title: str
    caption: str
    formula: str
    columns: int
    size: tuple[int, int]
    panels: list[Panel]
    scene: Scene   # the file's own, before any panel's `set`
    lang: str = "en"   # of its title, caption and labels
    display: Display = LINEAR   # how its renders are shown, said in its caption

    @property
    def file_name(self) -> str:
        return f"{self.name}.png"

    @property
    def files(self) -> tuple[Path, ...]:
        """The files it is read from: its own, and those of its scene and its panels'."""
        scenes = [self.scene] + [panel.scene for panel in self.panels if panel.scene]
        return (self.source, *(file for scene in scenes for file in scene.files))


def shipped() -> list[Path]:
    """The figure scene files, in their order (their names start with the number)."""
    return sorted(Path(str(p)) for p in files("lighting_demo.figures").iterdir()
                  if p.name.endswith(".toml"))


def _apply(data: dict, path: str, value, source: str, where: str) -> None:
    """Set one dotted key ("light[0].cutoff", "material.m.kd", "ambient") in the raw TOML of
    the scene; `where` is the panel, for the message. A table below the top level that is
    not there (a new material) is set whole ("material.new" = { kd = 0.5 }), never made by
    a dotted key: a misspelt one would be a new table, used by nothing."""
    field = f"{where}.set.{clipped(path)}"
    if path.split(".")[0].split("[")[0] == "figure":
        raise SceneError(source, field, "a panel sets the scene's fields, not the figure's")
    shown = {"display", "exposure"}   # one display for the figure, which its caption names
    if path in {f"render.{key}" for key in shown} or \
            path == "render" and isinstance(value, dict) and shown & set(value):
        raise SceneError(source, field, "the display is the whole figure's, named in its "
                         "caption: set render.display and render.exposure in the file itself")
    node = data
    parts = path.split(".")
    for k, part in enumerate(parts):
        found = re.fullmatch(r"([a-z_]+)\[(\d+)\]", part)
        last = k == len(parts) - 1
        try:
            if found:
                key, index = found.group(1), int(found.group(2))
                if last:
                    node[key][index] = value
                else:
                    node = node[key][index]
            elif last:
                node[part] = value
            elif k == 0:   # a table with defaults ([camera], [render]) may be absent
                node = node.setdefault(part, {})
            elif part in node:
                node = node[part]
            else:   # a material misspelt would be a new one, used by nothing
                table = clipped(".".join(parts[:k + 1]))
                raise SceneError(source, field, f"names nothing in this scene: there is no "
                                 f"{table}{did_you_mean(part, node)} (a new table is set "
                                 f"whole: \"{table}\" = {{ ... }})")
        except (KeyError, IndexError, TypeError, AttributeError):   # a path through a value
            raise SceneError(source, field, "names nothing in this scene") from None


def _count(value, source: str, field: str, *, at_most: int) -> int:
    """A whole number in [1, at_most], or a SceneError naming the field."""
    if isinstance(value, bool) or not isinstance(value, int) or not 1 <= value <= at_most:
        raise SceneError(source, field, f"must be an integer in [1, {at_most}], got {shown(value)}")
    return value


def _renders_nothing(entry: dict, kind: str, source: str, where: str) -> None:
    """A difference or plot panel renders no scene: a key that would set one up is a mistake
    (it was ignored without a word)."""
    extra = sorted(set(entry) - {"label", "label_zh", kind})
    if extra:
        raise SceneError(source, f"{where}.{extra[0]}", f"a {kind} panel renders no scene of "
                         f"its own: it takes only label, label_zh and {kind}")


def load_figure(path: Path, number: int, lang: str = "en", encoding=None,
                exposure=None) -> Figure:
    """A figure file: its scene, and its [figure] table, every field checked (a teacher's own
    copy is validated like a scene: one SceneError naming the file and the field); its texts
    in `lang`; its display its scene's, or `encoding` and `exposure` where given."""
    raw = read_toml(path)
    source = str(path)
    spec = raw.pop("figure", None)
    if not isinstance(spec, dict):
        raise SceneError(source, "figure", "a figure file needs a [figure] table")
    panel_tables = spec.get("panel", [])
    if not isinstance(panel_tables, list) or not all(isinstance(p, dict) for p in panel_tables):
        raise SceneError(source, "figure.panel", "must be [[figure.panel]] tables")
    for key in spec:
        if key not in _FIGURE_KEYS:
            raise SceneError(source, f"figure.{clipped(key)}",
                             f"unknown key; allowed: {', '.join(sorted(_FIGURE_KEYS))}")
    defaults = read_render_choices(spec, source, "figure")
    # the file's own scene is valid, whether or not a panel renders it (a figure of plots)
    own = parse_scene(copy.deepcopy(raw), source, path.parent, environment_root())
    panels = []
    for i, entry in enumerate(panel_tables):
        where = f"figure.panel[{i}]"
        unknown = set(entry) - _PANEL_KEYS
        if unknown:
            raise SceneError(source, f"{where}.{clipped(sorted(unknown)[0])}",
                             f"unknown key; allowed: {', '.join(sorted(_PANEL_KEYS))}")
        for key in ("label", "label_zh"):
            if not isinstance(entry.get(key, ""), str):
                raise SceneError(source, f"{where}.{key}", f"must be a string, got "
                                 f"{shown(entry[key])}")
        label = _in(lang, entry, "label", f"{i + 1}")
        if "difference" in entry:
            pair = entry["difference"]
            if not (isinstance(pair, list) and len(pair) == 2 and i > 0):
                raise SceneError(source, f"{where}.difference",
                                 "must be [a, b], two of the panels before this one (from 1)")
            a, b = (_count(k, source, f"{where}.difference", at_most=i) for k in pair)
            if a == b:
                raise SceneError(source, f"{where}.difference", f"must be two different "
                                 f"panels, got [{a}, {b}] (a panel minus itself is black)")
            if any(panels[k - 1].scene is None for k in (a, b)):
                raise SceneError(source, f"{where}.difference", "must name two render panels")
            _renders_nothing(entry, "difference", source, where)
            panels.append(Panel(label, difference=(a - 1, b - 1)))
            continue
        if "plot" in entry:
            if entry["plot"] not in PLOTS:
                raise SceneError(source, f"{where}.plot", f"allowed: {', '.join(PLOTS)}, "
                                 f"got {shown(entry['plot'])}")
            _renders_nothing(entry, "plot", source, where)
            panels.append(Panel(label, plot=entry["plot"]))
            continue
        settings = entry.get("set", {})
        if not isinstance(settings, dict):
            raise SceneError(source, f"{where}.set", 'must be a table: { "light[0].cutoff" = 30.0 }')
        data = copy.deepcopy(raw)
        for key, value in settings.items():
            _apply(data, key, value, source, where)
        scene = parse_scene(data, f"{source} ({where})", path.parent, environment_root())
        choices = {**defaults, **read_render_choices(entry, source, where)}
        try:
            features, reasons = decide(scene, *(choices.get(k) for k in RENDER_CHOICES))
        except UserError as e:
            raise SceneError(source, where, str(e)) from None
        # a panel that computes no stage at all shows the background: the index says why
        idle = [] if features.stages else idle_stages(reasons, choices.get("stages"))
        panels.append(Panel(label, scene, features, dict(settings), idle=idle))
    if not panels:
        raise SceneError(source, "figure.panel", "a figure needs at least one [[figure.panel]]")
    size = spec.get("panel_size", [raw.get("render", {}).get("width", 256),
                                   raw.get("render", {}).get("height", 256)])
    if not (isinstance(size, list) and len(size) == 2):
        raise SceneError(source, "figure.panel_size", f"must be [width, height], got {shown(size)}")
    width, height = (_count(side, source, "figure.panel_size", at_most=MAX_PANEL_SIDE)
                     for side in size)
    columns = _count(spec.get("columns", len(panels)), source, "figure.columns",
                     at_most=len(panels))
    for key in ("title", "title_zh", "caption", "caption_zh", "formula"):
        if not isinstance(spec.get(key, ""), str):
            raise SceneError(source, f"figure.{key}", f"must be a string, got {shown(spec[key])}")
    name = path.stem
    title, formula = _in(lang, spec, "title", name), spec.get("formula", "")
    _check_drawable(source, {"figure.title": title, "figure.formula": formula,
                             **{f"figure.panel[{i}].label": p.label for i, p in enumerate(panels)}})
    return Figure(number, name, path, title, _in(lang, spec, "caption", ""), formula, columns,
                  (width, height), panels, own, lang, Display.of(own.render, encoding, exposure))


def _check_drawable(source: str, texts: dict[str, str]) -> None:
    """Each text the figure's PNG draws has a glyph in one of the fonts, or a SceneError naming
    its field (matplotlib would draw an empty box, with a warning on stderr)."""
    from .plotting import font_families, missing_glyph
    for where, text in texts.items():
        glyph = missing_glyph(text)
        if glyph is not None:
            raise SceneError(source, where, f"{shown(glyph)} (U+{ord(glyph):04X} "
                             f"{unicodedata.name(glyph, 'unnamed')}) is in none of the fonts "
                             f"({', '.join(font_families())}): the figure would show an empty "
                             "box for it")


def render_panels(figure: Figure, renderer: Renderer) -> None:
    """Render every render panel supersampled and average it down; then the differences."""
    s = SUPERSAMPLE
    for panel in figure.panels:
        if panel.scene is not None:
            big = renderer.render_features(panel.scene, panel.features).astype(np.float64)
            h, w = figure.size[1], figure.size[0]
            panel.image = big.reshape(h, s, w, s, 3).mean(axis=(1, 3))
    for panel in figure.panels:
        if panel.difference is not None:
            a, b = (figure.panels[i].image for i in panel.difference)
            panel.image = np.abs(a - b)


def check_panels(figure: Figure, renderer: Renderer) -> list[str]:
    """Every render panel checked by the oracle, as rendered (at its supersampled size):
    the failures, one line each."""
    from .. import oracle
    from .check import compare_render
    failures = []
    geometry = oracle.Geometry()   # shared by the panels that change only lights or materials
    for panel in figure.panels:
        if panel.scene is not None:
            comparison = compare_render(renderer, panel.scene, panel.features, panel.label,
                                        geometry)
            if not comparison.passed:
                failures.append(f"{figure.name}: {comparison.summary()}")
    return failures


def figure_png(figure: Figure) -> bytes:
    from .plotting import png_bytes_of, pyplot
    n = len(figure.panels)
    columns = min(figure.columns, n)
    rows = -(-n // columns)
    width, height = figure.size
    scale = 2.6 / max(width, height) * 100
    fig, axes = pyplot().subplots(rows, columns, squeeze=False,
                                  figsize=(columns * width / 100 * scale / 1.0 + 0.4,
                                           rows * (height / 100 * scale + 0.45) + 0.9))
    for axis in axes.ravel():
        axis.set_axis_off()
    for k, panel in enumerate(figure.panels):
        axis = axes[k // columns, k % columns]
        if panel.plot == "f_radatten":
            _plot_radatten(axis, figure)
        elif panel.difference is not None:
            magnitude = panel.image.sum(axis=2)
            shown = axis.imshow(magnitude, cmap="magma", vmin=0,
                                vmax=max(float(magnitude.max()), 1e-6), interpolation="nearest")
            fig.colorbar(shown, ax=axis, fraction=0.046, pad=0.04)
        else:
            axis.imshow(figure.display.encode(panel.image), interpolation="nearest")
        axis.set_title(panel.label, fontsize=8)
    fig.suptitle(f"{figure.number}. {figure.title}\n{figure.formula}", fontsize=10)
    fig.tight_layout(rect=(0, 0.03, 1, 1))   # room for the display's line at the bottom
    fig.text(0.99, 0.005, figure.display.label(figure.lang), ha="right", va="bottom", fontsize=7)
    return png_bytes_of(fig)


def _plot_radatten(axis, figure: Figure) -> None:
    """f_radatten(d) = 1/(a0 + a1 d + a2 d²) for the first light of each render panel (of
    the file's own scene in a figure of plots alone)."""
    from ..oracle.terms import f_radatten
    axis.set_axis_on()
    d = np.linspace(0.0, 10.0, 401)
    scenes = [panel.scene for panel in figure.panels if panel.scene is not None] or [figure.scene]
    for scene in scenes:
        if scene.lights:
            a = scene.lights[0].attenuation
            axis.plot(d, f_radatten(d, np.array(a)), label=f"a = {list(a)}")
    axis.set_xlabel("d", fontsize=8)
    axis.set_ylabel("f_radatten(d)", fontsize=8)
    axis.tick_params(labelsize=7)
    if axis.get_lines():   # a scene without lights has no curve to name
        axis.legend(fontsize=6)


def _parameters(panel: Panel) -> str:
    if panel.difference is not None:
        return f"|panel {panel.difference[0] + 1} − panel {panel.difference[1] + 1}|"
    if panel.plot:
        return f"a plot of {panel.plot}(d)"
    settings = ", ".join(f"{k} = {v}" for k, v in panel.settings.items())
    idle = "".join(f" ({line})" for line in panel.idle)   # why it shows only the background
    return (f"{settings}; " if settings else "") + \
        f"stages {'+'.join(panel.features.stages) or 'none'}{idle}, {panel.features.shading} shading"


def _text(text: str) -> str:
    """Plain text as one Markdown paragraph or heading: a line break becomes a space, and
    what would start emphasis, a link, code, HTML, a heading's end or a list (`- `, `1. `)
    is escaped. An underscore inside a word, as in k_d, starts nothing and stays."""
    text = " ".join(text.splitlines())
    text = _MARKDOWN_PUNCTUATION.sub(r"\\\g<0>", text)
    text = _LONE_UNDERSCORE.sub(r"\\_", text)
    return _BLOCK_START.sub(lambda m: m[1] + "\\" + m[2], text, count=1)


_MARKDOWN_PUNCTUATION = re.compile(r"[\\`*\[\]<>#]")
_LONE_UNDERSCORE = re.compile(r"(?<![^\W_])_|_(?![^\W_])")   # not between two letters or digits
_BLOCK_START = re.compile(r"^(\s*\d*)([-+=>.)])(?=\s|$)")  # "- a", "> a", "1. a", "1) a"


def _code(text: str) -> str:
    """Text as a Markdown code span: fenced by more backticks than it holds in a row."""
    fence = "`" * (max(map(len, re.findall("`+", text)), default=0) + 1)
    pad = " " if text.startswith("`") or text.endswith("`") else ""
    return f"{fence}{pad}{' '.join(text.splitlines())}{pad}{fence}"


def _cell(text: str) -> str:
    """Text in a Markdown table's cell: a bar (|n|, |a − b|) would end the cell."""
    return _text(text).replace("|", "\\|")


def index_markdown(figures: list[Figure], lang: str = "en") -> str:
    words = WORDS[lang]
    lines = [f"# {words['heading']}", "", words["made"], ""]
    for f in figures:
        title = _text(f.title)
        lines += [f"## {f.number}. {title}", "", f"![{title}]({urllib.parse.quote(f.file_name)})", "",
                  _text(f.caption), "", _text(f.display.label(lang)), ""]
        lines += ([f"{words['formula']}: {_code(f.formula)}", ""] if f.formula else []) + [
                  f"{words['scene']}: {_code(f.source.name)}", "",
                  f"| {words['panel']} | {words['parameters']} |", "|---|---|"]
        lines += [f"| {_cell(p.label)} | {_cell(_parameters(p))} |" for p in f.panels]
        lines.append("")
    return "\n".join(lines)


def index_html(figures: list[Figure], lang: str = "en") -> str:
    words = WORDS[lang]
    parts = []
    for f in figures:
        rows = "".join(f"<tr><td>{html.escape(p.label)}</td><td>{html.escape(_parameters(p))}</td></tr>"
                       for p in f.panels)
        parts.append(f"""<section id="figure{f.number}"><h2>{f.number}. {html.escape(f.title)}</h2>
<img src="{html.escape(urllib.parse.quote(f.file_name))}" alt="{html.escape(f.title)}">
<p>{html.escape(f.caption)}</p><p class="display">{html.escape(f.display.label(lang))}</p>
<p class="formula">{html.escape(f.formula)}</p>
<p>{words['scene']}: <code>{html.escape(f.source.name)}</code></p>
<table><tr><th>{words['panel']}</th><th>{words['parameters']}</th></tr>{rows}</table></section>""")
    return f"""<!DOCTYPE html>
<html lang="{lang}"><head><meta charset="utf-8"><title>{words['heading']}</title>
<style>body {{ font-family: sans-serif; margin: 2em; }} img {{ max-width: 100%; }}
.formula {{ font-family: serif; font-size: 1.3em; }} td, th {{ padding: 0 1em; text-align: left; }}</style>
</head><body><h1>{words['heading']}</h1>
{''.join(parts)}
</body></html>
"""


def figures(folder, *, check: bool = False, only=None, paths=None, lang: str = "en",
            encoding=None, exposure=None, say=print, progress: bool = True) -> list[Figure]:
    """Render every shipped figure (or those numbered in `only`, or the figure files `paths`)
    into `folder`, titled in `lang`, shown by each file's display or by `encoding` and
    `exposure` where given."""
    from tqdm import tqdm

    from .plotting import require_language
    require_language(lang)
    folder = output_folder(folder)
    paths = [Path(p) for p in paths] if paths else shipped()
    names = [p.stem for p in paths]
    twice = next((name for name in names if names.count(name) > 1), None)
    if twice:   # each figure's PNG is named after its file
        raise UserError(f"two figure files are named {twice}.toml; each writes {twice}.png, "
                        "so give them different names")
    all_figures = [load_figure(p, k, lang, encoding, exposure)
                   for k, p in enumerate(paths, start=1) if only is None or k in only]
    if check:   # the oracle checks the supersampled panels: refused before any work
        from ..oracle.render import MAX_PIXELS
        for figure in all_figures:
            w, h = figure.size
            most = MAX_PIXELS // SUPERSAMPLE**2
            if w * h > most:
                side = math.isqrt(most)
                raise SceneError(str(figure.source), "figure.panel_size",
                                 f"with --check, at most {most} pixels a panel (e.g. "
                                 f"{side}x{side}): the oracle checks each panel supersampled "
                                 f"{SUPERSAMPLE}x{SUPERSAMPLE}, at most {MAX_PIXELS} pixels, "
                                 f"got {w}x{h}")
    outputs = {}
    renderers: dict[tuple[int, int], Renderer] = {}
    try:
        # progress on a terminal only (disable=None): a log or a pipe gets the result lines
        bar = tqdm(all_figures, desc="figures", unit="figure",
                   disable=None if progress else True)
        for figure in bar:
            bar.set_postfix_str(figure.name)
            w, h = figure.size
            key = (w * SUPERSAMPLE, h * SUPERSAMPLE)
            if key not in renderers:
                renderers[key] = Renderer(*key)
            if check:
                failures = check_panels(figure, renderers[key])
                if failures:
                    for failure in failures:
                        say(f"  {failure}")
                    raise CheckFailed(f"{figure.name}: the oracle does not confirm every "
                                      "panel (listed above); nothing was written")
            render_panels(figure, renderers[key])
            outputs[figure.file_name] = figure_png(figure)
    finally:
        for renderer in renderers.values():
            renderer.release()
    outputs["index.md"] = index_markdown(all_figures, lang).encode("utf-8")
    outputs["index.html"] = index_html(all_figures, lang).encode("utf-8")
    write_files(folder, outputs,
                inputs=[*paths, *(f for figure in all_figures for f in figure.files)])
    count = f"{len(all_figures)} figure{'s' if len(all_figures) != 1 else ''}"
    say(f"wrote {count} and {folder / 'index.html'}, {folder / 'index.md'}")
    return all_figures
