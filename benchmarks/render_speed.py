"""Issue 2's speed targets, measured side by side in one process (run: python benchmarks/render_speed.py).

1. A 512² Phong render of the ~20k-triangle sphere with 4 point lights, against a
   pass-through shader drawing the same mesh with the same float readback: ratio ≤ 1.5.
2. `lighting-demo render` of the default scene, cold (a new process), under 1.5 s.

Frames are timed with ctx.finish() around time.perf_counter() (timer queries mean nothing
on llvmpipe); the two renders alternate so that a noisy neighbour slows both alike.
"""
from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from lighting_demo import Renderer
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


def frame_time(renderer: Renderer, draw) -> float:
    renderer.ctx.finish()
    start = time.perf_counter()
    draw()  # ends with the float readback, which waits for the frame
    renderer.ctx.finish()
    return time.perf_counter() - start


def shader_ratio() -> tuple[float, float]:
    scene = four_light_sphere()
    with Renderer(512, 512) as renderer:
        phong = lambda: renderer.render(scene, shading="phong")
        baseline = lambda: renderer.render_passthrough(scene)
        for _ in range(5):  # warm-up: compile, upload, fault in the llvmpipe code
            phong(), baseline()
        times = {"phong": [], "passthrough": []}
        for _ in range(FRAMES):
            times["phong"].append(frame_time(renderer, phong))
            times["passthrough"].append(frame_time(renderer, baseline))
        print(f"backend {renderer.backend}, {renderer.gl.renderer}")
    return statistics.median(times["phong"]), statistics.median(times["passthrough"])


def cold_render() -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", "render", "-o",
                        str(Path(folder) / "default.png")], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    phong, baseline = shader_ratio()
    print(f"512² Phong, 4 point lights, 20k-triangle sphere: {phong * 1e3:.2f} ms; "
          f"pass-through: {baseline * 1e3:.2f} ms; ratio {phong / baseline:.2f} (target ≤ 1.5)")
    colds = [cold_render() for _ in range(3)]
    print(f"lighting-demo render of the default scene, cold: median {statistics.median(colds):.2f} s "
          f"of {', '.join(f'{c:.2f}' for c in colds)} (target < 1.5 s)")


if __name__ == "__main__":
    main()
