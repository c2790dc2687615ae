"""`lighting-demo compare [SCENE] -o OUT.png`: the lecture's model beside pyrender's PBR.

The same scene (pyrender_bridge.to_pyrender: what is lost in the mapping is listed there)
rendered by lighting_demo and by pyrender's OffscreenRenderer, side by side with labels and
the median frame time of each, so students see what the local illumination model does and
does not do compared with physically based shading.
"""
from __future__ import annotations

import numpy as np

from ..features import Features
from ..gl.renderer import Renderer
from ..images import output_file, write_atomically
from ..scene import Scene
from .timing import side_by_side

FRAMES = 10
DPI = 100
MIN_PANEL_INCHES = 3.2   # a title's longest line at 9 pt, with a margin
MAX_ENLARGED_INCHES = 8.0   # but a tall, thin render is not enlarged past this height


def side_by_side_figure(pyplot, panels: list[tuple[np.ndarray, str]]):
    """Images side by side, each with its title above. A small render is enlarged pixel for
    pixel to MIN_PANEL_INCHES wide, so that the titles fit and do not run into each other."""
    height, width = panels[0][0].shape[:2]
    scale = max(1.0, min(MIN_PANEL_INCHES * DPI / width, MAX_ENLARGED_INCHES * DPI / height))
    lines = max(title.count("\n") + 1 for _, title in panels)   # 0.2 inches each at 9 pt
    figure, axes = pyplot.subplots(1, len(panels), squeeze=False, figsize=(
        len(panels) * width * scale / DPI + 0.6, height * scale / DPI + 0.5 + 0.2 * lines))
    for axis, (image, title) in zip(axes[0], panels):
        axis.imshow(image, interpolation="nearest")
        axis.set_title(title, fontsize=9)
        axis.set_axis_off()
    figure.tight_layout()
    return figure


def compare_with_pyrender(scene: Scene, output, *, size=None,
                          say=print) -> tuple[np.ndarray, np.ndarray]:
    from tqdm import tqdm

    from ..pyrender_bridge import import_pyrender, to_pyrender
    output = output_file(output, inputs=scene.files)
    pyrender = import_pyrender()   # before anything else imports OpenGL: it picks EGL
    width, height = size or (scene.render.width, scene.render.height)
    features = Features.from_scene(scene)
    theirs_scene = to_pyrender(scene)
    offscreen = pyrender.OffscreenRenderer(width, height)
    try:
        with Renderer(width, height) as renderer:
            ours = renderer.render_features(scene, features)
            theirs = offscreen.render(theirs_scene)[0].astype(np.float64) / 255.0
            # a bar on a terminal: at the largest sizes each round takes seconds
            ms = side_by_side({"ours": lambda: (renderer.render_features(scene, features),
                                                renderer.finish()),
                               "theirs": lambda: offscreen.render(theirs_scene)}, FRAMES,
                              lambda n: tqdm(range(n), desc="compare: timing", unit="round",
                                             disable=None))
    finally:
        offscreen.delete()
    ours_ms, theirs_ms = ms["ours"], ms["theirs"]
    left_out = pyrender_leaves_out(scene, pyrender.constants.MAX_N_LIGHTS)
    for _, sentence in left_out:
        say(f"note: {sentence}")
    from .plotting import png_bytes_of, pyplot
    figure = side_by_side_figure(pyplot(), [
        (np.clip(ours, 0, 1), f"lighting_demo: the lecture's model ({features.shading})\n"
                              f"{ours_ms:.1f} ms a frame"),
        # pyrender draws into a 4× multisampled buffer, always (its renderer fixes it)
        (theirs, f"pyrender: PBR (metallic-roughness), 4× MSAA\n{theirs_ms:.1f} ms a frame"
                 + "".join(f"\n{words}" for words, _ in left_out))])
    write_atomically(output, png_bytes_of(figure, dpi=DPI))
    say(f"wrote {output}: lighting_demo {ours_ms:.1f} ms, pyrender {theirs_ms:.1f} ms a frame")
    return ours, theirs


def pyrender_leaves_out(scene: Scene, most: int) -> list[tuple[str, str]]:
    """What of the scene pyrender's picture cannot show (pyrender_bridge.to_pyrender maps the
    rest): (a few words for the picture, the sentence for the notes). Lights past its `most`
    (MAX_N_LIGHTS) of a type, the ones nearest each mesh drawn; transparency; a radial
    attenuation other than its 1/d²; a spot's exponent; the stage switches."""
    counts = {kind: sum(light.type == kind for light in scene.lights)
              for kind in ("point", "directional", "spot")}
    left_out = [(f"{count - most} of {count} {kind} lights missing",
                 f"pyrender draws at most {most} {kind} lights: {count - most} of the {count} "
                 f"{'is' if count - most == 1 else 'are'} missing from its picture")
                for kind, count in counts.items() if count > most]
    glass = [f"object[{i}]" for i, obj in enumerate(scene.objects)
             if max(scene.materials[obj.material].kt) > 0]
    if glass:
        left_out.append(("no transparency, no refraction",
                         f"pyrender draws {', '.join(glass)} opaque: no transparency (k_t), "
                         f"no refraction"))
    for i, light in enumerate(scene.lights):
        if light.type != "directional" and tuple(light.attenuation) != (0.0, 0.0, 1.0):
            left_out.append((f"light[{i}]: f_radatten = 1/d²",
                             f"light[{i}]: pyrender's f_radatten is always 1/d², not "
                             f"1/(a0 + a1 d + a2 d²) with a = {list(light.attenuation)}"))
        if light.type == "spot" and light.exponent != 0:
            left_out.append((f"light[{i}]: its own cone fall-off",
                             f"light[{i}]: pyrender's spot fades from its axis to the cone's "
                             f"edge its own way, not as (V_obj·V_light)^a_l with a_l = "
                             f"{light.exponent:g}"))
    if scene.render.stages is not None:
        left_out.append(("every stage on", "pyrender lights every term: render.stages has no "
                                           "effect on its picture"))
    return left_out
