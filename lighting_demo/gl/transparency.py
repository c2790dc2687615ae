"""The transparency stage on the GPU: depth peeling from the back, exact for any scene.

    opaque pass     the opaque objects (k_t = 0) → image₀, and their depth (and, first,
                    into the render target itself: its picture outside the rectangle below)
    peel pass k     the transparent objects, depth test GREATER on a cleared buffer, keeping
                    only fragments in front of `behind` (peel.glsl): the farthest layer left
    composite k     image_k = (1 − k_t) I_refl + k_t image_{k−1} where that layer has a
                    fragment (composite.frag); `behind` becomes the layer's depth
    ... until a peel pass draws no fragment (an occlusion query says so), or as many
                    layers are peeled as the objects can have (layer_bound)
    present         the image and the nearest depth into the render target

Where every transparent object is convex and no two can meet on the screen (their
rectangles apart), a pixel sees at most one object's back face and then its front face: the
first layer is the back faces (front ones culled), kept by the depth test against the
opaque depth, into which they write their own; the second the front faces, kept by the test
against that. So a front face is kept where it lies in front of the back face, as peeling
keeps it, and where rounding puts it behind (a silhouette, a sliver of a sphere far away)
it is dropped as peeling drops it. Each is laid over the image as it is drawn, by the blend
(peel.glsl's layer_colour): no composite pass, and no pass has a `discard` (which makes
llvmpipe test depth after shading, not before). The blend takes transmit() to be affine,
transmit(k_t, a, b) = transmit(k_t, a, 0) + b·transmit(k_t, 0, 1), as the lecture's is: so
only the package's own shaders take this path, never a folder of --shaders (a student's
transmit, right or wrong, is composited as it is written).

Every pass but the first is scissored to the window rectangle that holds every transparent
fragment (covering_rectangle): outside it the picture is the opaque objects alone, drawn
straight into the target, so that no pass covers the whole window in float.

Every layer behind a pixel is blended in depth order whatever order the objects are listed
in, including a closed mesh's back faces behind its front faces. Two transparent surfaces at
exactly the same depth: only the one drawn first is kept (the depth test's tie), documented
in docs/design.md. Textures are made once per renderer size and reused.
"""
from __future__ import annotations

from contextlib import contextmanager

import moderngl
import numpy as np

from ..models import object_mesh
from .programs import ShaderFiles, build
from .transforms import model_matrix, perspective

MAX_LAYERS = 64   # a bound on the passes; real scenes stop when a pass draws nothing
GL_SRC1_COLOR = 0x88F9   # dual-source blending (core in OpenGL 3.3), which moderngl does not name
EPS32 = float(np.finfo(np.float32).eps)


class DepthPeeling:
    def __init__(self, ctx: moderngl.Context, size: tuple[int, int], shaders: ShaderFiles):
        self.ctx = ctx
        self.own_shaders = shaders.folder is None   # the lecture's transmit, affine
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
        self.by_facing = False   # this frame's layers are the faces (see the module's text)
        self.composited = [ctx.framebuffer([self.images[i], self.behind[i]]) for i in range(2)]
        self.composite_program = build(ctx, "composite", {}, shaders)
        self.present_program = build(ctx, "present", {}, shaders)
        self._screens = {p: ctx.vertex_array(p, []) for p in (self.composite_program,
                                                              self.present_program)}
        self.query = ctx.query(samples=True)
        self.current = 0            # which of images/behind holds the image so far
        self.behind_now = self.depth
        self.layers = 0
        self.most_layers = MAX_LAYERS
        self.rectangle = (0, 0, *size)   # (x, y, width, height) of the peel and composite passes

    def opaque_passes(self, scene, transparent, view: np.ndarray, target):
        """Start a frame of `scene`, whose `transparent` objects are peeled after its opaque
        ones are drawn: a generator that sets up each pass of the opaque objects in turn,
        into `target` where the transparent ones leave some of it, then into image₀."""
        # each object's rectangle, projected once a frame: their union scissors the passes,
        # and whether they are apart decides the layers by facing
        boxes = [covering_rectangle(scene, [obj], view, self.depth.size) for obj in transparent]
        self.rectangle = rectangle = enclosing(boxes)
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "<"
        if rectangle != (0, 0, *self.depth.size):
            target.use()
            target.clear(*scene.render.background, 1.0, depth=1.0)
            yield target
        self.current, self.behind_now, self.layers = 0, self.depth, 0
        self.by_facing = self.own_shaders and apart_and_convex(transparent, boxes)
        self.most_layers = 2 if self.by_facing else layer_bound(transparent)
        for framebuffer in (self.opaque, self.peel, *self.composited):
            framebuffer.scissor = rectangle
        self.opaque.use()
        self.opaque.clear(*scene.render.background, 1.0, depth=1.0, viewport=rectangle)
        yield self.opaque

    def begin_layer(self, program: moderngl.Program) -> bool:
        """Set up the next peel pass; False when every layer has been peeled (the bound
        reached, or the last pass drew nothing)."""
        # by facing, a pass of back faces that drew nothing (hidden by an opaque object) says
        # nothing of the front faces' pass
        # (by_facing first: reading the query waits for the GPU)
        empty = self.layers and not self.by_facing and self.query.samples == 0
        if self.layers >= self.most_layers or empty:
            self.ctx.depth_func = "<"
            return False
        self.ctx.enable(moderngl.DEPTH_TEST)
        if self.by_facing:   # the back faces, then the front ones, over the image, by the blend
            self.opaque.use()
            self.ctx.depth_func = "<"
            self.ctx.enable(moderngl.BLEND)
            self.ctx.blend_func = moderngl.ONE, GL_SRC1_COLOR   # I_refl's share + k_t I_trans
            return True
        self.peel.use()
        self.peel.clear(0.0, 0.0, 0.0, 0.0, depth=0.0, viewport=self.rectangle)
        self.ctx.depth_func = ">"                 # the farthest fragment not yet peeled
        self.behind_now.use(location=0)
        program["u_behind"] = 0
        return True

    @property
    def culled(self) -> str | None:
        """The faces this layer's pass culls: by facing, the front ones and then the back
        ones; peeling, none."""
        return ("front" if self.layers == 0 else "back") if self.by_facing else None

    @contextmanager
    def counting(self):
        if self.by_facing:   # nothing asks: the two passes are drawn whatever they draw
            yield
            return
        with self.query:
            yield

    def composite(self) -> None:
        if self.by_facing:   # the blend composited it
            self.ctx.disable(moderngl.BLEND)
            self.ctx.blend_func = moderngl.DEFAULT_BLENDING
            self.layers += 1
            return
        if self.query.samples == 0:
            self.layers += 1   # nothing drawn: the loop stops at the next begin_layer
            return
        program, target = self.composite_program, 1 - self.current
        self.composited[target].use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        _use_textures(program, u_image=self.images[self.current], u_behind=self.behind_now,
                      u_layer_colour=self.layer_colour, u_layer=self.layer)
        self._screens[program].render(moderngl.TRIANGLES, vertices=3)
        self.current, self.behind_now = target, self.behind[target]
        self.layers += 1

    def present(self, target: moderngl.Framebuffer) -> None:
        """The image inside the rectangle into `target`, whose scissor is left as it was."""
        program, scissor = self.present_program, target.scissor
        target.scissor = self.rectangle
        target.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.depth_func = "1"                 # always: gl_FragDepth is the nearest surface
        _use_textures(program, u_image=self.images[self.current], u_behind=self.behind_now)
        self._screens[program].render(moderngl.TRIANGLES, vertices=3)
        self.ctx.depth_func = "<"
        target.scissor = scissor

    def release(self) -> None:
        """The GL objects it made, for a renderer of another size to make its own (but the
        occlusion query: moderngl's Query has no release; it goes with the context)."""
        framebuffers = (self.opaque, self.peel, *self.composited)
        attachments = {id(a): a for f in framebuffers
                       for a in (*f.color_attachments, f.depth_attachment) if a is not None}
        for thing in (*self._screens.values(), *self._screens, *framebuffers,
                      *attachments.values()):
            thing.release()


def enclosing(boxes) -> tuple[int, int, int, int]:
    """The rectangle round window rectangles (x, y, width, height): covering_rectangle of
    their objects together, as its rounding outward is monotone; none, an empty one."""
    if not boxes:
        return (0, 0, 0, 0)
    x0, y0 = min(b[0] for b in boxes), min(b[1] for b in boxes)
    x1, y1 = max(b[0] + b[2] for b in boxes), max(b[1] + b[3] for b in boxes)
    return (x0, y0, x1 - x0, y1 - y0)


def apart_and_convex(objects, boxes) -> bool:
    """Whether every one of `objects` is a closed convex mesh and no two of their window
    rectangles `boxes` (covering_rectangle of each) meet: then a pixel sees one object's
    back face at most, behind its front face at most."""
    if not all(object_mesh(obj).convex for obj in objects):
        return False
    return not any(x < x2 + w2 and x2 < x + w and y < y2 + h2 and y2 < y + h
                   for k, (x, y, w, h) in enumerate(boxes) for x2, y2, w2, h2 in boxes[:k])


def layer_bound(objects) -> int:
    """The most layers the objects can put behind a pixel (at most MAX_LAYERS): two for a
    convex mesh (its front and its back), any number for another. Peeling stops there
    without the pass that would find nothing left."""
    return min(MAX_LAYERS, sum(2 if object_mesh(obj).convex else MAX_LAYERS for obj in objects))


def _use_textures(program: moderngl.Program, **samplers: moderngl.Texture) -> None:
    """Bind each texture to a unit of its own and point its sampler uniform at it."""
    for unit, (name, texture) in enumerate(samplers.items()):
        texture.use(location=unit)
        program[name] = unit


def covering_rectangle(scene, objects, view: np.ndarray, size: tuple[int, int]) \
        -> tuple[int, int, int, int]:
    """A window rectangle (x, y, width, height) holding every fragment of `objects`: their
    vertices projected, widened by the most the GPU's float32 transform could move each one
    and by a pixel for snapping and pixel centres; the whole window where a vertex may lie
    before the near plane (a triangle cut there reaches out of its vertices' projection)."""
    camera = scene.camera
    projection = perspective(camera.fov_y, size[0] / size[1], camera.near, camera.far)
    focal = np.diag(projection)[:2]
    low, high = np.full(2, np.inf), np.full(2, -np.inf)
    for obj in objects:
        modelview = view @ model_matrix(obj.translate, obj.rotate, obj.scale)
        # coordinates in rows (3, N): NumPy reduces a contiguous row many times faster
        positions = object_mesh(obj).positions.T.astype(np.float64, order="C")
        eye = modelview[:3, :3] @ positions + modelview[:3, 3:]
        # the most the GPU's float32 arithmetic may move an eye coordinate: a few ulps of
        # the largest terms summed
        rounding = 4 * EPS32 * (np.abs(modelview[:3, :3]) @ np.abs(positions).max(axis=1)
                                + np.abs(modelview[:3, 3])).sum()
        w = -eye[2]
        nearest = w.min() - rounding
        if nearest < camera.near:
            return (0, 0, *size)
        ndc = eye[:2] / w * focal[:, None]
        reach = np.abs(ndc).max(axis=1)
        slack = (rounding * (focal + reach) / nearest + EPS32 * (1 + reach)) * size
        low = np.minimum(low, (ndc.min(axis=1) + 1.0) / 2.0 * size - slack)
        high = np.maximum(high, (ndc.max(axis=1) + 1.0) / 2.0 * size + slack)
    start = np.clip(np.floor(low) - 1, 0, size).astype(int)
    end = np.clip(np.ceil(high) + 1, 0, size).astype(int)
    return (int(start[0]), int(start[1]), *(int(n) for n in np.maximum(end - start, 0)))
