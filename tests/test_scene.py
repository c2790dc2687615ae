"""The scene file: loading, defaults, and one SceneError per kind of mistake (no GL here)."""
from __future__ import annotations

import math
from dataclasses import replace
import textwrap
from pathlib import Path

import pytest
import trimesh

from lighting_demo import scene as scene_module
from lighting_demo.errors import SceneError, UserError
from lighting_demo.scene import (LIGHT_TYPES, STAGES, Camera, Material, RenderSettings, Scene,
                                 bundled_models, default_scene, load_scene, parse_scene,
                                 resolve_mesh)

# A material and a mesh file that the object cases below can refer to.
PRELUDE = """
[material.red_plastic]
kd = [0.8, 0.1, 0.1]
"""


@pytest.fixture
def mesh_file(tmp_path: Path) -> Path:
    path = tmp_path / "ball.ply"
    path.write_bytes(trimesh.creation.icosphere(subdivisions=1).export(file_type="ply"))
    return path


@pytest.fixture
def write(tmp_path: Path, mesh_file: Path):
    """write(text) -> the path of a scene file holding text (dedented)."""
    def write(text: str, name: str = "scene.toml") -> Path:
        path = tmp_path / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return path
    return write


def load_error(path: Path) -> SceneError:
    with pytest.raises(SceneError) as info:
        load_scene(path)
    return info.value


# (the file's text, the field the error must name, words the message must contain)
MISTAKES = [
    # the file itself
    ("ambient = \n", "<toml>", "invalid TOML at line 1, column"),
    ("[camera]\nfov_y = 45\n[camera]\n", "<toml>", "at line 3"),
    # unknown keys, in every kind of table
    ("amient = 0.2\n", "amient", "did you mean 'ambient'?"),
    ("[render]\nwidht = 100\n", "render.widht", "did you mean 'width'?"),
    ("[render]\nzzz = 1\n", "render.zzz", "valid keys: width, height, shading"),
    ("[camera]\nfovy = 40\n", "camera.fovy", "did you mean 'fov_y'?"),
    ("[[light]]\ntype = 'point'\npositon = [0, 1, 0]\n", "light[0].positon",
     "did you mean 'position'?"),
    ("[material.red]\nkss = 0.5\n", "material.red.kss", "did you mean 'ks'?"),
    ("[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\ntranslat = [0, 0, 0]\n",
     "object[0].translat", "did you mean 'translate'?"),
    ("[lights]\n", "lights", "did you mean 'light'?"),
    # wrong types and shapes
    ("ambient = 'bright'\n", "ambient", "a number or [r, g, b]"),
    ("ambient = [0.1, 0.2]\n", "ambient", "a number or [r, g, b]"),
    ("ambient = true\n", "ambient", "a number or [r, g, b]"),
    ("[render]\nwidth = 512.0\n", "render.width", "integer in [1, 16384]"),
    ("[render]\nwidth = true\n", "render.width", "integer in [1, 16384]"),
    ("[render]\nbackground = '#000'\n", "render.background", "a number or [r, g, b]"),
    ("[camera]\neye = [0, 1]\n", "camera.eye", "[x, y, z] (3 numbers)"),
    ("[camera]\neye = [0, 1, 'z']\n", "camera.eye", "[x, y, z] (3 numbers)"),
    ("[camera]\nfov_y = '45'\n", "camera.fov_y", "a number in [0.01, 180)"),
    ("[camera]\nnear = false\n", "camera.near", "a number > 0"),
    ("render = 5\n", "render", "must be a table"),
    ("[light]\ntype = 'point'\n", "light", "[[light]]"),
    ("[[material]]\nka = 0.1\n", "material", "[material.NAME]"),
    ("material = { red = 0.5 }\n", "material.red", "must be a table"),
    ("material = 5\n", "material", "must be named tables: write [material.NAME]"),
    # numbers that are not finite (TOML has inf and nan)
    ("ambient = nan\n", "ambient", "finite"),
    ("[camera]\nfov_y = inf\n", "camera.fov_y", "finite"),
    ("[camera]\neye = [-inf, 0, 0]\n", "camera.eye", "finite"),
    ("[render]\nbackground = [0, nan, 0]\n", "render.background", "finite"),
    # ranges: render
    ("ambient = -0.1\n", "ambient", ">= 0"),
    ("[render]\nbackground = [0, -1, 0]\n", "render.background", ">= 0"),
    ("[render]\nwidth = 0\n", "render.width", "[1, 16384]"),
    ("[render]\nheight = 16385\n", "render.height", "[1, 16384]"),
    ("[render]\nshading = 'phnog'\n", "render.shading", "flat, gouraud, phong"),
    ("[render]\nshading = 'phnog'\n", "render.shading", "did you mean 'phong'?"),
    ("[render]\nspecular = 'blin'\n", "render.specular", "did you mean 'blinn'?"),
    ("[render]\nviewer = 'far'\n", "render.viewer", "local, infinite"),
    ("[render]\nstages = 'diffuse'\n", "render.stages", "list of stage names"),
    ("[render]\nstages = ['difuse']\n", "render.stages", "did you mean 'diffuse'?"),
    ("[render]\nstages = ['diffuse', 'ambient', 'diffuse']\n", "render.stages", "twice"),
    # ranges: camera
    ("[camera]\nnear = 0\n", "camera.near", "> 0"),
    ("[camera]\nnear = 2.0\nfar = 1.0\n", "camera.far", "far must be > near"),
    ("[camera]\nfar = 0.05\n", "camera.far", "far must be > near"),
    ("[camera]\nfov_y = 180\n", "camera.fov_y", "[0.01, 180) degrees"),
    ("[camera]\nfov_y = 0\n", "camera.fov_y", "[0.01, 180) degrees"),
    ("[camera]\neye = [0, 0, 0]\n", "camera.eye", "eye and target must differ"),
    ("[camera]\ntarget = [0, 1, 5]\n", "camera.target", "eye and target must differ"),
    ("[camera]\neye = [0, 5, 0]\n", "camera.up", "parallel to the view direction"),
    ("[camera]\nup = [0, 0, 0]\n", "camera.up", "zero vector"),
    # lights
    ("[[light]]\nposition = [0, 1, 0]\n", "light[0].type", "required: one of point"),
    ("[[light]]\ntype = 'area'\n", "light[0].type", "one of point, directional, spot"),
    ("[[light]]\ntype = 'point'\n", "light[0].position", "required for a point light"),
    ("[[light]]\ntype = 'directional'\n", "light[0].direction",
     "required for a directional light"),
    ("[[light]]\ntype = 'spot'\nposition = [0, 1, 0]\n", "light[0].direction",
     "required for a spot light"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\n",
     "light[0].direction", "a point light cannot have 'direction'"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\ncutoff = 30\n",
     "light[0].cutoff", "a point light cannot have 'cutoff'"),
    ("[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\nposition = [0, 1, 0]\n",
     "light[0].position", "a directional light cannot have 'position'"),
    ("[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\nattenuation = [1, 0, 0]\n",
     "light[0].attenuation", "a directional light cannot have 'attenuation'"),
    ("[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\nexponent = 2\n",
     "light[0].exponent", "a directional light cannot have 'exponent'"),
    ("[[light]]\ntype = 'directional'\ndirection = [0, 0, 0]\n", "light[0].direction",
     "zero vector"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\nattenuation = [0, 0, 0]\n",
     "light[0].attenuation", "a0 = a1 = a2 = 0 would make f_radatten = 1/0"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\nattenuation = [1, -0.1, 0]\n",
     "light[0].attenuation", ">= 0"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\nattenuation = 1.0\n",
     "light[0].attenuation", "[a0, a1, a2] (3 numbers)"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\nintensity = [1, -1, 1]\n",
     "light[0].intensity", ">= 0"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\nintensity = inf\n",
     "light[0].intensity", "finite"),
    ("[[light]]\ntype = 'spot'\nposition = [0, 1, 2e18]\ndirection = [0, 0, -1]\n",
     "light[0].position", "within 10¹⁸ of the eye"),
    # the eye moved away: the light it leaves behind is named, and the message shows the eye
    ("[camera]\neye = [0.5, 2.2, 1e30]\n[[light]]\ntype = 'point'\nposition = [0, 3, 0]\n",
     "light[0].position", "camera.eye = [0.5, 2.2, 1e+30]"),
    # each intensity finite, but the sum of the lights past float32's range
    ("[[light]]\ntype = 'directional'\ndirection = [0, -1, 0]\nintensity = 3e38\n" * 2,
     "light", "the intensities are too large"),
    ("[[light]]\ntype = 'spot'\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ncutoff = 0\n",
     "light[0].cutoff", "in (0, 90]"),
    ("[[light]]\ntype = 'spot'\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\ncutoff = 90.5\n",
     "light[0].cutoff", "in (0, 90]"),
    ("[[light]]\ntype = 'spot'\nposition = [0, 1, 0]\ndirection = [0, -1, 0]\nexponent = -1\n",
     "light[0].exponent", ">= 0"),
    ("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\n[[light]]\ntype = 'sun'\n",
     "light[1].type", "one of point, directional, spot"),
    # materials
    ("[material.red]\nka = 1.5\n", "material.red.ka", "in [0, 1]"),
    ("[material.red]\nkd = [0.5, 2, 0]\n", "material.red.kd", "in [0, 1]"),
    ("[material.red]\nks = -0.1\n", "material.red.ks", "in [0, 1]"),
    ("[material.red]\nkt = 1.01\n", "material.red.kt", "in [0, 1]"),
    ("[material.red]\nns = -1\n", "material.red.ns", ">= 0"),
    ("[material.red]\neta = 0\n", "material.red.eta", "> 0"),
    ("[material.'red plastic']\nka = 2\n", 'material."red plastic".ka', "in [0, 1]"),
    # objects
    (PRELUDE + "[[object]]\nmaterial = 'red_plastic'\n", "object[0].mesh", "required"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\n", "object[0].material", "required"),
    (PRELUDE + "[[object]]\nmesh = 5\nmaterial = 'red_plastic'\n", "object[0].mesh",
     "a bundled model name or a mesh file"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plasic'\n",
     "object[0].material", "did you mean 'red_plastic'?"),
    ("[[object]]\nmesh = 'ball.ply'\nmaterial = 'red'\n", "object[0].material",
     "defines no [material.NAME]"),
    (PRELUDE + "[[object]]\nmesh = 'no_such.ply'\nmaterial = 'red_plastic'\n",
     "object[0].mesh", "neither a bundled model"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\nscale = 0\n",
     "object[0].scale", "> 0"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\nscale = [1, -1, 1]\n",
     "object[0].scale", "> 0"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\n"
               "translate = [nan, 0, 0]\n", "object[0].translate", "finite"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\nrotate = 90\n",
     "object[0].rotate", "[rx, ry, rz] (3 numbers)"),
    # past 10¹⁸ from the eye the shaders' float32 squares of distances overflow (the default
    # eye is at (0, 1, 5); the ball's farthest corner is about 1.7 from its origin)
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\nscale = 1e18\n",
     "object[0]", "within 10¹⁸ of the eye"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\n"
               "translate = [0, 0, -2e18]\n", "object[0]", "within 10¹⁸ of the eye"),
    # a floor 10⁷ times near across lost pieces of itself on the GPU (its near-plane clipping
    # in float32): refused past 10⁶ × near, here 0.1 (the default eye is 5.1 from the origin)
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\nscale = 6e4\n",
     "object[0]", "within 10⁶ × camera.near = 1e+05 of the eye"),
    (PRELUDE + "[[object]]\nmesh = 'ball.ply'\nmaterial = 'red_plastic'\n"
               "[[object]]\nmesh = 'ball.ply'\nmaterial = 'blue'\n",
     "object[1].material", "no material 'blue'"),
]


@pytest.mark.parametrize("text, field, fragment", MISTAKES,
                         ids=[f"{i}-{m[1]}" for i, m in enumerate(MISTAKES)])
def test_each_mistake_is_one_scene_error_naming_field_and_range(write, text, field, fragment):
    path = write(text)
    err = load_error(path)
    assert err.field == field, str(err)
    assert fragment in err.message, str(err)
    assert str(err) == f"{path}: {field}: {err.message}"


def test_missing_file_and_directory(tmp_path):
    err = load_error(tmp_path / "nope.toml")
    assert (err.field, err.message) == ("<file>", "no such file")
    assert load_error(tmp_path).field == "<file>"


def test_not_utf8(tmp_path):
    path = tmp_path / "latin1.toml"
    path.write_bytes("# caf\xe9\n".encode("latin-1"))
    err = load_error(path)
    assert err.field == "<file>" and "UTF-8" in err.message


def test_scene_error_str_starts_with_the_file_name():
    err = SceneError("lesson3.toml", "camera.fov_y", "must be in (0, 180), got 200")
    assert str(err) == "lesson3.toml: camera.fov_y: must be in (0, 180), got 200"


def test_unknown_key_suggestion_is_exact(write):
    err = load_error(write("[[light]]\ntype = 'point'\npositon = [0, 1, 0]\n"))
    assert err.message == "unknown key 'positon'; did you mean 'position'?"


def test_empty_file_gives_the_dataclass_defaults(write):
    path = write("")
    scene = load_scene(path)
    assert scene == Scene(source=str(path))
    assert scene.render == RenderSettings() and scene.render.stages is None
    assert scene.camera == Camera()
    assert scene.lights == () and scene.objects == () and scene.materials == {}


def test_defaults_inside_each_table(write, mesh_file):
    scene = load_scene(write(
        "[[light]]\ntype = 'spot'\nposition = [0, 4, 0]\ndirection = [0, -1, 0]\n"
        "[material.m]\n"
        "[[object]]\nmesh = 'ball.ply'\nmaterial = 'm'\n"))
    light = scene.lights[0]
    assert (light.intensity, light.attenuation, light.cutoff, light.exponent) == (
        (1.0, 1.0, 1.0), (1.0, 0.0, 0.0), 45.0, 0.0)
    assert scene.materials == {"m": Material(name="m")}
    obj = scene.objects[0]
    assert (obj.mesh, obj.mesh_path, obj.material) == ("ball.ply", mesh_file.resolve(), "m")
    assert (obj.translate, obj.rotate, obj.scale) == ((0.0,) * 3, (0.0,) * 3, (1.0,) * 3)


def test_a_number_means_the_same_value_in_every_channel(write):
    scene = load_scene(write("""
        ambient = 1
        [render]
        background = 0.25
        [[light]]
        type = "point"
        position = [0, 1, 2]
        intensity = 0.5
        [material.grey]
        ka = 0
        ks = [0.5, 0.25, 1]
        [[object]]
        mesh = "ball.ply"
        material = "grey"
        scale = 2
        """))
    assert scene.ambient == (1.0, 1.0, 1.0)
    assert scene.render.background == (0.25, 0.25, 0.25)
    assert scene.lights[0].intensity == (0.5, 0.5, 0.5)
    assert scene.materials["grey"].ka == (0.0, 0.0, 0.0)
    assert scene.materials["grey"].ks == (0.5, 0.25, 1.0)
    assert scene.objects[0].scale == (2.0, 2.0, 2.0)
    for v in (scene.ambient, scene.lights[0].position, scene.materials["grey"].ka,
              scene.objects[0].scale):
        assert isinstance(v, tuple) and all(type(x) is float for x in v)


def test_directions_are_stored_as_unit_vectors(write):
    scene = load_scene(write("""
        [[light]]
        type = "directional"
        direction = [0, -3, -4]
        [[light]]
        type = "spot"
        position = [0, 4, 0]
        direction = [0, -1e-30, 0]
        """))
    assert scene.lights[0].direction == pytest.approx((0.0, -0.6, -0.8))
    assert scene.lights[1].direction == (0.0, -1.0, 0.0)
    assert scene.lights[0].position is None and scene.lights[0].attenuation == (1.0, 0.0, 0.0)


def test_stages_are_stored_in_lecture_order(write):
    scene = load_scene(write("[render]\nstages = ['specular', 'refraction', 'ambient', 'angular']\n"))
    assert scene.render.stages == ("ambient", "specular", "angular", "refraction")
    assert load_scene(write("[render]\nstages = []\n")).render.stages == ()
    every = load_scene(write(f"[render]\nstages = {list(reversed(STAGES))}\n".replace("'", '"')))
    assert every.render.stages == STAGES


def test_a0_zero_alone_is_allowed(write):
    scene = load_scene(write("[[light]]\ntype = 'point'\nposition = [0, 1, 0]\n"
                             "attenuation = [0, 0, 1]\n"))
    assert scene.lights[0].attenuation == (0.0, 0.0, 1.0)


def test_the_documented_example_loads(write, monkeypatch, mesh_file):
    """The example of docs/scene-files.md, with 'sphere' standing for the bundled model."""
    monkeypatch.setattr(scene_module, "bundled_models", lambda: {"sphere": mesh_file})
    page = (Path(__file__).parent.parent / "docs" / "scene-files.md").read_text(encoding="utf-8")
    example = page.split("```toml\n", 1)[1].split("```", 1)[0]
    scene = load_scene(write(example))
    assert [light.type for light in scene.lights] == ["point", "directional", "spot"]
    assert scene.objects[0].mesh_path == mesh_file
    assert scene.materials["red_plastic"].kd == (0.8, 0.1, 0.1)
    assert scene.lights[2].cutoff == 30.0 and scene.lights[2].exponent == 8.0


# --- meshes ---------------------------------------------------------------------------------

def test_mesh_bundled_name_wins_over_a_file(tmp_path, monkeypatch, mesh_file):
    (tmp_path / "sphere").write_text("not a mesh")
    monkeypatch.setattr(scene_module, "bundled_models", lambda: {"sphere": mesh_file})
    assert resolve_mesh("sphere", tmp_path, "s.toml", "object[0].mesh") == mesh_file


def test_mesh_relative_to_the_scene_file_not_the_working_directory(write, tmp_path, mesh_file,
                                                                  monkeypatch):
    monkeypatch.chdir(Path("/"))
    path = write(PRELUDE + "[[object]]\nmesh = '../ball.ply'\nmaterial = 'red_plastic'\n",
                 name="lessons/one.toml")
    assert load_scene(path).objects[0].mesh_path == mesh_file.resolve()


def test_mesh_error_lists_the_bundled_names(tmp_path, monkeypatch, mesh_file):
    monkeypatch.setattr(scene_module, "bundled_models",
                        lambda: {"sphere": mesh_file, "torus": mesh_file})
    with pytest.raises(SceneError) as info:
        resolve_mesh("sphre", tmp_path, "s.toml", "object[2].mesh")
    err = info.value
    assert err.field == "object[2].mesh" and str(err).startswith("s.toml: object[2].mesh: ")
    assert "(sphere, torus)" in err.message and "did you mean 'sphere'?" in err.message
    with pytest.raises(SceneError, match=r"object\[0\]\.mesh: '\.' is a folder, not a mesh file"):
        resolve_mesh(".", tmp_path, "s.toml", "object[0].mesh")


def test_bundled_models_are_the_packaged_ply_files():
    models = bundled_models()
    assert {"sphere", "plane_fine", "torus"} <= models.keys()
    assert all(path.suffix == ".ply" and path.is_file() for path in models.values())


# --- the built-in scene ---------------------------------------------------------------------

def test_default_scene_has_every_kind_of_light_and_loads_its_meshes():
    scene = default_scene()
    assert {light.type for light in scene.lights} == set(LIGHT_TYPES)
    assert scene.ambient != (0.0, 0.0, 0.0)
    assert (scene.render.width, scene.render.height, scene.render.shading) == (512, 512, "phong")
    assert {obj.mesh for obj in scene.objects} >= {"sphere", "plane_fine"}
    assert all(obj.mesh_path.is_file() for obj in scene.objects)
    point = next(light for light in scene.lights if light.type == "point")
    assert point.attenuation[1] > 0 or point.attenuation[2] > 0
    spot = next(light for light in scene.lights if light.type == "spot")
    assert 25.0 <= spot.cutoff <= 30.0 and spot.exponent > 0
    assert math.isclose(math.hypot(*spot.direction), 1.0)


def test_parse_scene_takes_a_dict(tmp_path):
    scene = parse_scene({"ambient": 0.5, "render": {"width": 64}}, "inline", tmp_path)
    assert scene.ambient == (0.5, 0.5, 0.5) and scene.render.width == 64
    assert scene.source == "inline"
    with pytest.raises(SceneError, match=r"^inline: camera\.near: "):
        parse_scene({"camera": {"near": -1}}, "inline", tmp_path)


def test_a_saved_scene_reads_back_equal(write, mesh_file, tmp_path):
    """Every field, each kind of light, a mesh file of its own (from another folder) and a
    material name that TOML must quote: the file written reads back to an equal scene."""
    scene = load_scene(write(f"""
        ambient = [0.1, 0.2, 0.3]
        [render]
        width = 96
        height = 64
        stages = ["ambient", "specular"]
        environment = "scene"
        [camera]
        eye = [0.3, 1.7, 4.1]
        up = [0.1, 1.0, 0.2]
        [[light]]
        type = "point"
        position = [1, 2, 3]
        attenuation = [1, 0.1, 0.01]
        [[light]]
        type = "directional"
        direction = [-1, -2, -1]
        intensity = [0.2, 0.3, 0.4]
        [[light]]
        type = "spot"
        position = [1.4, 1.2, 1.5]
        direction = [0.1, -2.2, 0.0]
        cutoff = 25.0
        exponent = 8.0
        [material."glass, clear"]
        kt = 0.9
        eta = 1.33
        ns = 1e-05
        [[object]]
        mesh = "{mesh_file.name}"
        material = "glass, clear"
        rotate = [10, 20, 30]
        scale = [1, 2, 3]
        smooth = false
        fit = true
        [[object]]
        mesh = "torus"
        material = "glass, clear"
        """))
    (tmp_path / "elsewhere").mkdir()
    saved = scene.save(tmp_path / "elsewhere" / "saved.toml")
    again = load_scene(saved)
    assert again.source == str(saved)
    # an object's `mesh` is the name as written (here the path from the new folder): the
    # file it resolves to, mesh_path, is compared
    unnamed = lambda s: replace(s, source="", objects=tuple(replace(o, mesh="")
                                                            for o in s.objects))
    assert unnamed(again) == unnamed(scene)
    assert 'mesh = "torus"' in saved.read_text()   # a bundled model by its name


@pytest.mark.parametrize("name", ["r\x7fp", "m" * 120, "tab\tquote\"back\\slash 材质"])
def test_a_saved_scene_keeps_a_material_name_toml_must_escape(tmp_path, name):
    """DEL, which a TOML string may not hold as it is; a name longer than error messages
    show (they clip it); tabs, quotes, backslashes and Chinese."""
    scene = default_scene()
    first = next(iter(scene.materials))
    materials = {name if key == first else key: replace(m, name=name) if key == first else m
                 for key, m in scene.materials.items()}
    objects = tuple(replace(o, material=name) if o.material == first else o
                    for o in scene.objects)
    scene = replace(scene, materials=materials, objects=objects)
    again = load_scene(scene.save(tmp_path / "saved.toml"))
    assert list(again.materials) == list(scene.materials)
    assert again.materials[name] == scene.materials[name]


def test_saving_a_scene_into_a_missing_folder_or_over_its_own_file_is_a_clear_error(tmp_path):
    with pytest.raises(UserError, match="the folder .* does not exist"):
        default_scene().save(tmp_path / "missing" / "saved.toml")
    with pytest.raises(UserError, match="name it \\*.toml"):
        default_scene().save(tmp_path / "saved.png")
    with pytest.raises(UserError, match="is an input of this run"):
        default_scene().save(default_scene().source)   # the package's own default.toml


def test_a_saved_scene_keeps_its_directions_bit_for_bit(tmp_path):
    """The loader normalises a direction; a unit one (as it stored it) it keeps as it is, so
    that saving and reading back changes no bit (dividing by |v| again would move an ulp)."""
    scene = default_scene()
    again = load_scene(scene.save(tmp_path / "saved.toml"))
    assert [light.direction for light in again.lights] == \
        [light.direction for light in scene.lights]
