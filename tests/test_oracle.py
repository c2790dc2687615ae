"""Tier 1 (docs/checking.md): the oracle itself against closed forms, no GPU involved.

The oracle works in float64, so where its geometry is exact (a plane, rays through pixel
centres) it must match the closed form to within float64 rounding: 1e-12 relative.
"""
from __future__ import annotations

import importlib

import numpy as np
import pytest

from lighting_demo import Features, oracle
from lighting_demo.models import load_mesh
from lighting_demo.oracle.terms import (diffuse, f_angatten, f_radatten, refraction_T,
                                        specular_blinn, specular_phong, transmit)

from scenes import FOV, HEIGHT, plane_from_above

EXACT = 1e-12   # float64 rounding of a few dozen operations, relative
SIZE = 33       # odd: the centre pixel's ray is the camera's axis


def top_down(lights: str, ks: float = 0.0, ns: float = 20.0) -> str:
    return plane_from_above(lights, size=SIZE, ks=ks, ns=ns)


FROM_ABOVE = '[[light]]\ntype = "directional"\ndirection = [0, -1, 0]'   # N·L = 1 on the plane


def tilted(t: float) -> str:
    """A directional light t radians from the plane's normal, in the x-y plane."""
    return f'[[light]]\ntype = "directional"\ndirection = [{-float(np.sin(t))!r}, {-float(np.cos(t))!r}, 0.0]'


def plane_points() -> np.ndarray:
    """(H, W, 3) the world point of y = 0 under each pixel centre (docs/design.md)."""
    ndc = (np.arange(SIZE) + 0.5) / SIZE * 2.0 - 1.0
    half = HEIGHT * np.tan(np.radians(FOV) / 2.0)
    x, z = np.meshgrid(ndc * half, ndc * half)   # row 0 (the top) is −z
    return np.stack([x, np.zeros_like(x), z], axis=-1)


def render(scene, **choices):
    return oracle.render(scene, Features.from_scene(scene, **choices), SIZE, SIZE)


def test_pixel_centres_hit_the_plane_where_the_closed_form_says(scene_from):
    image = render(scene_from(top_down(FROM_ABOVE)))
    assert image.covered.all()
    eye_P = image.term("P")             # eye space: world (x, y, z) → (x, −z, y − 3)
    world = plane_points()
    expected = np.stack([world[..., 0], -world[..., 2], world[..., 1] - HEIGHT], axis=-1)
    assert np.allclose(eye_P, expected, rtol=0, atol=EXACT * HEIGHT)


@pytest.mark.parametrize("theta", np.linspace(0.0, 120.0, 25))
def test_lambert_over_theta(scene_from, theta):
    """A directional light θ from the normal: k_d I_l cos θ on every pixel, 0 beyond 90°."""
    t = np.radians(theta)
    light = tilted(t)
    image = render(scene_from(top_down(light)), stages=("diffuse",))
    expected = 0.8 * max(np.cos(t), 0.0)
    assert np.allclose(image.image, expected, rtol=0, atol=EXACT)


def test_f_radatten_at_a_known_distance(scene_from):
    """a = (1, 0.09, 0.032) at d = 50: 1 / (1 + 4.5 + 80) = 1/85.5."""
    assert f_radatten(50.0, (1.0, 0.09, 0.032)) == pytest.approx(1 / 85.5, rel=EXACT)
    light = """
        [[light]]
        type = "point"
        position = [0.0, 50.0, 0.0]
        attenuation = [1.0, 0.09, 0.032]
    """
    image = render(scene_from(top_down(light)), stages=("diffuse", "radial"))
    c = SIZE // 2
    terms = image.terms_at(c, c)
    assert terms["light[0] (point).d"] == pytest.approx(50.0, rel=EXACT)
    assert terms["light[0] (point).f_radatten"] == pytest.approx(1 / 85.5, rel=EXACT)
    assert image.image[c, c] == pytest.approx(np.full(3, 0.8 / 85.5), rel=EXACT)


def test_f_radatten_falls_with_distance():
    d = np.linspace(0.0, 100.0, 1001)
    assert (np.diff(f_radatten(d, (1.0, 0.3, 0.2))) < 0).all()


@pytest.mark.parametrize("cutoff, exponent", [(10.0, 0.0), (25.0, 8.0), (60.0, 2.0), (90.0, 1.0)])
def test_spotlight_boundary_is_the_circle_h_tan_theta(scene_from, cutoff, exponent):
    h = 2.0
    light = f"""
        [[light]]
        type = "spot"
        position = [0.0, {h}, 0.0]
        direction = [0.0, -1.0, 0.0]
        cutoff = {cutoff}
        exponent = {exponent}
    """
    image = render(scene_from(top_down(light)), stages=("diffuse", "angular"))
    rho = np.hypot(plane_points()[..., 0], plane_points()[..., 2])
    cos_angle = h / np.hypot(h, rho)
    inside = rho < h * np.tan(np.radians(cutoff)) * (1 - 1e-9)
    outside = rho > h * np.tan(np.radians(cutoff)) * (1 + 1e-9)
    f = image.term("light[0] (spot).f_angatten")
    assert np.allclose(f[inside], cos_angle[inside] ** exponent, rtol=EXACT, atol=0)
    assert (f[outside] == 0).all()
    if cutoff < 60:
        assert inside.any() and outside.any()
    assert f_angatten(np.cos(np.radians(cutoff)), np.cos(np.radians(cutoff)), exponent) > 0, \
        "a point exactly on the cone's edge is inside (V_obj·V_light ≥ cos θ_l)"


@pytest.mark.parametrize("theta", [0.0, 10.0, 30.0, 50.0, 70.0, 85.0])
def test_phong_and_blinn_for_a_fixed_viewer_and_distant_light(scene_from, theta):
    """V = N (looking straight down, infinite viewer) and L at θ from N, all coplanar: the
    angle between V and R is θ, between N and H it is θ/2. So (V·R)^n = cos^n θ and
    (N·H)^n = cos^n (θ/2)."""
    t = np.radians(theta)
    light = tilted(t)
    scene = scene_from(top_down(light, ks=0.5, ns=20.0))
    phong = render(scene, stages=("specular",), specular="phong", viewer="infinite")
    blinn = render(scene, stages=("specular",), specular="blinn", viewer="infinite")
    assert np.allclose(phong.image, 0.5 * np.cos(t) ** 20, rtol=EXACT, atol=EXACT)
    assert np.allclose(blinn.image, 0.5 * np.cos(t / 2) ** 20, rtol=EXACT, atol=EXACT)


def test_local_viewer_highlight_peaks_at_the_mirror_point(scene_from):
    """Eye at height 3, light at height 5, both above the origin: along the row z = 0 a point
    x from the origin sees V at atan(x/3) and R at atan(x/5) on the other side of N, so
    V·R = cos(atan(x/3) + atan(x/5)) and N·H = cos of half that; both are 1 at x = 0."""
    light = '[[light]]\ntype = "point"\nposition = [0.0, 5.0, 0.0]'
    scene = scene_from(top_down(light, ks=1.0, ns=10.0))
    x = plane_points()[SIZE // 2, :, 0]
    angle = np.arctan(np.abs(x) / 3) + np.arctan(np.abs(x) / 5)
    for model, expected in (("phong", np.cos(angle)), ("blinn", np.cos(angle / 2))):
        image = render(scene, stages=("specular",), specular=model)
        assert np.allclose(image.image[SIZE // 2, :, 0], expected ** 10, rtol=1e-10, atol=EXACT)
        assert image.image[SIZE // 2, SIZE // 2, 0] == pytest.approx(1.0, rel=EXACT)


def test_ambient_is_k_a_times_I_a_whatever_k_d(scene_from):
    """k_a, k_d and I_a all differ (channel by channel): an ambient term that took k_d, or
    left I_a out, fails here; with the diffuse stage the two simply add (N·L = 1)."""
    scene = scene_from(top_down(FROM_ABOVE)
                       .replace("ambient = 0.0", "ambient = [0.5, 0.25, 0.125]")
                       .replace("ka = 0.0", "ka = [0.2, 0.4, 0.6]"))
    ambient = np.array([0.2 * 0.5, 0.4 * 0.25, 0.6 * 0.125])
    assert np.allclose(render(scene, stages=("ambient",)).image, ambient, rtol=EXACT, atol=0)
    assert np.allclose(render(scene, stages=("ambient", "diffuse")).image, ambient + 0.8,
                       rtol=EXACT, atol=0)


def test_a_surface_lit_from_behind_has_no_diffuse_and_no_highlight():
    """N·L ≤ 0: the light is behind the surface, and the lecture gates both terms off, even
    where V·R or N·H is 1 (a grazing view, the light beyond the surface along it)."""
    NoL = -np.logspace(-7, 0, 50)
    ks, Il = np.array([0.5, 0.6, 0.7]), np.array([1.0, 0.9, 0.8])
    assert (diffuse(ks, Il, NoL) == 0).all()
    for specular in (specular_phong, specular_blinn):
        assert (specular(ks, Il, NoL, np.ones_like(NoL), 24.0) == 0).all()
        assert (specular(ks, Il, np.zeros_like(NoL), np.ones_like(NoL), 0.0) == 0).all()
    # the control: in front, the same cosine gives the full highlight
    assert specular_phong(ks, Il, 1e-7, 1.0, 24.0) == pytest.approx(ks * Il, rel=EXACT)


def test_transmit_is_the_blend_of_what_is_reflected_and_what_is_seen_through():
    """I = (1 − k_t) I_refl + k_t I_trans: k_t = 0 is the surface alone, 1 what lies behind,
    ½ their mean, channel by channel."""
    I_refl, I_trans = np.array([0.9, 0.6, 0.3]), np.array([0.1, 0.2, 0.5])
    assert np.array_equal(transmit([0.0, 0.0, 0.0], I_refl, I_trans), I_refl)
    assert np.array_equal(transmit([1.0, 1.0, 1.0], I_refl, I_trans), I_trans)
    assert np.allclose(transmit([0.5, 0.5, 0.5], I_refl, I_trans), (I_refl + I_trans) / 2,
                       rtol=EXACT, atol=0)
    assert np.allclose(transmit([0.0, 0.5, 1.0], I_refl, I_trans), [0.9, 0.4, 0.5],
                       rtol=EXACT, atol=0)


# A transparent plane above top_down's floor, k_t = 0, ½ and 1 in its three channels
GLASS_OVER_THE_FLOOR = top_down(FROM_ABOVE) + """
    [material.glass]
    ka = 0.0
    kd = 0.3
    kt = [0.0, 0.5, 1.0]
    [[object]]
    mesh = "plane"
    material = "glass"
    translate = [0.0, 0.5, 0.0]
"""


def test_a_glass_floor_over_an_opaque_one_shows_the_blend_of_the_two(scene_from):
    """A transparent plane above the floor, both lit straight from above (N·L = 1), seen from
    above: each pixel the glass covers is (1 − k_t) k_d,glass + k_t k_d,floor, with k_t = 0, ½
    and 1 in the three channels."""
    scene = scene_from(GLASS_OVER_THE_FLOOR)
    image = render(scene, stages=("diffuse", "transparency"))
    glass = image.fragments.object == 1
    assert glass[SIZE // 2, SIZE // 2] and not glass[0, 0]
    assert np.allclose(image.image[glass], [0.3, (0.3 + 0.8) / 2, 0.8], rtol=EXACT, atol=0)
    assert np.allclose(image.image[~glass], 0.8, rtol=EXACT, atol=0)


def test_a_value_outside_its_own_bound_is_an_error_of_the_oracle(scene_from, monkeypatch):
    """The bound of each term comes from the same function as its value. Where the two part
    (here transmit swapped for the layers' blend, its bound left as it was) the bound no
    longer tests what the value shows, and the oracle says so rather than pass or fail the
    GPU by it."""
    oracle_render = importlib.import_module("lighting_demo.oracle.render")   # (not the function)
    scene = scene_from(GLASS_OVER_THE_FLOOR)
    render(scene, stages=("diffuse", "transparency"))   # the control
    monkeypatch.setattr(oracle_render, "transmit", lambda kt, I_refl, I_trans: transmit(
        1.0 - np.asarray(kt), I_refl, I_trans))
    with pytest.raises(RuntimeError, match=r"value at pixel \(\d+, \d+\).*outside its own bound"):
        render(scene, stages=("diffuse", "transparency"))


def test_refraction_obeys_snells_law():
    """T is a unit vector in the plane of N and V, on the far side of the surface, with
    sin θ_r = (η_i/η_r) sin θ_i; past the critical angle (sin θ_i > η_r/η_i) it is V mirrored
    about N: total internal reflection."""
    rng = np.random.default_rng(7)
    N = rng.normal(size=(2000, 3))
    N /= np.linalg.norm(N, axis=1, keepdims=True)
    V = rng.normal(size=(2000, 3))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    V = np.where((np.einsum("ij,ij->i", N, V) < 0)[:, None], -V, V)   # the viewer's side
    cos_i = np.einsum("ij,ij->i", N, V)
    sin_i = np.sqrt(1 - cos_i**2)
    for eta_r in (1.0, 1.33, 1.5, 2.0, 0.7):
        T = refraction_T(N, V, 1.0, eta_r)
        assert np.allclose(np.linalg.norm(T, axis=1), 1.0, atol=1e-12)
        assert np.allclose(np.einsum("ij,ij->i", np.cross(N, V), T), 0.0, atol=1e-12)
        reflected = sin_i > eta_r
        sin_r = np.linalg.norm(np.cross(N, T), axis=1)
        assert np.allclose(sin_r[~reflected], sin_i[~reflected] / eta_r, atol=1e-12)
        assert (np.einsum("ij,ij->i", N[~reflected], T[~reflected]) <= 0).all()
        mirror = 2 * cos_i[:, None] * N - V
        assert np.allclose(T[reflected], mirror[reflected], atol=1e-12)
        assert reflected.any() == (eta_r < 1.0)
    assert np.allclose(refraction_T(N, V, 1.0, 1.0), -V, atol=1e-12), "η = 1: straight on"


def test_the_nearer_surface_wins_the_depth_test(scene_from):
    scene = scene_from(top_down(FROM_ABOVE) + """
        [material.red]
        kd = [1.0, 0.0, 0.0]
        ka = 0.0
        [[object]]
        mesh = "plane"
        material = "red"
        translate = [0.0, 0.5, 0.0]     # above the floor: nearer the eye, smaller
    """)
    image = render(scene, stages=("diffuse",))
    red = image.fragments.object == 1
    assert red[SIZE // 2, SIZE // 2] and not red[0, 0]
    assert np.allclose(image.image[red], [1.0, 0.0, 0.0])
    # the raised unit square seen from 2.5 above covers |x|, |z| ≤ 1 at distance 2.5
    half = 2.5 * np.tan(np.radians(FOV) / 2)
    ndc = (np.arange(SIZE) + 0.5) / SIZE * 2 - 1
    inside = (np.abs(ndc * half) < 1.0)
    assert (red == np.outer(inside, inside)).all()


def test_nothing_behind_the_eye_or_past_far_is_drawn(scene_from):
    scene = scene_from(top_down(FROM_ABOVE)
                       .replace("target = [0.0, 0.0, 0.0]", "target = [0.0, 6.0, 0.0]"))
    assert not render(scene).covered.any()
    far = scene_from(top_down(FROM_ABOVE)
                     .replace("fov_y", "far = 2.0\n        fov_y"))
    assert not render(far).covered.any()


def test_a_fine_sphere_has_the_exact_normals_within_its_tessellation(scene_from):
    """The 20480-triangle sphere against the exact unit sphere, pixel by pixel.

    Vertex normals are exact, so the renormalised interpolated normal differs from the
    exact normal at the same point of the triangle by at most c²/2, c the largest angular
    circumradius of a face; and the ray meets the flat face up to the sagitta s = 1 − cos c
    away from the sphere, which turns the exact normal by at most s / cos γ (γ between the
    ray and the normal). Pixels with cos γ ≥ 0.5 are checked."""
    scene = scene_from("""
        [render]
        width = 96
        height = 96
        [camera]
        eye = [0.0, 0.0, 3.0]
        fov_y = 45.0
        [material.m]
        ka = 0.0
        [[object]]
        mesh = "sphere"
        material = "m"
        [[light]]
        type = "directional"
        direction = [-1.0, -1.0, -1.0]
    """)
    image = oracle.render(scene, Features.from_scene(scene, stages=("diffuse",)), 96, 96)
    mesh = load_mesh(scene.objects[0].mesh_path)
    corners = mesh.positions[mesh.faces].astype(np.float64)
    a, b, c = (np.linalg.norm(corners[:, i] - corners[:, j], axis=1) for i, j in ((1, 2), (2, 0), (0, 1)))
    area = np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]), axis=1) / 2
    circumradius = np.arcsin(np.minimum(a * b * c / (4 * area), 1.0)).max()
    sagitta = 1 - np.cos(circumradius)

    covered = image.covered
    N = image.term("N")[covered]                         # eye space; the eye is at the origin
    P = image.term("P")[covered]
    ray = P / np.linalg.norm(P, axis=1, keepdims=True)
    centre = np.array([0.0, 0.0, -3.0])
    b_ = ray @ centre
    t = b_ - np.sqrt(b_**2 - (centre @ centre - 1.0))    # the ray's hit on the exact sphere
    exact = t[:, None] * ray - centre
    cos_gamma = -np.sum(ray * exact, axis=1)
    checked = cos_gamma >= 0.5
    bound = circumradius**2 / 2 + sagitta / cos_gamma
    error = np.linalg.norm(N - exact, axis=1)
    assert checked.mean() > 0.6
    assert (error[checked] <= bound[checked]).all(), error[checked].max()
    L = np.ones(3) / np.sqrt(3)                           # the view is not rotated: eye = world axes
    lambert = 0.7 * np.maximum(exact @ L, 0.0)
    assert (np.abs(image.image[covered][:, 0] - lambert)[checked] <= 0.7 * bound[checked]).all()


def test_each_pixels_distance_to_its_triangles_edges_is_the_projected_one(scene_from):
    """The distance in pixels from a centre to each edge of its triangle, which decides where
    the GPU may take the triangle across (flat shading, split-normal seams): here measured on
    the projected triangle itself. It had been found from screen-space barycentrics taken as
    the perspective-correct ones divided by w (λ_k ∝ b_k w_k), up to 5 times off on a floor
    seen at a slant (found by review)."""
    from lighting_demo.oracle.raster import View, cast, eye_meshes, fragments
    scene = scene_from("""
        [camera]
        eye = [0.3, 1.2, 3.0]
        target = [0.0, -0.5, -2.0]
        fov_y = 70.0
        [material.m]
        [[object]]
        mesh = "plane_fine"
        material = "m"
        scale = 3.0
    """)
    view = View.of(scene.camera, 64, 48)
    hits = cast(eye_meshes(scene), view)
    front = fragments(hits, hits.nearest())
    index = np.flatnonzero(front.covered)
    corners = hits.corners[hits.first[front.object.ravel()[index]] + front.triangle]
    assert (corners[..., 2] < 0).all()   # every vertex in front of the eye: projectable
    # pixel coordinates of each vertex and of each centre (x right, y down, centres at k + ½)
    u = (corners[..., 0] / -corners[..., 2] - view.x[0]) / view.dx + 0.5
    v = (corners[..., 1] / -corners[..., 2] - view.y[0]) / view.dy + 0.5
    centre_u, centre_v = index % view.width + 0.5, index // view.width + 0.5
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3   # the edge opposite vertex k
        eu, ev = u[:, j] - u[:, i], v[:, j] - v[:, i]
        exact = np.abs(eu * (centre_v - v[:, i]) - ev * (centre_u - u[:, i])) / np.hypot(eu, ev)
        np.testing.assert_allclose(front.edge_distance[:, k], exact, rtol=1e-9, atol=1e-9)


GLASS_BEFORE_A_WALL = """
    ambient = 0.3
    [camera]
    eye = [0.3, 0.2, 2.0]
    fov_y = 50.0
    near = 0.05
    [[light]]
    type = "point"
    position = [1.0, 2.0, 2.0]
    [material.glass]
    kd = [0.2, 0.4, 0.9]
    ks = 0.5
    kt = 0.6
    eta = 1.5
    [material.wall]
    kd = 0.7
    [[object]]
    mesh = "sphere_lowpoly"
    material = "glass"
    scale = 0.6
    [[object]]
    mesh = "cube"
    material = "wall"
    translate = [0.0, 0.0, -1.5]
    scale = [3.0, 3.0, 0.2]
"""


@pytest.mark.parametrize("choices", [
    {"shading": "flat"}, {"shading": "gouraud"}, {"shading": "phong"},
    {"stages": ("ambient", "diffuse", "specular", "transparency")},
    {"stages": ("ambient", "diffuse", "specular", "transparency", "refraction")}])
def test_a_window_of_the_image_has_the_whole_images_pixels(scene_from, choices):
    """`explain` renders only a window round its pixel: each pixel's value, bounds and doubts
    are the whole image's, bit for bit, where the planes' lever from the framebuffer's origin
    (at the window's far corner) is the largest, and at the image's corner. Only the window's
    border pixels cannot see an edge just outside it."""
    from lighting_demo import default_scene
    from lighting_demo.oracle.raster import edges
    width, height = 96, 80
    for scene in (default_scene(), scene_from(GLASS_BEFORE_A_WALL)):
        features = Features.from_scene(scene, **choices)
        whole = oracle.render(scene, features, width, height)
        assert whole.covered.any() and edges(whole.fragments).any()
        for column, row, w, h in ((30, 17, 25, 31), (0, 0, 9, 7), (71, 60, 25, 20)):
            part = oracle.render(scene, features, width, height, window=(column, row, w, h))
            inner = np.s_[1:h - 1, 1:w - 1]
            of_whole = np.s_[row + 1:row + h - 1, column + 1:column + w - 1]
            for name, of in (("image", lambda o: o.image), ("lo", lambda o: o.lo),
                             ("hi", lambda o: o.hi), ("doubts", lambda o: o.ambiguous),
                             ("seen through", lambda o: o.edges),
                             ("depth", lambda o: o.fragments.depth),
                             ("edges", lambda o: edges(o.fragments))):
                assert np.array_equal(of(part)[inner], of(whole)[of_whole]), (name, column, row)


@pytest.mark.slow
@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_renders_sharing_a_geometry_are_the_renders_made_alone(scene_from, shading):
    """`check`'s renders of each stage set and of each light alone share the oracle's
    geometry (oracle.Geometry: meshes, hits, front-most fragments, what Phong's and
    Gouraud's interpolation take from them):
    each is the render made on its own, bit for bit, with the transparency stage off and on
    (which change what is hit) and with refraction."""
    from dataclasses import replace

    from lighting_demo import default_scene
    for scene in (default_scene(), scene_from(GLASS_BEFORE_A_WALL)):
        geometry = oracle.Geometry()
        on = Features.from_scene(scene, None, shading).stages
        renders = [(scene, on[:k]) for k in range(1, len(on) + 1)]
        renders += [(replace(scene, lights=(light,)), on) for light in scene.lights]
        for seen, stages in renders + renders[::-1]:   # and again from the parts kept
            features = Features.from_scene(seen, stages, shading)
            shared = oracle.render(seen, features, 48, 40, geometry=geometry)
            alone = oracle.render(seen, features, 48, 40)
            for name in ("image", "lo", "hi", "ambiguous", "edges"):
                assert np.array_equal(getattr(shared, name), getattr(alone, name)), \
                    (name, stages, len(seen.lights))
            assert shared.term_names == alone.term_names
            for term in alone.term_names:   # Gouraud's and flat's interpolated from corners
                assert np.array_equal(shared.term(term), alone.term(term), equal_nan=True), \
                    (term, stages, len(seen.lights))


def test_renders_of_each_shading_share_a_geometry():
    """Figure 11's panels, Gouraud beside Phong, share one Geometry: each shading's
    interpolation is kept apart, and each render is the one made alone, bit for bit."""
    from lighting_demo import default_scene
    scene = default_scene()
    geometry = oracle.Geometry()
    for shading in ("gouraud", "phong", "flat", "phong", "gouraud"):
        features = Features.from_scene(scene, None, shading)
        shared = oracle.render(scene, features, 48, 40, geometry=geometry)
        alone = oracle.render(scene, features, 48, 40)
        for name in ("image", "lo", "hi", "ambiguous"):
            assert np.array_equal(getattr(shared, name), getattr(alone, name)), (name, shading)


@pytest.mark.parametrize("shading", ["flat", "gouraud", "phong"])
def test_a_geometry_starts_anew_for_anything_its_parts_depend_on(scene_from, shading):
    """A Geometry keeps one geometry: a render through it of other objects, another camera,
    size, window, sub-pixel precision or set of transparent objects is that render, bit for
    bit, as one made alone; and so is the render after it, back on the first scene. (Both
    objects are glass in the first scene, so that the wall turned opaque still leaves the
    transparency stage on, where the set of transparent objects changes what is culled.)"""
    from dataclasses import replace
    glass = scene_from(GLASS_BEFORE_A_WALL)
    base = replace(glass, materials={**glass.materials,
                                     "wall": replace(glass.materials["wall"], kt=(0.5,) * 3)})
    sphere, wall = base.objects
    first = (base, 48, 40, 8, None)
    others = [(glass, 48, 40, 8, None),                                  # the wall opaque
              (base, 48, 40, 4, None),                                   # sub-pixel bits
              (base, 48, 40, 8, (5, 6, 20, 20)),                         # a window
              (replace(base, objects=(replace(sphere, translate=(0.3, 0.0, 0.0)), wall)),
               48, 40, 8, None),                                         # an object moved
              (replace(base, camera=replace(base.camera, eye=(0.0, 1.0, 2.2))),
               48, 40, 8, None),                                         # the camera
              (base, 40, 48, 8, None)]                                   # the size
    geometry = oracle.Geometry()
    for seen, width, height, bits, window in [r for other in others for r in (first, other)]:
        for transparency in (False, True):
            stages = [s for s in Features.from_scene(seen, None, shading).stages
                      if transparency or s not in ("transparency", "refraction")]
            features = Features.from_scene(seen, stages, shading)
            shared = oracle.render(seen, features, width, height, bits, window,
                                   geometry=geometry)
            alone = oracle.render(seen, features, width, height, bits, window)
            for name, of in (("image", lambda o: o.image), ("lo", lambda o: o.lo),
                             ("hi", lambda o: o.hi), ("doubts", lambda o: o.ambiguous),
                             ("seen through", lambda o: o.edges),
                             ("depth", lambda o: o.fragments.depth),
                             ("rival depth", lambda o: o.fragments.rival_depth)):
                assert np.array_equal(of(shared), of(alone)), (name, width, height, bits, window)


# -- the bounds on unit vectors and their cosines (oracle/error.py) --------------------------

def _units(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _moved(rng, a, reach):
    """Unit vectors up to `reach` (n,) from the unit vectors a, and how far each moved."""
    moved = a + _units(rng, len(a)) * (reach * rng.uniform(0, 1, len(a)))[:, None]
    moved /= np.linalg.norm(moved, axis=1, keepdims=True)
    return moved, np.linalg.norm(moved - a, axis=1)


@pytest.mark.parametrize("reach", [1e-6, 1e-3, 0.1, 0.5])
def test_the_cosines_of_moved_unit_vectors_stay_within_their_bounds(reach):
    """Exact unit vectors moved to other unit vectors (no rounding: every rounding term of
    the bounds is slack here), half of them near Phong's mirror point R = V, where V·R is
    flat in N: a·b within unit_dot_radius, V·R within mirror_cosine_radius, and v/|v| of a
    moved v within unit_radius. Each is within a few per cent of tight at some reach (a
    bound that dropped its second-order term, the factor 2 of N's or the e/2 of a unit
    vector's, fails here)."""
    from lighting_demo.oracle.error import (NORMALIZE, mirror_cosine_radius, unit_dot_radius,
                                            unit_radius)
    rng = np.random.default_rng(25)
    n = 100_000
    N, L, V = (_units(rng, n) for _ in range(3))
    R = 2 * np.sum(N * L, axis=1)[:, None] * N - L
    V[: n // 2] = R[: n // 2] + 0.05 * rng.normal(size=(n // 2, 3))
    V /= np.linalg.norm(V, axis=1, keepdims=True)
    reaches = reach * rng.uniform(0, 1, size=(3, n))
    (N2, rN), (L2, rL), (V2, rV) = (_moved(rng, a, r) for a, r in zip((N, L, V), reaches))
    NoL = np.sum(N * L, axis=1)
    assert np.all(np.abs(np.sum(N2 * L2, axis=1) - NoL) <= unit_dot_radius(NoL, rN, rL))
    VoR = np.sum(V * R, axis=1)
    R2 = 2 * np.sum(N2 * L2, axis=1)[:, None] * N2 - L2
    assert np.all(np.abs(np.sum(V2 * R2, axis=1) - VoR)
                  <= mirror_cosine_radius(N, L, V, VoR, rN, rL, rV))
    v = rng.normal(size=(n, 3)) * rng.uniform(0.01, 10, size=(n, 1))
    length = np.linalg.norm(v, axis=1)
    e = reach * length * rng.uniform(0, 4, n)   # past 2|v| too, where the direction is lost
    w = v + _units(rng, n) * (e * rng.uniform(0, 1, n))[:, None]
    moved = np.linalg.norm(w / np.linalg.norm(w, axis=1, keepdims=True) - v / length[:, None],
                           axis=1)
    assert np.all(moved <= unit_radius(e, length) - NORMALIZE)
