"""From pyrender: a pyrender.Scene built here converts to the lecture's model and
renders; the mapped attenuation and cone behave as the mapping says."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from lighting_demo import Features, from_pyrender, oracle
from lighting_demo.apps.check import compare_render
from lighting_demo.pyrender_bridge import import_pyrender

SIZE = 65   # odd: the centre pixel looks straight down at the origin


def floor_scene(light, light_pose):
    pyrender = import_pyrender()
    floor = trimesh.creation.box(extents=(8.0, 0.02, 8.0)).apply_translation([0, -0.01, 0])
    material = pyrender.MetallicRoughnessMaterial(baseColorFactor=[0.8, 0.6, 0.4, 1.0],
                                                  metallicFactor=0.0, roughnessFactor=1.0)
    scene = pyrender.Scene(ambient_light=[0.05, 0.05, 0.05])
    scene.add(pyrender.Mesh.from_trimesh(floor, material=material, smooth=False))
    scene.add(light, pose=light_pose)
    camera = np.array([[1, 0, 0, 0], [0, 0, 1, 3.0], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)
    scene.add(pyrender.PerspectiveCamera(yfov=np.radians(60.0), znear=0.1, zfar=50.0), pose=camera)
    return scene


def at(height):
    pose = np.eye(4)
    pose[1, 3] = height
    return pose


def down(height):   # a light's −z along world −y
    pose = np.array([[1, 0, 0, 0], [0, 0, 1, height], [0, -1, 0, 0], [0, 0, 0, 1]], dtype=float)
    return pose


def test_a_point_lights_falloff_is_one_over_d_squared(renderer_of):
    pyrender = import_pyrender()
    h = 1.0
    scene = from_pyrender(floor_scene(pyrender.PointLight(color=[1.0, 1.0, 1.0], intensity=2.0),
                                      at(h)), SIZE, SIZE)
    light = scene.lights[0]
    assert light.type == "point" and light.attenuation == (0.0, 0.0, 1.0)
    assert light.intensity == (2.0, 2.0, 2.0)
    assert scene.camera.eye == (0.0, 3.0, 0.0)
    assert scene.ambient == pytest.approx((0.05, 0.05, 0.05))   # pyrender stores float32
    assert scene.materials[scene.objects[0].material].kd == pytest.approx((0.8, 0.6, 0.4))
    renderer = renderer_of(SIZE, SIZE)
    features = Features.from_scene(scene, ("diffuse", "radial"))
    comparison = compare_render(renderer, scene, features)
    assert comparison.passed, comparison.summary()
    expected = oracle.render(scene, features, SIZE, SIZE)
    c = SIZE // 2
    d = expected.terms_at(c + 20, c)["light[0] (point).d"]
    # pyrender's 1/d² fall-off under the light: the centre pixel's ray meets the floor's top
    # (y = 0) at the origin, d = h, in float64
    f = expected.terms_at(c, c)["light[0] (point).f_radatten"]
    assert f == pytest.approx(1 / h**2, rel=1e-12)
    # the diffuse floor: k_d I_l (N·L)/d², N·L = h/d, so centre / off-centre = (d/h)³, each
    # pixel within its own float32 bound
    gpu, bound = comparison.gpu, comparison.bound
    slack = bound[c, c, 0] / gpu[c, c, 0] + bound[c, c + 20, 0] / gpu[c, c + 20, 0]
    assert gpu[c, c, 0] / gpu[c, c + 20, 0] == pytest.approx((d / h) ** 3, rel=slack + 1e-12)


def test_a_spotlights_cone_edge_lands_where_the_mapping_says():
    pyrender = import_pyrender()
    h, inner, outer = 2.0, 0.1, 0.4
    scene = from_pyrender(floor_scene(pyrender.SpotLight(color=[1, 1, 1], intensity=4.0,
                                                         innerConeAngle=inner,
                                                         outerConeAngle=outer), down(h)),
                          SIZE, SIZE)
    light = scene.lights[0]
    assert light.type == "spot" and light.cutoff == pytest.approx(np.degrees(outer))
    assert light.direction == pytest.approx((0.0, -1.0, 0.0))
    # halfway between the cones the power fall-off meets pyrender's smoothstep², 1/4
    assert np.cos((inner + outer) / 2) ** light.exponent == pytest.approx(0.25)
    expected = oracle.render(scene, Features.from_scene(scene, ("diffuse", "angular")), SIZE, SIZE)
    f = expected.term("light[0] (spot).f_angatten")
    P = expected.term("P")                              # eye space: x right, −z down the view
    rho = np.hypot(P[..., 0], P[..., 1])                # distance from the spot's axis
    edge = h * np.tan(outer)
    assert (f[rho > edge * 1.001] == 0).all() and (f[rho < edge * 0.999] > 0).all()
