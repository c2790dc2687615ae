"""lighting_demo.Widget, driven as the page drives it (jupyter_rfb's events, the controls'
values) without a browser: each frame is the offscreen render of the edited scene, and the
scene it saves is what `render` and `explain` read back.

Frames are compared exactly: the widget's frame and the prediction are the same float32
render of the same scene, on the same backend, turned into 8 bits by the same to_8bit.
"""
from __future__ import annotations

import html
import math
import subprocess
import sys

import numpy as np
import PIL.Image
import pytest

from lighting_demo import Widget, default_scene, load_scene
from lighting_demo.apps.explain import explain
from lighting_demo.cli import main
from lighting_demo.controls import DEGREES_PER_PIXEL, ZOOM_PER_STEP, sum_formula
from lighting_demo.display import Display
from lighting_demo.images import to_8bit

WIDTH, HEIGHT = 96, 72


def control(widget, description, box=None):
    """The first of the widget's inputs with this description (within `box` if given)."""
    inputs = [c for c, _ in widget._inputs if c.description == description]
    if box is not None:
        inputs = [c for c in inputs if c in box.children]
    assert inputs, f"no control {description!r}"
    return inputs[0]


def material_box(widget, name):
    accordion = widget.panel.children[-1].children[0]
    return accordion.children[accordion.titles.index(name)]


@pytest.fixture
def widget():
    made = Widget(default_scene(), WIDTH, HEIGHT)
    yield made
    made.close()


def test_a_slider_changes_the_scene_and_the_frame_is_its_render(backend, renderer_of):
    widget = Widget(default_scene(), WIDTH, HEIGHT, backend=backend)
    try:
        before = widget.get_frame()
        control(widget, "n_s", material_box(widget, "red_plastic")).value = 4.0
        assert widget.controls.scene.materials["red_plastic"].ns == 4.0
        frame = widget.get_frame()
        predicted = to_8bit(renderer_of(WIDTH, HEIGHT).render(widget.scene))
        assert np.array_equal(frame, predicted)
        assert np.abs(frame.astype(int) - before).max() > 30, "n_s 32 → 4 spreads the highlight"
    finally:
        widget.close()


def test_a_colour_slider_sets_its_strength_and_keeps_its_hue(widget):
    box = material_box(widget, "gold")
    control(widget, "k_d", box).value = 0.3
    assert widget.controls.scene.materials["gold"].kd == pytest.approx((0.3, 0.225, 0.05))
    control(widget, "k_d", box).value = 0.6   # and back: default.toml's gold
    assert widget.controls.scene.materials["gold"].kd == pytest.approx((0.6, 0.45, 0.1))


def test_toggles_and_choices_set_the_stages_and_the_formula(widget):
    control(widget, "specular").value = False   # the stage's toggle (the first "specular")
    assert "specular" not in widget.controls.stages
    assert widget.formula.value.startswith(f"<b>{html.escape(sum_formula(widget.controls.features))}")
    assert "k_s" not in widget.formula.value
    choice = [c for c, _ in widget._inputs if c.description == "specular"][1]
    choice.value = "blinn"
    assert widget.controls.specular == "blinn"


def test_keys_do_what_they_do_in_view_and_the_controls_follow(widget):
    ns = control(widget, "n_s", material_box(widget, "gold"))
    for key in ("3", "g", "+"):
        widget.handle_event({"type": "key_down", "key": key, "modifiers": ()})
    assert "specular" not in widget.controls.stages and widget.controls.shading == "gouraud"
    assert widget.controls.scene.materials["gold"].ns == 64 * 1.5
    assert ns.value == 64 * 1.5 and control(widget, "specular").value is False
    assert control(widget, "shading").value == "gouraud"


def drag(widget, start, end):
    for kind, (x, y), buttons in (("pointer_down", start, (1,)), ("pointer_move", end, (1,)),
                                  ("pointer_up", end, ())):
        widget.handle_event({"type": kind, "x": x, "y": y, "button": 1, "buttons": buttons})


def elevation(offset) -> float:
    return math.degrees(math.asin(offset[1] / np.linalg.norm(offset)))


def test_dragging_orbits_the_camera_and_the_wheel_zooms(widget):
    """As in view (whose pyglet y is up), the eye moves the way the hand does: a drag to the
    right turns it 0.5° a pixel to the right about the vertical, a drag up (the page's y
    falls) raises it 0.5° a pixel."""
    camera = widget.controls.scene.camera
    offset = np.subtract(camera.eye, camera.target)
    drag(widget, (10, 10), (30, 10))
    moved = np.subtract(widget.controls.scene.camera.eye, camera.target)
    turned = math.degrees(math.atan2(moved[0], moved[2]) - math.atan2(offset[0], offset[2]))
    assert turned == pytest.approx(20 * DEGREES_PER_PIXEL)   # 20 pixels to the right
    assert moved[1] == pytest.approx(offset[1])
    drag(widget, (30, 30), (30, 20))
    raised = np.subtract(widget.controls.scene.camera.eye, camera.target)
    assert elevation(raised) == pytest.approx(elevation(moved) + 10 * DEGREES_PER_PIXEL)
    widget.handle_event({"type": "wheel", "x": 0, "y": 0, "dx": 0, "dy": -100,
                         "buttons": (), "modifiers": ()})
    nearer = np.subtract(widget.controls.scene.camera.eye, camera.target)
    assert np.linalg.norm(nearer) == pytest.approx(ZOOM_PER_STEP * np.linalg.norm(offset))
    assert "Click the picture" in widget.explanation.value, "a drag is not a click"


def test_a_click_shows_explains_table_for_that_pixel_of_the_saved_scene(widget, tmp_path):
    control(widget, "k_s", material_box(widget, "red_plastic")).value = 0.9
    widget.handle_event({"type": "resize", "width": 2 * WIDTH, "height": 2 * HEIGHT,
                         "ratio": 1.0})   # shown twice as large: page pixels are halves
    column, row = 40, 30
    for kind in ("pointer_down", "pointer_up"):
        widget.handle_event({"type": kind, "x": 2 * column + 1, "y": 2 * row + 1, "button": 1,
                             "buttons": (1,) if kind == "pointer_down" else ()})
    lines = []
    explain(load_scene(widget.scene.save(tmp_path / "edited.toml")), column, row,
            say=lines.append)
    assert lines[0].startswith(f"pixel ({column}, {row}) of {WIDTH}x{HEIGHT}")
    assert widget.explanation.value == "<pre>" + html.escape("\n".join(lines)) + "</pre>"


def test_the_saved_scene_renders_to_the_picture_shown(widget, tmp_path):
    control(widget, "I_l").value = 1.7   # the first light's intensity
    control(widget, "position x").value = 0.5
    control(widget, "shading").value = "gouraud"
    control(widget, "radial").value = False
    widget.controls.orbit(25, -10)
    saved = widget.scene.save(tmp_path / "edited.toml")
    assert main(["render", str(saved), "-o", str(tmp_path / "out.png")]) == 0
    shown = np.asarray(PIL.Image.open(tmp_path / "out.png").convert("RGB"))
    assert np.array_equal(shown, widget.get_frame())


def test_without_the_notebook_extra_the_widget_says_what_to_install():
    hidden = ("import sys; sys.modules['jupyter_rfb'] = None\n"   # as if not installed
              "import lighting_demo\nlighting_demo.Widget")
    result = subprocess.run([sys.executable, "-c", hidden], capture_output=True, text=True)
    assert result.returncode == 1
    assert result.stderr.splitlines()[-1] == (
        "ImportError: lighting_demo.Widget needs the notebook extra (jupyter_rfb is not "
        "installed): pip install 'lighting_demo[notebook]'")


def test_every_key_of_view_is_one_the_shared_controls_know():
    """view translates pyglet's keys to the names the widget gets from the page; each must be
    one that controls.py acts on, or the window and the notebook would differ."""
    from lighting_demo.apps.view import KEY_NAMES
    from lighting_demo.controls import Controls
    for name in sorted(set(KEY_NAMES.values())):
        assert Controls.of(default_scene()).key(name), f"{name!r} does nothing"
    assert not Controls.of(default_scene()).key("x")


def test_the_display_control_and_keys_show_the_frame_through_it(backend, renderer_of):
    """The display transform of `render`: the frame is to_8bit through the widget's display,
    and the saved scene keeps it."""
    widget = Widget(default_scene(), WIDTH, HEIGHT, backend=backend, encoding="srgb")
    try:
        linear = renderer_of(WIDTH, HEIGHT).render(default_scene())
        assert np.array_equal(widget.get_frame(), to_8bit(linear, Display("srgb")))
        control(widget, "exposure").value = 1.0
        assert np.array_equal(widget.get_frame(), to_8bit(linear, Display("srgb", 1.0)))
        widget.handle_event({"type": "key_down", "key": "d", "modifiers": ()})
        assert control(widget, "display").value == "linear"
        assert np.array_equal(widget.get_frame(), to_8bit(linear, Display("linear", 1.0)))
        assert "display: linear, exposure +1 EV" in widget.formula.value
        saved = widget.scene.render
        assert (saved.display, saved.exposure) == ("linear", 1.0)
    finally:
        widget.close()
