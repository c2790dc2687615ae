"""The glass scene's transparency at an interactive rate, measured side by side in one process
(run: python benchmarks/glass_speed.py).

The scene of the transparency figure (a glass sphere, k_t = 0.7, before a wall) at 1280×720,
Phong, drawn as `view` draws a frame: into an 8-bit colour and depth framebuffer, then
finished (ctx.finish()), nothing read back. Transparency on, refraction off, against the same
scene with the transparency stage off (the sphere then drawn opaque): ratio ≤ 2.5.

Then where the transparent frame's time goes: the same frame with one part of it left out
(a wrong picture, timed only), side by side with the whole; what a part costs is the
difference, given in opaque frames.

Frames are timed with ctx.finish() (timer queries mean nothing on llvmpipe), all of them
frame by frame in turn, so that a noisy neighbour slows them alike.
"""
from __future__ import annotations

from contextlib import contextmanager
from pathlib import Path

import moderngl

from lighting_demo import Features, Renderer, load_scene
from lighting_demo.apps.timing import side_by_side
from lighting_demo.gl import renderer as gl_renderer
from lighting_demo.gl.transparency import DepthPeeling

FRAMES = 40
SIZE = (1280, 720)
GLASS_SCENE = Path(__file__).parent.parent / "lighting_demo" / "figures" / \
    "12_transparency_refraction.toml"
STAGES = ("ambient", "diffuse", "specular")
PARTS = ("the peel passes", "the composite passes", "the present pass",
         "the opaque objects into the target")


def _stand_ins() -> dict[str, tuple[type, str, object]]:
    """For each of PARTS: the class, the method, and what replaces it to leave it out."""
    draw, opaque_passes = gl_renderer.Renderer._draw_objects, DepthPeeling.opaque_passes

    def opaque_and_glass(self, *args, cull=True, **options):   # the peel passes: cull=False
        if cull:
            draw(self, *args, cull=cull, **options)

    def uncomposited(peeling):   # (by facing, the blend composites: it stays in the passes)
        peeling.ctx.disable(moderngl.BLEND)
        peeling.layers += 1

    def into_float_only(peeling, scene, transparent, view, target):
        yield from (framebuffer for framebuffer
                    in opaque_passes(peeling, scene, transparent, view, target)
                    if framebuffer is not target)
    return dict(zip(PARTS, (
        (gl_renderer.Renderer, "_draw_objects", opaque_and_glass),
        (DepthPeeling, "composite", uncomposited),
        (DepthPeeling, "present", lambda peeling, target: None),
        (DepthPeeling, "opaque_passes", into_float_only))))


@contextmanager
def left_out(part: str | None):
    """The transparent frame without one of PARTS (for its time only: a wrong picture)."""
    if part is None:
        yield
        return
    cls, name, stand_in = _stand_ins()[part]
    method = getattr(cls, name)
    setattr(cls, name, stand_in)
    try:
        yield
    finally:
        setattr(cls, name, method)


def frame_times() -> tuple[dict[str, float], int, tuple[int, int, int, int]]:
    """Median milliseconds of an opaque frame, a transparent one, and the transparent one
    with each of PARTS left out; the transparent frame's peel passes and the rectangle they
    were scissored to."""
    scene = load_scene(GLASS_SCENE)
    opaque = Features.from_scene(scene, STAGES)
    transparent = Features.from_scene(scene, STAGES + ("transparency",))
    assert transparent.transparency and not transparent.refraction
    with Renderer(*SIZE) as renderer:
        with renderer.ctx as ctx:   # a window's screen: 8-bit colour and a depth buffer
            screen = ctx.framebuffer(ctx.renderbuffer(SIZE, 4), ctx.depth_renderbuffer(SIZE))

        def frame(features, part=None):
            def draw():
                with left_out(part):
                    renderer.draw(scene, features, screen)
                renderer.finish()
            return draw
        works = {"opaque": frame(opaque), "transparency": frame(transparent)}
        works.update({part: frame(transparent, part) for part in PARTS})
        times = side_by_side(works, FRAMES)
        renderer.draw(scene, transparent, screen)
        peeling = renderer._peeling
        print(f"backend {renderer.backend}, {renderer.gl.renderer}")
        return times, peeling.layers, peeling.rectangle


def main() -> None:
    times, passes, rectangle = frame_times()
    opaque, transparent = times["opaque"], times["transparency"]
    print(f"glass scene, 1280×720, Phong, opaque: {opaque:.1f} ms; transparency on "
          f"(refraction off): {transparent:.1f} ms, {passes} peel passes in a "
          f"{rectangle[2]}×{rectangle[3]} rectangle")
    print(f"ratio transparency / opaque: {transparent / opaque:.2f} (target ≤ 2.5)")
    for part in PARTS:
        print(f"  {part}: {(transparent - times[part]) / opaque:.2f} opaque frames")


if __name__ == "__main__":
    main()
