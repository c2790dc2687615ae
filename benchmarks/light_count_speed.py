"""What each further light costs, by kind, measured side by side in one process (run:
python benchmarks/light_count_speed.py).

Time should grow no faster than linearly in the number of lights. With one loop over a
kind's lights, Mesa stopped unrolling it from 10 point lights (8 spotlights) on, and every
light then cost about 1.7 times as much; the program builder splits illuminate.glsl's loop
of each kind into runs of 4 instead (gl/programs.py, split_light_loops). This prints, for
point, directional and spot lights, the 512² Phong frame time of the 20k-triangle sphere for
1 to 16 lights, and the cost of a light below and above 8: the two should be about equal.
The lights are the first n of one fixed set of 16, so that adding one adds a light and moves
none. It also prints how long the slowest variant to build, the depth-peeling Phong one with
32 spotlights (the most a scene may have, in eight runs of the largest body), takes to
compile.

Frames are timed with ctx.finish() (timer queries mean nothing on llvmpipe), all the counts
of a kind frame by frame in turn, so that a noisy neighbour slows them alike.
"""
from __future__ import annotations

import time
from dataclasses import replace

import numpy as np

from lighting_demo import Features, Renderer
from lighting_demo.apps.bench import bench_scene
from lighting_demo.apps.timing import side_by_side
from lighting_demo.models import bundled_path
from lighting_demo.scene import Light, Material, SceneObject

FRAMES = 15
COUNTS = (1, 2, 4, 8, 9, 10, 12, 16)


def lights(kind: str, count: int) -> tuple[Light, ...]:
    """The first `count` of 16 lights of one kind round the sphere, each aimed at it."""
    out = []
    for a in np.linspace(0.0, 2 * np.pi, 16, endpoint=False)[:count]:
        where = np.array([3.0 * np.cos(a), 2.0 * np.sin(2 * a), 3.0 + np.sin(a)])
        toward = tuple(-where / np.linalg.norm(where))
        out.append(Light(kind, intensity=(0.2, 0.2, 0.2), attenuation=(1.0, 0.05, 0.01),
                         position=None if kind == "directional" else tuple(where),
                         direction=None if kind == "point" else toward,
                         cutoff=40.0, exponent=2.0))
    return tuple(out)


def frame_times(renderer: Renderer, kind: str) -> dict[int, float]:
    works = {}
    for count in COUNTS:
        scene = replace(bench_scene(bundled_path("sphere")), lights=lights(kind, count))
        features = Features.from_scene(scene, None, "phong", "phong", "local")
        works[count] = (lambda s=scene, f=features:
                        (renderer.render_features(s, f), renderer.finish()))
    return side_by_side(works, FRAMES)


def peeling_compile_seconds() -> float:
    """The first render of a glass sphere before a wall with 32 spotlights through the
    depth-peeling Phong variant: almost all of it is compiling that variant."""
    base = bench_scene(bundled_path("sphere"))
    scene = replace(base, lights=lights("spot", 16) * 2, materials={
        "m": base.materials["m"], "glass": Material("glass", kd=(0.2, 0.4, 0.9), kt=(0.6,) * 3)},
        objects=(SceneObject("glass", bundled_path("sphere"), "glass"),
                 SceneObject("wall", bundled_path("cube"), "m", translate=(0.0, 0.0, -2.0),
                             scale=(3.0, 3.0, 0.2))))
    stages = ("ambient", "diffuse", "specular", "radial", "angular", "transparency")
    with Renderer(32, 32) as renderer:
        start = time.perf_counter()
        renderer.render(scene, shading="phong", stages=stages)
        return time.perf_counter() - start


def main() -> None:
    with Renderer(512, 512) as renderer:
        print(f"backend {renderer.backend}, {renderer.gl.renderer}; 512², Phong, 20k triangles")
        for kind in ("point", "directional", "spot"):
            ms = frame_times(renderer, kind)
            print(f"{kind:>11}: " + "  ".join(f"{n}: {ms[n]:.1f}" for n in COUNTS) + " ms")
            below = (ms[8] - ms[1]) / 7
            above = (ms[16] - ms[8]) / 8
            print(f"{'':>11}  a light costs {below:.2f} ms from 1 to 8, {above:.2f} ms from 8 "
                  f"to 16: ratio {above / below:.2f} (linear: about 1)")
    print(f"the depth-peeling Phong variant with 32 spotlights: first render "
          f"{peeling_compile_seconds():.1f} s")


if __name__ == "__main__":
    main()
