"""What the live window draws over the scene for a projector: its text in a corner, and a
marker where each light is (a spotlight's with its cone).

The title bar is invisible in full screen or without a window manager, so the text is drawn
in the frame itself: Pillow writes it into an RGBA image (only when it changes), which is
blended over the frame. Markers are lines in world space, drawn with the scene's camera and
no depth test, so that a light behind an object still shows where it is.
"""
from __future__ import annotations

from functools import lru_cache

import moderngl
import numpy as np
import PIL.Image
import PIL.ImageDraw
import PIL.ImageFont

from ..scene import Scene
from .programs import ShaderFiles, build
from .transforms import gl_matrix, look_at, perspective

MARGIN = 12   # pixels from the window's top left corner
SELECTED = (1.0, 0.85, 0.2)   # the light that Tab selected
OTHER = (0.75, 0.75, 0.75)


@lru_cache(maxsize=4)
def _font(size: int) -> PIL.ImageFont.FreeTypeFont:
    """matplotlib's DejaVu Sans: it has the lecture's symbols (Σ · θ ‖ ²)."""
    from matplotlib import font_manager
    return PIL.ImageFont.truetype(font_manager.findfont("DejaVu Sans"), size)


def text_image(lines: list[str], size: int = 16) -> np.ndarray:
    """The lines, white on translucent black, as (H, W, 4) uint8, row 0 at the top."""
    font = _font(size)
    step = round(size * 1.35)
    width = max(round(font.getlength(line)) for line in lines) + 2 * 8
    image = PIL.Image.new("RGBA", (width, step * len(lines) + 2 * 6), (0, 0, 0, 160))
    draw = PIL.ImageDraw.Draw(image)
    for k, line in enumerate(lines):
        draw.text((8, 6 + k * step), line, font=font, fill=(255, 255, 255, 255))
    return np.asarray(image)


class Overlay:
    def __init__(self, ctx: moderngl.Context, shaders: ShaderFiles):
        self.ctx = ctx
        self.text_program = build(ctx, "overlay", {}, shaders)
        self._quad = ctx.vertex_array(self.text_program, [])
        self.marker_program = build(ctx, "marker", {}, shaders)
        self._texture: moderngl.Texture | None = None
        self._lines: list[str] | None = None   # what the texture shows
        self._marked = None   # the lights that the marker buffer shows
        self._marker_buffer = self._marker_array = None
        self._marker_counts: list[int] = []

    def draw_text(self, target: moderngl.Framebuffer, lines: list[str], size: int = 16) -> None:
        """`lines` in the top left corner of `target`, over what it shows."""
        if lines != self._lines:
            image = text_image(lines, size)
            if self._texture is not None:
                self._texture.release()
            self._texture = self.ctx.texture(image.shape[1::-1], 4, image[::-1].tobytes())
            self._lines = lines
        width, height = self._texture.size
        viewport = target.viewport   # a window's screen: its size now, not when it was made
        x, y = MARGIN, max(viewport[3] - MARGIN - height, 0)
        target.use()
        target.viewport = (x, y, width, height)
        self.ctx.disable(moderngl.DEPTH_TEST)
        self.ctx.enable(moderngl.BLEND)
        self.ctx.blend_func = moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA
        self._texture.use(location=0)
        self.text_program["u_text"] = 0
        self.text_program["u_origin"] = (x, y)
        self._quad.render(moderngl.TRIANGLES, vertices=3)
        self.ctx.disable(moderngl.BLEND)
        self.ctx.enable(moderngl.DEPTH_TEST)
        target.viewport = viewport

    def draw_markers(self, target: moderngl.Framebuffer, scene: Scene, selected: int) -> None:
        """A cross where each point light and spotlight is, a spotlight's cone, in `target`
        through the scene's camera; the selected light in SELECTED's colour."""
        if self._marked != scene.lights:   # the buffer made again only when a light moves
            self._release_markers()
            segments = light_marker_lines(scene)
            points = np.concatenate([np.zeros((0, 3)), *segments]).astype("f4")
            self._marker_buffer = self.ctx.buffer(reserve=max(points.nbytes, 12))
            self._marker_buffer.write(points.tobytes())
            self._marker_array = self.ctx.vertex_array(
                self.marker_program, [(self._marker_buffer, "3f", "in_position")])
            self._marker_counts = [len(segment) for segment in segments]
            self._marked = scene.lights
        camera = scene.camera
        view = look_at(camera.eye, camera.target, camera.up)
        _, _, width, height = target.viewport
        projection = perspective(camera.fov_y, width / height, camera.near, camera.far)
        program = self.marker_program
        program["u_projection"].write(gl_matrix(projection))
        program["u_modelview"].write(gl_matrix(view))
        target.use()
        self.ctx.disable(moderngl.DEPTH_TEST)
        first = 0
        for k, count in enumerate(self._marker_counts):
            program["u_colour"] = SELECTED if k == selected else OTHER
            if count:
                self._marker_array.render(moderngl.LINES, vertices=count, first=first)
            first += count
        self.ctx.enable(moderngl.DEPTH_TEST)

    def _release_markers(self) -> None:
        for thing in (self._marker_array, self._marker_buffer):
            if thing is not None:
                thing.release()

    def release(self) -> None:
        self._release_markers()
        if self._texture is not None:
            self._texture.release()


def light_marker_lines(scene: Scene) -> list[np.ndarray]:
    """Each light's marker as line segments in world space, (2k, 3) endpoints: a cross of
    three axis-aligned strokes at a point light or spotlight, sized to the camera's distance,
    and a spotlight's cone, its apex at the light and its rim at cutoff θ_l about V_light. A
    directional light has no place: its list is empty."""
    camera = scene.camera
    size = 0.04 * float(np.linalg.norm(np.subtract(camera.eye, camera.target)))
    out = []
    for light in scene.lights:
        if light.position is None:
            out.append(np.zeros((0, 3)))
            continue
        p = np.asarray(light.position, dtype=np.float64)
        strokes = [p + sign * size * axis for axis in np.identity(3) for sign in (-1, 1)]
        if light.type == "spot":
            strokes += _cone(p, np.asarray(light.direction, dtype=np.float64), light.cutoff,
                             6 * size)
        out.append(np.array(strokes))
    return out


def _cone(apex: np.ndarray, axis: np.ndarray, cutoff_degrees: float, length: float) -> list:
    """The cone's rim (16 segments) at `length` along `axis`, and 4 lines from the apex."""
    axis = axis / np.linalg.norm(axis)
    helper = np.array([1.0, 0, 0]) if abs(axis[0]) < 0.9 else np.array([0, 1.0, 0])
    u = np.cross(axis, helper)
    u /= np.linalg.norm(u)
    v = np.cross(axis, u)
    centre = apex + length * axis
    radius = length * np.tan(np.radians(min(cutoff_degrees, 89.0)))   # 90°: a flat disc
    angles = np.linspace(0, 2 * np.pi, 17)
    rim = [centre + radius * (np.cos(a) * u + np.sin(a) * v) for a in angles]
    lines = [point for k in range(16) for point in (rim[k], rim[k + 1])]
    return lines + [point for k in range(0, 16, 4) for point in (apex, rim[k])]
