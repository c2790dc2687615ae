"""The renderer's speed targets, measured side by side in one process (run: python benchmarks/render_speed.py).

1. A 512² Phong render of the ~20k-triangle sphere with 4 point lights, against a
   pass-through shader drawing the same mesh with the same float readback: ratio ≤ 1.5.
   The renderer skips the back faces of a closed mesh seen from outside (the same image);
   the ratios are reported with that culling on both sides and against a pass-through that
   draws every triangle.
2. `lighting-demo render` of the default scene, cold (a new process), under 1.5 s.

Frames are timed with ctx.finish() around time.perf_counter() (timer queries mean nothing
on llvmpipe); the renders alternate frame by frame so that a noisy neighbour slows all alike.
A naive Phong shader (the same sum as one plain loop, no stages, no guards) shows what the
lighting itself costs on this GPU, and its rate on the low-polygon sphere's large triangles
estimates the least a Phong shader could take (lighting_demo.apps.bench).
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from lighting_demo import Renderer
from lighting_demo.apps.bench import full_block_phong_over_pass_through
from lighting_demo.apps.timing import side_by_side
from lighting_demo.models import bundled_path
from lighting_demo.scene import Camera, Light, Material, Scene, SceneObject

FRAMES = 40


def four_light_sphere() -> Scene:
    positions = [(3.0, 3.0, 4.0), (-3.0, 2.0, 4.0), (0.0, -3.0, 3.0), (0.0, 4.0, -2.0)]
    return Scene(
        ambient=(0.1, 0.1, 0.1),
        camera=Camera(eye=(0.0, 0.0, 3.0)),
        lights=tuple(Light("point", position=p, intensity=(0.5, 0.5, 0.5),
                           attenuation=(1.0, 0.05, 0.01)) for p in positions),
        materials={"m": Material("m", kd=(0.8, 0.2, 0.2), ks=(0.5, 0.5, 0.5), ns=32.0)},
        objects=(SceneObject("sphere", bundled_path("sphere"), "m"),),
    )


def uncull(renderer: Renderer, draw):
    """`draw` with back-face culling off: every triangle of the mesh is drawn."""
    def whole():
        renderer.cull = False
        try:
            return draw()
        finally:
            renderer.cull = True
    return whole


def shader_times() -> tuple[dict[str, float], float]:
    """Median frame times (ms): Phong, the naive Phong shader and the pass-through, with the
    renderer's culling of the closed sphere's back faces, and Phong and pass-through with
    every triangle drawn; and the full-block estimate of the least a Phong shader could take,
    over the pass-through."""
    scene = four_light_sphere()
    with Renderer(512, 512) as renderer:
        def framed(draw):   # ends with the float readback, which waits for the frame
            return lambda: (renderer.finish(), draw(), renderer.finish())
        phong = lambda: renderer.render(scene, shading="phong")
        baseline = lambda: renderer.render_baseline(scene)
        draws = {"phong": phong, "naive phong": lambda: renderer.render_baseline(scene, "naive_phong"),
                 "passthrough": baseline, "phong, every triangle": uncull(renderer, phong),
                 "passthrough, every triangle": uncull(renderer, baseline)}
        times = side_by_side({name: framed(draw) for name, draw in draws.items()}, FRAMES)
        full_block = full_block_phong_over_pass_through(renderer, scene, FRAMES)
        print(f"backend {renderer.backend}, {renderer.gl.renderer}")
    return times, full_block


def cold_render() -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", "render", "-o",
                        str(Path(folder) / "default.png")], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    t, full_block = shader_times()
    for name, value in t.items():
        print(f"512² {name} (20k-triangle sphere, 4 point lights): {value:.2f} ms")
    print(f"ratio Phong / pass-through, both culled: {t['phong'] / t['passthrough']:.2f}; "
          f"Phong culled / pass-through drawing every triangle: "
          f"{t['phong'] / t['passthrough, every triangle']:.2f}; both drawing every triangle: "
          f"{t['phong, every triangle'] / t['passthrough, every triangle']:.2f} (target ≤ 1.5)")
    print(f"the naive Phong shader / pass-through: {t['naive phong'] / t['passthrough']:.2f}; "
          f"Phong / naive Phong: {t['phong'] / t['naive phong']:.2f}")
    print(f"the naive Phong shader at the rate of full blocks of pixels / pass-through: "
          f"{full_block:.2f} (an estimate of the least a Phong shader could take here)")
    colds = [cold_render() for _ in range(3)]
    print(f"lighting-demo render of the default scene, cold: median {statistics.median(colds):.2f} s "
          f"of {', '.join(f'{c:.2f}' for c in colds)} (target < 1.5 s)")


if __name__ == "__main__":
    main()
