"""`lighting-demo check`: the GPU's render against the oracle's, stage by stage.

The stages the scene calls for are added one at a time in lecture order (ambient → diffuse →
specular → radial → angular), and each accumulated set is rendered on the GPU and in the
oracle and compared. The first set that fails names the stage it added; the lights are then
checked one at a time, and the oracle's terms at the worst pixel are printed.
"""
from __future__ import annotations

import shlex
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import lecture, oracle
from ..compare import Comparison, compare_with_oracle, ratio_text, readback_layout
from ..features import Features, decide, idle_stages
from ..gl.renderer import Renderer
from ..images import output_file, png_bytes, write_atomically
from ..scene import Scene

# The terms printed at a failing pixel: the lecture's quantities but P, and of each light
# but L and its whole share I.
SURFACE_TERMS = tuple(name for name in lecture.SURFACE_QUANTITIES if name != "P")
LIGHT_TERMS = tuple(name for name in lecture.LIGHT_QUANTITIES if name not in ("L", "I"))


@dataclass
class CheckReport:
    comparisons: list[Comparison]
    findings: list[str] = field(default_factory=list)   # what accounts for a difference

    @property
    def passed(self) -> bool:
        return all(c.passed for c in self.comparisons)

    @property
    def first_failure(self) -> Comparison | None:
        return next((c for c in self.comparisons if not c.passed), None)


def stage_sets(features: Features) -> list[tuple[str, ...]]:
    """The accumulated stage sets: (ambient,), (ambient, diffuse), … up to all of them."""
    on = features.stages
    return [on[:k] for k in range(1, len(on) + 1)]


def check_scene(renderer: Renderer, scene: Scene, *, shading=None, specular=None, viewer=None,
                stages=None) -> CheckReport:
    """Compare every accumulated stage set; explain the first that fails. Only the render it
    explains keeps the oracle's terms (a check at 2048² holds one render's terms at a time)."""
    full = Features.from_scene(scene, stages, shading, specular, viewer)
    report = CheckReport([])
    explained = None   # (subset, features, index) of the failing set to explain
    geometry = oracle.Geometry()   # the oracle's, shared by every render below
    for subset in stage_sets(full) or [()]:
        features = Features.from_scene(scene, subset, shading, specular, viewer)
        comparison = compare_render(renderer, scene, features, "+".join(subset) or "(no stage)",
                                    geometry)
        report.comparisons.append(comparison)
        # a pixel outside the bound names a formula; a set that fails only for want of
        # pixels to compare (too small at this size) does not, and must not hide one
        if not comparison.passed and (explained is None or (
                comparison.outside.any()
                and not report.comparisons[explained[2]].outside.any())):
            if explained is not None:
                _forget_terms(report, explained[2])
            explained = (subset, features, len(report.comparisons) - 1)
        else:
            _forget_terms(report, -1)
    if explained is not None:
        subset, features, index = explained
        report.findings = _explain(renderer, scene, features, subset,
                                   report.comparisons[index], (shading, specular, viewer),
                                   geometry)
    return report


def _forget_terms(report: CheckReport, index: int) -> None:
    comparison = report.comparisons[index]
    report.comparisons[index] = replace(comparison,
                                        expected=comparison.expected.without_terms())


def compare_render(renderer: Renderer, scene: Scene, features: Features,
                   label: str = "", geometry: oracle.Geometry | None = None) -> Comparison:
    """One render on the GPU against the oracle's (which shares `geometry` with other
    renders of the scene's objects)."""
    gpu = renderer.render_features(scene, features)
    depth = renderer.read_depth()
    bits = renderer.ctx.info["GL_SUBPIXEL_BITS"]
    expected = oracle.render(scene, features, renderer.width, renderer.height, bits,
                             geometry=geometry)
    return compare_with_oracle(gpu, depth, expected, label)


def _explain(renderer, scene, features, subset, comparison, choices, geometry) -> list[str]:
    stage = subset[-1] if subset else None
    layout = readback_layout(comparison)
    if layout is not None:
        return [f"not a formula: the readback's layout: {layout} (undone, it agrees with "
                "the oracle everywhere)"]
    if stage is None or not comparison.outside.any():
        return [f"not a formula: {'; '.join(comparison.problems())}"]
    added = lecture.TABLE[stage]
    lines = [f"the difference appears when the stage `{stage}` is added "
             f"(term {added.oracle_term})"] + ([added.first_used] if added.first_used else [])
    worst, explained = comparison, None   # the light whose scene of its own is explained
    if added.per_light:
        for i, light in enumerate(scene.lights):
            alone = replace(scene, lights=(light,))
            single = Features.from_scene(alone, subset, *choices)
            if stage not in single.stages:
                continue   # this light gives the stage nothing to do
            c = compare_render(renderer, alone, single, f"light[{i}] alone", geometry)
            if c.outside.any():
                column, row = c.worst
                lines.append(f"light[{i}] ({light.type}) alone fails: term "
                             f"light[{i}] ({light.type}).{added.oracle_term}, "
                             f"{np.count_nonzero(c.outside)} pixels outside the bound, "
                             f"worst error/bound {ratio_text(c.ratio[row, column])}")
                if worst is comparison:
                    worst, explained = c, i
            elif not c.passed:   # too little of its light to compare: it names no formula
                lines.append(f"light[{i}] ({light.type}) alone cannot be checked: "
                             f"{'; '.join(c.problems())}")
    column, row = worst.worst
    lines.append(f"at pixel ({column}, {row}): GPU {_rgb(worst.gpu[row, column])}, oracle "
                 f"{_rgb(worst.expected.image[row, column])}, allowed "
                 f"[{_rgb(worst.expected.lo[row, column])}, {_rgb(worst.expected.hi[row, column])}]")
    terms = worst.expected.terms_at(column, row)
    if explained is not None:   # its own scene's light[0] is the scene's light[explained]
        terms = {name.replace("light[0] ", f"light[{explained}] ", 1): value
                 for name, value in terms.items()}
    shown = [f"{name} = {_value(terms[name])}" for name in terms
             if name in SURFACE_TERMS or name.rsplit(".", 1)[-1] in LIGHT_TERMS]
    lines.append("oracle terms there: " + ", ".join(shown))
    if Path(scene.source).is_file():
        lines.append("each formula there with its inputs: "
                     + _explain_command(scene, features, renderer, column, row))
    return lines


def _explain_command(scene: Scene, features: Features, renderer: Renderer, column: int,
                     row: int) -> str:
    """The `lighting-demo explain` of the pixel in the render that failed."""
    words = ["lighting-demo explain", *([] if scene.builtin else [shlex.quote(scene.source)]),
             f"--pixel {column} {row}", f"--stages {','.join(features.stages)}"]
    if (renderer.width, renderer.height) != (scene.render.width, scene.render.height):
        words.append(f"--size {renderer.width}x{renderer.height}")
    for choice in ("shading", "specular", "viewer"):
        if getattr(features, choice) not in (None, getattr(scene.render, choice)):   # None: unused
            words.append(f"--{choice} {getattr(features, choice)}")
    if renderer.shaders.folder is not None:
        words.append(f"--shaders {shlex.quote(renderer.shaders.folder)}")
    return " ".join(words)


def _rgb(v) -> str:
    return "(" + ", ".join(f"{x:.6g}" for x in np.atleast_1d(v)) + ")"


def _value(v) -> str:
    return _rgb(v) if np.ndim(v) else f"{float(v):.6g}"


def heat_map(comparison: Comparison) -> np.ndarray:
    """(H, W, 3) in [0, 1]: error/bound on a log scale from 10⁻⁴ (black) to 1 (yellow) with
    matplotlib's 'inferno'; beyond the bound cyan; excluded pixels mid-grey."""
    from matplotlib import colormaps

    ratio = comparison.ratio
    scale = np.clip((np.log10(np.maximum(ratio, 1e-12)) + 4.0) / 4.0, 0.0, 1.0)
    image = colormaps["inferno"](scale)[..., :3]
    image[ratio > 1.0] = (0.0, 1.0, 1.0)
    image[comparison.excluded] = (0.5, 0.5, 0.5)
    return image


def check(scene: Scene, *, size=None, shading=None, specular=None, viewer=None, stages=None,
          diff=None, backend=None, shaders=None, say=print) -> bool:
    width, height = size or (scene.render.width, scene.render.height)
    oracle.require_size(width, height)
    if diff is not None:
        diff = output_file(diff, "--diff", inputs=scene.files)
    with Renderer(width, height, backend=backend, shaders=shaders) as renderer:
        say(f"{scene.name}: {width}x{height} on {renderer.backend} ({renderer.gl.renderer})")
        if shaders is not None:
            say(f"shaders: {renderer.shaders.where}")
        for line in idle_stages(decide(scene, stages, shading, specular, viewer)[1], stages):
            say(f"not checked: {line}")
        report = check_scene(renderer, scene, shading=shading, specular=specular,
                             viewer=viewer, stages=stages)
    for comparison in report.comparisons:
        say(comparison.summary())
    for line in report.findings:
        say(f"  {line}")
    if diff is not None:
        shown = report.first_failure or report.comparisons[-1]
        write_atomically(diff, png_bytes(heat_map(shown), display=None))   # false colour
        say(f"wrote {diff} (error/bound of {shown.label})")
    say("within the bound" if report.passed else "NOT within the bound")
    return report.passed
