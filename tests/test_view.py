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
