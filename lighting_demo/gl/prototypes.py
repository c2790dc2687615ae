"""The prototype of a function of shaders/lighting.glsl, parsed from the text the renderer
compiles: what the harness (gl/harness.py) builds its wrapper shader from, and what the
formula bounds (lighting_demo/formula_bounds.py) name and shape each input by.
"""
from __future__ import annotations

import re
from dataclasses import dataclass

from . import programs

COMPONENTS = {"float": 1, "vec2": 2, "vec3": 3, "vec4": 4}


@dataclass(frozen=True)
class Signature:
    name: str
    returns: str                           # "float", "vec2" or "vec3"
    params: tuple[tuple[str, str], ...]    # (GLSL type, parameter name), in order

    @property
    def components(self) -> int:
        return COMPONENTS[self.returns]


def signature(name: str, source: str | None = None) -> Signature:
    """The prototype of `name`, parsed from lighting.glsl (or from `source`)."""
    text = programs.chunk("lighting.glsl") if source is None else source
    text = re.sub(r"//[^\n]*|/\*.*?\*/", " ", text, flags=re.S)  # a comment may quote a prototype
    match = re.search(rf"\b(float|vec[23])\s+{re.escape(name)}\s*\(([^)]*)\)\s*\{{", text)
    if match is None:
        raise ValueError(f"lighting.glsl has no function {name}(...) returning float, vec2 or vec3")
    params = []
    for param in filter(None, (p.strip() for p in match[2].split(","))):
        *qualifiers, type_, pname = param.split()
        if type_ not in COMPONENTS or set(qualifiers) - {"in", "const"}:
            raise ValueError(f"{name}: parameter {param!r} is not a float/vecN input")
        params.append((type_, pname))
    return Signature(name, match[1], tuple(params))
