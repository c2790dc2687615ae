"""`lighting-demo view` under Xvfb: a key press toggles a stage, and the window's
pixels change as the offscreen render of that stage set predicts.

The window's 8-bit pixels are GL's conversion of the same float32 values that the offscreen
render reads back; rounding to 8 bits may differ by one level (GL converts float to unorm
with round-to-nearest, implementations may round either way at exactly half a level).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from lighting_demo import Renderer, default_scene
from lighting_demo.images import to_8bit

DRIVER = textwrap.dedent("""
    import sys
    import numpy as np
    from pyglet.window import key
    from lighting_demo import default_scene
    from lighting_demo.apps.view import Viewer
    out = sys.argv[1]
    viewer = Viewer(default_scene(), 160, 120)
    viewer.window.dispatch_event("on_key_press", key.H, 0)   # the overlay off: renders alone
    viewer.window.dispatch_pending_events()
    shots = []
    for symbol in (None, key._2, key._2, key.G, key._3):   # diffuse off, on; Gouraud; no specular
        if symbol is not None:
            viewer.window.dispatch_event("on_key_press", symbol, 0)
            viewer.window.dispatch_pending_events()
        viewer.draw()
        shots.append(viewer.pixels())
        print(viewer.window.caption, flush=True)
    for symbol in (key.TAB, key.TAB, key.RIGHT, key.TAB):   # directional, spot, moved; point
        viewer.window.dispatch_event("on_key_press", symbol, 0)
        viewer.window.dispatch_pending_events()
        viewer.draw()
        print(viewer.window.caption, flush=True)
    np.save(out, np.stack(shots))
    viewer.close()
""")


@pytest.fixture(scope="module")
def display():
    """An Xvfb server on a free display number, for this module."""
    assert shutil.which("Xvfb"), "CI installs Debian's xvfb (.ci/run)"
    number = next(n for n in range(91, 200) if not Path(f"/tmp/.X11-unix/X{n}").exists()
                  and not Path(f"/tmp/.X{n}-lock").exists())
    server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1280x800x24", "-nolisten",
                               "tcp"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    for _ in range(100):
        if Path(f"/tmp/.X11-unix/X{number}").exists():
            break
        time.sleep(0.05)
    yield f":{number}"
    server.terminate()
    server.wait(timeout=10)


@pytest.mark.display
def test_keys_toggle_stages_and_the_window_shows_the_predicted_render(display, tmp_path):
    out = tmp_path / "shots.npy"
    result = subprocess.run([sys.executable, "-c", DRIVER, str(out)], capture_output=True,
                            text=True, timeout=120, env={**os.environ, "DISPLAY": display})
    assert result.returncode == 0, result.stderr
    captions = result.stdout.splitlines()
    assert captions[0].startswith("ambient+diffuse+specular+radial+angular | I = k_a I_a + Σ_l")
    assert captions[1].startswith("ambient+specular+radial+angular | ")
    assert " ms" in captions[0] and "gouraud" in captions[3]
    # the light Tab selects, and where the arrows move it (default.toml's three lights)
    assert "| light 1/3: point at (-2.00, 3.50, 3.00) |" in captions[0]
    assert "| light 2/3: directional cannot move |" in captions[5]
    assert "| light 3/3: spot at (1.40, 1.20, 1.50) |" in captions[6]
    assert "| light 3/3: spot at (1.65, 1.20, 1.50) |" in captions[7]
    assert "| light 1/3: point at (-2.00, 3.50, 3.00) |" in captions[8]
    shots = np.load(out)
    scene = default_scene()
    every = ("ambient", "diffuse", "specular", "radial", "angular")
    predicted = [("phong", every), ("phong", tuple(s for s in every if s != "diffuse")),
                 ("phong", every), ("gouraud", every),
                 ("gouraud", tuple(s for s in every if s != "specular"))]
    with Renderer(160, 120) as renderer:
        for shot, (shading, stages) in zip(shots, predicted):
            expected = to_8bit(renderer.render(scene, shading=shading, stages=stages))
            assert np.abs(shot.astype(int) - expected).max() <= 1
    assert np.abs(shots[0].astype(int) - shots[1]).max() > 50, "diffuse off changes the picture"


PROJECTOR = textwrap.dedent("""
    import os, sys
    import numpy as np
    from pyglet.window import key
    from lighting_demo import default_scene
    from lighting_demo.apps.view import Viewer
    out = sys.argv[1]
    os.chdir(os.path.dirname(out))
    viewer = Viewer(default_scene(), 320, 240)
    press = lambda symbol: (viewer.window.dispatch_event("on_key_press", symbol, 0),
                            viewer.window.dispatch_pending_events())
    shots = {}
    for name, symbol in (("overlay", None), ("bare", key.H), ("srgb", key.D),
                         ("brighter", key.BRACKETRIGHT)):
        if symbol is not None:
            press(symbol)
        viewer.draw()
        shots[name] = viewer.pixels()
        print(viewer.window.caption, flush=True)
    press(key.S)
    press(key.F11)
    for _ in range(50):   # the server resizes the window when it can
        viewer.window.dispatch_events()
        if viewer.window.get_framebuffer_size() != (320, 240):
            break
    viewer.draw()
    shots["full"] = viewer.pixels()
    print(viewer.renderer.width, viewer.renderer.height, flush=True)
    np.savez(out, **shots)
    viewer.close()
""")


@pytest.mark.display
def test_the_overlay_the_display_keys_saving_and_full_screen(display, tmp_path):
    """The overlay writes the state into the frame's corner and marks the lights; H takes it
    away, leaving the render; D and ] show it through sRGB and +½ stop; S writes what is
    shown as `render` would; F11 renders at the screen's size (Xvfb's 1280×800)."""
    from lighting_demo.display import Display
    out = tmp_path / "shots.npz"
    result = subprocess.run([sys.executable, "-c", PROJECTOR, str(out)], capture_output=True,
                            text=True, timeout=120, env={**os.environ, "DISPLAY": display})
    assert result.returncode == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[-1] == "1280 800", lines
    saved = tmp_path / "view-1.png"
    assert f"wrote view-1.png (320x240, phong shading, display: sRGB, exposure +0.5 EV)" in \
        result.stdout
    shots = np.load(out)
    scene = default_scene()
    with Renderer(320, 240) as renderer:
        linear = renderer.render(scene)
    for name, display_ in (("bare", Display()), ("srgb", Display("srgb")),
                           ("brighter", Display("srgb", 0.5))):
        assert np.abs(shots[name].astype(int) - to_8bit(linear, display_)).max() <= 1, name
    from PIL import Image
    assert np.array_equal(np.asarray(Image.open(saved)), to_8bit(linear, Display("srgb", 0.5)))
    white = lambda shot: (shot > 200).all(axis=2)
    text = white(shots["overlay"]) & ~white(shots["bare"])
    assert text[:100, :200].mean() > 0.05, "the overlay's white text in the top left corner"
    below = (shots["overlay"] != shots["bare"]).any(axis=2)[150:]   # under the text's box
    assert 0 < below.mean() < 0.03, "the spotlight's marker and cone: lines, not areas"
    assert shots["full"].shape == (800, 1280, 3)
    with Renderer(1280, 800) as renderer:
        full = to_8bit(renderer.render(scene), Display("srgb", 0.5))
    bare_part = ~(shots["full"] != full).any(axis=2)
    assert bare_part.mean() > 0.9, "the full screen render, crisp at its own size"


# --- the shared controls, as view drives them ---------------------------------------------------

def test_a_drag_moves_the_eye_the_way_the_hand_moves():
    from lighting_demo.controls import Controls
    from lighting_demo.oracle.raster import view_matrix
    controls = Controls.of(default_scene())
    camera = controls.scene.camera
    side, up = view_matrix(camera)[0, :3], view_matrix(camera)[1, :3]
    eye = np.asarray(camera.eye)
    controls.orbit(20, 0)
    assert (np.asarray(controls.scene.camera.eye) - eye) @ side > 0, "right: the eye goes right"
    controls.key("r")
    assert controls.scene.camera == camera, "R: back where it started"
    controls.orbit(0, 20)
    assert (np.asarray(controls.scene.camera.eye) - eye) @ up > 0, "up: the eye rises"


def test_the_eye_stops_at_the_floor_however_far_it_is_dragged_down():
    from lighting_demo.controls import Controls
    controls = Controls.of(default_scene())
    floor = controls.floor
    assert floor == pytest.approx(-1.0), "default.toml's floor plane, at y = -1"
    for _ in range(50):
        controls.orbit(3, -40)
        camera = controls.scene.camera
        radius = np.linalg.norm(np.subtract(camera.eye, camera.target))
        assert camera.eye[1] >= floor + 0.01 * radius - 1e-9
    assert camera.eye[1] < floor + 0.02 * radius, "it went down to the floor"
    for _ in range(30):   # farther, along the line down from the target past the eye
        controls.zoom(-1)
        camera = controls.scene.camera
        radius = np.linalg.norm(np.subtract(camera.eye, camera.target))
        assert camera.eye[1] >= floor + 0.01 * radius - 1e-9


def test_the_display_keys_and_the_saved_scene_keep_the_display():
    from lighting_demo.controls import Controls
    from lighting_demo.display import Display
    controls = Controls.of(default_scene(), exposure=1.0)
    assert controls.display == Display("linear", 1.0)
    for name in ("d", "]", "]", "["):
        controls.key(name)
    assert controls.display == Display("srgb", 1.5)
    for _ in range(40):
        controls.key("]")
    assert controls.display.exposure == 16.0, "at most the scene files' limit"
    saved = controls.scene_file(64, 48).render
    assert (saved.display, saved.exposure) == ("srgb", 16.0)
