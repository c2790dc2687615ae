"""`lighting-demo compare`: lighting_demo and pyrender side by side, both present."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from PIL import Image

from scenes import SPHERE


@pytest.mark.slow
def test_compare_writes_both_renders_side_by_side(tmp_path):
    out = tmp_path / "compare.png"
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "compare", "-o", str(out),
                             "--size", "96x96"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    assert "lighting_demo" in result.stdout and "pyrender" in result.stdout
    picture = np.asarray(Image.open(out).convert("L"), dtype=float)
    left, right = picture[:, : picture.shape[1] // 2], picture[:, picture.shape[1] // 2:]
    for half in (left, right):
        assert (half < 100).mean() > 0.1 and half.std() > 20, "a render, not a blank panel"


@pytest.mark.parametrize("width, height", [(64, 64), (128, 128), (96, 48), (512, 512)])
def test_the_titles_fit_over_a_small_render(width, height):
    """At 64² the two titles ran into each other: a small render is enlarged to fit them."""
    from lighting_demo.apps.compare import side_by_side_figure
    from lighting_demo.apps import plotting
    pyplot = plotting.pyplot()
    image = np.zeros((height, width, 3))
    figure = side_by_side_figure(pyplot, [
        (image, "lighting_demo: the lecture's model (gouraud)\n12.3 ms a frame"),
        (image, "pyrender: PBR (metallic-roughness), 4× MSAA\n45.6 ms a frame")])
    figure.canvas.draw()
    left, right = (axis.title.get_window_extent() for axis in figure.axes)
    whole = figure.bbox
    try:
        assert left.x1 < right.x0, "the titles overlap"
        assert whole.x0 <= left.x0 and right.x1 <= whole.x1, "a title runs off the figure"
        image_box = figure.axes[0].get_window_extent()
        assert image_box.width >= min(width, 300) - 1   # enlarged, never shrunk
    finally:
        pyplot.close(figure)


@pytest.mark.slow
def test_the_lights_pyrender_leaves_out_are_named(tmp_path):
    """pyrender draws at most 4 lights of each type (found by review: of four faint lights
    and a strong one, its picture was black, silently)."""
    lights = "".join(f"[[light]]\ntype = 'point'\nposition = [{x}, 0, -1.5]\nintensity = 0.01\n"
                     for x in (-1.5, -0.5, 0.5, 1.5))
    scene = tmp_path / "five.toml"
    scene.write_text(lights + "[[light]]\ntype = 'point'\nposition = [0, 0, 6]\n"
                     "[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\n"
                     + SPHERE)
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "compare", str(scene),
                             "-o", str(tmp_path / "five.png"), "--size", "32x32"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stdout.splitlines() if line.startswith("note:")]
    assert notes == ["note: pyrender draws at most 4 point lights: 1 of the 5 is missing from "
                     "pyrender's picture"]
