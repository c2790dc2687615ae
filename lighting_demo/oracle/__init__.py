"""The NumPy oracle: every pixel of a render recomputed in float64 from the scene alone.

It imports nothing from lighting_demo.gl: its camera, rasteriser and formulas are its own.

    from lighting_demo import oracle
    expected = oracle.render(scene, features, 512, 512)
    expected.image, expected.lo, expected.hi, expected.term("light[0] (point).specular")
"""
from .render import OracleImage, render, require_size
from .shading import Geometry

__all__ = ["Geometry", "OracleImage", "render", "require_size"]
