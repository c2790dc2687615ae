"""`lighting-demo step`: the lecture's stages one at a time, as slides for the classroom.

The stages the scene calls for are switched on in lecture order (ambient → diffuse →
specular → radial → angular → transparency → refraction), accumulating. Each step has its
render, the difference from the step before (what this formula added or, an attenuation,
took away, in false colour with its scale), the formula in the lecture's notation and the
parameter values it used. The
steps are written as one self-contained HTML page (images embedded, arrow keys and buttons,
nothing fetched: it works offline on a projector) and a PNG contact sheet.
"""
from __future__ import annotations

import dataclasses
import html
from dataclasses import dataclass

import numpy as np

from .. import lecture
from ..display import Display
from ..errors import UserError
from ..features import Features
from ..gl.renderer import Renderer
from ..images import Image, Images, data_uri, is_one_of, output_folder, write_files
from ..scene import Scene
from .plotting import formula_svg, png_bytes_of, pyplot, require_language

# a stage's caption is its name in lecture.TABLE
TEXT = {  # the page's own words
    "zh": {"title": "光照模型：逐步加入每一项", "step": "第 {k} 步，共 {n} 步", "added": "本项增加的光强",
           "removed": "本项减少的光强", "changed": "本项改变的光强",
           "parameters": "参数", "previous": "上一步", "next": "下一步", "sum": "总光强"},
    "en": {"title": "The lighting model, one term at a time", "step": "step {k} of {n}",
           "added": "what this term added", "removed": "what this term took away",
           "changed": "what this term changed", "parameters": "parameters",
           "previous": "previous", "next": "next", "sum": "the sum so far"},
}


@dataclass(repr=False)
class Step:
    stage: str                 # the stage this step adds
    stages: tuple[str, ...]    # every stage on in this step
    image: Image               # the render (float32, unclamped) and the display it is shown by
    difference: np.ndarray     # (H, W, 3) this render minus the step before's (step 1: minus
                               # the render with no stage, the objects black)
    formula: str
    parameters: list[str]
    lang: str = "en"           # of its captions where it shows itself (a notebook)
    tex: str = ""              # the formula in mathtext, typeset on its slide

    def __repr__(self) -> str:   # a line, not the arrays
        height, width, _ = self.image.shape
        return (f"Step({self.stage!r}: {self.formula}; stages {'+'.join(self.stages)}; "
                f"{width}x{height})")

    def _repr_html_(self) -> str:
        """In a notebook: the slide of `step` (its render, its difference with the scale, its
        formula and parameters)."""
        return slide_html(self, self.caption(self.lang))

    def caption(self, lang: str) -> str:
        row = lecture.TABLE[self.stage]
        return row.zh if lang == "zh" else row.en

    def change(self, lang: str) -> str:
        """What the difference panel shows: light added (a term of the sum), taken away (an
        attenuation, f ≤ 1), or both (f_radatten > 1 near a light with a0 < 1; a blend)."""
        gained = float(np.clip(self.difference, 0, None).sum(dtype=np.float64))  # in float32
        lost = float(np.clip(-self.difference, 0, None).sum(dtype=np.float64))   # it overflows
        kind = "added" if lost <= 1e-6 * gained else "removed" if gained <= 1e-6 * lost \
            else "changed"
        return TEXT[lang][kind]


def formula(stage: str, features: Features, tex: bool = False) -> str:
    """The stage's formula in plain text, or in mathtext where `tex`."""
    if stage == "specular":
        return lecture.specular_formula(features.specular, features.viewer, tex)
    row = lecture.TABLE[stage]
    return row.tex if tex else row.formula


def parameters(stage: str, scene: Scene, features: Features) -> list[str]:
    """The values this stage uses, one line each, in the lecture's symbols."""
    materials = [scene.materials[name] for name in dict.fromkeys(o.material for o in scene.objects)]
    lights = list(enumerate(scene.lights))
    v = lambda x: "[" + ", ".join(f"{c:g}" for c in x) + "]" if len(set(x)) > 1 else f"{x[0]:g}"
    if stage == "ambient":
        return [f"I_a = {v(scene.ambient)}"] + [f"{m.name}: k_a = {v(m.ka)}" for m in materials]
    if stage == "diffuse":
        return ([f"light[{i}] ({l.type}): I_l = {v(l.intensity)}" for i, l in lights]
                + [f"{m.name}: k_d = {v(m.kd)}" for m in materials])
    if stage == "specular":
        return [f"{m.name}: k_s = {v(m.ks)}, n_s = {m.ns:g}" for m in materials]
    if stage == "radial":
        return [f"light[{i}]: a = {v(l.attenuation)}" for i, l in lights if l.type != "directional"]
    if stage == "angular":
        return [f"light[{i}]: θ_l = {l.cutoff:g}°, a_l = {l.exponent:g}" for i, l in lights
                if l.type == "spot"]
    if stage == "transparency":
        return [f"{m.name}: k_t = {v(m.kt)}" for m in materials if max(m.kt) > 0]
    if stage == "refraction":
        return ([f"{m.name}: η_r = {m.eta:g} (η_i = 1)" for m in materials if max(m.kt) > 0]
                + [f"environment: {features.environment}"])
    return []


class Steps(list):
    """The steps, a list that a notebook shows as the slides one below the other."""

    @property
    def images(self) -> Images:
        """The renders alone, side by side, each under its stage's caption."""
        return Images([step.image for step in self],
                      [step.caption(step.lang) for step in self])

    def _repr_html_(self) -> str:
        return "".join(slide_html(step, f"{TEXT[step.lang]['step'].format(k=k, n=len(self))}: "
                                        f"{step.caption(step.lang)}")
                       for k, step in enumerate(self, start=1))


def steps(scene: Scene, *, shading=None, specular=None, viewer=None, size=None,
          backend=None, shaders=None, renderer: Renderer | None = None,
          lang: str = "en", encoding=None, exposure=None) -> Steps:
    """The accumulating steps, for the command line and for notebooks alike; `lang` is that of
    their captions where they show themselves, `encoding` and `exposure` override the
    scene's display (display.py)."""
    require_language(lang)   # zh: a font with Chinese glyphs, or the captions are boxes
    full = Features.from_scene(scene, None, shading, specular, viewer)
    if not full.stages:
        chosen = scene.render.stages
        raise UserError(f"{scene.source}: no stage to step through: " + (
            f"render.stages = {list(chosen)} chooses none that the scene calls for"
            if chosen is not None else "the scene calls for none (nothing is lit)"))
    width, height = size or (scene.render.width, scene.render.height)
    display = Display.of(scene.render, encoding, exposure)
    own = renderer is None
    renderer = renderer or Renderer(width, height, backend=backend, shaders=shaders)
    try:
        # step 0: no stage at all, the objects black on the background
        previous = renderer.render_features(scene, Features.from_scene(scene, (), shading,
                                                                       specular, viewer))
        out = Steps()
        for k, stage in enumerate(full.stages, start=1):
            on = full.stages[:k]
            features = Features.from_scene(scene, on, shading, specular, viewer)
            image = renderer.render_features(scene, features)
            difference = image - previous
            out.append(Step(stage, on, Image(image, display), difference,
                            formula(stage, features), parameters(stage, scene, features), lang,
                            formula(stage, features, tex=True)))
            previous = image
        return out
    finally:
        if own:
            renderer.release()


# -- the figures ------------------------------------------------------------------------------

def _show_difference(axes, step: Step):
    """|ΔI_r| + |ΔI_g| + |ΔI_b| in false colour on `axes`, from 0 to its largest. Summed in
    float64: in float32 three large channels (an I_a of 3·10³⁸) overflow to inf."""
    magnitude = np.abs(step.difference.astype(np.float64)).sum(axis=2)
    return axes.imshow(magnitude, cmap="magma", vmin=0.0,
                       vmax=max(float(magnitude.max()), 1e-6))


def difference_png(step: Step, lang: str) -> bytes:
    """The difference in false colour (magnitude summed over r, g, b), with its scale."""
    figure, axes = pyplot().subplots(figsize=(4.2, 3.6))
    shown = _show_difference(axes, step)
    axes.set_axis_off()
    axes.set_title(step.change(lang) + "  |ΔI_r| + |ΔI_g| + |ΔI_b|", fontsize=9)
    figure.colorbar(shown, ax=axes, fraction=0.046, pad=0.04)
    figure.tight_layout()
    return png_bytes_of(figure)


def contact_sheet_png(all_steps: list[Step], lang: str) -> bytes:
    return png_bytes_of(contact_sheet_figure(all_steps, lang)[0])


def contact_sheet_figure(all_steps: list[Step], lang: str):
    """The contact sheet's figure and its (n, 2) axes: each step's render and difference."""
    n = len(all_steps)
    figure, axes = pyplot().subplots(n, 2, figsize=(7.5, 3.4 * n), squeeze=False)
    for row, step in enumerate(all_steps):
        axes[row, 0].imshow(step.image.display.encode(step.image.array))
        axes[row, 0].set_title(f"{row + 1}. {step.caption(lang)}\n{step.tex}\n"
                               f"{step.image.display.label(lang)}", fontsize=8)
        shown = _show_difference(axes[row, 1], step)
        axes[row, 1].set_title(step.change(lang), fontsize=8)
        figure.colorbar(shown, ax=axes[row, 1], fraction=0.046, pad=0.04)
        for axis in axes[row]:
            axis.set_axis_off()
    figure.tight_layout()
    return figure, axes


def slide_html(step: Step, heading: str) -> str:
    """A step's slide under `heading`, in step.lang: its render beside its difference in false
    colour, the formula and the parameters; the images embedded."""
    words = TEXT[step.lang]
    rows = "".join(f"<li>{html.escape(p)}</li>" for p in step.parameters)
    return f"""
  <h2>{html.escape(heading)}</h2>
  <p class="formula"><img src="{data_uri(formula_svg(step.tex), 'svg+xml')}"
    alt="{html.escape(step.formula)}"></p>
  <div class="content">
    <div class="images">
      <figure><img src="{data_uri(step.image.png())}" alt="{html.escape(step.stage)}">
        <figcaption>{words['sum']}: {html.escape(' + '.join(step.stages))}
          <span class="display">({html.escape(step.image.display.label(step.lang))})</span>
        </figcaption></figure>
      <figure><img src="{data_uri(difference_png(step, step.lang))}" alt="difference">
        <figcaption>{html.escape(step.change(step.lang))}</figcaption></figure>
    </div>
    <div class="parameters"><h3>{words['parameters']}</h3><ul>{rows}</ul></div>
  </div>"""


def page_html(all_steps: list[Step], scene: Scene, lang: str) -> str:
    words = TEXT[lang]
    slides = []
    for k, step in enumerate(all_steps, start=1):
        heading = f"{words['step'].format(k=k, n=len(all_steps))}: {step.caption(lang)}"
        shown = dataclasses.replace(step, lang=lang)
        slides.append(f"""
<section class="slide" id="step{k}" data-step="{k}"{' hidden' if k > 1 else ''}>"""
                      f"{slide_html(shown, heading)}\n</section>")
    return f"""<!DOCTYPE html>
<html lang="{lang}"><head><meta charset="utf-8">
<title>{html.escape(words['title'])}</title>
<style>
  /* one screen, never scrolled: the images take what the words leave (1280×720 and up) */
  html, body {{ height: 100%; margin: 0; overflow: hidden; }}
  body {{ font-family: sans-serif; background: #111; color: #eee; box-sizing: border-box;
         padding: 0.6em 1.5em; display: flex; flex-direction: column; }}
  header {{ display: flex; gap: 1.5em; align-items: baseline; color: #aaa; }}
  header h1 {{ font-size: 1.1em; margin: 0; color: #eee; }}
  button {{ font-size: 1em; }}
  .slide {{ flex: 1; min-height: 0; display: flex; flex-direction: column; }}
  .slide[hidden] {{ display: none; }}
  .slide h2 {{ font-size: 1.5em; margin: 0.3em 0 0; }}
  .formula {{ margin: 0.2em 0 0.4em; }}
  .formula img {{ height: 2.4em; }}   /* typeset at 20 pt: scaled with the page's font */
  .content {{ flex: 1; min-height: 0; display: flex; gap: 2em; }}
  .images {{ flex: 3; min-width: 0; display: flex; gap: 1.5em; }}
  figure {{ margin: 0; flex: 1; min-width: 0; display: flex; flex-direction: column; }}
  figure img {{ flex: 1; min-height: 0; width: 100%; object-fit: contain;
               object-position: left top; image-rendering: pixelated; }}
  figcaption {{ order: -1; margin-bottom: 0.3em; }}   /* above its picture, not a screen below */
  .parameters {{ flex: 1; min-width: 12em; min-height: 0; overflow-y: auto; font-size: 0.95em; }}
  .parameters h3 {{ margin: 0; }}
</style></head>
<body>
<header><h1>{html.escape(words['title'])}</h1><span>{html.escape(scene.name)}</span>
<nav><button id="previous">← {words['previous']}</button>
<button id="next">{words['next']} →</button> <span id="counter"></span></nav></header>
{''.join(slides)}
<script>
  // keys: → ↓ PageDown Space the next step, ← ↑ PageUp the one before, Home the first,
  // End the last, F full screen; each step's link (#step3) survives a reload
  const slides = Array.from(document.querySelectorAll(".slide"));
  let current = 0;
  function show(k) {{
    current = Math.max(0, Math.min(slides.length - 1, k));
    slides.forEach((s, i) => s.hidden = i !== current);
    document.getElementById("counter").textContent = (current + 1) + " / " + slides.length;
    document.body.dataset.step = current + 1;
    history.replaceState(null, "", "#step" + (current + 1));
  }}
  function fromLink() {{
    const found = /^#step(\\d+)$/.exec(location.hash);
    show(found ? Number(found[1]) - 1 : 0);
  }}
  document.getElementById("previous").onclick = () => show(current - 1);
  document.getElementById("next").onclick = () => show(current + 1);
  document.addEventListener("keydown", (e) => {{
    if (e.ctrlKey || e.metaKey || e.altKey) return;   // the browser's own (Ctrl+F, Alt+←)
    if (["ArrowRight", "ArrowDown", "PageDown", " "].includes(e.key)) show(current + 1);
    else if (["ArrowLeft", "ArrowUp", "PageUp"].includes(e.key)) show(current - 1);
    else if (e.key === "Home") show(0);
    else if (e.key === "End") show(slides.length - 1);
    else if (e.key === "f" || e.key === "F") {{
      if (document.fullscreenElement) document.exitFullscreen();
      else document.documentElement.requestFullscreen();
    }} else return;
    e.preventDefault();
  }});
  window.addEventListener("hashchange", fromLink);
  fromLink();
</script>
</body></html>
"""


def step(scene: Scene, folder, *, lang: str = "zh", size=None, shading=None, specular=None,
         viewer=None, shaders=None, encoding=None, exposure=None, say=print) -> list[Step]:
    """Write DIR/steps.html, DIR/contact_sheet.png and DIR/step_K.png (each render)."""
    require_language(lang)   # before any work
    folder = output_folder(folder)
    all_steps = steps(scene, shading=shading, specular=specular, viewer=viewer, size=size,
                      shaders=shaders, lang=lang, encoding=encoding, exposure=exposure)
    # everything encoded before anything is written: a failure leaves the folder as it was
    outputs = {f"step_{k}_{s.stage}.png": s.image.png()
               for k, s in enumerate(all_steps, start=1)}
    outputs["contact_sheet.png"] = contact_sheet_png(all_steps, lang)
    outputs["steps.html"] = page_html(all_steps, scene, lang).encode("utf-8")
    # an earlier run's slides that this run does not write (it had more steps) would sit beside
    # this run's as if they belonged to it; a file this run reads is never one of them
    slides = {f"step_{k}_{stage}.png" for k in range(1, len(lecture.STAGES) + 1)
              for stage in lecture.STAGES}
    stale = [folder / name for name in sorted(slides - outputs.keys())
             if ((folder / name).is_file() or (folder / name).is_symlink())
             and not is_one_of(folder / name, scene.files)]
    write_files(folder, outputs, inputs=scene.files)
    for path in stale:
        try:
            path.unlink(missing_ok=True)
        except OSError as exc:   # the new slides are written: say so, and go on
            say(f"note: could not remove the earlier slide {path}: {exc.strerror}")
    count = f"{len(all_steps)} step" + ("" if len(all_steps) == 1 else "s")
    say(f"wrote {folder / 'steps.html'} and {folder / 'contact_sheet.png'}: {count} "
        f"({', '.join(s.stage for s in all_steps)})")
    return all_steps
