"""Features decide the program: variants differ exactly where the scene's needs differ."""
from __future__ import annotations

import re
from dataclasses import replace
from importlib.resources import files

import pytest

from lighting_demo import Features, default_scene
from lighting_demo.features import DEFINE_NAMES, decide, idle_stages, parse_stages
from lighting_demo.errors import UserError
from lighting_demo.gl.programs import PROGRAMS, expand, preamble
from lighting_demo.scene import Light

ALL = ("ambient", "diffuse", "specular", "radial", "angular")


def only_lights(scene, *types):
    return replace(scene, lights=tuple(l for l in scene.lights if l.type in types))


def test_the_default_scene_calls_for_every_lighting_stage():
    f = Features.from_scene(default_scene())
    assert (f.ambient, f.diffuse, f.specular, f.viewer, f.radial, f.angular) == \
        (True, True, "phong", "local", True, True)
    assert (f.num_point_lights, f.num_directional_lights, f.num_spot_lights) == (1, 1, 1)


def test_no_spotlight_compiles_no_spotlight_code():
    f = Features.from_scene(only_lights(default_scene(), "point", "directional"))
    assert not f.angular and f.num_spot_lights == 0
    assert f.defines()["NUM_SPOT_LIGHTS"] == 0


def test_stages_asked_for_by_name_with_nothing_to_do_are_named_with_the_reason():
    """`--stages angular,refraction` on a scene with no spotlight and nothing transparent: both
    are left out, and said to be (check once printed "within the bound" for them)."""
    scene = only_lights(default_scene(), "point", "directional")

    def idle(stages):
        return idle_stages(decide(scene, stages)[1], stages)
    assert idle(("ambient", "angular", "refraction")) == [
        "angular: not compiled (the scene has no lit spotlight)",
        "refraction: not compiled (it needs the transparency stage, which is off)"]
    assert idle(("ambient", "diffuse")) == []
    assert idle(None) == []   # all the scene calls for: nothing was asked by name
    # the default scene has attenuation and a spotlight: without a lit term, that is why
    unlit = "not compiled (diffuse and specular are off: no light's term to attenuate)"
    assert idle_stages(decide(default_scene(), ("radial", "angular"))[1],
                       ("radial", "angular")) == [f"radial: {unlit}", f"angular: {unlit}"]


def test_only_directional_lights_compile_no_attenuation():
    f = Features.from_scene(only_lights(default_scene(), "directional"))
    assert not f.radial and not f.angular and f.num_point_lights == 0


def test_unit_attenuation_everywhere_compiles_no_attenuation():
    scene = default_scene()
    scene = replace(scene, lights=tuple(replace(l, attenuation=(1.0, 0.0, 0.0))
                                        for l in scene.lights))
    assert not Features.from_scene(scene).radial


def test_ks_zero_everywhere_compiles_no_specular_and_no_viewer():
    scene = default_scene()
    matte = {name: replace(m, ks=(0.0, 0.0, 0.0)) for name, m in scene.materials.items()}
    f = Features.from_scene(replace(scene, materials=matte))
    assert f.specular is None and f.viewer is None
    # with no specular term, viewer and model no longer change the program
    assert Features.from_scene(replace(scene, materials=matte), specular="blinn",
                               viewer="infinite") == f


def test_angular_off_counts_spotlights_as_point_lights():
    f = Features.from_scene(default_scene(), stages=("diffuse",))
    assert (f.num_point_lights, f.num_spot_lights, f.angular) == (2, 0, False)
    groups = f.light_groups(default_scene())
    assert [l.type for l in groups["point"]] == ["point", "spot"] and not groups["spot"]


def test_dark_lights_are_left_out():
    scene = default_scene()
    dark = replace(scene, lights=scene.lights + (Light("point", intensity=(0.0, 0.0, 0.0),
                                                       position=(0.0, 1.0, 0.0)),))
    assert Features.from_scene(dark) == Features.from_scene(scene)


def test_stages_that_are_off_change_the_variant_and_each_other_choice_does_too():
    scene = default_scene()
    variants = {Features.from_scene(scene, stages=ALL[:n]) for n in range(1, len(ALL) + 1)}
    variants |= {Features.from_scene(scene, shading=s) for s in ("flat", "gouraud", "phong")}
    variants |= {Features.from_scene(scene, specular="blinn"),
                 Features.from_scene(scene, viewer="infinite")}
    assert len(variants) == 5 + 2 + 2   # phong with all stages appears twice


def test_explain_gives_a_reason_for_every_stage():
    _, reasons = decide(only_lights(default_scene(), "directional"))
    text = "\n".join(reasons)
    for stage in ("ambient", "diffuse", "specular", "radial", "angular", "transparency"):
        assert re.search(rf"^{stage}: ", text, re.MULTILINE), stage
    assert "radial: not compiled (no lit point or spot light" in text
    assert "angular: not compiled (the scene has no lit spotlight)" in text


def test_stage_list_parsing():
    assert parse_stages("specular, ambient") == ("ambient", "specular")
    with pytest.raises(UserError, match="unknown stage 'difuse'"):
        parse_stages("ambient,difuse")


def test_defines_are_exactly_the_names_the_shaders_test():
    """Every name in an #if is a define, and every define is used: in an #if, or (the switches
    the uber-shader makes uniforms) in a run-time test, a loop bound or an array size."""
    in_if, anywhere = set(), set()
    for program in PROGRAMS.values():
        for name in filter(None, program):
            source, _ = expand(name)
            for line in re.findall(r"^\s*#(?:el)?if\b(.*)$", source, re.MULTILINE):
                in_if |= set(re.findall(r"[A-Z_][A-Z0-9_]+", line))
            anywhere |= set(re.findall(r"\b[A-Z][A-Z0-9_]+\b", source))
    assert in_if <= DEFINE_NAMES
    assert DEFINE_NAMES <= anywhere | in_if


def test_the_uber_shader_makes_the_switches_uniforms():
    from lighting_demo.features import RUNTIME_SWITCHES, UBER_MAX_LIGHTS
    features = replace(Features.from_scene(default_scene()), uber=True)
    defines = features.defines()
    assert all(defines[name] == f"u_{name.lower()}" for name in RUNTIME_SWITCHES)
    assert defines["MAX_POINT_LIGHTS"] == UBER_MAX_LIGHTS
    text = preamble(defines)
    assert "uniform int u_stage_diffuse;\n#define STAGE_DIFFUSE u_stage_diffuse" in text


def test_an_unknown_define_is_an_error():
    with pytest.raises(ValueError, match="STAGE_AMBEINT"):
        preamble({"STAGE_AMBEINT": 1})


def test_includes_are_spliced_once_with_line_directives():
    source, names = expand("gouraud.vert")
    # (chunks behind an #if are spliced too: the GLSL preprocessor drops what a variant skips)
    assert names == ["gouraud.vert", "transform_pars.glsl", "illuminate.glsl", "lighting.glsl",
                     "illumination_pars.glsl", "transparency_pars.glsl", "environment.glsl"]
    assert "#include" not in source
    assert source.count("vec3 f_radatten") == 0 and source.count("float f_radatten(") == 1
    assert files("lighting_demo.shaders").joinpath("lighting.glsl").is_file()
