"""No leaks: a thousand renders of changing scenes, stages and shading in one
process, as an hour of toggling in class; the GL objects the renderer holds and the process's
memory stay flat."""
from __future__ import annotations

import itertools
from dataclasses import replace

import pytest

from lighting_demo import Features, Renderer, default_scene
from lighting_demo.scene import SHADINGS, STAGES


def resident_megabytes() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * 4096 / 2**20


def held(renderer: Renderer) -> int:
    """The GL objects the renderer keeps between renders."""
    return len(renderer.programs) + len(renderer._vertex_arrays) + len(renderer._meshes)


@pytest.mark.slow
def test_a_thousand_renders_hold_a_bounded_set_of_gl_objects_and_memory(backend):
    base = default_scene()
    glass = replace(base, materials={**base.materials, "gold": replace(
        base.materials["gold"], kt=(0.5, 0.5, 0.5))})
    scene_env = replace(glass, render=replace(glass.render, environment="scene"))
    scenes = [base, glass, scene_env]
    stage_sets = [STAGES[:k] for k in range(1, len(STAGES) + 1)] + [("diffuse",), ("specular",)]
    choices = list(itertools.product(scenes, stage_sets, SHADINGS, ("phong", "blinn")))
    with Renderer(24, 24, backend=backend) as renderer:
        counts, memory = [], []
        for k in range(1000):
            scene, stages, shading, specular = choices[k % len(choices)]
            moved = replace(scene, camera=replace(scene.camera, eye=(0.5 + 0.001 * k, 2.2, 5.5)))
            renderer.render_features(moved, Features.from_scene(moved, stages, shading, specular))
            if k % 100 == 99:
                counts.append(held(renderer))
                memory.append(resident_megabytes())
        assert renderer.ctx.error == "GL_NO_ERROR"
    # the program cache is bounded (32 variants), and with it the vertex arrays
    assert max(counts) <= 32 + 32 * len(base.objects) + 8
    assert counts[-1] <= counts[2], "nothing accumulates once every variant has been seen"
    # a few megabytes of allocator noise at most, not a leak per render: over the last 700
    # renders 25 MB is 36 KB a render, so a program compiled anew for each (llvmpipe keeps
    # its machine code, far more) fails it; the GL objects themselves are counted above
    assert memory[-1] - memory[2] < 25, memory


def test_many_mesh_files_keep_at_most_the_mesh_cache_on_the_gpu(tmp_path, backend):
    """A session that renders more distinct mesh files than the cache holds: the least
    recently used meshes' buffers and vertex arrays are released, and a mesh evicted and
    drawn again renders as before."""
    import numpy as np
    import trimesh

    from lighting_demo.gl import renderer as gl_renderer
    from lighting_demo.scene import SceneObject
    capacity = 4
    scene = default_scene()
    paths = []
    for k in range(capacity + 3):
        paths.append(tmp_path / f"box_{k}.ply")
        trimesh.creation.box(extents=(1.0 + 0.1 * k,) * 3).export(paths[-1])

    def with_mesh(path):
        return replace(scene, objects=(SceneObject(path.name, path, "gold"),))
    with Renderer(32, 32, backend=backend) as renderer:
        original = gl_renderer.MESH_CAPACITY
        gl_renderer.MESH_CAPACITY = capacity
        try:
            first = renderer.render(with_mesh(paths[0]))
            buffers = renderer._meshes[next(iter(renderer._meshes))][1:]
            for path in paths[1:]:
                renderer.render(with_mesh(path))
                assert len(renderer._meshes) <= capacity
                assert len(renderer._vertex_arrays) <= capacity
            # moderngl swaps a released object's handle for an InvalidObject
            assert all(type(buffer.mglo).__name__ == "InvalidObject" for buffer in buffers)
            again = renderer.render(with_mesh(paths[0]))
        finally:
            gl_renderer.MESH_CAPACITY = original
        assert renderer.ctx.error == "GL_NO_ERROR"
    assert np.array_equal(first, again)


def test_an_edited_mesh_file_is_drawn_anew_by_the_same_renderer(tmp_path, backend):
    """The renderer kept the buffers of a mesh file after the file changed (a teacher editing
    a model between renders): its cache is keyed by the file's modification time too."""
    import os

    import numpy as np
    import trimesh

    from lighting_demo.scene import SceneObject
    path = tmp_path / "edit_me.ply"
    trimesh.creation.icosphere(1).export(path)
    scene = replace(default_scene(), objects=(SceneObject(path.name, path, "gold"),))
    with Renderer(32, 32, backend=backend) as renderer:
        sphere = renderer.render(scene)
        trimesh.creation.box(extents=(1.5, 1.5, 1.5)).export(path)
        modified = os.stat(path).st_mtime_ns
        os.utime(path, ns=(modified + 10**9, modified + 10**9))   # a later time, surely
        box = renderer.render(scene)
    with Renderer(32, 32, backend=backend) as fresh:
        assert np.array_equal(box, fresh.render(scene))
    assert not np.array_equal(box, sphere)
