"""`lighting-demo view`: the scene in a live window (pyglet), each stage on a key.

    1 … 7           toggle ambient, diffuse, specular, radial, angular, transparency, refraction
    F  G  P         flat, Gouraud, Phong shading
    B               Phong (V·R) ↔ Blinn (N·H) specular
    I               local ↔ infinite viewer (V = (0, 0, 1))
    Tab             select the next light;  arrows, PageUp/PageDown: move it in x, z and y
    +  −            n_s of every material × 1.5, ÷ 1.5
    mouse drag      orbit the camera about its target;  scroll: nearer, farther
    Esc             close

The title shows the stages on, the lecture's sum for them, the light that Tab selected (and
where the arrows have moved it) and the frame time. The window's
own OpenGL context renders through the same Renderer (and program cache: only the variants
used are compiled, each once) as the offscreen renders.
"""
from __future__ import annotations

import os
import time
from dataclasses import replace

import numpy as np

from .. import lecture
from ..errors import UserError
from ..features import Features
from ..gl.context import GLContext
from ..gl.renderer import Renderer
from ..interrupts import deferred
from ..scene import SHADINGS, Scene


def sum_formula(features: Features) -> str:
    """The lecture's sum as the stages on make it, of their pieces (lecture.TABLE's in_sum)."""
    piece = {name: row.in_sum for name, row in lecture.TABLE.items()}
    bracket = [piece["diffuse"]] if features.diffuse else []
    if features.specular:
        bracket.append(lecture.specular_term(lecture.SPECULAR_SHAPES[features.specular][0]))
    parts = [piece["ambient"]] if features.ambient else []
    if bracket:
        factors = [piece[s] for s in ("radial", "angular") if s in features.stages]
        parts.append("Σ_l " + " ".join(factors + [f"[{' + '.join(bracket)}]"]))
    text = "I = " + (" + ".join(parts) or "0")
    if features.transparency:
        text += ";  " + lecture.TABLE["transparency"].formula
    return text


def light_label(scene: Scene, selected: int) -> str:
    """Which light the arrow keys move, and where it is (a directional light has no place)."""
    if not scene.lights:
        return "no light"
    light = scene.lights[selected]
    where = "cannot move" if light.position is None else \
        "at (" + ", ".join(f"{c:.2f}" for c in light.position) + ")"
    return f"light {selected + 1}/{len(scene.lights)}: {light.type} {where}"


class Viewer:
    """A pyglet window showing `scene`; keys and the mouse change what is drawn."""

    def __init__(self, scene: Scene, width: int = 1280, height: int = 720, *, shading=None,
                 specular=None, viewer=None, stages=None, visible: bool = True):
        with deferred():   # pyglet's imports catch everything, Ctrl-C too
            import moderngl
            import pyglet

        config = pyglet.gl.Config(major_version=3, minor_version=3, forward_compatible=True,
                                  double_buffer=True, depth_size=24)
        self.window = pyglet.window.Window(width, height, caption="lighting-demo view",
                                           config=config, visible=visible)
        with deferred():   # moderngl calls Python from C here (see interrupts.py)
            ctx = moderngl.create_context(require=330)
        self.renderer = Renderer(width, height, context=GLContext(ctx, "window"))
        self.scene = scene
        settings = scene.render
        self.shading = shading or settings.shading
        self.specular = specular or settings.specular
        self.viewer = viewer or settings.viewer
        called_for = Features.from_scene(scene).stages
        self.stages = set(stages if stages is not None else called_for)
        self.selected = 0
        self.frame_time = 0.0
        self.window.push_handlers(on_draw=self.draw, on_key_press=self.key,
                                  on_mouse_drag=self.drag, on_mouse_scroll=self.scroll)

    # -- what is drawn ----------------------------------------------------------------------

    @property
    def features(self) -> Features:
        return Features.from_scene(self.scene, tuple(self.stages), self.shading, self.specular,
                                   self.viewer)

    def draw(self) -> None:
        start = time.perf_counter()
        features = self.features
        self.renderer.draw(self.scene, features, self.renderer.ctx.screen)
        self.renderer.finish()
        self.frame_time = time.perf_counter() - start
        self.window.set_caption(f"{'+'.join(features.stages) or 'no stage'} | "
                                f"{sum_formula(features)} | {self.shading}, {self.specular}, "
                                f"viewer {self.viewer} | {light_label(self.scene, self.selected)} "
                                f"| {self.frame_time * 1e3:.1f} ms")

    def pixels(self) -> np.ndarray:
        """The window's (back buffer's) 8-bit pixels, (H, W, 3), row 0 at the top."""
        import pyglet
        # pyglet reads the default framebuffer (moderngl's screen.read names an attachment,
        # which the default framebuffer does not have)
        image = pyglet.image.get_buffer_manager().get_color_buffer().get_image_data()
        data = np.frombuffer(image.get_data("RGB", self.window.width * 3), dtype=np.uint8)
        return data.reshape(self.window.height, self.window.width, 3)[::-1]

    # -- input ------------------------------------------------------------------------------

    def key(self, symbol, modifiers) -> None:
        from pyglet.window import key
        digits = [key._1, key._2, key._3, key._4, key._5, key._6, key._7]
        if symbol in digits:
            self.stages ^= {lecture.STAGES[digits.index(symbol)]}
        elif symbol in (key.F, key.G, key.P):
            self.shading = SHADINGS[(key.F, key.G, key.P).index(symbol)]
        elif symbol == key.B:
            self.specular = "blinn" if self.specular == "phong" else "phong"
        elif symbol == key.I:
            self.viewer = "infinite" if self.viewer == "local" else "local"
        elif symbol == key.TAB and self.scene.lights:
            self.selected = (self.selected + 1) % len(self.scene.lights)
        elif symbol in (key.LEFT, key.RIGHT, key.UP, key.DOWN, key.PAGEUP, key.PAGEDOWN):
            step = {key.LEFT: (-0.25, 0, 0), key.RIGHT: (0.25, 0, 0), key.UP: (0, 0, -0.25),
                    key.DOWN: (0, 0, 0.25), key.PAGEUP: (0, 0.25, 0), key.PAGEDOWN: (0, -0.25, 0)}
            self._move_light(np.array(step[symbol], dtype=np.float64))
        elif symbol in (key.PLUS, key.EQUAL, key.MINUS, key.NUM_ADD, key.NUM_SUBTRACT):
            factor = 1.5 if symbol in (key.PLUS, key.EQUAL, key.NUM_ADD) else 1 / 1.5
            self.scene = replace(self.scene, materials={
                name: replace(m, ns=m.ns * factor) for name, m in self.scene.materials.items()})

    def _move_light(self, step: np.ndarray) -> None:
        lights = list(self.scene.lights)
        if not lights or lights[self.selected].position is None:
            return   # a directional light has no position
        light = lights[self.selected]
        lights[self.selected] = replace(light, position=tuple(np.add(light.position, step)))
        self.scene = replace(self.scene, lights=tuple(lights))

    def drag(self, x, y, dx, dy, buttons, modifiers) -> None:
        """Orbit: turn the eye about the target, 0.5° per pixel of mouse movement."""
        camera = self.scene.camera
        target, eye = np.asarray(camera.target), np.asarray(camera.eye)
        offset = eye - target
        radius = np.linalg.norm(offset)
        azimuth = np.arctan2(offset[0], offset[2]) - np.radians(0.5 * dx)
        elevation = np.clip(np.arcsin(offset[1] / radius) - np.radians(0.5 * dy), -1.5, 1.5)
        eye = target + radius * np.array([np.cos(elevation) * np.sin(azimuth), np.sin(elevation),
                                          np.cos(elevation) * np.cos(azimuth)])
        self.scene = replace(self.scene, camera=replace(camera, eye=tuple(eye)))

    def scroll(self, x, y, scroll_x, scroll_y) -> None:
        camera = self.scene.camera
        target = np.asarray(camera.target)
        eye = target + (np.asarray(camera.eye) - target) * 0.9 ** scroll_y
        self.scene = replace(self.scene, camera=replace(camera, eye=tuple(eye)))

    def close(self) -> None:
        self.renderer.release()
        self.window.close()


def view(scene: Scene, *, size=None, shading=None, specular=None, viewer=None,
         stages=None) -> None:
    import pyglet
    width, height = size or (1280, 720)
    try:
        window = Viewer(scene, width, height, shading=shading, specular=specular,
                        viewer=viewer, stages=stages)
    except Exception as exc:   # no display, or no OpenGL 3.3 window on it
        what = f"{type(exc).__name__}: {exc}".lower()   # NoSuchDisplayException, ...Config...
        if "display" not in what and "config" not in what:
            raise
        if type(exc).__name__ == "NoSuchDisplayException":   # pyglet names it "None"
            name = os.environ.get("DISPLAY")
            reason = f"cannot connect to DISPLAY={name}" if name else "DISPLAY is not set"
        else:
            reason = f"{type(exc).__name__}: {exc}"
        raise UserError(f"view needs a display with OpenGL 3.3 ({reason}); run it on a "
                        "desktop, or under Xvfb (Debian xvfb: xvfb-run lighting-demo view)") \
            from None
    try:
        pyglet.clock.schedule_interval(lambda dt: None, 1 / 60)   # redraw continuously
        pyglet.app.run()
    finally:
        window.renderer.release()
