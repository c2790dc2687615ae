"""Transparency and refraction, on EGL and OSMesa, against the oracle and exactly.

    transparency  I = (1 − k_t) I_refl + k_t I_trans, the layers behind each pixel peeled on
                  the GPU and composited back to front; in the oracle every hit along the ray
    refraction    at the front-most transparent surface, I_trans is the procedural
                  environment along T = ((η_i/η_r) cos θ_i − cos θ_r) N − (η_i/η_r) V

The scenes fill the frame, so few pixels touch a silhouette (the 2 % rule of the check).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from lighting_demo import Features, Renderer, oracle
from lighting_demo.apps.check import check_scene
from lighting_demo.oracle.terms import refraction_T
from lighting_demo.scene import SHADINGS

SIZE = 64
BACK_WALL = """
    [material.wall]
    ka = 0.3
    kd = [0.9, 0.7, 0.2]
    [[object]]                     # facing the camera, behind everything, filling the frame
    mesh = "plane_fine"
    material = "wall"
    rotate = [90.0, 0.0, 0.0]
    translate = [0.0, 0.0, -4.0]
    scale = 8.0
"""


def scene_text(objects: str, size: int = SIZE, eye_z: float = 1.6) -> str:
    return f"""
        ambient = 0.3
        [render]
        width = {size}
        height = {size}
        [camera]
        eye = [0.0, 0.0, {eye_z}]
        target = [0.0, 0.0, 0.0]
        fov_y = 40.0
        near = 0.05
        [[light]]
        type = "point"
        position = [1.0, 1.5, 2.5]
        attenuation = [1.0, 0.1, 0.02]
        [[light]]
        type = "directional"
        direction = [0.3, -0.5, -1.0]
        intensity = 0.4
    """ + BACK_WALL + objects


GLASS = """
    [material.glass]
    ka = 0.1
    kd = [0.2, 0.4, 0.9]
    ks = 0.7
    ns = 40.0
    kt = [0.6, 0.7, 0.8]
    eta = 1.5
"""
CLOSE_GLASS_SPHERE = GLASS + """
    [[object]]
    mesh = "sphere"
    material = "glass"
"""


TRANSPARENCY = ("ambient", "diffuse", "specular", "radial", "transparency")   # no refraction


def assert_passes(report):
    failing = [c.summary() for c in report.comparisons if not c.passed]
    assert not failing, "\n".join(failing + report.findings)


# -- only when needed ----------------------------------------------------------------------

def test_no_transparent_material_means_no_transparency_code_and_no_extra_pass(scene_from, backend):
    scene = scene_from(scene_text(GLASS.replace("kt = [0.6, 0.7, 0.8]", "kt = 0.0") + """
        [[object]]
        mesh = "sphere"
        material = "glass"
    """))
    features = Features.from_scene(scene)
    assert not features.transparency and not features.refraction
    assert features.defines()["STAGE_TRANSPARENCY"] == 0 == features.defines()["STAGE_REFRACTION"]
    with Renderer(SIZE, SIZE, backend=backend) as renderer:
        image = renderer.render(scene)
        assert renderer._peeling is None and renderer.programs.builds == 1
        # k_t = 0: the transparency stage, forced on (the peeling program and its passes),
        # draws exactly the opaque render: (1 − 0) I_refl + 0 I_trans is I_refl, bit for bit
        peeled = renderer.render_features(scene, replace(features, transparency=True))
        assert renderer._peeling is not None and renderer.programs.builds == 2
        assert np.array_equal(image, peeled)


def test_a_transparent_material_switches_the_stages_on(scene_from):
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE))
    features = Features.from_scene(scene)
    assert features.transparency and features.refraction
    assert Features.from_scene(scene, stages=("diffuse", "transparency")).refraction is False
    without = Features.from_scene(scene, stages=("diffuse", "refraction"))
    assert not without.transparency and not without.refraction   # refraction needs transparency


# -- only where needed: the peel and composite passes' rectangle -----------------------------

OFF_CENTRE = {
    "a sphere": """
        [[object]]
        mesh = "sphere"
        material = "glass"
        translate = [0.5, -0.2, -1.0]
        scale = 0.4
    """,
    "a turned cube and a torus, one partly out of the window": """
        [[object]]
        mesh = "cube"
        material = "glass"
        translate = [-0.2, 0.35, -1.5]
        rotate = [20.0, 30.0, 10.0]
        scale = 0.3
        [[object]]
        mesh = "torus"
        material = "glass"
        translate = [1.1, -0.3, -1.2]
        rotate = [60.0, 0.0, 20.0]
        scale = 0.5
    """,
    "a pane reaching past the near plane": """
        [[object]]
        mesh = "plane"
        material = "glass"
        rotate = [0.0, 0.0, 10.0]
        translate = [0.0, -0.3, 0.0]
        scale = 4.0
    """,
}


@pytest.mark.parametrize("placement", OFF_CENTRE)
def test_the_peel_passes_cover_every_transparent_fragment_and_little_more(renderer_of,
                                                                           scene_from,
                                                                           placement):
    """The peel and composite passes are scissored to a rectangle (x, y, width, height, GL's
    window coordinates) that must hold every pixel a transparent object covers, found here by
    drawing the objects opaque without a wall (no scissor on that path), and reach at most 3
    pixels past them: 1 for snapping and pixel centres, floor and ceiling, and the float32
    slack, a small fraction of a pixel at this scale. A pane reaching past the near plane
    has no bounded projection: the whole window."""
    width, height = 96, 64   # not square: x and y, width and height are not interchangeable
    scene = scene_from(scene_text(GLASS + OFF_CENTRE[placement], size=width).replace(
        f"height = {width}", f"height = {height}"))
    renderer = renderer_of(width, height)
    renderer.render(scene, stages=TRANSPARENCY)
    x, y, w, h = renderer._peeling.rectangle
    alone = type(scene)(**{**vars(scene), "objects": scene.objects[1:]})   # without the wall
    covered = np.any(renderer.render(alone, stages=("ambient",)) > 0, axis=-1)[::-1]  # GL rows
    rows, columns = np.nonzero(covered)
    assert rows.size > 0
    inside = (x <= columns) & (columns < x + w) & (y <= rows) & (rows < y + h)
    assert inside.all(), f"{np.count_nonzero(~inside)} covered pixels outside {(x, y, w, h)}"
    if placement == "a pane reaching past the near plane":
        assert (x, y, w, h) == (0, 0, width, height)
        return
    assert x >= columns.min() - 3 and x + w <= columns.max() + 1 + 3
    assert y >= rows.min() - 3 and y + h <= rows.max() + 1 + 3


def test_outside_the_rectangle_the_picture_is_the_opaque_objects_alone(renderer_of, scene_from):
    """Outside the peel passes' rectangle the transparent objects put nothing: there the
    target holds the opaque objects drawn straight into it, colour and depth bit for bit
    those of the same scene without them (not a copy through a float texture and
    gl_FragDepth, which moved some depths by one 24-bit step)."""
    width, height = 200, 150
    scene = scene_from(scene_text(GLASS + OFF_CENTRE["a sphere"], size=width).replace(
        f"height = {width}", f"height = {height}"))
    renderer = renderer_of(width, height)
    image, depth = renderer.render(scene, stages=TRANSPARENCY), renderer.read_depth()
    x, y, w, h = renderer._peeling.rectangle
    outside = np.ones((height, width), dtype=bool)
    outside[height - y - h:height - y, x:x + w] = False   # GL's rows from the bottom
    assert 0 < np.count_nonzero(outside) < width * height
    wall_only = type(scene)(**{**vars(scene), "objects": scene.objects[:1]})
    assert np.array_equal(image[outside], renderer.render(wall_only)[outside])
    assert np.array_equal(depth[outside], renderer.read_depth()[outside])


EYES = [(0.0, 0.0, 1.6), (1.2, 0.9, 0.7), (-0.3, -1.4, 0.5), (0.4, 0.2, 3.5)]


def test_a_convex_glass_takes_two_peel_passes_and_the_same_image(renderer_of, scene_from,
                                                                 monkeypatch):
    """A convex mesh is at most two layers deep, so its back and front are peeled in two
    passes, without a third that would find nothing (a torus is not: its passes go on until
    one draws nothing). Seen from around it, near and far, the image is bit for bit the one
    the passes give when they go on until one draws nothing."""
    from lighting_demo.gl import transparency
    monkeypatch.setattr(transparency, "apart_and_convex", lambda *args: False)   # peeling
    renderer = renderer_of(SIZE, SIZE)
    sphere = scene_from(scene_text(CLOSE_GLASS_SPHERE))
    torus = scene_from(scene_text(CLOSE_GLASS_SPHERE.replace('"sphere"', '"torus"')), "t.toml")
    renderer.render(torus, stages=TRANSPARENCY)
    assert renderer._peeling.most_layers == transparency.MAX_LAYERS
    assert renderer._peeling.layers >= 3
    bounded = []
    for eye in EYES:
        scene = replace(sphere, camera=replace(sphere.camera, eye=eye))
        bounded.append(renderer.render(scene, stages=TRANSPARENCY))
        assert renderer._peeling.layers == 2
    monkeypatch.setattr(transparency, "layer_bound", lambda objects: transparency.MAX_LAYERS)
    for eye, image in zip(EYES, bounded):
        scene = replace(sphere, camera=replace(sphere.camera, eye=eye))
        assert np.array_equal(renderer.render(scene, stages=TRANSPARENCY), image), eye
        assert renderer._peeling.layers == 3


TWO_SPHERES = GLASS + """
    [[object]]
    mesh = "sphere"
    material = "glass"
    translate = [-0.6, 0.0, -1.0]
    scale = 0.4
    [[object]]
    mesh = "sphere"
    material = "glass"
    translate = [{x}, 0.0, -0.5]
    scale = 0.4
"""


@pytest.mark.parametrize("shading", SHADINGS)
def test_convex_glass_apart_on_the_screen_takes_its_layers_by_facing(renderer_of, scene_from,
                                                                     monkeypatch, shading):
    """A lone convex glass, or convex ones whose rectangles are apart, are drawn back faces
    first, then front faces, by the depth test and with no discard; spheres whose rectangles
    meet, and a torus, are peeled. Each image passes the oracle, and is peeling's to within
    its rounding: the variant without the discard is the same formulas, which the compiler
    may schedule and contract (a·b + c in one rounding or two: GLSL does not say) otherwise,
    a few ulps (one measured), checked here at 8 ulps of the value, far inside check's
    bound."""
    from lighting_demo.gl import transparency
    renderer = renderer_of(SIZE, SIZE)
    sphere = scene_from(scene_text(CLOSE_GLASS_SPHERE))
    scenes = [replace(sphere, camera=replace(sphere.camera, eye=eye)) for eye in EYES]
    scenes += [scene_from(scene_text(TWO_SPHERES.format(x=x)), f"two{x}.toml")
               for x in (0.6, -0.3)]   # apart, and one half before the other
    by_facing = []
    for scene in scenes[:2]:   # near, and from the side (the rest are too few pixels here)
        assert_passes(check_scene(renderer_of(2 * SIZE, 2 * SIZE), scene, shading=shading,
                                  stages=TRANSPARENCY))
        assert renderer_of(2 * SIZE, 2 * SIZE)._peeling.by_facing
    for scene in scenes:
        image = renderer.render(scene, shading=shading, stages=TRANSPARENCY)
        by_facing.append((image, renderer._peeling.by_facing, renderer._peeling.layers))
    torus = scene_from(scene_text(CLOSE_GLASS_SPHERE.replace('"sphere"', '"torus"')), "t.toml")
    renderer.render(torus, shading=shading, stages=TRANSPARENCY)
    assert not renderer._peeling.by_facing
    assert [f for _, f, _ in by_facing] == [True] * (len(EYES) + 1) + [False]
    assert all(layers == 2 for _, facing, layers in by_facing if facing), \
        "both passes drawn, the front faces' too where every back face was hidden"
    monkeypatch.setattr(transparency, "apart_and_convex", lambda *args: False)
    for scene, (image, _, _) in zip(scenes, by_facing):
        peeled = renderer.render(scene, shading=shading, stages=TRANSPARENCY)
        assert (np.abs(image - peeled) <= 8 * 2.0**-23 * np.abs(peeled)).all(), \
            scene.camera.eye


@pytest.mark.parametrize("x", [0.6, -0.3, 3.0, 40.0])   # apart, overlapping, one off screen
def test_the_rectangle_round_each_objects_is_the_rectangle_of_all(scene_from, x):
    from lighting_demo.gl.renderer import look_at
    from lighting_demo.gl.transparency import covering_rectangle, enclosing
    scene = scene_from(scene_text(TWO_SPHERES.format(x=x).replace(
        "[-0.6, 0.0, -1.0]", "[-0.6, 0.5, -1.0]"), eye_z=6.0))   # small, apart in y too
    view = look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
    glass = [obj for obj in scene.objects if obj.material == "glass"]   # not the wall
    for size in ((SIZE, SIZE), (97, 41)):
        boxes = [covering_rectangle(scene, [obj], view, size) for obj in glass]
        assert enclosing(boxes) == covering_rectangle(scene, glass, view, size)


def test_a_folder_of_shaders_is_peeled_so_a_wrong_transmit_shows(tmp_path, backend):
    """The blend of the layers by facing takes transmit() to be affine, as the lecture's
    is; a student's need not be (here clamped at 1), so a folder of --shaders is peeled,
    and check sees the mistake on a glass sphere bright enough to reach the clamp."""
    from lighting_demo.gl.programs import chunk
    (tmp_path / "mine").mkdir()
    right = chunk("lighting.glsl")
    wrong = right.replace("return (1.0 - kt) * I_refl + kt * I_trans;",
                          "return min((1.0 - kt) * I_refl + kt * I_trans, vec3(1.0));")
    assert wrong != right
    (tmp_path / "mine" / "lighting.glsl").write_text(wrong, encoding="utf-8")
    path = tmp_path / "scene.toml"
    path.write_text(scene_text(CLOSE_GLASS_SPHERE, eye_z=2.5).replace(
        "ambient = 0.3", "ambient = 3.0"), encoding="utf-8")
    from lighting_demo import load_scene
    scene = load_scene(path)
    with Renderer(SIZE, SIZE, backend=backend, shaders=tmp_path / "mine") as renderer:
        report = check_scene(renderer, scene, stages=TRANSPARENCY)
        assert not renderer._peeling.by_facing
    assert not report.passed and "transparency" in report.findings[0]
    with Renderer(SIZE, SIZE, backend=backend) as renderer:   # the package's: by facing
        assert_passes(check_scene(renderer, scene, stages=TRANSPARENCY))
        assert renderer._peeling.by_facing


# -- transparency ----------------------------------------------------------------------------

@pytest.mark.parametrize("shading", SHADINGS)
def test_a_closed_glass_sphere_is_seen_through_itself(renderer_of, scene_from, shading):
    """Filling the frame: behind every pixel its front face, its back face (lit with the
    normal turned toward the viewer), then the wall."""
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE))
    report = check_scene(renderer_of(SIZE, SIZE), scene, shading=shading, stages=TRANSPARENCY)
    assert_passes(report)
    expected = report.comparisons[-1].expected
    layers = [s for s in expected.surfaces if s.fragments.covered[SIZE // 2, SIZE // 2]]
    assert [s.fragments.object[SIZE // 2, SIZE // 2] for s in layers] == [1, 1, 0]


@pytest.mark.parametrize("wall", [True, False])
def test_glass_behind_the_camera_leaves_the_opaque_scene_to_be_checked(renderer_of, scene_from,
                                                                         wall):
    """No transparent surface in front of any pixel: the oracle crashed (an IndexError in
    its layers), and with nothing in front at all it indexed an empty list of hits."""
    text = scene_text(CLOSE_GLASS_SPHERE.replace('material = "glass"', 'material = "glass"\n'
                                                 "    translate = [0.0, 0.0, 10.0]"))
    if not wall:
        text = text.replace(BACK_WALL, "")
    report = check_scene(renderer_of(SIZE, SIZE), scene_from(text), stages=TRANSPARENCY)
    if wall:
        assert_passes(report)
    else:
        assert all("nothing is covered" in c.summary() for c in report.comparisons)


def test_kt_one_with_no_reflection_shows_exactly_what_lies_behind(renderer_of, scene_from):
    pane = """
        [material.clear]
        ka = 0.0
        kd = 0.0
        ks = 0.0
        kt = 1.0
        [[object]]
        mesh = "plane"
        material = "clear"
        rotate = [90.0, 0.0, 0.0]
        translate = [0.0, 0.0, -1.0]
        scale = 3.0
    """
    renderer = renderer_of(SIZE, SIZE)
    behind = renderer.render(scene_from(scene_text(""), "wall.toml"))
    through = renderer.render(scene_from(scene_text(pane), "pane.toml"), stages=TRANSPARENCY)
    assert np.array_equal(through, behind)   # (1 − 1)·0 + 1·I_trans is I_trans exactly


def panes(first: str, second: str) -> str:
    return f"""
        [material.{first}]
        kd = [0.9, 0.1, 0.1]
        ks = 0.5
        kt = 0.3
        [material.{second}]
        kd = [0.1, 0.3, 0.9]
        kt = [0.8, 0.6, 0.5]
        [[object]]
        mesh = "plane"
        material = "{first}"
        rotate = [80.0, 10.0, 0.0]
        translate = [0.0, 0.0, -1.0]
        scale = 3.0
        [[object]]
        mesh = "plane"
        material = "{second}"
        rotate = [95.0, -8.0, 0.0]
        translate = [0.0, 0.0, -2.0]
        scale = 4.0
    """


@pytest.mark.parametrize("shading", SHADINGS)
def test_two_overlapping_panes_give_the_same_image_in_either_order(renderer_of, scene_from,
                                                                    shading):
    renderer = renderer_of(SIZE, SIZE)
    one = scene_from(scene_text(panes("red", "blue")), "one.toml")
    objects = one.objects
    other = type(one)(**{**vars(one), "objects": (objects[0], objects[2], objects[1])})
    stages = TRANSPARENCY
    assert_passes(check_scene(renderer, one, shading=shading, stages=stages))
    assert np.array_equal(renderer.render(one, shading=shading, stages=stages),
                          renderer.render(other, shading=shading, stages=stages))


def test_a_glass_sphere_in_front_of_a_glass_cube(renderer_of, scene_from):
    size = 200   # the cube's outline, seen through the sphere, is excluded: 1.5 % of 200²
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE + """
        [material.tinted]
        kd = [0.2, 0.9, 0.3]
        ks = 0.3
        kt = 0.5
        [[object]]
        mesh = "cube"
        material = "tinted"
        translate = [0.3, 0.2, -2.5]
        rotate = [20.0, 30.0, 0.0]
        scale = 0.4
    """, size=size))
    report = check_scene(renderer_of(size, size), scene,
                         stages=TRANSPARENCY)
    assert_passes(report)
    expected = report.comparisons[-1].expected
    assert len(expected.surfaces) == 5   # sphere front, sphere back, cube front, cube back, wall


def test_two_transparent_surfaces_at_equal_depth_keep_the_first_listed(renderer_of, scene_from):
    """Documented: of two copies of one transparent surface (the same pane twice, in one
    place) only the first listed is composited (the depth test's tie, at bit-for-bit equal
    depths), in the oracle as on the GPU."""
    same_place = panes("red", "blue").replace("rotate = [95.0, -8.0, 0.0]",
                                              "rotate = [80.0, 10.0, 0.0]") \
        .replace("translate = [0.0, 0.0, -2.0]\n        scale = 4.0",
                 "translate = [0.0, 0.0, -1.0]\n        scale = 3.0")
    renderer = renderer_of(SIZE, SIZE)
    both = scene_from(scene_text(same_place), "both.toml")
    first_only = type(both)(**{**vars(both), "objects": both.objects[:2]})
    image = renderer.render(both, stages=TRANSPARENCY)
    assert np.isfinite(image).all()
    assert np.array_equal(image, renderer.render(first_only, stages=TRANSPARENCY))
    expected = oracle.render(both, Features.from_scene(both, TRANSPARENCY), SIZE, SIZE)
    alone = oracle.render(first_only, Features.from_scene(first_only, TRANSPARENCY), SIZE, SIZE)
    assert np.array_equal(expected.image, alone.image)


def test_two_faces_at_exactly_the_same_depth_behind_a_pane_are_a_tie(scene_from):
    """A glass sphere squashed to 10⁻²⁰ puts its front and back halves at exactly the same
    float64 depth; they are different triangles, whose float32 depths on the GPU may come in
    either order. The oracle kept one of them as one layer, unflagged, and compared the pixel
    (466 of the 1258 pixels here), as if they were copies of one triangle."""
    scene = scene_from(scene_text(GLASS + """
        [material.pane]
        kd = [0.9, 0.1, 0.1]
        kt = 0.3
        [[object]]
        mesh = "plane"
        material = "pane"
        rotate = [80.0, 10.0, 0.0]
        translate = [0.0, 0.0, -1.0]
        scale = 3.0
        [[object]]
        mesh = "sphere"
        material = "glass"
        rotate = [20.0, 30.0, 0.0]
        translate = [0.0, 0.0, -2.0]
        scale = [0.6, 0.6, 1e-20]
    """, size=96), "squashed.toml")
    expected = oracle.render(scene, Features.from_scene(scene, TRANSPARENCY), 96, 96)
    pane, sphere = 1, 2   # after the wall
    front = expected.surfaces[0].fragments
    behind_the_pane = front.covered & (front.object == pane) & np.logical_or.reduce(
        [s.fragments.covered & (s.fragments.object == sphere) for s in expected.surfaces[1:]])
    assert np.count_nonzero(behind_the_pane) > 1000
    assert expected.ambiguous[behind_the_pane].all()


def test_transparency_with_msaa_is_a_clear_error(scene_from, backend):
    from lighting_demo import UserError
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE, size=16))
    with Renderer(16, 16, msaa=2, backend=backend) as renderer:
        with pytest.raises(UserError) as error:
            renderer.render(scene)
    first = next(i for i, o in enumerate(scene.objects) if max(scene.materials[o.material].kt))
    assert str(error.value).startswith(f"{scene.source}: object[{first}] is transparent "
                                       f"(material {scene.objects[first].material!r}, k_t > 0)")
    assert "--msaa" in str(error.value)


@pytest.mark.parametrize("old, new, term", [
    ("kt * I_trans", "kt * kt * I_trans", "transmit"),
    ("float ratio = eta_i / eta_r;", "float ratio = eta_r / eta_i;", "refraction_T"),
])
def test_a_wrong_transparency_formula_is_named(backend, scene_from, broken_shaders, old, new,
                                               term):
    """The check's explanation looked these stages up among the per-light terms and
    crashed (KeyError: 'transparency'), on exactly the failure it exists to explain."""
    broken_shaders(old, new)
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE))
    with Renderer(SIZE, SIZE, backend=backend) as renderer:
        report = check_scene(renderer, scene)
    assert not report.passed
    assert f"(term {term})" in report.findings[0], report.findings
    assert any(line.startswith("at pixel (") for line in report.findings)


# -- refraction -----------------------------------------------------------------------------

@pytest.mark.parametrize("shading", SHADINGS)
@pytest.mark.parametrize("eta", [1.5, 1.0, 0.7])
def test_refraction_shows_the_environment_along_T(renderer_of, scene_from, shading, eta):
    """Glass (η = 1.5), no bending (η = 1: T = −V, the environment straight through), and an
    air bubble (η = 0.7: total internal reflection toward the frame's corners)."""
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE.replace("eta = 1.5", f"eta = {eta}")))
    report = check_scene(renderer_of(SIZE, SIZE), scene, shading=shading)
    assert report.comparisons[-1].label.endswith("transparency+refraction")
    assert_passes(report)
    # (a check keeps no terms of a render that passed)
    expected = oracle.render(scene, report.comparisons[-1].expected.features, SIZE, SIZE)
    T, V = expected.term("T"), expected.term("V")
    if eta == 1.0:
        assert np.allclose(T, -V, atol=1e-12)
    N = expected.term("N")
    cos_i = np.sum(N * V, axis=-1)
    internal = 1 - (1 / eta) ** 2 * (1 - cos_i**2) < 0
    if eta == 0.7 and shading == "phong":
        assert internal.any() and not internal.all()
        mirror = 2 * cos_i[..., None] * N - V
        assert np.allclose(T[internal], mirror[internal], atol=1e-12)


@pytest.mark.parametrize("angle", np.linspace(0.0, 85.0, 20))
@pytest.mark.parametrize("eta", [1.5, 0.7])
def test_snells_law_holds_in_the_oracle(angle, eta):
    theta = np.radians(angle)
    N = np.array([0.0, 0.0, 1.0])
    V = np.array([np.sin(theta), 0.0, np.cos(theta)])
    T = refraction_T(N, V, 1.0, eta)
    assert np.linalg.norm(T) == pytest.approx(1.0, abs=1e-12)
    if np.sin(theta) / eta <= 1:
        sin_r = np.linalg.norm(np.cross(T, -N))
        assert sin_r == pytest.approx(np.sin(theta) / eta, abs=1e-12)
        assert T[0] * V[0] <= 0, "the refracted ray continues to the other side of N"
    else:   # beyond the critical angle: the mirror direction
        assert np.allclose(T, 2 * np.cos(theta) * N - V, atol=1e-12)


def test_explain_says_what_the_transparency_stages_do(scene_from):
    from lighting_demo.features import decide
    _, reasons = decide(scene_from(scene_text(CLOSE_GLASS_SPHERE)))
    assert "transparency: on" in reasons and "refraction: on" in reasons
    assert any("environment along the bent ray T" in r for r in reasons)
    _, reasons = decide(scene_from(scene_text("")))
    assert "transparency: not compiled (k_t = 0 on every object: every surface is opaque)" in reasons


# -- environment = "scene": the opaque scene captured in a cube map ------------------------

ROOM = """
    [material.floor]
    kd = [0.3, 0.8, 0.3]
    [[object]]                     # a floor under the sphere, seen in it upside down
    mesh = "plane_fine"
    material = "floor"
    translate = [0.0, -1.5, 0.0]
    scale = 8.0
"""


@pytest.mark.parametrize("shading", ["phong", "gouraud"])
def test_refraction_through_the_captured_scene(renderer_of, scene_from, shading):
    """The cube map is captured from the sphere's centre on the GPU and rendered by the oracle
    face by face; the two agree texel for texel, so the refracted image does too."""
    scene = scene_from(scene_text(CLOSE_GLASS_SPHERE + ROOM).replace(
        f"height = {SIZE}", f'height = {SIZE}\n        environment = "scene"'))
    assert scene.render.environment == "scene"
    features = Features.from_scene(scene, shading=shading)
    assert features.environment == "scene" and features.defines()["ENVIRONMENT_SCENE"] == 1
    renderer = renderer_of(SIZE, SIZE)
    gpu = renderer.render_features(scene, features)
    from lighting_demo.compare import compare_with_oracle
    expected = oracle.render(scene, features, SIZE, SIZE, renderer.ctx.info["GL_SUBPIXEL_BITS"])
    comparison = compare_with_oracle(gpu, renderer.read_depth(), expected)
    assert comparison.passed, comparison.summary()
    procedural = renderer.render(type(scene)(**{**vars(scene), "render": type(scene.render)(
        **{**vars(scene.render), "environment": "procedural"})}), shading=shading)
    assert np.abs(procedural - gpu).max() > 0.1, "the captured scene is not the checker"


def test_the_oracle_renders_each_cube_face_along_the_specifications_directions():
    """The oracle's face cameras (90°, up along increasing t), rows turned to t order, look
    through the texel centres of the GL specification's face selection table."""
    from lighting_demo.oracle.environment import FACE_COORDINATES, face_directions
    from lighting_demo.oracle.raster import View, view_matrix
    from lighting_demo.scene import Camera
    size = 8
    expected = face_directions(size)
    for f, (_, (t_axis, t_sign)) in enumerate(FACE_COORDINATES):
        axis, up = np.zeros(3), np.zeros(3)
        axis[f // 2], up[t_axis] = (1.0 if f % 2 == 0 else -1.0), t_sign
        camera = Camera(eye=(0.0, 0.0, 0.0), target=tuple(axis), up=tuple(up), fov_y=90.0)
        view = View.of(camera, size, size)
        rays = np.stack(np.broadcast_arrays(view.x[None, :], view.y[:, None], -1.0), axis=-1)
        world = rays @ view_matrix(camera)[:3, :3]    # eye → world: the transpose
        world /= np.linalg.norm(world, axis=-1, keepdims=True)
        assert np.allclose(world[::-1], expected[f], atol=1e-12)
