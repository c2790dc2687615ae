"""The transparency stage on the GPU: depth peeling from the back, exact for any scene.

    opaque pass     the opaque objects (k_t = 0) → image₀, and their depth
    peel pass k     the transparent objects, depth test GREATER on a cleared buffer, keeping
                    only fragments in front of `behind` (peel.glsl): the farthest layer left
    composite k     image_k = (1 − k_t) I_refl + k_t image_{k−1} where that layer has a
                    fragment (composite.frag); `behind` becomes the layer's depth
    ... until a peel pass draws no fragment (an occlusion query says so)
    present         the image and the nearest depth into the render target

Every layer behind a pixel is blended in depth order whatever order the objects are listed
in, including a closed mesh's back faces behind its front faces. Two transparent surfaces at
exactly the same depth: only the one drawn first is kept (the depth test's tie), documented
in docs/design.md. Textures are made once per renderer size and reused.
"""
from __future__ import annotations

from contextlib import contextmanager

import moderngl

from .programs import ShaderFiles, build

MAX_LAYERS = 64   # a bound on the passes; real scenes stop when a pass draws nothing


class DepthPeeling:
    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], shaders: ShaderFiles):
        self.ctx = ctx
        self.depth = ctx.depth_texture(size)
        self.depth.compare_func = ""            # sampled as a value, not compared
        self.images = [ctx.texture(size, 4, dtype="f4") for _ in range(2)]
        self.behind = [ctx.texture(size, 1, dtype="f4") for _ in range(2)]
        for texture in (self.depth, *self.images, *self.behind):
            texture.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.opaque = ctx.framebuffer([self.images[0]], self.depth)
        self.layer_colour = ctx.texture(size, 4, dtype="f4")
        self.layer = ctx.texture(size, 4, dtype="f4")
        self.peel = ctx.framebuffer([self.layer_colour, self.layer], ctx.depth_renderbuffer(size))
        self.composited = [ctx.framebuffer([self.images[i], self.behind[i]]) for i in range(2)]
        self.composite_program = build(ctx, "composite", {}, shaders)
        self.present_program = build(ctx, "present", {}, shaders)
        self._screens = {p: ctx.vertex_array(p, []) for p in (self.composite_program,
                                                              self.present_program)}
        self.query = ctx.query(samples=True)
        self.current = 0            # which of images/behind holds the image so far
        self.behind_now = self.depth
        self.layers = 0

    def begin_opaque(self, background) -> None:
        self.opaque.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "<"
        self.opaque.clear(*background, 1.0, depth=1.0)
        self.current, self.behind_now, self.layers = 0, self.depth, 0

    def begin_layer(self, program: moderngl.Program) -> bool:
        """Set up the next peel pass; False when the last pass drew nothing."""
        if self.layers and self.query.samples == 0 or self.layers >= MAX_LAYERS:
            self.ctx.depth_func = "<"
            return False
        self.peel.use()
        self.peel.clear(0.0, 0.0, 0.0, 0.0, depth=0.0)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = ">"                 # the farthest fragment not yet peeled
        self.behind_now.use(location=0)
        program["u_behind"] = 0
        return True

    @contextmanager
    def counting(self):
        with self.query:
            yield

    def composite(self) -> None:
        if self.query.samples == 0:
            self.layers += 1   # nothing drawn: the loop stops at the next begin_layer
            return
        program, target = self.composite_program, 1 - self.current
        self.composited[target].use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        for unit, (name, texture) in enumerate((("u_image", self.images[self.current]),
                                                ("u_behind", self.behind_now),
                                                ("u_layer_colour", self.layer_colour),
                                                ("u_layer", self.layer))):
            texture.use(location=unit)
            program[name] = unit
        self._screens[program].render(moderngl.TRIANGLES, vertices=3)
        self.current, self.behind_now = target, self.behind[target]
        self.layers += 1

    def present(self, target: moderngl.Framebuffer) -> None:
        program = self.present_program
        target.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "1"                 # always: gl_FragDepth is the nearest surface
        self.images[self.current].use(location=0)
        self.behind_now.use(location=1)
        program["u_image"], program["u_behind"] = 0, 1
        self._screens[program].render(moderngl.TRIANGLES, vertices=3)
        self.ctx.depth_func = "<"

    def release(self) -> None:
        """The GL objects it made, for a renderer of another size to make its own (but the
        occlusion query: moderngl's Query has no release; it goes with the context)."""
        framebuffers = (self.opaque, self.peel, *self.composited)
        attachments = {id(a): a for f in framebuffers
                       for a in (*f.color_attachments, f.depth_attachment) if a is not None}
        for thing in (*self._screens.values(), *self._screens, *framebuffers,
                      *attachments.values()):
            thing.release()
