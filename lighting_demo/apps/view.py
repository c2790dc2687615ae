"""`lighting-demo view`: the scene in a live window (pyglet), each stage on a key.

The keys and the mouse do what controls.py says (the notebook's Widget shares it); Esc closes.

The title shows the stages on, the lecture's sum for them, the light that Tab selected (and
where the arrows have moved it) and the frame time. The window's
own OpenGL context renders through the same Renderer (and program cache: only the variants
used are compiled, each once) as the offscreen renders.
"""
from __future__ import annotations

import os
import time

import numpy as np

from ..controls import Controls
from ..errors import UserError
from ..gl.context import GLContext
from ..gl.renderer import Renderer
from ..interrupts import deferred
from ..scene import Scene

# pyglet's names of the keys (pyglet.window.key.symbol_string) → the browser's, which
# controls.py takes
KEY_NAMES = {**{f"_{n}": str(n) for n in range(1, 8)}, "F": "f", "G": "g", "P": "p", "B": "b",
             "I": "i", "TAB": "Tab", "LEFT": "ArrowLeft", "RIGHT": "ArrowRight",
             "UP": "ArrowUp", "DOWN": "ArrowDown", "PAGEUP": "PageUp", "PAGEDOWN": "PageDown",
             "PLUS": "+", "EQUAL": "=", "NUM_ADD": "+", "MINUS": "-", "NUM_SUBTRACT": "-"}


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
        self.controls = Controls.of(scene, shading=shading, specular=specular, viewer=viewer,
                                    stages=stages)
        self.frame_time = 0.0
        self.window.push_handlers(on_draw=self.draw, on_key_press=self.key,
                                  on_mouse_drag=self.drag, on_mouse_scroll=self.scroll)

    @property
    def scene(self) -> Scene:
        """The scene as the keys and the mouse have changed it."""
        return self.controls.scene

    def draw(self) -> None:
        start = time.perf_counter()
        controls = self.controls
        features = controls.features
        self.renderer.draw(controls.scene, features, self.renderer.ctx.screen)
        self.renderer.finish()
        self.frame_time = time.perf_counter() - start
        self.window.set_caption(f"{'+'.join(features.stages) or 'no stage'} | "
                                f"{controls.formula} | {controls.shading}, {controls.specular}, "
                                f"viewer {controls.viewer} | {controls.light_label} "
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
        name = KEY_NAMES.get(key.symbol_string(symbol))
        if name is not None:
            self.controls.key(name)

    def drag(self, x, y, dx, dy, buttons, modifiers) -> None:
        self.controls.orbit(dx, dy)   # pyglet's dy is up, as the controls take it

    def scroll(self, x, y, scroll_x, scroll_y) -> None:
        self.controls.zoom(scroll_y)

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
