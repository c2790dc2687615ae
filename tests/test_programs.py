"""Program variants on the GPU: compiled once per Features, built for every combination."""
from __future__ import annotations

import re
from dataclasses import replace

import pytest

from lighting_demo import Features, Renderer, default_scene
from lighting_demo.gl import programs
from lighting_demo.gl.programs import (ProgramCache, ShaderError, build, expand, program_source,
                                       split_light_loops)

POINT_LOOP = "    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) I += point_light(i, P, N, V);"


def test_the_cache_compiles_each_variant_once(backend):
    scene = default_scene()
    with Renderer(32, 32, backend=backend) as renderer:   # its own cache: no earlier variants
        cache = renderer.programs
        renderer.render(scene, shading="flat", stages=("ambient", "diffuse"))
        renderer.render(scene, shading="flat", stages=("diffuse", "ambient"))
        renderer.render(scene, shading="flat", stages=("ambient", "diffuse"), viewer="infinite")
        assert cache.builds == 1   # the viewer does not matter without specular
        renderer.render(scene, shading="flat", stages=("ambient", "diffuse", "specular"))
        assert cache.builds == 2


def test_the_cache_is_bounded_and_releases_what_it_evicts(renderer_of):
    ctx = renderer_of(32, 32).ctx
    cache = ProgramCache(ctx, capacity=2)
    base = Features.from_scene(default_scene())
    variants = [replace(base, num_point_lights=n) for n in (1, 2, 3)]
    with ctx:
        for features in variants:
            cache.get(features)
        assert len(cache) == 2 and cache.builds == 3
        cache.get(variants[0])
        assert cache.builds == 4   # it had been evicted
        cache.release()


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_every_combination_of_stages_builds(renderer_of, shading):
    ctx = renderer_of(32, 32).ctx
    for specular in (None, "phong", "blinn"):
        for viewer in ("local", "infinite"):
            for radial in (False, True):
                for counts in ((0, 0, 0), (2, 1, 0), (1, 0, 2)):
                    features = Features(shading, True, True, specular,
                                        viewer if specular else None, radial, *counts)
                    with ctx:
                        build(ctx, shading, features.defines()).release()


def test_a_compile_error_names_the_chunk_file(renderer_of, monkeypatch):
    ctx = renderer_of(32, 32).ctx
    real = programs.chunk
    monkeypatch.setattr(programs, "chunk", lambda name: real(name).replace(
        "return ka * Ia;", "return ka * Ia") if name == "lighting.glsl" else real(name))
    with ctx, pytest.raises(ShaderError, match=r"lighting\.glsl:\d+"):
        build(ctx, "phong", Features.from_scene(default_scene()).defines())


def test_an_error_inside_an_expression_names_its_chunk_and_line(renderer_of, monkeypatch):
    """Mesa gives such an error source number 0 (phong.vert's) whatever the #line said."""
    ctx = renderer_of(32, 32).ctx
    real = programs.chunk
    text = real("lighting.glsl")
    line = text[:text.index("return ka * Ia;")].count("\n") + 1
    monkeypatch.setattr(programs, "chunk", lambda name: real(name).replace(
        "return ka * Ia;", "return ka * Ib;") if name == "lighting.glsl" else real(name))
    with ctx, pytest.raises(ShaderError, match=rf"(?m)^lighting\.glsl:{line}\(\d+\): error: `Ib' "
                                               "undeclared"):
        build(ctx, "phong", Features.from_scene(default_scene()).defines())


def test_a_light_loop_is_split_into_runs_of_four_on_its_own_line():
    split = split_light_loops("x;\n" + POINT_LOOP + "\ny;", {"NUM_POINT_LIGHTS": 10})
    assert split == ("x;\n    for (int i = 0; i < 4; ++i) I += point_light(i, P, N, V);"
                     " for (int i = 4; i < 8; ++i) I += point_light(i, P, N, V);"
                     " for (int i = 8; i < 10; ++i) I += point_light(i, P, N, V);\ny;")
    assert split_light_loops(POINT_LOOP, {"NUM_POINT_LIGHTS": 4}) == \
        "    for (int i = 0; i < 4; ++i) I += point_light(i, P, N, V);"
    assert split_light_loops(POINT_LOOP, {"NUM_POINT_LIGHTS": 0}) == "    "   # no empty loop


def test_the_uber_shader_and_a_loop_with_a_block_keep_their_loop():
    uber = {"NUM_POINT_LIGHTS": "u_num_point_lights"}   # a uniform's name: known at run time
    assert split_light_loops(POINT_LOOP, uber) == POINT_LOOP
    block = "    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {\n        I += f(i);\n    }"
    assert split_light_loops(block, {"NUM_POINT_LIGHTS": 9}) == block
    naive = program_source("naive_phong", {"NUM_POINT_LIGHTS": 9})["fragment_shader"][0]
    assert "for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {" in naive   # the plain-loop baseline


def test_a_variant_splits_each_kind_of_light_loop_and_changes_no_other_line():
    runs = {"point": (9, 3), "directional": (4, 1), "spot": (6, 2)}   # kind: (count, runs)
    features = Features("phong", True, True, "phong", "local", True,
                        *(count for count, _ in runs.values()))
    lines = expand("illuminate.glsl")[0].splitlines()
    split = split_light_loops("\n".join(lines), features.defines()).splitlines()
    assert len(split) == len(lines)
    for kind, (count, loops) in runs.items():
        k = next(k for k, line in enumerate(lines) if f"i < NUM_{kind.upper()}_LIGHTS" in line)
        assert split[k].count("for (int i = ") == loops
        assert split[k].endswith(f"; i < {count}; ++i) I += {lines[k].split(' I += ')[1]}")
        split[k] = lines[k]
    assert split == lines   # and no other line changed
    for program in ("flat", "gouraud", "phong"):   # program_source splits them in every stage
        assert not any("i < NUM_" in source
                       for source, _ in program_source(program, features.defines()).values())


def _error_line(ctx, monkeypatch, old: str, new: str) -> str:
    """The `illuminate.glsl:LINE` a compile error names, after `old` is replaced by `new`."""
    real = programs.chunk
    assert old in real("illuminate.glsl")
    monkeypatch.setattr(programs, "chunk", lambda name: real(name).replace(old, new)
                        if name == "illuminate.glsl" else real(name))
    features = Features("phong", True, True, "phong", "local", True, 9, 4, 6)
    with ctx, pytest.raises(ShaderError) as error:
        build(ctx, "phong", features.defines())
    return re.search(r"illuminate\.glsl:(\d+)", str(error.value))[1]


@pytest.mark.parametrize("old, new", [
    ("I += spot_light(i, P, N, V);", "I += spot_light(i, P, N, V) V;"),   # in a split loop
    ("return illuminate(P, N);", "return illuminate(P, N) N;"),   # below a skipped #include
])
def test_a_compile_error_names_its_line_of_illuminate_glsl(renderer_of, monkeypatch, old, new):
    lines = programs.chunk("illuminate.glsl").splitlines()
    line = next(n for n, text in enumerate(lines, start=1) if old in text)
    assert _error_line(renderer_of(32, 32).ctx, monkeypatch, old, new) == str(line)
