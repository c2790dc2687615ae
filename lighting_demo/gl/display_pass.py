"""The display transform on the GPU, for the live window: the render is drawn into a float
texture of its own, then shown through shaders/display.frag (display.py's twin) in the
target. Offscreen renders never use it: their readback stays linear."""
from __future__ import annotations

import moderngl

from ..display import Display
from .programs import ShaderFiles, build


class DisplayPass:
    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], shaders: ShaderFiles):
        self.ctx = ctx
        self.image = ctx.texture(size, 4, dtype="f4")
        self.image.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self._depth = ctx.depth_renderbuffer(size)
        self.framebuffer = ctx.framebuffer([self.image], self._depth)
        self.program = build(ctx, "display", {}, shaders)
        self._screen = ctx.vertex_array(self.program, [])

    def show(self, target: moderngl.Framebuffer, display: Display) -> None:
        """The image drawn into `framebuffer`, through `display`, into `target`."""
        target.use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.image.use(location=0)
        self.program["u_image"] = 0
        self.program["u_exposure_scale"] = 2.0 ** display.exposure
        self.program["u_srgb"] = display.encoding == "srgb"
        self._screen.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.enable(moderngl.DEPTH_TEST)

    def release(self) -> None:
        for thing in (self._screen, self.program, self.framebuffer, self.image, self._depth):
            thing.release()
