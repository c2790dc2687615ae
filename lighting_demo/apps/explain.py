"""`lighting-demo explain --pixel X Y`: every quantity of the lecture at one pixel.

The oracle's terms at the pixel, in the order the lecture forms them (N, V, and per light L,
d, f_radatten, V_obj·V_light, f_angatten, N·L, diffuse, R or H, V·R or N·H, specular), the sum,
the transparency blend and the bent ray, and the GPU's value beside the oracle's.
"""
from __future__ import annotations

import numpy as np

from .. import lecture, oracle
from ..compare import compare_with_oracle
from ..errors import UserError
from ..features import Features
from ..gl.renderer import Renderer
from ..scene import Scene

SUM = f"sum I = {lecture.AMBIENT} + Σ_l f_radatten f_angatten [..]"   # [..]: as each light's above
WINDOW_MARGIN = 2   # pixels on each side: an edge within a pixel excludes a pixel from the check


def _show(value) -> str:
    value = np.asarray(value, dtype=np.float64)
    if value.ndim == 0:
        return f"{float(value):.7g}"
    return "(" + ", ".join(f"{float(v):.7g}" for v in value) + ")"


def explain_lines(scene: Scene, features: Features, expected, gpu: np.ndarray, comparison,
                  column: int, row: int, image_size: tuple[int, int] | None = None,
                  origin: tuple[int, int] = (0, 0)) -> list[str]:
    """The explanation of pixel (column, row) of the image as lines of text. `expected`,
    `gpu` and `comparison` may cover a window of it whose first pixel is `origin`, the
    image being `image_size` (width, height; default: the window's)."""
    width, height = image_size or (gpu.shape[1], gpu.shape[0])
    lines = [f"pixel ({column}, {row}) of {width}x{height}, {features.shading} "
             f"shading, stages: {', '.join(features.stages) or 'none'}"]
    column, row = column - origin[0], row - origin[1]   # within the window from here on
    pixel = row * gpu.shape[1] + column
    surfaces = [s for s in expected.surfaces
                if s.fragments.covered.reshape(-1)[pixel]]
    if not surfaces:
        lines.append(f"  nothing is hit: the background {_show(scene.render.background)}")
    for depth, surface in enumerate(surfaces):
        k = int(surface.fragments.object[row, column])
        obj = scene.objects[k]
        material = scene.materials[obj.material]
        where = "the front-most surface" if depth == 0 else f"layer {depth + 1} behind it"
        terms = surface_terms(surface, pixel)
        lines.append(f"{where}: object[{k}] ({obj.mesh}), material {obj.material}"
                     + (f", k_t = {_show(material.kt)}" if max(material.kt) > 0 else ""))
        for name, label in lecture.SURFACE_QUANTITIES.items():
            if name in terms:
                lines.append(f"  {label:<48} {_show(terms[name])}")
        for i, light in enumerate(scene.lights):
            prefix = f"light[{i}] ({light.type})."
            shown = [(name, label, terms[prefix + name])
                     for name, label in lecture.LIGHT_QUANTITIES.items() if prefix + name in terms]
            if shown:
                lines.append(f"  light[{i}] ({light.type})")
                lines += [f"    {label:<46} {_show(value)}"
                          + (_against_the_cone(light, value) if name == "VobjoVlight" else "")
                          for name, label, value in shown]
        lit = terms.get("I_refl", surface_value(surface, pixel))
        lines.append(f"  {SUM:<48} {_show(lit)}")
        if "T" in terms:
            lines.append(f"  {lecture.REFRACTION_T:<48} "
                         f"{_show(terms['T'])}  (η_r = {material.eta:g})")
            lines.append(f"  {'I_trans, the environment along T':<48} {_show(terms['I_trans'])}")
            lines.append(f"  {lecture.BLEND:<48} {_show(surface_value(surface, pixel))}")
    if features.transparency and not features.refraction and len(surfaces) > 1:
        lines.append(f"  {'composited back to front, ' + lecture.BLEND:<48} "
                     f"{_show(expected.image[row, column])}")
    error = np.abs(gpu[row, column] - expected.image[row, column])
    verdict = ("excluded from the comparison (a silhouette, a depth step or an edge is within "
               "a pixel)" if comparison.excluded[row, column] else
               "outside the bound" if comparison.outside[row, column] else "within the bound")
    lines.append(f"GPU {_show(gpu[row, column])}   oracle {_show(expected.image[row, column])}")
    lines.append(f"|GPU − oracle| {_show(error)}   bound {_show(comparison.bound[row, column])}: "
                 f"{verdict}")
    return lines


def _against_the_cone(light, cosine) -> str:
    """V_obj·V_light beside cos θ_l, the lecture's test of the cone: f_angatten is 0 outside."""
    edge = float(np.cos(np.radians(light.cutoff)))
    inside = float(cosine) >= edge
    return (f"  {'≥' if inside else '<'} cos θ_l = {edge:.7g}: "
            f"{'inside the cone' if inside else 'outside the cone, so f_angatten = 0'}")


def surface_terms(surface, pixel: int) -> dict:
    k = int(np.searchsorted(surface.index, pixel))
    return {name: surface.to_pixels(values)[k] for name, values in surface.evaluation.terms.items()}


def surface_value(surface, pixel: int) -> np.ndarray:
    return surface.value[int(np.searchsorted(surface.index, pixel))]


def explain(scene: Scene, column: int, row: int, *, size=None, shading=None, specular=None,
            viewer=None, stages=None, backend=None, shaders=None, say=print) -> None:
    width, height = size or (scene.render.width, scene.render.height)
    if not (0 <= column < width and 0 <= row < height):
        raise UserError(f"--pixel {column} {row}: the column must be in [0, {width - 1}] and the "
                        f"row in [0, {height - 1}] (row 0 is the top)")
    features = Features.from_scene(scene, stages, shading, specular, viewer)
    with Renderer(width, height, backend=backend, shaders=shaders) as renderer:
        lines = explain_pixel(renderer, scene, features, column, row)
    for line in lines:
        say(line)


def explain_pixel(renderer: Renderer, scene: Scene, features: Features, column: int,
                  row: int) -> list[str]:
    """The explanation of pixel (column, row) of renderer's render of the scene (the widget
    explains a click with its own renderer)."""
    width, height = renderer.width, renderer.height
    gpu = renderer.render_features(scene, features)
    depth = renderer.read_depth()
    bits = renderer.ctx.info["GL_SUBPIXEL_BITS"]
    # the oracle for the pixel and its neighbours only, which say whether it is on an edge:
    # every value there is the whole image's (render's window), at any size in a moment
    left, top = max(0, column - WINDOW_MARGIN), max(0, row - WINDOW_MARGIN)
    right, bottom = min(width, column + WINDOW_MARGIN + 1), min(height, row + WINDOW_MARGIN + 1)
    window = (left, top, right - left, bottom - top)
    expected = oracle.render(scene, features, width, height, bits, window=window)
    gpu, depth = gpu[top:bottom, left:right], depth[top:bottom, left:right]
    comparison = compare_with_oracle(gpu, depth, expected)
    return explain_lines(scene, features, expected, gpu, comparison, column, row,
                         (width, height), (left, top))
