"""Every hard case of docs/numerics.md gives finite values with the documented limit, on the GPU
(EGL and OSMesa) and in the oracle, and the two agree within the derived bound.

Each test renders a scene that puts the hazard under pixel centres, checks the float image
for NaN/Inf, compares GPU and oracle (lighting_demo.compare: the bound of oracle/error.py),
and checks the limit that docs/numerics.md promises. (Refraction at the critical angle and
k_t = 0 or 1 are tested in tests/test_transparency.py.)
"""
from __future__ import annotations

import warnings

import numpy as np
import pytest
import trimesh

from lighting_demo import Features, SceneError, oracle
from lighting_demo.apps.check import check_scene
from lighting_demo.compare import compare_with_oracle
from lighting_demo.float32 import U, pow_relative_error
from lighting_demo.gl.transforms import model_matrix, normal_matrix
from lighting_demo.images import png_bytes, to_8bit
from lighting_demo.oracle.raster import eye_meshes
from lighting_demo.scene import SHADINGS, brightest_allowed

from scenes import plane_from_above

SIZE = 33        # odd: the centre pixel's ray is the camera's axis and hits the origin
F32 = np.float32


def rendered(renderer, scene, **choices):
    """(GPU image, oracle image, comparison) for one stage set; both images finite."""
    features = Features.from_scene(scene, **choices)
    gpu = renderer.render_features(scene, features)
    expected = oracle.render(scene, features, renderer.width, renderer.height,
                             renderer.ctx.info["GL_SUBPIXEL_BITS"])
    comparison = compare_with_oracle(gpu, renderer.read_depth(), expected)
    assert np.isfinite(gpu).all(), "NaN or Inf in the GPU image"
    assert np.isfinite(expected.image).all(), "NaN or Inf in the oracle image"
    assert comparison.passed, comparison.summary()
    return gpu, expected, comparison


def plane(lights: str, *, eye_y: float = 3.0, ka=0.2, kd=0.8, ks=0.5, ns=20.0, mesh="plane") -> str:
    """A plane y = 0 filling the frame, seen straight down (or up, eye_y < 0)."""
    return plane_from_above(lights, size=SIZE, ambient=0.5, ka=ka, kd=kd, ks=ks, ns=ns,
                            eye_y=eye_y, mesh=mesh)


# 1. N·L < 0 and N·L = 0 ----------------------------------------------------------------------

@pytest.mark.parametrize("direction", ["[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]"],
                         ids=["behind", "grazing"])
def test_light_behind_or_grazing_adds_nothing(renderer_of, scene_from, direction):
    scene = scene_from(plane(f'[[light]]\ntype = "directional"\ndirection = {direction}'))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene)
    # the limit: no diffuse, no specular, so exactly the float32 product k_a I_a
    assert (gpu == F32(0.2) * F32(0.5)).all()
    assert (expected.image == 0.2 * 0.5).all()


# 2, 3. n_s = 0, V·R < 0 with a large n_s, n_s = 10⁴ --------------------------------------------

MIRROR = '[[light]]\ntype = "point"\nposition = [0.0, 5.0, 0.0]'   # above the eye: peak at the centre


@pytest.mark.parametrize("model", ["phong", "blinn"])
def test_ns_zero_gives_ks_Il_wherever_the_gates_open(renderer_of, scene_from, model):
    scene = scene_from(plane(MIRROR, ns=0.0, ks=0.5))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene, stages=("specular",),
                                specular=model)
    # x^0 = 1 (also 0^0): k_s I_l where V·R > 0 (N·H > 0) and N·L > 0, else 0
    assert set(np.unique(expected.image)) <= {0.0, 0.5}
    assert (expected.image == 0.5).mean() > 0.9
    assert np.isin(gpu, [F32(0.0), F32(0.5)]).all()


@pytest.mark.parametrize("model", ["phong", "blinn"])
def test_ns_ten_thousand_peaks_at_the_mirror_point_and_vanishes_elsewhere(renderer_of,
                                                                          scene_from, model):
    scene = scene_from(plane(MIRROR, ns=1e4, ks=0.5))
    gpu, expected, comparison = rendered(renderer_of(SIZE, SIZE), scene, stages=("specular",),
                                         specular=model)
    c = SIZE // 2
    assert expected.image[c, c, 0] == 0.5                      # (V·R)^n_s = 1 at the peak
    assert comparison.bound[c, c, 0] >= abs(gpu[c, c, 0] - 0.5)
    # pow's own error at n_s = 10⁴: 2^(10⁴·2⁻²¹) − 1 = 0.33 %, and the product with k_s
    assert gpu[c, c, 0] == pytest.approx(0.5, rel=pow_relative_error(1.0, 1e4) + 2 * U)
    far = np.abs(np.arange(SIZE) - c) > 3
    assert (gpu[np.ix_(far, far)] < 1e-30).all(), "(V·R)^10⁴ is 0 well away from the peak"


@pytest.mark.parametrize("ns", [1e3, 1e4, 1e6])
@pytest.mark.parametrize("model", ["phong", "blinn"])
def test_the_bound_at_the_peak_holds_what_a_conforming_pow_may_give(scene_from, model, ns):
    """GLSL 4.60 lets log2(1) be off by 2⁻²¹, so pow(1, n_s) = exp2(n_s·log2 1) may be as large
    as 2^(n_s·2⁻²¹): the oracle's interval must hold that, exactly, not to first order (which
    fell short from n_s ≈ 2000 on, once a cosine past 1 was clamped; found by review)."""
    scene = scene_from(plane(MIRROR, ns=ns, ks=0.5))
    expected = oracle.render(scene, Features.from_scene(scene, stages=("specular",),
                                                        specular=model), SIZE, SIZE)
    c = SIZE // 2
    assert expected.image[c, c, 0] == 0.5
    assert expected.hi[c, c, 0] >= 0.5 * 2.0 ** (ns * 2.0**-21)


def test_VoR_below_zero_with_a_large_ns_is_exactly_zero(renderer_of, scene_from):
    """The light low on the horizon: R points away from the eye over most of the plane."""
    scene = scene_from(plane('[[light]]\ntype = "directional"\ndirection = [-1.0, -0.05, 0.0]',
                             ns=5000.0))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene, stages=("specular",))
    negative = expected.term("light[0] (directional).VoR") < 0
    assert negative.mean() > 0.4
    assert (gpu[negative] == 0).all()


# 4. L = −V for Blinn ---------------------------------------------------------------------------

def test_blinn_with_L_opposite_V_has_no_specular(renderer_of, scene_from):
    """Seen from below with the fixed viewer V = (0, 0, 1), a light shining down on the plane's
    top has L = −V exactly: H = (L + V)/‖L + V‖ is 0/0. The guard makes H = 0: no specular."""
    scene = scene_from(plane('[[light]]\ntype = "directional"\ndirection = [0.0, -1.0, 0.0]',
                             eye_y=-3.0))
    renderer = renderer_of(SIZE, SIZE)
    gpu, expected, _ = rendered(renderer, scene, stages=("specular",), specular="blinn",
                                viewer="infinite")
    assert (gpu == 0).all() and (expected.image == 0).all()
    lit, _, _ = rendered(renderer, scene, stages=("diffuse", "specular"), specular="blinn",
                         viewer="infinite")
    assert (lit == F32(0.8)).all(), "k_d I_l (N·L) with N·L = 1, and nothing else"


# 5, 6. the light at the surface (d → 0), a0 = 0, and all-zero attenuation ----------------------

def test_a_light_on_the_surface_point_lights_nothing_there(renderer_of, scene_from):
    """The light at the origin, in the plane, above the centre pixel's hit: d = 0 there and the
    guard makes L = 0. Everywhere else L lies in the plane: N·L = 0. With a0 = 0,
    f_radatten = 1/(a2 d²) would be inf at d = 0; it is capped at 10⁶."""
    scene = scene_from(plane('[[light]]\ntype = "point"\nposition = [0.0, 0.0, 0.0]\n'
                             'attenuation = [0.0, 0.0, 1.0]'))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene,
                                stages=("diffuse", "specular", "radial"))
    c = SIZE // 2
    terms = expected.terms_at(c, c)
    assert terms["light[0] (point).d"] == 0 and terms["light[0] (point).f_radatten"] == 1e6
    assert (terms["light[0] (point).L"] == 0).all()
    assert gpu[c, c, 0] == 0.0
    # elsewhere N·L is 0 up to the float64 rounding of the eye-space transform (~1e-16),
    # times f_radatten ≤ 10⁶
    assert np.abs(expected.image).max() < 1e-9


def test_a_light_just_above_the_surface_is_bright_but_finite(renderer_of, scene_from):
    scene = scene_from(plane('[[light]]\ntype = "point"\nposition = [0.0, 1e-4, 0.0]\n'
                             'attenuation = [0.0, 0.0, 1.0]'))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene, stages=("diffuse", "radial"))
    c = SIZE // 2
    # f_radatten = 1 / max(d², 10⁻⁶) = 10⁶ at d = 10⁻⁴, and N·L = 1 straight below the light
    assert expected.image[c, c, 0] == pytest.approx(0.8 * 1e6, rel=1e-9)
    assert to_8bit(gpu)[c, c, 0] == 255


def test_a_light_on_a_vertex_is_checked_under_gouraud(renderer_of, scene_from):
    """The light on a corner of the cube (d = 0 there: the corner's colour may be anything in
    [k_a I_a, 10⁶ k_s]). The GPU lit it at 10⁶ and interpolated 56089.0 where the bound ended
    at 56088.97: the interpolation's rounding had been sized from the oracle's own value,
    0.01, not from 10⁶ (found by review)."""
    scene = scene_from("""
        ambient = 0.1
        [render]
        width = 96
        height = 96
        [camera]
        eye = [0.3, 1.5, 4.0]
        [[light]]
        type = "point"
        position = [1.0, 1.0, 1.0]
        attenuation = [0.0, 0.0, 1.0]
        [material.box]
        kd = [1.0, 0.0, 0.5]
        ks = 1.0
        ns = 0.0
        [[object]]
        mesh = "cube"
        material = "box"
    """)
    report = check_scene(renderer_of(96, 96), scene, shading="gouraud")
    assert report.passed, [c.summary() for c in report.comparisons]
    assert report.comparisons[-1].gpu.max() > 1e4   # the corner's 10⁶, interpolated


def test_all_zero_attenuation_is_rejected_when_the_scene_loads(scene_from):
    with pytest.raises(SceneError, match=r"light\[0\]\.attenuation: must not be all zero"):
        scene_from(plane('[[light]]\ntype = "point"\nposition = [0.0, 1.0, 0.0]\n'
                         'attenuation = [0.0, 0.0, 0.0]'))


# 7. the spotlight: θ_l = 90°, a tiny θ_l, a_l = 0, the cone's edge -------------------------------

def spot(position, direction, cutoff, exponent):
    return f"""
        [[light]]
        type = "spot"
        position = {position}
        direction = {direction}
        cutoff = {cutoff}
        exponent = {exponent}
    """


def test_a_90_degree_cone_with_exponent_zero_lights_its_whole_half_space(renderer_of, scene_from):
    """Aimed along +x from above the origin: the centre column has V_obj·V_light = 0 = cos 90°
    up to rounding, on the edge, where f_angatten = 0^0 (test_harness.py has it exactly): the
    guard makes it 1, as everywhere inside; just outside it is 0."""
    scene = scene_from(plane(spot("[0.0, 1.0, 0.0]", "[1.0, 0.0, 0.0]", 90.0, 0.0)))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene, stages=("diffuse", "angular"))
    f = expected.term("light[0] (spot).f_angatten")
    c = SIZE // 2
    assert (f[:, c + 1:] == 1).all() and (f[:, :c] == 0).all()
    assert set(np.unique(f[:, c])) <= {0.0, 1.0}, "on the edge: inside (0^0 = 1) or outside"


def test_a_tiny_cone_lights_at_most_its_axis(renderer_of, scene_from):
    scene = scene_from(plane(spot("[0.0, 2.0, 0.0]", "[0.0, -1.0, 0.0]", 1e-3, 2.0)))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene, stages=("diffuse", "angular"))
    assert np.count_nonzero(gpu.max(axis=2)) <= 1


@pytest.mark.parametrize("shading", SHADINGS)
def test_the_cone_edge_is_one_step_with_no_flicker(renderer_of, scene_from, shading):
    """A spot straight down at height h with θ_l = 45° edges the circle of radius h, which
    passes through pixel centres of the middle row. Along that row the light falls
    monotonically from the centre and steps to 0 once on each side."""
    h = 2 * (SIZE // 2 - 8 + 0.5) / SIZE * 3.0 * np.tan(np.radians(30))   # a pixel centre's x
    scene = scene_from(plane(spot(f"[0.0, {float(h)!r}, 0.0]", "[0.0, -1.0, 0.0]", 45.0, 4.0),
                             mesh="plane_fine"))
    gpu, expected, comparison = rendered(renderer_of(SIZE, SIZE), scene,
                                         stages=("diffuse", "angular"), shading=shading)
    row = gpu[SIZE // 2, :, 0]
    lit = row > 0
    assert lit.any() and not lit.all()
    edges = np.flatnonzero(np.diff(lit.astype(int)))
    assert len(edges) == 2, f"the lit run should be one interval, got {lit.astype(int)}"
    if shading == "phong":   # "falls" up to both neighbours' float32 bounds
        lit_half = np.flatnonzero(lit)[np.flatnonzero(lit) >= SIZE // 2]
        half, slack = row[lit_half], comparison.bound[SIZE // 2, lit_half, 0]
        assert (np.diff(half) <= slack[1:] + slack[:-1]).all(), "f_angatten falls away from the axis"


# 9. degenerate normals and zero-area triangles ---------------------------------------------------

def degenerate_mesh(folder) -> str:
    """A square of two triangles and a zero-area one. Triangle 0 has opposite vertex normals
    (+y, −y, +y): its interpolated normal (1 − 2 b₁)·y vanishes on a line across it. Vertex 3
    has a zero normal in the file. Triangle 2 repeats a vertex: no area."""
    vertices = [[-1, 0, -1], [1, 0, -1], [-1, 0, 1], [1, 0, 1]]
    faces = [[0, 2, 1], [1, 2, 3], [0, 0, 3]]
    normals = [[0, 1, 0], [0, -1, 0], [0, 1, 0], [0, 0, 0]]
    mesh = trimesh.Trimesh(vertices, faces, vertex_normals=normals, process=False)
    path = folder / "degenerate.ply"
    mesh.export(path, vertex_normal=True)
    return str(path)


def shrunk(scene, k: float):
    """The same scene k times as large (every length; no radial attenuation, so the same
    image)."""
    from dataclasses import replace
    times = lambda v: tuple(k * x for x in v)
    camera = scene.camera
    return replace(scene, camera=replace(camera, eye=times(camera.eye),
                                         target=times(camera.target), near=k * camera.near,
                                         far=k * camera.far),
                   lights=tuple(replace(light, position=times(light.position))
                                for light in scene.lights),
                   objects=tuple(replace(obj, translate=times(obj.translate),
                                         scale=times(obj.scale)) for obj in scene.objects))


# 10⁻⁹: the triangle's normal, from the derivatives of the eye-space position, was not a unit
# vector there (their cross product's square fell below the guard's 10⁻³⁰)
@pytest.mark.parametrize("scale", [1.0, 1e-9])
@pytest.mark.parametrize("shading", SHADINGS)
def test_degenerate_normals_fall_back_and_stay_finite(renderer_of, scene_from, tmp_path, shading,
                                                      scale):
    size = 129
    scene = shrunk(scene_from(plane('[[light]]\ntype = "point"\nposition = [0.3, 1.0, 0.2]',
                                    mesh=degenerate_mesh(tmp_path))
                              .replace(f"= {SIZE}", f"= {size}")
                              .replace("scale = 4.0", "scale = 1.8")), scale)
    gpu, expected, comparison = rendered(renderer_of(size, size), scene, shading=shading)
    if shading == "phong":
        # the line where the normals cancel runs through pixel centres, which were lit with
        # the triangle's normal: every normal used is a unit vector
        from lighting_demo.models import load_mesh
        mesh, fragments = load_mesh(scene.objects[0].mesh_path), expected.fragments
        n = np.einsum("nk,nkj->nj", fragments.bary, mesh.normals[mesh.faces[fragments.triangle]])
        assert np.count_nonzero(np.linalg.norm(n, axis=1) < 1e-3) > 10
        N = expected.term("N")[expected.covered]
        assert np.all(np.abs(np.linalg.norm(N, axis=1) - 1) < 1e-12)
    lit = gpu.max(axis=2) > 0.2 * 0.5 + 1e-3
    assert lit.mean() > 0.5, "the repaired and the fallback normals face the light"


@pytest.mark.parametrize("size", [320, 400])
@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_slivers_seen_edge_on_are_checked_like_any_triangle(renderer_of, scene_from, size,
                                                             shading):
    """The bundled cylinder from above: its sides' long triangles are seen edge-on, thinner
    than a pixel, and their barycentrics change by up to 10 per pixel. llvmpipe interpolated
    the constant ambient 0.3 as 0.299999, 1.5 times what the bound then allowed (32u
    relative; now also times 1 + the barycentrics' slopes: error.py)."""
    scene = scene_from("""
        ambient = 1.0
        [camera]
        eye = [0.0, 2.5, 2.5]
        [material.m]
        ka = 0.3
        [[object]]
        mesh = "cylinder"
        material = "m"
    """)
    report = check_scene(renderer_of(size, size), scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]


def test_gouraud_colours_near_float32_underflow_are_checked(renderer_of, scene_from):
    """(N·H)^360 at the plane's corners is about 10⁻³⁶: the colour changes by a denormal per
    pixel, which llvmpipe flushes, so its plane of colour/w is flat and the pixels took the
    far corner's colour times their own w, 9 times what the bound then allowed."""
    scene = scene_from("""
        ambient = 0.0
        [render]
        shading = "gouraud"
        specular = "blinn"
        [camera]
        eye = [0.0, 3.0, 0.5]
        [[light]]
        type = "point"
        position = [0.0, 1.0, 0.0]
        [material.s]
        ka = 0.0
        kd = 0.0
        ks = 1.0
        ns = 360.0
        [[object]]
        mesh = "plane"
        material = "s"
    """)
    report = check_scene(renderer_of(128, 128), scene)
    assert report.passed, [c.summary() for c in report.comparisons]
    assert 0 < report.comparisons[-1].gpu.max() < 1e-35


def test_the_loader_repairs_a_zero_normal_from_its_triangles(tmp_path):
    from lighting_demo.models import load_mesh
    mesh = load_mesh(degenerate_mesh(tmp_path))
    assert np.allclose(mesh.normals[3], [0.0, 1.0, 0.0])
    assert np.allclose(mesh.normals[:3], [[0, 1, 0], [0, -1, 0], [0, 1, 0]])


# 10. far from the origin -------------------------------------------------------------------------

CLOSE_SPHERE = """
    ambient = 0.2
    [render]
    width = 48
    height = 48
    [camera]
    eye = [{x}, {y}, {z_eye}]
    target = [{x}, {y}, {z}]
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
    translate = [{x}, {y}, {z}]
    [[light]]
    type = "point"
    position = [{lx}, {ly}, {lz}]
    attenuation = [1.0, 0.2, 0.1]
    [[light]]
    type = "spot"
    position = [{sx}, {sy}, {sz}]
    direction = [-0.3, -0.4, -1.0]
    cutoff = 14.0
    exponent = 6.0
"""


def sphere_at(offset):
    x, y, z = offset
    return CLOSE_SPHERE.format(x=x, y=y, z=z, z_eye=z + 1.6, lx=x + 1.5, ly=y + 1.2, lz=z + 2.0,
                               sx=x + 0.6, sy=y + 0.8, sz=z + 2.5)


@pytest.mark.parametrize("offset", [(1e4, -2e4, 3e4), (1e5, 1e5, -1e5)])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_scene_far_from_the_origin_renders_like_the_scene_at_the_origin(
        renderer_of, scene_from, offset, shading):
    renderer = renderer_of(48, 48)
    near = scene_from(sphere_at((0.0, 0.0, 0.0)), "near.toml")
    far = scene_from(sphere_at(offset), "far.toml")
    features = Features.from_scene(far, shading=shading)
    gpu_far = renderer.render_features(far, features)
    at_origin = oracle.render(near, Features.from_scene(near, shading=shading), 48, 48)
    comparison = compare_with_oracle(gpu_far, renderer.read_depth(), at_origin)
    assert comparison.passed, comparison.summary()


def sphere_scaled_by(k: float) -> str:
    """A smooth sphere, its camera and a point light, all scaled by k about the origin: with no
    radial attenuation every term depends on directions only, so the image does not change."""
    return f"""
        ambient = 0.1
        [render]
        width = 48
        height = 48
        [camera]
        eye = [0.0, 0.0, {2.5 * k!r}]
        near = {0.05 * k!r}
        far = {10.0 * k!r}
        [[light]]
        type = "point"
        position = [{1.5 * k!r}, {1.2 * k!r}, {2.0 * k!r}]
        [material.m]
        kd = [0.7, 0.3, 0.2]
        ks = 0.5
        ns = 20.0
        [[object]]
        mesh = "sphere_lowpoly"
        material = "m"
        scale = {k!r}
    """


@pytest.mark.parametrize("k", [2048.0, 1 / 1024, 2.0**-26, 2.0**-30, 2.0**-40, 2.0**34, 2.0**57])
@pytest.mark.parametrize("shading", SHADINGS)
def test_a_scene_scaled_up_or_down_renders_like_the_scene_at_scale_one(
        renderer_of, scene_from, k, shading):
    """The degenerate-normal guard (|n| < 10⁻³) must not see the scale: the inverse-transpose
    of 2048 · R is R / 2048, which once made every normal "degenerate" and the sphere faceted.
    Nor flat shading's zero-area test: at 2⁻²⁶ an absolute one dropped every triangle, and at
    2⁻³⁰ and 2³⁴ its float32 squares underflowed and overflowed (the edges are now scaled).
    2⁻⁴⁰ was refused as "eye and target must differ" (an absolute 10⁻⁹); 2⁵⁷ is near the
    largest allowed, everything within 10¹⁸ of the eye.
    k is a power of two, so the oracle's float64 scaled scene is the same computation scaled
    exactly (every product, quotient and square root of it too): its image is the one at
    scale 1, bit for bit."""
    renderer = renderer_of(48, 48)
    one = scene_from(sphere_scaled_by(1.0), "one.toml")
    scaled = scene_from(sphere_scaled_by(k), "scaled.toml")
    at_one = oracle.render(one, Features.from_scene(one, shading=shading), 48, 48)
    features = Features.from_scene(scaled, shading=shading)
    assert np.array_equal(oracle.render(scaled, features, 48, 48).image, at_one.image)
    comparison = compare_with_oracle(renderer.render_features(scaled, features),
                                     renderer.read_depth(), at_one)
    assert comparison.passed, comparison.summary()


@pytest.mark.parametrize("k", [1.0, 1.0001, 2048.0, 1 / 1024])
def test_the_normal_matrix_keeps_unit_normals_unit_under_a_uniform_scale(scene_from, k):
    """On the GPU side (the uniform) and in the oracle (its eye-space normals), at scale 1 and
    just above it as at any other: the guard's 10⁻³ is a length relative to 1."""
    model = model_matrix((0.0, 0.0, 0.0), (30.0, 40.0, 50.0), (k, k, k))
    normals = normal_matrix(model)
    np.testing.assert_allclose(normals @ normals.T, np.eye(3), rtol=0, atol=1e-12)
    anisotropic = normal_matrix(model_matrix((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (k, 2 * k, 8 * k)))
    assert np.linalg.norm(anisotropic, 2) == pytest.approx(1.0, abs=1e-12)
    # a scale past float64's inverse (1/10⁻³¹⁰ overflows) still has its normals: a plane
    # squashed flat along y keeps the normal +y
    flat = normal_matrix(model_matrix((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (4 * k, 1e-310, 4 * k)))
    np.testing.assert_allclose(flat @ [0.0, 1.0, 0.0], [0.0, 1.0, 0.0], rtol=0, atol=1e-12)
    mesh = eye_meshes(scene_from(sphere_scaled_by(k)))[0]
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, rtol=0, atol=1e-6)
    squashed = plane("").replace("scale = 4.0", "scale = [4.0, 1e-310, 4.0]")
    mesh = eye_meshes(scene_from(squashed, "squashed.toml"))[0]
    np.testing.assert_allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, rtol=0, atol=1e-12)


def test_a_non_uniform_scale_lights_like_the_same_mesh_scaled_in_its_file(renderer_of,
                                                                          scene_from, tmp_path):
    """The lecture interpolates unit vertex normals. Under scale [2, 0.5, 1] the turned normals
    M⁻ᵀn have different lengths, which Phong's interpolation weighed (0.12 off a mesh written
    already scaled, on both sides, and check passed; found by review): each is made unit at
    its vertex. The file holds the scaled positions and their unit normals."""
    import trimesh
    from lighting_demo.models import bundled_path, load_mesh
    mesh = load_mesh(bundled_path("sphere_lowpoly"))
    scale = np.array([2.0, 0.5, 1.0])
    normals = mesh.normals.astype(np.float64) / scale
    trimesh.Trimesh(mesh.positions.astype(np.float64) * scale, mesh.faces,
                    vertex_normals=normals / np.linalg.norm(normals, axis=1, keepdims=True),
                    process=False).export(tmp_path / "scaled.ply")
    base = CLOSE_SPHERE.format(x=0.0, y=0.0, z=0.0, z_eye=4.0, lx=2.0, ly=3.0, lz=4.0,
                               sx=0.6, sy=0.8, sz=2.5).replace('"sphere"', '"sphere_lowpoly"')
    at_origin = "translate = [0.0, 0.0, 0.0]"
    assert at_origin in base
    in_scene = scene_from(base.replace(at_origin, at_origin + "\n    scale = [2.0, 0.5, 1.0]"),
                          "in_scene.toml")
    in_file = scene_from(base.replace('"sphere_lowpoly"', '"scaled.ply"'), "in_file.toml")
    renderer = renderer_of(96, 96)   # the sphere 50 pixels in radius: few at its silhouette
    for shading in ("phong", "gouraud"):
        a, b = (oracle.render(s, Features.from_scene(s, shading=shading), 96, 96)
                for s in (in_scene, in_file))
        gpu, _, _ = rendered(renderer, in_scene, shading=shading)
        against_file = compare_with_oracle(gpu, renderer.read_depth(), b)
        assert against_file.passed, against_file.summary()
        # the file's float32 positions and normals are rounded as the GPU rounds the
        # scene's: the scaled scene's oracle lies in the file's bound, wherever it compares
        compared = b.covered & ~against_file.excluded
        assert compared.mean() > 0.2
        assert ((b.lo <= a.image) & (a.image <= b.hi))[compared].all()


@pytest.mark.parametrize("scale", ["[1.0, 1.0, 1e-6]", "[1.0, 1.0, 1e-8]"])   # a disc facing the eye
def test_a_sphere_squashed_flat_is_checked_like_a_round_one(renderer_of, scene_from, scale):
    """At the squashed sphere's rim |M⁻ᵀn| ≪ ‖M⁻ᵀ‖‖n‖: a vertex normal's float32 radius from
    the norms there hit its cap of 2 and the rim was excluded as undecided (11 % of the disc,
    a failing check; found by review). The product's error is bounded component by component."""
    scene = scene_from(sphere_scaled_by(1.0).replace("= 48", "= 128").replace(
        "scale = 1.0", f"scale = {scale}"))
    report = check_scene(renderer_of(128, 128), scene, shading="phong")
    assert report.passed, [c.summary() for c in report.comparisons]


@pytest.mark.parametrize("shading", SHADINGS)
def test_a_sphere_squashed_to_no_thickness_shows_its_front_or_is_a_depth_tie(renderer_of,
                                                                           scene_from, shading):
    """Squashed to 10⁻²⁰, the sphere's front and back halves meet at one depth. The oracle
    chose between them by float64 rounding, often a back face lit from behind, and blamed the
    diffuse term (10⁸ times its bound; found by fuzzing). Wholly beyond the near plane, the
    renderer culls its back faces and the oracle counts on it: the front is checked. Cut by
    the near plane, it is drawn whole and the depth test keeps either half: a depth tie, as a
    card's two sides are, and no formula is blamed."""
    disc = sphere_scaled_by(1.0).replace("= 48", "= 64").replace(
        "scale = 1.0", "scale = [1.0, 1.0, 1e-20]")
    report = check_scene(renderer_of(64, 64), scene_from(disc), shading=shading)
    assert not any(c.outside.any() for c in report.comparisons), report.findings
    # Phong's rim normals have no sure direction in float32 (the next test): not checked
    assert report.passed or shading == "phong", [c.summary() for c in report.comparisons]
    cut = disc.replace("scale = [1.0", "rotate = [60.0, 0.0, 0.0]\n        scale = [1.0") \
        .replace("near = 0.05", "near = 2.3")
    report = check_scene(renderer_of(64, 64), scene_from(cut, "cut.toml"), shading=shading)
    problems = [p for c in report.comparisons for p in c.problems()]
    assert problems and all("either of two values" in p for p in problems), problems


def test_a_normal_too_short_for_float32_has_no_sure_direction(scene_from):
    """The same sphere's rim normals are (x, y, 0) turned by the cofactor matrix (10⁻²⁰,
    10⁻²⁰, 1): |n|² = 10⁻⁴⁰ is below float32's smallest normal, and llvmpipe flushes it to 0,
    so the GPU's unit normal there is 0. The oracle's radius for such a normal is 2 (any
    direction, or none); it was 10⁻⁷, and the rim was blamed on the diffuse term."""
    scene = scene_from(sphere_scaled_by(1.0).replace(
        "scale = 1.0", "scale = [1.0, 1.0, 1e-20]"))
    mesh = eye_meshes(scene)[0]
    rim = np.abs(mesh.normals[:, 2]) < 0.5
    assert rim.any() and (mesh.normal_radius[rim] == 2.0).all()
    assert (mesh.normal_radius[~rim] < 1e-5).all()


def test_a_long_bar_keeps_its_end_face_lit_under_gouraud(renderer_of, scene_from):
    """A cube scaled 3000 × 1 × 1: its end face's turned normals are 1/3000 long after the
    normal matrix, below the guard's 10⁻³, and Gouraud lit them with ambient only (0.04
    instead of 0.8, on both sides; found by review). Made unit at each vertex, they light."""
    scene = scene_from("""
        ambient = 0.2
        [render]
        width = 48
        height = 48
        shading = "gouraud"
        [camera]
        eye = [3.0, 0.3, 0.4]
        fov_y = 60.0
        near = 0.1
        far = 8.0
        [[light]]
        type = "point"
        position = [3.0, 2.0, 2.0]
        [material.m]
        ka = 0.2
        kd = [0.8, 0.5, 0.2]
        ks = 0.4
        ns = 10.0
        [[object]]
        mesh = "cube"
        material = "m"
        scale = [3000.0, 1.0, 1.0]
        translate = [-3000.0, 0.0, 0.0]
    """)
    gpu, expected, _ = rendered(renderer_of(96, 96), scene)
    assert gpu[48, 48, 0] > 0.5 and expected.image[48, 48, 0] > 0.5   # lit, not ambient only


def test_a_floor_as_large_as_allowed_is_drawn_whole(renderer_of, scene_from):
    """A plane 1400 across, as far as 10⁶ × near reaches (near = 0.001): the GPU clips its
    triangles at the near plane in float32, and 10⁷ × near across it lost pieces (100 times
    this floor: 9602 of the 11264 pixels below the horizon were black at 128², found by
    review). At the limit it is whole and checked like any floor."""
    scene = scene_from("""
        [render]
        width = 96
        height = 96
        [camera]
        eye = [0.0, 2.0, 6.0]
        near = 0.001
        far = 1000.0
        [[light]]
        type = "directional"
        direction = [0.0, -1.0, -0.3]
        [material.m]
        [[object]]
        mesh = "plane"
        material = "m"
        translate = [0.0, -1.0, 0.0]
        scale = 700.0
    """)
    renderer = renderer_of(96, 96)
    report = check_scene(renderer, scene)
    assert report.passed, [c.summary() for c in report.comparisons]
    below_horizon = report.comparisons[-1].gpu[48:]
    assert (below_horizon.max(axis=2) > 0).all()


@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_a_floor_seen_at_a_grazing_angle_is_checked(renderer_of, scene_from, shading):
    """Ambient alone, constant 0.3, on a floor seen from 0.05 above it: llvmpipe evaluates
    each plane a/w from the framebuffer's origin, and toward the horizon 1/w changes fast
    there, so Gouraud's 0.3 came out 0.300001, 159u off, 1.95 times the bound of its
    interpolation then (found by review; now 16u times the planes' lever at the origin)."""
    scene = scene_from("""
        ambient = 1.0
        [render]
        width = 160
        height = 160
        [camera]
        eye = [0.0, 0.05, 9.0]
        fov_y = 90.0
        [material.m]
        ka = 0.3
        [[object]]
        mesh = "plane"
        material = "m"
        scale = 10.0
    """)
    report = check_scene(renderer_of(160, 160), scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]


def test_a_denormal_highlight_times_f_radatten_may_have_been_flushed(renderer_of, scene_from):
    """k_s (V·R)^n_s at the highlight's far edge is about 10⁻³⁸, a denormal the GPU flushes
    to 0 before f_radatten = 100 multiplies it: the oracle's 8.8·10⁻³⁷ allowed no 0 there
    (found by review; invisible, but a failing check)."""
    scene = scene_from("""
        [render]
        width = 128
        height = 112
        [camera]
        eye = [3.2772, -0.0559, -1.1475]
        [[light]]
        type = "point"
        position = [3.035, 4.226, -4.112]
        attenuation = [0.01, 0.0, 0.0]
        [material.shiny_black]
        kd = 0.0
        ks = 0.4321
        [[object]]
        mesh = "sphere_lowpoly"
        material = "shiny_black"
    """)
    report = check_scene(renderer_of(128, 112), scene, viewer="infinite")
    assert report.passed, [c.summary() for c in report.comparisons]


EXTREMES = {   # finite in float32, far outside any lesson: (the scene's text → what, verdict)
    "ns 1e10, a zero channel of ks": (("ns = 20.0", "ns = 1e10"), ("ks = 0.5", "ks = [1.0, 0.0, 0.5]"),
                                      True),
    "scale 1e-39, denormal in float32": (("scale = 1.0", "scale = 1e-39"), None, False),
    # the farthest allowed (within 10¹⁸ of the eye, and 10⁶ × near; 10²⁰ is refused as the
    # scene loads)
    "translate 9e17": (("scale = 1.0", "scale = 1.0\n        translate = [9e17, 0.0, 0.0]"),
                       ("near = 0.05\n        far = 10.0", "near = 1e12\n        far = 1e18"),
                       False),
}


@pytest.mark.parametrize("extreme", EXTREMES)
def test_extreme_values_render_and_check_without_numpy_warnings(renderer_of, scene_from, extreme):
    """Each once printed a NumPy RuntimeWarning (overflow in the normal matrix's cast, in the
    oracle's interval of (V·R)^n_s, in its pixel boxes), and n_s = 10¹⁰ made the interval
    NaN where k_s is 0 (0 · inf), failing a correct render. Now a check passes the highlight
    of n_s = 10¹⁰ and finds nothing covered by the others (a point of no size; far away)."""
    first, second, passes = EXTREMES[extreme]
    text = sphere_scaled_by(1.0).replace("= 48", "= 64")   # a radius of 33 pixels
    for old, new in filter(None, (first, second)):
        assert old in text
        text = text.replace(old, new)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report = check_scene(renderer_of(64, 64), scene_from(text))
    assert all(np.isfinite(c.gpu).all() for c in report.comparisons)
    if passes:
        assert report.passed, [c.summary() for c in report.comparisons]
    else:
        assert all("nothing is covered" in c.summary() for c in report.comparisons)


def _default_scene_with(change: str):
    from dataclasses import replace

    from lighting_demo import default_scene
    scene = default_scene()
    materials, lights = scene.materials, scene.lights
    if "ns" in change:
        materials = {name: replace(m, ns=1e10) for name, m in materials.items()}
    if "exponent" in change:
        lights = tuple(replace(light, exponent=float(change.split()[-1]))
                       if light.type == "spot" else light for light in lights)
    if "k_t" in change:   # the sphere's red channel wholly transmitted, its blue not at all
        first = next(iter(materials))
        materials = {**materials, first: replace(materials[first], kt=(1.0, 0.5, 0.0))}
    assert (materials, lights) != (scene.materials, scene.lights)
    return replace(scene, materials=materials, lights=lights)


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("change", ["ns 1e10", "spot exponent 1e8", "spot exponent 1e30",
                                    "ns 1e10, k_t 1"])
@pytest.mark.slow
def test_a_power_past_float32s_range_leaves_the_bound_open_not_nan(renderer_of, change,
                                                                   shading):
    """Past n ≈ 2.7·10⁸ GLSL lets pow(x ≤ 1, n) overflow: the oracle's bound above is then
    inf. Times a factor that is 0 (f_angatten outside the cone, a light's bracket where N·L ≤
    0, 1 − k_t at k_t = 1, a Gouraud corner of weight 0) it was NaN, and a check of the
    default scene with n_s = 10¹⁰ or a_l = 10⁸ failed a correct render, with a NumPy
    warning. A zero factor gives 0, as the GPU's finite factors do; a pixel a Gouraud corner
    left unbounded is unbounded both ways."""
    scene = _default_scene_with(change)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        report = check_scene(renderer_of(128, 128), scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]
    for comparison in report.comparisons:
        assert not (np.isnan(comparison.expected.lo).any() or np.isnan(comparison.expected.hi).any())
    # the bound is open above where pow's error passes float32's range: at the highlight's
    # peak for n_s = 10¹⁰ (Gouraud's vertices and flat's centroids miss it: none has a
    # cosine within 10⁻⁷ of 1, even at the end of its bound), where the cone's cosine may
    # reach 1 for a_l = 10³⁰: at a Gouraud vertex, and then both ways round it (flat's
    # centroids and Phong's pixel centres at 128² lie too far from the axis for that)
    last = report.comparisons[-1]
    lo, hi = last.expected.lo, last.expected.hi
    if (change.startswith("ns") and shading == "phong"
            or change.endswith("1e30") and shading == "gouraud"):
        assert np.isposinf(hi).any()
        # and the check says how many compared pixels it cannot bound
        assert last.open_bounds > 0 and f"({last.open_bounds} with an open bound)" in \
            last.summary()
    else:
        assert last.open_bounds == 0 and "open bound" not in last.summary()
    if change.endswith("1e30") and shading == "gouraud":
        assert np.isneginf(lo).any() and np.array_equal(np.isneginf(lo), np.isposinf(hi))


@pytest.mark.parametrize("shading", SHADINGS)
def test_the_narrowest_field_of_view_allowed_is_drawn_right(renderer_of, shading):
    """fov_y = 0.01° (the least camera.fov_y may be; 10⁻⁷° drew wrong pixels far from any
    edge) on the default scene's floor, at its left edge: the floor, its silhouette against
    the background, and the background, each within the bound."""
    from dataclasses import replace

    from lighting_demo import default_scene
    from lighting_demo.scene import MIN_FOV_Y
    scene = default_scene()
    scene = replace(scene, camera=replace(scene.camera, fov_y=MIN_FOV_Y,
                                          target=(-4.0, -1.0, 0.3)))
    report = check_scene(renderer_of(128, 128), scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]
    covered = report.comparisons[-1].expected.covered
    assert 0.2 < covered.mean() < 0.8   # the edge crosses the view


# 11. many lights summing past 1 -----------------------------------------------------------------

def test_many_lights_sum_past_one_unclamped_and_saturate_the_png(renderer_of, scene_from):
    lights = "".join(f'[[light]]\ntype = "directional"\ndirection = [{float(np.sin(a))!r}, -1.0, '
                     f'{float(np.cos(a))!r}]\nintensity = 0.3\n'
                     for a in map(float, np.linspace(0, 2 * np.pi, 16, endpoint=False)))
    scene = scene_from(plane(lights))
    gpu, expected, _ = rendered(renderer_of(SIZE, SIZE), scene)
    assert gpu.max() > 2.0 and expected.image.max() > 2.0
    assert (to_8bit(gpu)[gpu > 1.0] == 255).all()


# 12. intensities near float32's top ---------------------------------------------------------------

BRIGHT_SPHERE = """
    ambient = {ambient!r}
    [render]
    width = 64
    height = 64
    background = {background!r}
    environment = "scene"
    [camera]
    eye = [0.0, 0.0, {eye_z!r}]
    near = {near!r}
    [material.m]
    ka = {ka}
    kd = 0.0
    kt = {kt}
    [[object]]
    mesh = "sphere"
    material = "m"
"""
# the fuzz's finds, each within the lit sum's old limit (3.4·10³⁸) and not finite under
# Gouraud on both backends: (the field a refusal names, its value, the scene's other keys)
BRIGHT = {
    # Gouraud's colour/w at the vertex 0.02 from the eye: 5·10³⁸, inf; then inf·0: all NaN
    "the eye 0.02 from a sphere": ("ambient", 1e37, dict(eye_z=1.02, near=1e-4, ka=1.0, kt=0.0)),
    # the planes of colour/w set up at the framebuffer's origin: Inf at the silhouette
    "the eye 3 from a sphere": ("ambient", 1e38, dict(eye_z=3.0, near=0.1, ka=1.0, kt=0.0)),
    # and with the near plane just in front of it (w ≥ 2 there): the lever alone overflows
    "the eye 3 from a sphere, near 1.9": ("ambient", 1e38,
                                          dict(eye_z=3.0, near=1.9, ka=1.0, kt=0.0)),
    # the background in the cube map, refracted into Gouraud's colours and interpolated
    "a background seen through glass": ("render.background", 3e38,
                                        dict(eye_z=3.0, near=0.1, ka=0.0, kt=1.0)),
}


def bright_scene(case: str, value: float) -> str:
    """BRIGHT's scene for `case`, with its field set to `value` (the other to 0)."""
    field, _, keys = BRIGHT[case]
    values = {"ambient": 0.0, "background": 0.0, field.split(".")[-1]: value}
    return BRIGHT_SPHERE.format(**values, **keys)


@pytest.mark.parametrize("case", BRIGHT)
def test_an_intensity_past_the_brightest_allowed_is_refused_when_the_scene_loads(scene_from,
                                                                                  case):
    field, value, keys = BRIGHT[case]
    with pytest.raises(SceneError) as refused:
        scene_from(bright_scene(case, value))
    assert refused.value.field == field and "\n" not in str(refused.value)
    assert f"at most {brightest_allowed(keys['near']):.3g}" in refused.value.message


@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("case", BRIGHT)
def test_the_brightest_allowed_renders_finite_and_checks(renderer_of, scene_from, case,
                                                         shading):
    """At the limit itself (brightest_allowed(near), rounded to a float32 uniform by at most
    u, which its 2⁴⁰ margin over the interpolation's lever takes) every value is finite and
    the check passes."""
    keys = BRIGHT[case][2]
    limit = brightest_allowed(keys["near"])
    scene = scene_from(bright_scene(case, limit))
    report = check_scene(renderer_of(64, 64), scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]
    brightest = report.comparisons[-1].gpu
    assert np.isfinite(brightest).all() and brightest.max() >= limit * (1 - 4 * U)


@pytest.mark.parametrize("msaa", [2, 4])
@pytest.mark.parametrize("shading", SHADINGS)
def test_the_msaa_resolve_of_the_brightest_allowed_is_finite(backend, scene_from, shading,
                                                             msaa):
    """The resolve sums a pixel's samples before dividing by their number: 4 samples of
    ambient 10³⁸ (llvmpipe gives the same for 2) summed to inf, where the render without MSAA was
    finite. At the limit each sample is the background's 0 or a value of the sphere, which
    lies in the oracle's interval for the sphere's pixels [lo, hi] (the ambient term alone, a
    constant whose interval does not depend on where in its triangle it is taken): every
    pixel, an average, lies in [0, max hi], and one inside the sphere in [min lo, max hi],
    each widened by the resolve's N − 1 sums and one division (N u)."""
    from lighting_demo import Renderer
    case = "the eye 3 from a sphere"
    scene = scene_from(bright_scene(case, brightest_allowed(BRIGHT[case][2]["near"])))
    with Renderer(64, 64, msaa=msaa, backend=backend) as renderer:
        image = renderer.render(scene, shading=shading)
    expected = oracle.render(scene, Features.from_scene(scene, shading=shading), 64, 64)
    covered = expected.covered
    lo, hi = expected.lo[covered].min(), expected.hi[covered].max()
    assert np.isfinite(image).all()
    assert (image >= 0).all() and (image <= hi * (1 + msaa * U)).all()
    inside = covered.copy()   # and its four neighbours: no sample of the background
    inside[1:-1, 1:-1] &= covered[:-2, 1:-1] & covered[2:, 1:-1] & covered[1:-1, :-2] \
        & covered[1:-1, 2:]
    inside[[0, -1]] = inside[:, [0, -1]] = False
    assert inside.sum() > 1000
    assert (image[inside] >= lo * (1 - msaa * U)).all()


def test_a_png_of_nan_or_inf_is_written_without_numpy_warnings():
    """No scene within the limits gives NaN or Inf, but a render that did (a mesh of slivers
    past the interpolation's assumed lever) must still write its PNG quietly: NaN as 0,
    +inf as 255, −inf as 0, as clamping to [0, 1] takes the infinities."""
    image = np.array([[[np.nan, np.inf, -np.inf], [0.5, 2.0, -1.0]]], dtype=np.float32)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert to_8bit(image).tolist() == [[[0, 255, 0], [128, 255, 0]]]
        assert png_bytes(image)


# the lesson of Gouraud shading is not a bug ------------------------------------------------------

@pytest.mark.parametrize("shading", ["gouraud", "phong"])
def test_the_lowpoly_sphere_is_finite_and_agrees_with_the_oracle(renderer_of, scene_from, shading):
    scene = scene_from(sphere_at((0.0, 0.0, 0.0)).replace('"sphere"', '"sphere_lowpoly"'))
    rendered(renderer_of(48, 48), scene, shading=shading)
