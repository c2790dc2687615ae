"""Property-based tests (hypothesis) over random valid parameters and scenes.

For the harness, each GLSL formula on the GPU: f_radatten never rises with d, f_angatten never
rises away from the cone's axis and changes across the edge only by the formula's own step,
specular never rises with the angle from R (Phong) or from N (Blinn); "never rises" within
the float32 bound of formula_bounds.bound, since a GPU's division and pow need not be
monotone to the last ulp. For whole small renders: every value finite and within
[0, k_a I_a + Σ_l I_l (k_d + k_s) · max f_radatten] per channel, and the GPU agreeing with the
oracle on every compared pixel.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from lighting_demo import Features, oracle
from lighting_demo.compare import compare_with_oracle
from lighting_demo.float32 import U, pow_relative_error
from lighting_demo.formula_bounds import bound
from lighting_demo.gl.harness import Harness
from lighting_demo.oracle.error import INTERPOLATE, ORIGIN_INTERPOLATE
from lighting_demo.scene import LIGHT_TYPES, SHADINGS, SPECULAR_MODELS, STAGES, VIEWERS, parse_scene

F32 = np.float32
GPU_SETTINGS = settings(max_examples=25, deadline=None, derandomize=True,
                        suppress_health_check=[HealthCheck.function_scoped_fixture])
unit_float = st.floats(0.0, 1.0)
rgb = st.tuples(unit_float, unit_float, unit_float)
_harnesses: dict[int, Harness] = {}


def harness_for(renderer_of) -> Harness:
    ctx = renderer_of(32, 32).ctx
    if id(ctx) not in _harnesses:
        _harnesses[id(ctx)] = Harness(ctx)
    return _harnesses[id(ctx)]


def never_rises(values, tolerance):
    """values[i + 1] ≤ values[i] up to both values' float32 bounds."""
    values, tolerance = np.asarray(values, np.float64), np.asarray(tolerance, np.float64)
    return bool(np.all(values[1:] <= values[:-1] + tolerance[1:] + tolerance[:-1]))


# -- the formulas, on the GPU -------------------------------------------------------------

attenuation = st.tuples(unit_float, unit_float, unit_float).filter(any)


@GPU_SETTINGS
@given(a=attenuation, scale=st.floats(1e-3, 1e3), stage=st.sampled_from(["fragment", "vertex"]))
def test_f_radatten_never_rises_with_distance(renderer_of, a, scale, stage):
    d = F32(np.linspace(0.0, scale, 2001))
    a = np.broadcast_to(F32(a), (len(d), 3))
    f = harness_for(renderer_of).run("f_radatten", [d, a], stage)
    assert np.isfinite(f).all() and (f > 0).all()
    assert f.max() <= min(1 / max(a[0, 0], 1e-6), 1e6) * (1 + 8 * U)
    assert never_rises(f, bound("f_radatten", [d, a], f))


@GPU_SETTINGS
@given(cutoff=st.floats(0.01, 90.0), a_l=st.floats(0.0, 64.0),
       stage=st.sampled_from(["fragment", "vertex"]))
def test_f_angatten_never_rises_away_from_the_axis_and_steps_once(renderer_of, cutoff, a_l, stage):
    angle = np.radians(np.linspace(0.0, min(2 * cutoff, 90.0), 2001))
    x = F32(np.cos(angle))
    cos_cutoff = F32(np.cos(np.radians(cutoff)))
    f = harness_for(renderer_of).run("f_angatten", [x, np.full_like(x, cos_cutoff),
                                                    np.full_like(x, F32(a_l))], stage)
    assert np.isfinite(f).all() and (f >= 0).all() and (f <= 1 + 8 * U).all()
    assert never_rises(f, bound("f_angatten", [x, cos_cutoff, F32(a_l)], f))
    inside = x >= cos_cutoff
    assert (f[~inside] == 0).all()   # outside the cone: exactly 0, one step at the edge
    # on the axis (V_obj·V_light = 1) the full light, 1^a_l, up to pow's own error at 1
    assert abs(f[0] - 1.0) <= pow_relative_error(1.0, a_l) + 8 * U


@GPU_SETTINGS
@given(model=st.sampled_from(SPECULAR_MODELS), ns=st.floats(0.0, 1e4), ks=rgb, Il=rgb,
       stage=st.sampled_from(["fragment", "vertex"]))
def test_specular_never_rises_with_the_angle_from_R_or_N(renderer_of, model, ns, ks, Il, stage):
    cosine = F32(np.cos(np.linspace(0.0, np.pi, 2001)))   # V·R (Phong) or N·H (Blinn)
    n = len(cosine)
    ks, Il = np.broadcast_to(F32(ks), (n, 3)), np.broadcast_to(F32(Il), (n, 3))
    NoL, ns_ = np.full(n, F32(0.5)), np.full(n, F32(ns))
    name = f"specular_{model}"
    out = harness_for(renderer_of).run(name, [ks, Il, NoL, cosine, ns_], stage)
    assert np.isfinite(out).all() and (out >= 0).all()
    # (V·R)^n_s ≤ 1 up to pow's own error at 1, and 0 where the cosine is not positive
    assert (out <= ks * Il * (1 + pow_relative_error(1.0, ns) + 4 * U)).all()
    assert (out[cosine <= 0] == 0).all()
    # at the cosine 1 (V = R, or N = H) the full highlight k_s I_l, up to the same errors
    assert (out[0] >= ks[0] * Il[0] * (1 - pow_relative_error(1.0, ns) - 4 * U)).all()
    assert never_rises(out.max(axis=1), bound(name, [ks, Il, NoL, cosine, ns_], out).max(axis=1))


# -- whole small renders -----------------------------------------------------------------------

SIZE = 24
direction = st.tuples(*[st.floats(-1.0, 1.0)] * 3).filter(lambda v: np.linalg.norm(v) > 0.1)
position = st.tuples(*[st.floats(-4.0, 4.0)] * 3)


@st.composite
def lights(draw):
    kind = draw(st.sampled_from(LIGHT_TYPES))
    light = {"type": kind, "intensity": list(draw(st.tuples(*[st.floats(0.0, 2.0)] * 3)))}
    if kind != "directional":
        light["position"] = list(draw(position))
        light["attenuation"] = list(draw(attenuation))
    if kind != "point":
        light["direction"] = list(draw(direction))
    if kind == "spot":
        light["cutoff"] = draw(st.floats(0.5, 90.0))
        light["exponent"] = draw(st.floats(0.0, 64.0))
    return light


@st.composite
def scenes(draw):
    """A valid scene as tomllib would read it: one mesh, 1–3 lights, a camera on a sphere."""
    theta, phi = draw(st.floats(0.2, 2.9)), draw(st.floats(0.0, 2 * np.pi))
    radius = draw(st.floats(2.5, 6.0))
    eye = radius * np.array([np.sin(theta) * np.cos(phi), np.cos(theta), np.sin(theta) * np.sin(phi)])
    return {
        "ambient": list(draw(rgb)),
        "render": {"width": SIZE, "height": SIZE},
        "camera": {"eye": [float(v) for v in eye], "target": [0.0, 0.0, 0.0],
                   "up": [0.0, 1.0, 0.0], "fov_y": draw(st.floats(20.0, 80.0))},
        "light": draw(st.lists(lights(), min_size=1, max_size=3)),
        "material": {"m": {"ka": list(draw(rgb)), "kd": list(draw(rgb)), "ks": list(draw(rgb)),
                           "ns": draw(st.floats(0.0, 1000.0))}},
        "object": [{"mesh": draw(st.sampled_from(["sphere", "sphere_lowpoly", "torus", "cube",
                                                  "plane_fine"])),
                    "material": "m",
                    "rotate": list(draw(st.tuples(*[st.floats(0.0, 360.0)] * 3))),
                    "scale": draw(st.floats(0.5, 1.5))}],
    }


def largest_value(scene) -> np.ndarray:
    """k_a I_a + Σ_l I_l (k_d + k_s) max f_radatten, per channel; f_radatten is largest at
    d = 0, where it is 1/a0 (capped at 10⁶), and 1 for a directional light."""
    m = scene.materials["m"]
    total = np.multiply(m.ka, scene.ambient)
    for light in scene.lights:
        f = 1.0 if light.type == "directional" else min(1 / max(light.attenuation[0], 1e-6), 1e6)
        total = total + np.multiply(light.intensity, np.add(m.kd, m.ks)) * f
    # float32: the sum's rounding, and (V·R)^n_s may exceed 1 by pow's error and V·R's rounding
    return total * (1 + pow_relative_error(1.0, m.ns) + 8 * U * (1 + m.ns) + 32 * U)


# A constant colour k_a I_a = 1.2·10⁻⁸ under Gouraud, 89u above itself at a pixel whose planes
# reach 400u times their value at the framebuffer's origin: the slack of 32u once allowed for
# the interpolation missed it. Hypothesis draws some of its values from the constants of the
# modules imported when it draws them, so which scenes a run makes depends on which other
# tests ran before: this one is named, to be drawn in every run.
CONSTANT_COLOUR = {
    "ambient": [1.0, 0.0, 0.0], "render": {"width": SIZE, "height": SIZE},
    "camera": {"eye": [-3.5273912475333837, 0.2873698817750431, -1.994701929580828],
               "target": [0.0, 0.0, 0.0], "up": [0.0, 1.0, 0.0], "fov_y": 70.0},
    "light": [{"type": "directional", "intensity": [0.0, 0.0, 0.0], "direction": [0.0, 0.0, 1.0]}],
    "material": {"m": {"ka": [1.1992545927712677e-08, 0.0, 0.0], "kd": [0.0, 0.0, 0.0],
                       "ks": [0.0, 0.0, 0.0], "ns": 0.0}},
    "object": [{"mesh": "sphere_lowpoly", "material": "m", "rotate": [282.0, 328.75, 161.0],
                "scale": 1.048828125}],
}


@GPU_SETTINGS
@given(data=scenes(), shading=st.sampled_from(SHADINGS), specular=st.sampled_from(SPECULAR_MODELS),
       viewer=st.sampled_from(VIEWERS),
       stages=st.sets(st.sampled_from(STAGES[:5]), min_size=1))
@example(data=CONSTANT_COLOUR, shading="gouraud", specular="phong", viewer="local",
         stages={"ambient"})
def test_random_scenes_are_finite_bounded_and_agree_with_the_oracle(renderer_of, data, shading,
                                                                   specular, viewer, stages):
    scene = parse_scene(data, "<hypothesis>", Path("."))
    features = Features.from_scene(scene, stages, shading, specular, viewer)
    renderer = renderer_of(SIZE, SIZE)
    gpu = renderer.render_features(scene, features)
    assert np.isfinite(gpu).all()
    expected = oracle.render(scene, features, SIZE, SIZE, renderer.ctx.info["GL_SUBPIXEL_BITS"])
    assert np.isfinite(expected.image).all()
    # every term is ≥ 0; Gouraud's interpolation of vertex values in [0, largest] may round
    # them off by its rounding, for any vertex values (oracle/error.py: 32u of the largest
    # times 1 + the barycentrics' slopes, and 16u times the planes' levers from the
    # framebuffer's origin and from the triangle's farthest corner): at most its largest
    # over the pixels the oracle covers
    largest = largest_value(scene)
    fragments = expected.fragments
    slopes = np.abs(fragments.bary_dx).sum(axis=1) + np.abs(fragments.bary_dy).sum(axis=1)
    rounding = INTERPOLATE * (1 + slopes) + ORIGIN_INTERPOLATE * (fragments.origin_lever
                                                                  + fragments.anchor_lever)
    slack = largest * rounding.max(initial=0.0) if shading == "gouraud" else 0.0
    assert (gpu >= -slack).all()
    assert (gpu <= largest + slack).all()
    comparison = compare_with_oracle(gpu, renderer.read_depth(), expected)
    # small renders are mostly silhouette, so the 2 % rule is not asked of them here
    assert not comparison.outside.any() and not comparison.coverage_mismatch.any(), \
        comparison.summary()
