"""`lighting-demo view`: the scene in a live window (pyglet), each stage on a key.

The keys and the mouse do what controls.py says (the notebook's Widget shares it). The
window's own keys:

    H               the overlay (its text and the light markers) off ↔ on
    S               save what is shown as view-K.png (K the first free number), as `render`
                    would write it, without the overlay
    F11             full screen ↔ the window
    Esc             close

The overlay, for a projector, where a title bar does not show: the stages on, the lecture's
sum for them, the shading, the light that Tab selected and its parameters, n_s, the display
and the frame time, and a marker where each light is (a spotlight's with its cone). The title
says the same in short. The window's own OpenGL context renders through the same Renderer
(and program cache: only the variants used are compiled, each once) as the offscreen
renders.
"""
from __future__ import annotations

import os
import time
from pathlib import Path

import numpy as np

from ..controls import Controls, sum_formula
from ..errors import UserError
from ..features import Features
from ..gl.context import GLContext
from ..gl.overlay import Overlay
from ..gl.renderer import Renderer
from ..images import png_bytes, write_atomically
from ..interrupts import deferred
from ..scene import Scene

# pyglet's names of the keys (pyglet.window.key.symbol_string) → the browser's, which
# controls.py takes
KEY_NAMES = {**{f"_{n}": str(n) for n in range(1, 8)}, "F": "f", "G": "g", "P": "p", "B": "b",
             "I": "i", "TAB": "Tab", "LEFT": "ArrowLeft", "RIGHT": "ArrowRight",
             "UP": "ArrowUp", "DOWN": "ArrowDown", "PAGEUP": "PageUp", "PAGEDOWN": "PageDown",
             "PLUS": "+", "EQUAL": "=", "NUM_ADD": "+", "MINUS": "-", "NUM_SUBTRACT": "-",
             "D": "d", "BRACKETLEFT": "[", "BRACKETRIGHT": "]", "R": "r"}


class Viewer:
    """A pyglet window showing `scene`; keys and the mouse change what is drawn."""

    def __init__(self, scene: Scene, width: int = 1280, height: int = 720, *, shading=None,
                 specular=None, viewer=None, stages=None, encoding=None, exposure=None,
                 visible: bool = True, say=print):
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
        self.overlay = Overlay(ctx, self.renderer.shaders)
        self.controls = Controls.of(scene, shading=shading, specular=specular, viewer=viewer,
                                    stages=stages, encoding=encoding, exposure=exposure)
        self.frame_time = 0.0
        self._shown_time = (0.0, -1.0)   # the overlay's frame time, and when it was taken
        self.overlay_shown = True
        self.say = say
        self.window.push_handlers(on_draw=self.draw, on_key_press=self.key,
                                  on_mouse_drag=self.drag, on_mouse_scroll=self.scroll,
                                  on_resize=self.resize)

    @property
    def scene(self) -> Scene:
        """The scene as the keys and the mouse have changed it."""
        return self.controls.scene

    def draw(self) -> None:
        start = time.perf_counter()
        controls = self.controls
        features = controls.features   # once a frame, for the render and both texts
        formula = sum_formula(features)
        screen = self.renderer.ctx.screen
        self.renderer.draw(controls.scene, features, screen, controls.display)
        if self.overlay_shown:
            self.overlay.draw_markers(screen, controls.scene, controls.selected)
            self.overlay.draw_text(screen, self.overlay_lines(features, formula), size=max(
                12, round(self.window.height / 45)))   # 16 px at 720, 24 at 1080
        self.renderer.finish()
        self.frame_time = time.perf_counter() - start
        self.window.set_caption(f"{'+'.join(features.stages) or 'no stage'} | "
                                f"{formula} | {controls.shading}, {controls.specular}, "
                                f"viewer {controls.viewer} | {controls.light_label} "
                                f"| {self.frame_time * 1e3:.1f} ms")

    def overlay_lines(self, features: Features, formula: str) -> list[str]:
        controls = self.controls
        materials = {o.material: controls.scene.materials[o.material]
                     for o in controls.scene.objects}
        lines = [f"stages: {' + '.join(features.stages) or 'none'}", formula,
                 f"{controls.shading} shading, {controls.specular} specular, "
                 f"viewer {controls.viewer}; {controls.display.label()}",
                 controls.light_label + light_parameters(controls),
                 "n_s: " + ", ".join(f"{name} {m.ns:g}" for name, m in materials.items()),
                 f"frame {self._frame_time_shown() * 1e3:.0f} ms",
                 "1-7 stages  F G P shading  B Blinn  I viewer  Tab light  arrows move it  "
                 "+ - n_s  D display  [ ] exposure  R camera  S save  H overlay  F11 full screen"]
        return lines

    def _frame_time_shown(self) -> float:
        """The frame time, taken twice a second: the overlay's text (drawn again only when
        it changes) would otherwise change every frame."""
        now = time.perf_counter()
        if now - self._shown_time[1] >= 0.5:
            self._shown_time = (self.frame_time, now)
        return self._shown_time[0]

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
        if symbol == key.H:
            self.overlay_shown = not self.overlay_shown
        elif symbol == key.S:
            try:
                self.save()
            except UserError as exc:   # a folder it cannot write in: said, and the view goes on
                self.say(f"note: {exc}")
        elif symbol == key.F11:
            self.window.set_fullscreen(not self.window.fullscreen)
        elif (name := KEY_NAMES.get(key.symbol_string(symbol))) is not None:
            self.controls.key(name)

    def save(self, folder: Path = Path(".")) -> Path:
        """What is shown, without the overlay, as `render` writes it: view-K.png."""
        controls = self.controls
        image = self.renderer.render_features(controls.scene, controls.features)
        path = next(folder / f"view-{k}.png" for k in range(1, 10**6)
                    if not (folder / f"view-{k}.png").exists())
        write_atomically(path, png_bytes(image, controls.display))
        self.say(f"wrote {path} ({self.renderer.width}x{self.renderer.height}, "
                 f"{controls.shading} shading, {controls.display.label()})")
        return path

    def resize(self, width: int, height: int) -> bool:
        """Full screen, or back: render at the window's new size (its pixels, not points).
        Handled here alone: pyglet's own handler would set up its projection for its own
        drawing, in GL state that moderngl has changed."""
        width, height = self.window.get_framebuffer_size()
        if (width, height) != (self.renderer.width, self.renderer.height) and width and height:
            self.renderer.resize(width, height)
            self.renderer.ctx.screen.viewport = (0, 0, width, height)   # moderngl keeps the first
        return True   # pyglet.event.EVENT_HANDLED

    def drag(self, x, y, dx, dy, buttons, modifiers) -> None:
        self.controls.orbit(dx, dy)   # pyglet's dy is up, as the controls take it

    def scroll(self, x, y, scroll_x, scroll_y) -> None:
        self.controls.zoom(scroll_y)

    def close(self) -> None:
        self.overlay.release()
        self.renderer.release()
        self.window.close()


def light_parameters(controls: Controls) -> str:
    """The selected light's parameters, in the lecture's symbols."""
    if not controls.scene.lights:
        return ""
    light = controls.scene.lights[controls.selected]
    numbers = lambda v: "[" + ", ".join(f"{c:g}" for c in v) + "]"
    text = f", I_l = {numbers(light.intensity)}"
    if light.type != "directional":
        text += f", a = {numbers(light.attenuation)}"
    if light.type == "spot":
        text += f", θ_l = {light.cutoff:g}°, a_l = {light.exponent:g}"
    return text


def view(scene: Scene, *, size=None, shading=None, specular=None, viewer=None,
         stages=None, encoding=None, exposure=None, say=print) -> None:
    import pyglet
    width, height = size or (1280, 720)
    try:
        window = Viewer(scene, width, height, shading=shading, specular=specular,
                        viewer=viewer, stages=stages, encoding=encoding, exposure=exposure,
                        say=say)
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
