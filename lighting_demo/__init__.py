"""lighting_demo: the lighting-model lecture as switchable GLSL stages, checked pixel by pixel.

    import lighting_demo
    scene = lighting_demo.default_scene()           # or lighting_demo.load_scene("my.toml")
    with lighting_demo.Renderer(512, 512) as r:
        image = r.render(scene, shading="phong", stages=("ambient", "diffuse"))
    lighting_demo.Image(image)                      # shows itself in a notebook
    for step in lighting_demo.steps(scene):         # the stages one at a time
        step.image, step.formula, step.parameters
    lighting_demo.Widget(scene)                     # live in a notebook, with its controls
"""
from __future__ import annotations

import importlib

from .errors import ContextError, SceneError, UserError

# Imported when first used (PEP 562): `import lighting_demo` stays light, so the command
# line can take charge of Ctrl-C before trimesh's imports (which swallow it) run.
_LAZY = {"Features": ".features", "Renderer": ".gl.renderer", "Image": ".images",
         "Images": ".images", "STAGES": ".lecture", "Scene": ".scene", "default_scene": ".scene",
         "load_scene": ".scene", "Widget": ".widget"}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name], __name__), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'lighting_demo' has no attribute {name!r}")


def steps(scene, **choices):
    """The lecture's stages one at a time (see apps/step.py): a list of Step, each with its
    `.image` (shown inline in a notebook), `.difference`, `.formula` and `.parameters`."""
    from .apps.step import steps as make
    return make(scene, **choices)


def from_pyrender(scene, width: int = 512, height: int = 512):
    """A pyrender.Scene as a lighting_demo Scene (the mapping: pyrender_bridge.py)."""
    from .pyrender_bridge import from_pyrender as convert
    return convert(scene, width, height)


__all__ = ["ContextError", "Features", "Image", "Images", "Renderer", "STAGES", "Scene",
           "SceneError", "UserError", "Widget", "default_scene", "from_pyrender", "load_scene", "steps"]
