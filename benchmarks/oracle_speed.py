"""The oracle's speed target (run: python benchmarks/oracle_speed.py).

The oracle's 512² Phong render of the default scene, in float64 on the CPU: under 1 s on
2 cores. It runs side by side with the GPU render of the same scene, alternating, so the
ratio holds even when a noisy neighbour slows both; the oracle's own stages are timed too.
"""
from __future__ import annotations

import statistics
import time

from lighting_demo import Features, Renderer, default_scene, oracle
from lighting_demo.oracle.raster import View, eye_meshes, rasterise

RUNS = 7


def timed(work) -> float:
    start = time.perf_counter()
    work()
    return time.perf_counter() - start


def main() -> None:
    scene = default_scene()
    features = Features.from_scene(scene, shading="phong")
    times = {"oracle": [], "gpu": [], "rasterise": []}
    with Renderer(512, 512) as renderer:
        for _ in range(2):   # warm-up: mesh loading and caches, the program variant
            oracle.render(scene, features, 512, 512), renderer.render_features(scene, features)
        for _ in range(RUNS):
            times["oracle"].append(timed(lambda: oracle.render(scene, features, 512, 512)))
            times["gpu"].append(timed(lambda: (renderer.render_features(scene, features),
                                               renderer.finish())))
            times["rasterise"].append(timed(lambda: rasterise(
                eye_meshes(scene), View.of(scene.camera, 512, 512))))
        print(f"backend {renderer.backend}, {renderer.gl.renderer}")
    o, g, r = (statistics.median(times[k]) for k in ("oracle", "gpu", "rasterise"))
    print(f"oracle, 512² Phong of the default scene: {o:.3f} s (target < 1 s), of which "
          f"rasterising {r:.3f} s; GPU render {g * 1e3:.1f} ms; oracle/GPU {o / g:.0f}×")


if __name__ == "__main__":
    main()
