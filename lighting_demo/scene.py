"""The scene file: dataclasses with the lecture's symbols, loaded from TOML and validated.

Every vector is a tuple of floats; every colour-like quantity (I_a, I_l, k_a, k_d, k_s, k_t)
is an RGB triple, a single number in the file meaning the same value in all three channels.
A scene is immutable once loaded; nothing downstream re-validates it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from .errors import SceneError

Vec3 = tuple[float, float, float]

STAGES = ("ambient", "diffuse", "specular", "radial", "angular", "transparency", "refraction")
SHADINGS = ("flat", "gouraud", "phong")
SPECULAR_MODELS = ("phong", "blinn")
VIEWERS = ("local", "infinite")
LIGHT_TYPES = ("point", "directional", "spot")


@dataclass(frozen=True)
class RenderSettings:
    width: int = 512
    height: int = 512
    shading: str = "phong"
    specular: str = "phong"
    viewer: str = "local"
    background: Vec3 = (0.0, 0.0, 0.0)
    stages: tuple[str, ...] | None = None  # None: every stage the scene calls for


@dataclass(frozen=True)
class Camera:
    """gluLookAt(eye, target, up) and gluPerspective(fov_y, width/height, near, far)."""
    eye: Vec3 = (0.0, 1.0, 5.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class Light:
    type: str                              # point | directional | spot
    intensity: Vec3 = (1.0, 1.0, 1.0)      # I_l
    position: Vec3 | None = None           # point and spot
    direction: Vec3 | None = None          # directional: the way light travels; spot: V_light
    attenuation: Vec3 = (1.0, 0.0, 0.0)    # a0, a1, a2 (point and spot)
    cutoff: float = 45.0                   # θ_l in degrees (spot)
    exponent: float = 0.0                  # a_l (spot)


@dataclass(frozen=True)
class Material:
    name: str
    ka: Vec3 = (0.1, 0.1, 0.1)
    kd: Vec3 = (0.7, 0.7, 0.7)
    ks: Vec3 = (0.0, 0.0, 0.0)
    ns: float = 32.0
    kt: Vec3 = (0.0, 0.0, 0.0)
    eta: float = 1.5


@dataclass(frozen=True)
class SceneObject:
    mesh: str                  # as written in the file: a bundled model name or a path
    mesh_path: Path            # resolved: the bundled file, or relative to the scene file
    material: str              # a key of Scene.materials
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)   # degrees about x, then y, then z: M = T · Rz · Ry · Rx · S
    scale: Vec3 = (1.0, 1.0, 1.0)


@dataclass(frozen=True)
class Scene:
    ambient: Vec3 = (0.0, 0.0, 0.0)          # I_a
    render: RenderSettings = field(default_factory=RenderSettings)
    camera: Camera = field(default_factory=Camera)
    lights: tuple[Light, ...] = ()
    materials: dict[str, Material] = field(default_factory=dict)
    objects: tuple[SceneObject, ...] = ()
    source: str = "<scene>"                  # the file it came from, for messages
