"""Issue 2's speed targets, measured side by side in one process (run: python benchmarks/render_speed.py).

1. A 512² Phong render of the ~20k-triangle sphere with 4 point lights, against a
   pass-through shader drawing the same mesh with the same float readback: ratio ≤ 1.5.
   The renderer skips the back faces of a closed mesh seen from outside (the same image);
   the ratios are reported with that culling on both sides and against a pass-through that
   draws every triangle.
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


def uncull(renderer: Renderer, draw):
    """`draw` with back-face culling off: every triangle of the mesh is drawn."""
    def whole():
        renderer.cull = False
        try:
            return draw()
        finally:
            renderer.cull = True
    return whole


def shader_times() -> dict[str, float]:
    """Median frame times: Phong and pass-through, each with the renderer's culling of the
    closed sphere's back faces and with every triangle drawn."""
    scene = four_light_sphere()
    with Renderer(512, 512) as renderer:
        phong = lambda: renderer.render(scene, shading="phong")
        baseline = lambda: renderer.render_passthrough(scene)
        draws = {"phong": phong, "passthrough": baseline,
                 "phong, every triangle": uncull(renderer, phong),
                 "passthrough, every triangle": uncull(renderer, baseline)}
        for _ in range(5):  # warm-up: compile, upload, fault in the llvmpipe code
            for draw in draws.values():
                draw()
        times = {name: [] for name in draws}
        for _ in range(FRAMES):   # interleaved, so a noisy neighbour slows all alike
            for name, draw in draws.items():
                times[name].append(frame_time(renderer, draw))
        print(f"backend {renderer.backend}, {renderer.gl.renderer}")
    return {name: statistics.median(t) for name, t in times.items()}


def cold_render() -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", "render", "-o",
                        str(Path(folder) / "default.png")], check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    t = shader_times()
    for name, value in t.items():
        print(f"512² {name} (20k-triangle sphere, 4 point lights): {value * 1e3:.2f} ms")
    print(f"ratio Phong / pass-through, both culled: {t['phong'] / t['passthrough']:.2f}; "
          f"Phong culled / pass-through drawing every triangle: "
          f"{t['phong'] / t['passthrough, every triangle']:.2f}; both drawing every triangle: "
          f"{t['phong, every triangle'] / t['passthrough, every triangle']:.2f} (target ≤ 1.5)")
    colds = [cold_render() for _ in range(3)]
    print(f"lighting-demo render of the default scene, cold: median {statistics.median(colds):.2f} s "
          f"of {', '.join(f'{c:.2f}' for c in colds)} (target < 1.5 s)")


if __name__ == "__main__":
    main()
