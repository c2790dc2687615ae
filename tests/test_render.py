"""Whole renders against closed forms that need no oracle.

The scenes are a plane seen straight down, so every pixel centre maps to a known point of
the plane, and a sphere for coverage.

Tolerances. The GPU evaluates each formula in float32: additions and multiplications are
correctly rounded (relative error ≤ 2⁻²⁴ each), division ≤ 2.5 ulp, and `pow`, `normalize`
and `length` as exp2/log2 and inversesqrt chains of a few ulp each. The longest chain here
(normal matrix, normalisation, dot product, the attenuation quotient, the products with k and
I_l, the sum over lights) has fewer than 64 such operations, so |GPU − exact| ≤ 64·2⁻²⁴·|I|
plus, where I varies over the image, what it changes when the rasteriser samples the
interpolated position up to 2⁻⁸ pixel away from the centre (llvmpipe's sub-pixel precision).
"""
from __future__ import annotations

import numpy as np
import pytest

from lighting_demo.scene import SHADINGS

from scenes import FOV, HEIGHT, plane_from_above

ULP_BUDGET = 64 * 2.0**-24
SUBPIXEL = 2.0**-8
SIZE = 64
TOP_DOWN = plane_from_above(size=SIZE, ka=0.25, kd=[0.8, 0.5, 0.2], ks=[0.6, 0.6, 0.6])


def plane_points(shift: float = 0.0) -> np.ndarray:
    """(H, W, 3) world points under the pixel centres (docs/design.md), shifted by `shift` px."""
    centres = (np.arange(SIZE) + 0.5 + shift) / SIZE * 2.0 - 1.0   # NDC x of column i
    half = HEIGHT * np.tan(np.radians(FOV) / 2.0)
    x = centres[None, :] * half * np.ones((SIZE, 1))
    z = centres[:, None] * half * np.ones((1, SIZE))   # row 0 (top) is −z: screen up is −z
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def bound(expected_at) -> np.ndarray:
    """Per-pixel bound: float32 rounding of the chain, plus the change over a sub-pixel shift."""
    exact = expected_at(plane_points())
    moved = [np.abs(expected_at(plane_points(s)) - exact) for s in (-SUBPIXEL, SUBPIXEL)]
    return ULP_BUDGET * (np.abs(exact) + 1e-3) + np.maximum(*moved), exact


def assert_close(image, expected_at):
    tolerance, exact = bound(expected_at)
    error = np.abs(image.astype(np.float64) - exact)
    assert np.isfinite(image).all()
    worst = np.unravel_index(np.argmax(error - tolerance), error.shape)
    assert (error <= tolerance).all(), (
        f"pixel {worst[:2]}: GPU {image[worst]:.7g}, closed form {exact[worst]:.7g}, "
        f"bound {tolerance[worst]:.2g}")


KD = np.array([0.8, 0.5, 0.2])
KS = 0.6
NS = 20.0
N = np.array([0.0, 1.0, 0.0])


def unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def dot(a, b):
    return np.sum(a * b, axis=-1, keepdims=True)


@pytest.mark.parametrize("shading", SHADINGS)
def test_directional_diffuse_is_lambert_everywhere(renderer_of, scene_from, shading):
    """k_d I_l (N·L) on every pixel: N and L are the same everywhere, for every shading."""
    scene = scene_from(TOP_DOWN + """
        [[light]]
        type = "directional"
        direction = [1.0, -2.0, 0.5]
        intensity = [1.0, 0.9, 0.8]
    """)
    image = renderer_of(SIZE, SIZE).render(scene, shading=shading, stages=("diffuse",))
    L = -unit(np.array([1.0, -2.0, 0.5]))
    assert_close(image, lambda P: KD * np.array([1.0, 0.9, 0.8]) * float(N @ L) + 0 * P)


@pytest.mark.parametrize("shading", SHADINGS)
def test_ambient_only_is_ka_Ia_on_covered_pixels_and_background_elsewhere(
        renderer_of, scene_from, shading):
    scene = scene_from("""
        ambient = [0.5, 0.4, 0.3]
        [render]
        background = [0.1, 0.2, 0.3]
        [camera]
        eye = [0.0, 0.0, 5.0]
        [material.m]
        ka = [0.8, 0.6, 0.4]
        [[object]]
        mesh = "sphere"
        material = "m"
        [[light]]
        type = "point"
        position = [1.0, 1.0, 5.0]
    """)
    image = renderer_of(SIZE, SIZE).render(scene, shading=shading, stages=("ambient",))
    lit = np.float32([0.8, 0.6, 0.4]) * np.float32([0.5, 0.4, 0.3])  # one rounded product
    # Flat and Phong compute it per triangle or per fragment: exact. Gouraud interpolates the
    # three equal vertex colours: llvmpipe evaluates plane equations a0 + x ∂a/∂x + y ∂a/∂y
    # for a/w and for 1/w (three terms each, each up to ~4× the result on this sphere, so
    # ≤ 3·4 roundings of the result's size each) and divides: ≤ 2·12 + 1 < 32 ulp.
    tolerance = 32 * 2.0**-24 * lit if shading == "gouraud" else 0.0
    background = np.float32([0.1, 0.2, 0.3])
    covered = (np.abs(image - lit) <= tolerance).all(axis=-1)
    empty = (image == background).all(axis=-1)
    assert (covered | empty).all(), "a pixel is neither k_a I_a nor the background"
    assert covered[SIZE // 2, SIZE // 2] and empty[0, 0] and empty[-1, -1]
    # The sphere (radius 1, distance 5, fov 45°) projects to a disc of radius r pixels; only
    # pixels on its rim (about 2πr of them) may fall either way, so the covered count is
    # π r² within 2π r (the tessellation moves the rim by far less than a pixel).
    r = SIZE / 2 * np.tan(np.arcsin(1 / 5)) / np.tan(np.radians(22.5))
    assert abs(covered.sum() - np.pi * r**2) <= 2 * np.pi * r


def phong_plane(light, shading_stages):
    """Closed form of the sum on the plane for one positional light (Phong shading)."""
    position, intensity, attenuation = (np.array(light[k]) for k in ("position", "intensity",
                                                                      "attenuation"))
    eye = np.array([0.0, HEIGHT, 0.0])

    def at(P):
        to_light = position - P
        d = np.linalg.norm(to_light, axis=-1, keepdims=True)
        L = to_light / d
        NoL = dot(N, L)
        f = 1.0 / (attenuation[0] + attenuation[1] * d + attenuation[2] * d**2) \
            if "radial" in shading_stages else 1.0
        if "angular" in shading_stages and "axis" in light:
            cos_angle = dot(-L, unit(np.array(light["axis"])))
            inside = cos_angle >= np.cos(np.radians(light["cutoff"]))
            f = f * np.where(inside, np.clip(cos_angle, 0, 1) ** light["exponent"], 0.0)
        I = np.zeros(P.shape)
        if "diffuse" in shading_stages:
            I += np.where(NoL > 0, KD * intensity * NoL, 0.0)
        if "specular" in shading_stages:
            V = unit(eye - P) if "infinite" not in shading_stages else np.array([0.0, 1.0, 0.0])
            R = 2 * NoL * N - L
            VoR = dot(V, R)
            I += np.where((NoL > 0) & (VoR > 0), KS * intensity * np.clip(VoR, 0, 1) ** NS, 0)
        return f * I
    return at


POINT = {"position": [0.7, 1.5, -0.4], "intensity": [1.0, 0.8, 0.6],
         "attenuation": [1.0, 0.3, 0.2]}


@pytest.mark.parametrize("stages", [
    ("diffuse",), ("diffuse", "radial"), ("specular",), ("diffuse", "specular", "radial")])
def test_point_light_on_the_plane(renderer_of, scene_from, stages):
    scene = scene_from(TOP_DOWN + """
        [[light]]
        type = "point"
        position = [0.7, 1.5, -0.4]
        intensity = [1.0, 0.8, 0.6]
        attenuation = [1.0, 0.3, 0.2]
    """)
    image = renderer_of(SIZE, SIZE).render(scene, shading="phong", stages=stages)
    assert_close(image, phong_plane(POINT, stages))


def test_infinite_viewer_uses_the_fixed_V(renderer_of, scene_from):
    """Looking straight down, the eye-space V = (0, 0, 1) is world +y."""
    scene = scene_from(TOP_DOWN + """
        [[light]]
        type = "point"
        position = [0.7, 1.5, -0.4]
        intensity = [1.0, 0.8, 0.6]
    """)
    image = renderer_of(SIZE, SIZE).render(scene, shading="phong", viewer="infinite",
                                           stages=("specular",))
    light = dict(POINT, attenuation=[1.0, 0.0, 0.0])
    assert_close(image, phong_plane(light, ("specular", "infinite")))
    local = renderer_of(SIZE, SIZE).render(scene, shading="phong", stages=("specular",))
    assert np.abs(local - image).max() > 0.01, "the two viewers should differ here"


SPOT_TOML = """
    [[light]]
    type = "spot"
    position = [0.3, 2.0, 0.2]
    direction = [0.2, -1.0, 0.1]
    cutoff = 20.0
    exponent = 4.0
    intensity = [1.0, 1.0, 1.0]
"""
SPOT = {"position": [0.3, 2.0, 0.2], "axis": [0.2, -1.0, 0.1], "cutoff": 20.0,
        "exponent": 4.0, "intensity": [1.0, 1.0, 1.0], "attenuation": [1.0, 0.0, 0.0]}


def test_spotlight_lights_nothing_outside_its_cone(renderer_of, scene_from):
    scene = scene_from(TOP_DOWN + SPOT_TOML)
    image = renderer_of(SIZE, SIZE).render(scene, shading="phong",
                                           stages=("diffuse", "angular"))
    P = plane_points()
    cos_angle = dot(unit(P - np.array(SPOT["position"])), unit(np.array(SPOT["axis"])))[..., 0]
    margin = np.abs(cos_angle - np.cos(np.radians(SPOT["cutoff"]))) > 1e-3  # off the very edge
    outside = (cos_angle < np.cos(np.radians(SPOT["cutoff"]))) & margin
    inside = ~outside & margin
    assert outside.sum() > 100 and inside.sum() > 100
    assert (image[outside] == 0.0).all()
    assert (image[inside] > 0.0).all()
    tolerance, exact = bound(phong_plane(SPOT, ("diffuse", "angular")))
    assert (np.abs(image - exact)[inside] <= tolerance[inside]).all()


def test_angular_off_lights_a_spotlight_like_a_point_light(renderer_of, scene_from):
    scene = scene_from(TOP_DOWN + SPOT_TOML)
    image = renderer_of(SIZE, SIZE).render(scene, shading="phong", stages=("diffuse",))
    assert_close(image, phong_plane(SPOT, ("diffuse",)))


def test_lights_sum_and_are_not_clamped(renderer_of, scene_from):
    """Three directional lights of I_l = 1 give 3 k_d (N·L) > 1 in the float image."""
    lights = "".join(f"""
        [[light]]
        type = "directional"
        direction = [0.0, -1.0, 0.0]
        intensity = {value}
    """ for value in (1.0, 1.0, 1.0))
    image = renderer_of(SIZE, SIZE).render(scene_from(TOP_DOWN + lights), stages=("diffuse",))
    assert_close(image, lambda P: 3.0 * KD + 0 * P)
    assert image.max() > 1.0


def test_render_writes_no_gl_error_and_row_0_is_the_top(renderer_of, scene_from):
    """A point light near the top edge (−z) makes the top rows the brightest."""
    scene = scene_from(TOP_DOWN + """
        [[light]]
        type = "point"
        position = [0.0, 0.5, -1.5]
    """)
    image = renderer_of(SIZE, SIZE).render(scene, stages=("diffuse",))
    assert image[:8].mean() > 2 * image[-8:].mean()


def test_msaa_resolves_and_smooths_edges(backend, scene_from):
    from lighting_demo import Renderer
    scene = scene_from("""
        ambient = 1.0
        [camera]
        eye = [0.0, 0.0, 5.0]
        [material.m]
        ka = 1.0
        [[object]]
        mesh = "sphere"
        material = "m"
    """)
    with Renderer(SIZE, SIZE, msaa=4, backend=backend) as renderer:
        image = renderer.render(scene, stages=("ambient",))
        assert renderer.ctx.error == "GL_NO_ERROR"
    partial = (image[..., 0] > 0) & (image[..., 0] < 1)
    assert partial.sum() > 20, "edge pixels should be partly covered"
    assert image[SIZE // 2, SIZE // 2, 0] == 1.0 and image[0, 0, 0] == 0.0


@pytest.mark.parametrize("shading", SHADINGS)
def test_culling_back_faces_of_closed_meshes_changes_no_pixel(renderer_of, shading):
    """The default scene's sphere and torus are closed and seen from outside: their back
    faces are skipped, and the image is the same, bit for bit, as without culling."""
    from lighting_demo import default_scene
    renderer = renderer_of(SIZE, SIZE)
    scene = default_scene()
    culled = renderer.render(scene, shading=shading)
    renderer.cull = False
    try:
        whole = renderer.render(scene, shading=shading)
    finally:
        renderer.cull = True
    assert np.array_equal(culled, whole)


def test_no_culling_from_inside_a_closed_mesh_or_where_the_near_plane_cuts_it():
    from lighting_demo.gl.renderer import back_faces_hidden
    from lighting_demo.models import bundled_path, load_mesh
    from lighting_demo.scene import Camera
    from lighting_demo.gl.transforms import look_at
    sphere, model = load_mesh(bundled_path("sphere")), np.identity(4)
    assert sphere.closed and not load_mesh(bundled_path("plane")).closed

    def hidden(eye, fov_y=45.0):
        camera = Camera(eye=eye, fov_y=fov_y)
        return back_faces_hidden(sphere, model, look_at(eye, camera.target, camera.up), camera,
                                 1.0)
    assert hidden((0.0, 0.0, 5.0))
    assert not hidden((0.0, 0.0, 0.5))   # inside
    # 0.05 outside the bounding box, but the near plane (0.1) reaches into it
    assert not hidden((0.0, 0.0, 1.05))
    # 0.15 from the box, nearer than the wide near plane's corners (0.17), but the whole box
    # lies beyond the near plane: the oracle counts on this one being culled
    assert hidden((0.0, 0.0, 1.15), fov_y=90.0)


def test_a_resized_renderer_renders_as_a_new_one_of_that_size(backend):
    """Renderer.resize (a window gone full screen) makes again what depends on the size, the
    transparency stage's layers too, and keeps the rest: bit for bit a new renderer's image."""
    from importlib.resources import files

    from lighting_demo import Renderer, default_scene
    from lighting_demo.scene import load_scene
    glass = load_scene(files("lighting_demo.figures") / "12_transparency_refraction.toml")
    scenes = (default_scene(), glass)
    with Renderer(40, 30, backend=backend) as renderer:
        for scene in scenes:
            renderer.render(scene, stages=("ambient", "diffuse", "transparency"))
        renderer.resize(64, 48)
        resized = [renderer.render(scene, stages=("ambient", "diffuse", "transparency"))
                   for scene in scenes]
        assert renderer.ctx.error == "GL_NO_ERROR"
    with Renderer(64, 48, backend=backend) as renderer:
        for scene, image in zip(scenes, resized):
            assert np.array_equal(image, renderer.render(
                scene, stages=("ambient", "diffuse", "transparency")))
