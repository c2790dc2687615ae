"""The notebook widget's speed target (run: python benchmarks/widget_speed.py).

lighting_demo.Widget of the default scene at 640×480 with Phong shading, while a slider is
dragged: at least 15 frames per second on llvmpipe. The drag is simulated as the page makes
it: each frame the slider (red_plastic's n_s) takes a new value, which edits the scene and
syncs the other controls, and then get_frame renders and converts the picture; the time of
both is taken with ctx.finish() (Renderer.finish) before the clock is read. What jupyter_rfb
then spends encoding the frame (JPEG while the drag goes on) is timed on its own, as is the
click's explanation of a pixel.
"""
from __future__ import annotations

import statistics
import time

import numpy as np

FRAMES = 60


def main() -> None:
    from jupyter_rfb._utils import array2compressed

    from lighting_demo import Widget, default_scene
    widget = Widget(default_scene(), 640, 480, shading="phong")
    accordion = widget.panel.children[-1].children[0]
    box = accordion.children[accordion.titles.index("red_plastic")]
    slider = next(c for c in box.children if c.description == "n_s")
    widget.get_frame()   # the first frame compiles the variant; its time is not a frame's
    frames, encodings = [], []
    for value in np.linspace(4.0, 128.0, FRAMES + 5):
        start = time.perf_counter()
        slider.value = float(value)
        frame = widget.get_frame()
        widget.renderer.finish()
        frames.append(time.perf_counter() - start)
        start = time.perf_counter()
        array2compressed(frame, widget.quality)
        encodings.append(time.perf_counter() - start)
    start = time.perf_counter()
    widget.explain(320, 240)
    explained = time.perf_counter() - start
    print(f"\nrenderer: {widget.renderer.gl.renderer}")
    rate = 1.0 / statistics.median(frames[5:])
    print(f"widget, default scene, 640×480, phong, n_s slider dragged: {rate:.1f} frames per "
          f"second (target ≥ 15)")
    print(f"jupyter_rfb's JPEG encoding of a frame (quality {widget.quality}): "
          f"{statistics.median(encodings[5:]) * 1e3:.1f} ms; a click's explanation: "
          f"{explained * 1e3:.0f} ms")
    widget.close()


if __name__ == "__main__":
    main()
