"""Real meshes: any format trimesh loads, smooth or faceted normals, several parts,
fit to unit size, polygons triangulated, duplicate vertices merged."""
from __future__ import annotations

import numpy as np
import pytest
import trimesh

from lighting_demo.models import load_mesh

FORMATS = ("obj", "ply", "stl", "off", "glb")


def scene_with(mesh_file: str, extra: str = "") -> str:
    return f"""
        ambient = 0.2
        [render]
        width = 64
        height = 64
        [camera]
        eye = [0.4, 0.6, 3.0]
        [material.m]
        kd = [0.8, 0.5, 0.3]
        ks = 0.4
        [[light]]
        type = "directional"
        direction = [-1.0, -1.0, -2.0]
        [[light]]
        type = "point"
        position = [2.0, 1.0, 2.0]
        [[object]]
        mesh = "{mesh_file}"
        material = "m"
        {extra}
    """


@pytest.fixture
def ball():
    return trimesh.creation.icosphere(subdivisions=3)


@pytest.mark.parametrize("fmt", FORMATS)
def test_each_format_round_trips_to_the_same_image(renderer_of, scene_from, tmp_path, ball, fmt):
    """Saved by trimesh in each format, the sphere renders as its PLY with the in-memory
    mesh's own normals does. The files hold float32 positions and normals (or none: then they
    are computed the same way, angle-weighted), so N·L moves by a few float32 ulps and every
    pixel by less than 1e-5 (two lights, all coefficients ≤ 1)."""
    reference = tmp_path / "reference.ply"
    ball.export(reference, vertex_normal=True)
    saved = tmp_path / f"ball.{fmt}"
    ball.export(saved)
    renderer = renderer_of(64, 64)
    expected = renderer.render(scene_from(scene_with(reference.name), "a.toml"))
    image = renderer.render(scene_from(scene_with(saved.name), "b.toml"))
    assert np.abs(image - expected).max() < 1e-5
    assert len(load_mesh(saved).faces) == len(ball.faces)


def test_a_faceted_cube_has_flat_faces(renderer_of, scene_from, tmp_path):
    cube = tmp_path / "cube.off"
    trimesh.creation.box().export(cube)   # no normals in an OFF file
    mesh = load_mesh(cube, smooth=False)
    corners = mesh.positions[mesh.faces]
    face_normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    face_normals /= np.linalg.norm(face_normals, axis=1, keepdims=True)
    assert np.allclose(mesh.normals[mesh.faces], face_normals[:, None, :], atol=1e-6)
    # lit by the directional light alone, every face is one colour
    only_distant = lambda text: text.replace("position = [2.0, 1.0, 2.0]",
                                             "position = [2.0, 1.0, 2.0]\n        intensity = 0.0")
    scene = scene_from(only_distant(scene_with(cube.name, 'smooth = false\n        rotate = [20.0, 30.0, 0.0]')))
    image = renderer_of(64, 64).render(scene, stages=("diffuse",), shading="phong")
    shades = np.unique(np.round(image[image.max(axis=2) > 0], 5), axis=0)
    assert len(shades) <= 3 + 2, "at most three faces are seen (plus edge pixels' rounding)"
    smooth = renderer_of(64, 64).render(scene_from(only_distant(scene_with(
        cube.name, 'rotate = [20.0, 30.0, 0.0]')), "s.toml"), stages=("diffuse",), shading="phong")
    assert len(np.unique(np.round(smooth[smooth.max(axis=2) > 0], 5), axis=0)) > 20


@pytest.mark.parametrize("fmt", ("stl", "off"))
def test_a_sphere_without_normals_gets_them_within_one_degree(tmp_path, fmt):
    path = tmp_path / f"ball.{fmt}"
    trimesh.creation.icosphere(subdivisions=4).export(path)
    mesh = load_mesh(path)
    exact = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    cosines = np.sum(mesh.normals * exact, axis=1)
    assert np.degrees(np.arccos(np.clip(cosines.min(), -1, 1))) < 1.0
    assert len(mesh.positions) < 3 * len(mesh.faces) / 2, "the STL's duplicates are merged"


def test_fit_centres_and_scales_to_unit_size(tmp_path):
    path = tmp_path / "far.ply"
    trimesh.creation.box(extents=(4.0, 2.0, 1.0)).apply_translation([10.0, -3.0, 5.0]).export(path)
    mesh = load_mesh(path, fit=True)
    low, high = mesh.positions.min(axis=0), mesh.positions.max(axis=0)
    assert np.allclose((low + high) / 2, 0.0, atol=1e-6)
    assert np.max(high - low) == pytest.approx(2.0)
    assert np.allclose(high - low, [2.0, 1.0, 0.5])


def test_every_part_of_a_gltf_scene_with_its_own_transform(tmp_path):
    parts = trimesh.Scene()
    parts.add_geometry(trimesh.creation.box(), transform=trimesh.transformations.translation_matrix([3, 0, 0]))
    parts.add_geometry(trimesh.creation.icosphere(subdivisions=2),
                       transform=trimesh.transformations.translation_matrix([-3, 0, 0]))
    path = tmp_path / "parts.glb"
    parts.export(path)
    mesh = load_mesh(path)
    assert len(mesh.faces) == 12 + 320
    assert mesh.positions[:, 0].min() == pytest.approx(-4.0) and mesh.positions[:, 0].max() == pytest.approx(3.5)


def test_quads_and_polygons_are_triangulated(tmp_path):
    path = tmp_path / "quad.obj"
    path.write_text("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0.5 1.5 0\nf 1 2 3 4\nf 4 3 5\n")
    mesh = load_mesh(path)
    assert len(mesh.faces) == 3 and mesh.faces.max() < 5
    assert np.allclose(mesh.normals, [0.0, 0.0, 1.0])


def test_object_options_are_read_and_checked(scene_from):
    scene = scene_from(scene_with("sphere", "smooth = false\n        fit = true"))
    assert scene.objects[0].smooth is False and scene.objects[0].fit is True
    from lighting_demo import SceneError
    with pytest.raises(SceneError, match=r"object\[0\]\.smooth: must be true or false"):
        scene_from(scene_with("sphere", "smooth = 1"), "bad.toml")


@pytest.mark.parametrize("shading", ["flat", "phong"])
def test_a_part_turned_inside_out_is_not_culled_away(renderer_of, scene_from, tmp_path, shading):
    """A box, and beside it a smaller one wound inside out: watertight, consistently wound,
    of positive total volume, so it was taken as closed and its back faces culled; but the
    eye sees the small box's inside, its back faces. Each part's volume must be positive."""
    from lighting_demo.apps.check import check_scene
    small = trimesh.creation.box((1.0, 1.0, 1.0))
    small.apply_translation((1.8, 0.0, 0.0))
    small.invert()
    trimesh.util.concatenate([trimesh.creation.box((2.0, 2.0, 2.0)), small]).export(
        tmp_path / "two_boxes.obj")
    assert not load_mesh(tmp_path / "two_boxes.obj").closed
    scene = scene_from(scene_with("two_boxes.obj").replace("[0.4, 0.6, 3.0]", "[1.0, 1.5, 4.5]"))
    renderer = renderer_of(128, 128)
    report = check_scene(renderer, scene, shading=shading)
    assert report.passed, [c.summary() for c in report.comparisons]
    inside = renderer.render(scene, shading=shading)
    assert not np.array_equal(inside, renderer.render(scene, shading=shading, stages=())), \
        "something is drawn"


def test_convex_meshes_are_known_for_the_transparency_stages_bound(tmp_path):
    """A convex mesh is at most two layers deep (the depth peeling stops there): closed, one
    body, no edge folded inward. Two boxes side by side in one file are four layers deep
    along a line through both; a torus folds inward; a plane is open. A cube's faces split at
    its edges (faceted normals) are welded before the test."""
    from lighting_demo.models import BUNDLED, bundled_path
    convex = {name: load_mesh(bundled_path(name)).convex for name in BUNDLED}
    assert convex == {"sphere": True, "sphere_lowpoly": True, "cube": True, "cylinder": True,
                      "torus": False, "plane": False, "plane_fine": False}
    assert load_mesh(bundled_path("cube"), smooth=False).convex
    far = trimesh.creation.box((1.0, 1.0, 1.0))
    far.apply_translation((3.0, 0.0, 0.0))
    trimesh.util.concatenate([trimesh.creation.box((1.0, 1.0, 1.0)), far]).export(
        tmp_path / "two_boxes.obj")
    two = load_mesh(tmp_path / "two_boxes.obj")
    assert two.closed and not two.convex
