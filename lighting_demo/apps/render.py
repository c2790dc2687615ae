"""`lighting-demo render`: one scene, one stage set, to PNG and/or .npy."""
from __future__ import annotations

from ..display import Display
from ..errors import UserError
from ..features import decide, idle_stages
from ..gl.programs import ShaderFiles
from ..gl.renderer import Renderer
from ..images import npy_bytes, output_file, png_bytes, write_together
from ..scene import Scene


def render(scene: Scene, *, png=None, npy=None, size=None, shading=None, specular=None,
           viewer=None, stages=None, msaa=0, explain=False, shaders=None, encoding=None,
           exposure=None, say=print) -> None:
    shaders = ShaderFiles(shaders)   # checked before any work, and named by --explain
    png, npy = (output_file(path, option, suffix, scene.files) if path is not None else None
                for path, option, suffix in ((png, "-o", ".png"), (npy, "--npy", ".npy")))
    if png and npy and png.resolve() == npy.resolve():
        raise UserError(f"-o and --npy name the same file, {png}; give each its own")
    features, reasons = decide(scene, stages, shading, specular, viewer)
    display = Display.of(scene.render, encoding, exposure)
    for line in idle_stages(reasons, stages):
        say(f"note: {line}")
    if explain:
        say(f"features for {scene.name}:")
        for reason in reasons:
            say(f"  {reason}")
        say(f"shaders: {shaders.where}")
    width, height = size or (scene.render.width, scene.render.height)
    with Renderer(width, height, msaa=msaa, shaders=shaders) as renderer:
        image = renderer.render_features(scene, features)
    # both encoded, then written together: a failure leaves neither changed
    outputs = {path: data for path, data in ((png, png and png_bytes(image, display)),
                                             (npy, npy and npy_bytes(image))) if path}
    write_together(outputs)
    for path in outputs:
        shown = f", {display.label()}" if path == png else ""
        say(f"wrote {path} ({width}x{height}, {features.shading} shading{shown})")
