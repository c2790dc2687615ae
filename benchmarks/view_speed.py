"""The live window's speed targets (run: python benchmarks/view_speed.py; it starts Xvfb if there is no
display).

1. `lighting-demo view` of the default scene at 1280×720: at least 30 frames per second on
   llvmpipe. Each frame is drawn, finished (ctx.finish()) and swapped, as the window loop does.
2. The overlay (its text and the light markers) costs little: its frames beside frames
   without it, taken in turn in one process, as a ratio of their medians.
3. `lighting-demo step` of the default scene: under 5 s, in a new process.
"""
from __future__ import annotations

import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

FRAMES = 60


def frames_per_second() -> dict[str, float]:
    from pyglet.window import key
    from lighting_demo import default_scene
    from lighting_demo.apps.view import Viewer
    viewer = Viewer(default_scene(), 1280, 720)
    viewer.overlay_shown = False   # the frames themselves; overlay_cost() times the overlay
    rates = {}
    for shading, symbol in (("phong", key.P), ("gouraud", key.G), ("flat", key.F)):
        viewer.window.dispatch_event("on_key_press", symbol, 0)
        viewer.window.dispatch_pending_events()
        times = []
        for _ in range(FRAMES + 5):
            start = time.perf_counter()
            viewer.window.dispatch_events()
            viewer.draw()
            viewer.window.flip()
            times.append(time.perf_counter() - start)
        rates[shading] = 1.0 / statistics.median(times[5:])
    print(f"renderer: {viewer.renderer.gl.renderer}")
    viewer.close()
    return rates


def overlay_cost() -> float:
    """Median frame time with the overlay over that without, frames taken in turn."""
    from lighting_demo import default_scene
    from lighting_demo.apps.view import Viewer
    viewer = Viewer(default_scene(), 1280, 720)
    viewer.draw()   # compiles the variant
    times = {True: [], False: []}
    for k in range(2 * FRAMES):
        viewer.overlay_shown = k % 2 == 0
        start = time.perf_counter()
        viewer.window.dispatch_events()
        viewer.draw()
        viewer.window.flip()
        times[viewer.overlay_shown].append(time.perf_counter() - start)
    viewer.close()
    return statistics.median(times[True]) / statistics.median(times[False])


def step_time() -> float:
    with tempfile.TemporaryDirectory() as folder:
        start = time.perf_counter()
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", "step", "-o", folder],
                       check=True, capture_output=True)
        return time.perf_counter() - start


def main() -> None:
    server = None
    if not os.environ.get("DISPLAY"):
        number = next(n for n in range(91, 200) if not Path(f"/tmp/.X11-unix/X{n}").exists())
        server = subprocess.Popen(["Xvfb", f":{number}", "-screen", "0", "1600x900x24"],
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        os.environ["DISPLAY"] = f":{number}"
        time.sleep(1.0)
    try:
        for shading, rate in frames_per_second().items():
            print(f"view, default scene, 1280×720, {shading}: {rate:.1f} frames per second"
                  + (" (target ≥ 30)" if shading == "phong" else ""))
        print(f"view, default scene, 1280×720, phong: the overlay's frames take "
              f"{overlay_cost():.2f}× those without it")
    finally:
        if server:
            server.terminate()
    runs = [step_time() for _ in range(3)]
    print(f"step, default scene, cold: median {statistics.median(runs):.2f} s of "
          f"{', '.join(f'{r:.2f}' for r in runs)} (target < 5 s)")


if __name__ == "__main__":
    main()
