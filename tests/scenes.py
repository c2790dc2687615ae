"""Scenes that several tests share, as TOML text: load one with the `scene_from` fixture
(tests/conftest.py), or write it to a file for the command line. A scene that one test
alone needs stays in that test.
"""
from __future__ import annotations

# One bundled sphere of the default material: a scene's object, to which a test adds the rest.
SPHERE = "[material.m]\n[[object]]\nmesh = 'sphere'\nmaterial = 'm'\n"

# A lit plastic sphere under one directional light: `step` shows three stages (ambient, diffuse,
# specular), there being nothing to attenuate.
THREE_STEPS = ("ambient = 0.2\n[[light]]\ntype = 'directional'\ndirection = [0, -1, -1]\n"
               "[material.m]\nkd = 0.8\nks = 0.5\n[[object]]\nmesh = 'sphere'\nmaterial = 'm'\n")



def close_sphere(size: int) -> str:
    """A unit sphere seen from 1.6 units at `size`²: its angular radius asin(1/1.6) = 38.7°
    exceeds the half field of view, so it fills the frame and there is no silhouette at all
    (every pixel is compared). Material plastic, its highlight in view; add the lights."""
    return f"""
    ambient = 0.2
    [render]
    width = {size}
    height = {size}
    [camera]
    eye = [0.0, 0.0, 1.6]
    target = [0.0, 0.0, 0.0]
    fov_y = 40.0
    near = 0.05
    [material.plastic]
    ka = [0.3, 0.2, 0.1]
    kd = [0.7, 0.3, 0.2]
    ks = [0.6, 0.6, 0.5]
    ns = 24.0
    [[object]]
    mesh = "sphere"
    material = "plastic"
"""


HEIGHT = 3.0   # plane_from_above's camera above the plane
FOV = 60.0     # and its field of view, in degrees


def plane_from_above(lights: str = "", *, size: int, ambient=0.0, ka=0.0, kd=0.8, ks=0.0,
                     ns=20.0, eye_y: float = HEIGHT, mesh: str = "plane") -> str:
    """The plane y = 0 (4 × 4, material m) filling a `size`² frame, seen straight down from
    `eye_y` (or up, eye_y < 0), every pixel centre over a known point; then `lights`."""
    return f"""
        ambient = {ambient}
        [render]
        width = {size}
        height = {size}
        [camera]
        eye = [0.0, {eye_y}, 0.0]
        target = [0.0, 0.0, 0.0]
        up = [0.0, 0.0, -1.0]
        fov_y = {FOV}
        [material.m]
        ka = {ka}
        kd = {kd}
        ks = {ks}
        ns = {ns}
        [[object]]
        mesh = "{mesh}"
        material = "m"
        scale = 4.0
    """ + lights
