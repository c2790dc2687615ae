"""What the live window draws over the scene (gl/overlay.py): its text, blended in a corner,
and a marker where each light is. Drawn offscreen here, on both backends; tests/test_view.py
sees them in the window."""
from __future__ import annotations

import numpy as np
import pytest

from lighting_demo.float32 import U
from lighting_demo.gl.overlay import MARGIN, OTHER, SELECTED, Overlay, text_image
from lighting_demo.oracle.raster import View, view_matrix

W, H = 160, 120
LIGHTS = """
[camera]
eye = [0.0, 1.0, 6.0]
[[light]]
type = "point"
position = [-1.0, 0.5, 0.0]
[[light]]
type = "spot"
position = [1.2, 0.8, 0.0]
direction = [0.0, -1.0, 0.0]
cutoff = 30.0
[[light]]
type = "directional"
direction = [0.0, -1.0, 0.0]
"""


def _target(renderer):
    with renderer.ctx:
        texture = renderer.ctx.texture((W, H), 4, dtype="f4")
        return renderer.ctx.framebuffer([texture], renderer.ctx.depth_renderbuffer((W, H)))


def _read(renderer, target) -> np.ndarray:
    """RGBA, row 0 at the top."""
    with renderer.ctx:
        data = np.frombuffer(target.read(components=4, dtype="f4"), np.float32)
    return data.reshape(H, W, 4)[::-1]


def _pixel(scene, point) -> tuple[int, int]:
    """Where `point` (world) lands, (column, row), by the oracle's own camera."""
    eye = view_matrix(scene.camera) @ np.append(point, 1.0)
    view = View.of(scene.camera, W, H)
    x, y = eye[0] / -eye[2], eye[1] / -eye[2]
    return int((x - view.x[0]) / view.dx + 0.5), int((y - view.y[0]) / view.dy + 0.5)


def test_the_text_is_blended_over_the_frame_in_its_corner_and_nothing_else_changes(
        renderer_of, scene_from):
    """Inside its rectangle each pixel is the text's colour c and alpha a (8-bit, exact as
    k/255) over the frame's I: c a + I (1 − a), blended in float32, three roundings (3 u of
    the larger sum) and one each for a and 1 − a; outside, the frame is as it was."""
    from lighting_demo import Features
    renderer = renderer_of(W, H)
    scene = scene_from("ambient = 0.3\n" + "[material.m]\nka = 1\n[[object]]\nmesh = 'sphere'\n"
                       "material = 'm'\nscale = 3\n")
    target = _target(renderer)
    renderer.draw(scene, Features.from_scene(scene), target)
    before = _read(renderer, target)
    lines = ["stages: ambient", "I = k_a I_a + Σ_l f_radatten [k_d I_l (N·L)]"]
    with renderer.ctx:
        overlay = Overlay(renderer.ctx, renderer.shaders)
        overlay.draw_text(target, lines, size=12)
    after = _read(renderer, target)
    text = text_image(lines, size=12).astype(np.float64) / 255.0
    h, w = min(text.shape[0], H - MARGIN), min(text.shape[1], W - MARGIN)
    inside = np.zeros((H, W), bool)
    inside[MARGIN:MARGIN + h, MARGIN:MARGIN + w] = True
    assert np.array_equal(after[~inside], before[~inside])
    c, a = text[:h, :w, :3], text[:h, :w, 3:]
    frame = before[inside].reshape(h, w, 4)[..., :3]
    expected = c * a + frame * (1 - a)
    bound = 5 * U * (c * a + frame)
    shown = after[inside].reshape(h, w, 4)[..., :3]
    assert (np.abs(shown - expected) <= bound).all()
    assert (c * a > 0.5).any() and (frame > 0.2).any(), "white text over the lit sphere"
    with renderer.ctx:
        overlay.draw_text(target, ["another line"], size=12)   # the text follows the lines
        overlay.release()
    assert not np.array_equal(_read(renderer, target)[inside], after[inside])


def test_each_light_with_a_place_is_marked_where_it_projects_the_selected_one_apart(
        renderer_of, scene_from):
    renderer = renderer_of(W, H)
    scene = scene_from(LIGHTS)
    for selected in (0, 1):
        target = _target(renderer)
        with renderer.ctx:
            target.clear(0.0, 0.0, 0.0, 0.0)
            overlay = Overlay(renderer.ctx, renderer.shaders)
            overlay.draw_markers(target, scene, selected)
            overlay.release()
        image = _read(renderer, target)[..., :3]
        for k, light in enumerate(scene.lights[:2]):
            column, row = _pixel(scene, light.position)
            near = image[row - 1:row + 2, column - 1:column + 2].reshape(-1, 3)
            colour = SELECTED if k == selected else OTHER
            assert (np.abs(near - colour) < 1e-6).all(axis=1).any(), (k, selected)
        # the cone's rim, 6 sizes below the spot (0.04 of the eye's distance each), at θ_l
        size = 0.04 * np.linalg.norm(np.subtract(scene.camera.eye, scene.camera.target))
        spot = scene.lights[1]
        rim = np.add(spot.position, (6 * size * np.tan(np.radians(spot.cutoff)), -6 * size, 0))
        column, row = _pixel(scene, rim)
        assert (image[row - 1:row + 2, column - 1:column + 2] > 0).any()
        drawn = (image > 0).any(axis=2)
        assert 0 < drawn.mean() < 0.05, "lines, not areas"


def test_a_directional_light_alone_marks_nothing(renderer_of, scene_from):
    renderer = renderer_of(W, H)
    scene = scene_from("[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\n")
    target = _target(renderer)
    with renderer.ctx:
        target.clear(0.0, 0.0, 0.0, 0.0)
        overlay = Overlay(renderer.ctx, renderer.shaders)
        overlay.draw_markers(target, scene, 0)
        overlay.release()
    assert not _read(renderer, target).any()
