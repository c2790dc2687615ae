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
        (image, "pyrender: PBR (metallic-roughness), 4× MSAA\n45.6 ms a frame\n"
                "no transparency, no refraction\nlight[12]: f_radatten = 1/d²\n"
                "light[12]: its own cone fall-off\nevery stage on")])   # all it leaves out
    figure.canvas.draw()
    left, right = (axis.title.get_window_extent() for axis in figure.axes)
    whole = figure.bbox
    try:
        assert left.x1 < right.x0, "the titles overlap"
        assert whole.x0 <= left.x0 and right.x1 <= whole.x1, "a title runs off the figure"
        assert right.y1 <= whole.y1, "a title's lines run off the top"
        image_box = figure.axes[0].get_window_extent()
        assert image_box.width >= min(width, 300) - 1   # enlarged, never shrunk
    finally:
        pyplot.close(figure)


@pytest.mark.slow
def test_the_lights_pyrender_leaves_out_are_named(tmp_path):
    """pyrender draws at most 4 lights of each type (found by review: of four faint lights
    and a strong one, its picture was black, silently)."""
    inverse_square = "attenuation = [0, 0, 1]\n"   # as pyrender's: nothing else is left out
    lights = "".join(f"[[light]]\ntype = 'point'\nposition = [{x}, 0, -1.5]\nintensity = 0.01\n"
                     + inverse_square for x in (-1.5, -0.5, 0.5, 1.5))
    scene = tmp_path / "five.toml"
    scene.write_text(lights + "[[light]]\ntype = 'point'\nposition = [0, 0, 6]\n"
                     + inverse_square + "[[light]]\ntype = 'directional'\n"
                     "direction = [0, -1, 0]\n" + SPHERE)
    result = subprocess.run([sys.executable, "-m", "lighting_demo.cli", "compare", str(scene),
                             "-o", str(tmp_path / "five.png"), "--size", "32x32"],
                            capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    notes = [line for line in result.stdout.splitlines() if line.startswith("note:")]
    assert notes == ["note: pyrender draws at most 4 point lights: 1 of the 5 is missing from "
                     "its picture"]


def test_what_pyrender_cannot_show_is_named_light_by_light(scene_from):
    """Transparency, an attenuation other than 1/d², a spot's exponent and the stage switches
    are the lecture's, not pyrender's: each is said, in a few words for the picture and a
    sentence for the notes; a scene pyrender can show has none."""
    from lighting_demo.apps.compare import pyrender_leaves_out
    scene = scene_from(
        "[render]\nstages = ['ambient', 'diffuse']\n"
        "[[light]]\ntype = 'point'\nposition = [0, 2, 2]\nattenuation = [0, 0, 1]\n"
        "[[light]]\ntype = 'spot'\nposition = [0, 2, 0]\ndirection = [0, -1, 0]\n"
        "exponent = 8\nattenuation = [1, 0.1, 0]\n"
        "[material.glass]\nkt = 0.5\n[[object]]\nmesh = 'cube'\nmaterial = 'glass'\n" + SPHERE)
    assert [words for words, _ in pyrender_leaves_out(scene, 4)] == [
        "no transparency, no refraction", "light[1]: f_radatten = 1/d²",
        "light[1]: its own cone fall-off", "every stage on"]
    sentences = [sentence for _, sentence in pyrender_leaves_out(scene, 4)]
    assert sentences[0] == "pyrender draws object[0] opaque: no transparency (k_t), no refraction"
    assert "a = [1.0, 0.1, 0.0]" in sentences[1] and "a_l = 8" in sentences[2]
    shown = scene_from("[[light]]\ntype = 'point'\nposition = [0, 2, 2]\n"
                       "attenuation = [0, 0, 1]\n[[light]]\ntype = 'spot'\nposition = [0, 2, 0]\n"
                       "direction = [0, -1, 0]\nattenuation = [0, 0, 1]\n" + SPHERE)
    assert pyrender_leaves_out(shown, 4) == []
