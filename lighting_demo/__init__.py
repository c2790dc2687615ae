"""lighting_demo: the lighting-model lecture as switchable GLSL stages, checked pixel by pixel.

    import lighting_demo
    scene = lighting_demo.default_scene()           # or lighting_demo.load_scene("my.toml")
    with lighting_demo.Renderer(512, 512) as r:
        image = r.render(scene, shading="phong", stages=("ambient", "diffuse"))
"""
from .errors import ContextError, SceneError, UserError
from .features import Features
from .gl.renderer import Renderer
from .scene import STAGES, Scene, default_scene, load_scene

__all__ = ["ContextError", "Features", "Renderer", "STAGES", "Scene", "SceneError", "UserError",
           "default_scene", "load_scene"]
