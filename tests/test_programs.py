"""Program variants on the GPU: compiled once per Features, built for every combination."""
from __future__ import annotations

from dataclasses import replace

import pytest

from lighting_demo import Features, Renderer, default_scene
from lighting_demo.gl import programs
from lighting_demo.gl.programs import ProgramCache, ShaderError, build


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
