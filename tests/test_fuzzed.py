"""Scenes a fuzzer of random scenes found false alarms in (the GPU right, the check saying a
formula was wrong), kept as it wrote them: under the choices that raised each, no pixel may
lie outside the bound, and the oracle raises no NumPy warning. (Most of them have too many
excluded pixels to pass at their size, which is no formula's fault and not what is tested
here.)"""
from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from lighting_demo.apps.check import check_scene
from lighting_demo.scene import load_scene

FOLDER = Path(__file__).parent / "fuzzed"

FOUND = {   # scene → (shading, specular, viewer), and what the bound had left out
    # a constant colour 0.01 px from an edge of a steep triangle clipped at the near plane,
    # 164 pixels' lever from the framebuffer's origin: 1.69 times 8u of it (now 16u)
    "s198": ("gouraud", "phong", "infinite"),
    # within a sub-pixel unit of an edge, the neighbour's colour at a sample off the centre
    "t1133": ("gouraud", "phong", "infinite"),
    "s1044": ("gouraud", "phong", "local"),
    # colours of 10⁻³⁸: a flushed plane slope, 2⁻¹²⁶ a pixel from the origin, times w
    "t25": ("gouraud", "blinn", "local"),
    # behind the glass sphere's front, a glass cylinder squashed to 3·10⁻¹³: its front and
    # back faces, at one depth, taken for one surface hit twice (one layer, no tie)
    "g1100": ("phong", "phong", "local"),
    # L + V within its float32 error of halfway_H's floor: the GPU may take H = 0, and the
    # bound took only the halfway vector (N·H = 0.61 ± 0.24)
    "b_halfway": ("phong", "blinn", "infinite"),
    # 1 − k_t for k_t = 0.99999 off by 10⁵ u of itself: k_t's rounding to a float32 uniform,
    # which the bound of (1 − k_t) I_refl + k_t I_trans left out
    "k_transmit": ("phong", "phong", "local"),
    # colours whose planes over w hold denormals that llvmpipe flushes: the bound allowed for
    # it only where the colour itself was that small, as at w ≈ 1 (t25)
    "d_far": ("gouraud", "phong", "local"),
    "d_far_spot": ("gouraud", "blinn", "local"),
    # a pixel centre 10⁻³ pixels from a vertex: the GPU's snapped vertex may put it in any
    # triangle of the vertex's fan, whose colour it then extrapolates (1.6 · 10⁻³ past k_s I_l)
    "v_fan": ("gouraud", "blinn", "local"),
    # a NumPy warning, no false alarm: the oracle's V at a vertex at the eye was 0/0 (every
    # triangle through the eye is edge-on and covers no pixel)
    "w_eye_vertex": ("gouraud", "phong", "local"),
    # a constant colour on a sliver whose depths differ 20 and 6 times: the rounding of its
    # planes' slopes, applied from the vertex they are set up at, 26 rows away (found when
    # the origin's rounding was first bounded by the colour's own slopes alone)
    "a_anchor": ("gouraud", "phong", "infinite"),
    "a_anchor_near": ("gouraud", "blinn", "infinite"),
    # a constant colour on a triangle clipped at the near plane, whose planes may be set up
    # at a corner of the clipped piece 2760 pixels away (2.16 times the bound that took the
    # lever from the framebuffer's origin alone)
    "c_clipped": ("gouraud", "phong", "infinite"),
}


@pytest.mark.slow
@pytest.mark.parametrize("name", FOUND)
def test_a_scene_the_fuzzer_found_has_no_pixel_outside_the_bound(renderer_of, name):
    scene = load_scene(FOLDER / f"{name}.toml")
    shading, specular, viewer = FOUND[name]
    with warnings.catch_warnings():
        # NumPy's warnings (the oracle dividing by 0, say) as errors
        warnings.simplefilter("error", RuntimeWarning)
        report = check_scene(renderer_of(scene.render.width, scene.render.height), scene,
                             shading=shading, specular=specular, viewer=viewer)
    for comparison in report.comparisons:
        assert np.isfinite(comparison.gpu).all()
        assert not comparison.outside.any(), comparison.summary()


def test_the_fuzzer_writes_each_scene_as_it_made_it(tmp_path):
    """tests/fuzz_check.py's findings replay from the files it keeps: each scene's TOML loads
    as the scene it checked (the fuzzer's own scenes: any refused is skipped by the round)."""
    from dataclasses import replace

    from fuzz_check import make_scene, toml_text

    from lighting_demo import SceneError
    from lighting_demo.scene import parse_scene
    loaded = 0
    for number in range(40):
        data, _ = make_scene(0, number)
        try:
            made = parse_scene(data, "made", tmp_path)
        except SceneError:
            continue
        path = tmp_path / f"scene{number}.toml"
        path.write_text(toml_text(data), encoding="utf-8")
        assert replace(load_scene(path), source="made") == made, number
        loaded += 1
    assert loaded > 30
