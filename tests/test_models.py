import os
import warnings
from pathlib import Path

import numpy as np
import pytest
import trimesh

from lighting_demo.errors import SceneError
from lighting_demo.models import BUNDLED, bundled_path, load_mesh, mesh_key

MODELS = Path(__file__).parent.parent / "models"


def bundled(name):
    return load_mesh(MODELS / f"{name}.ply")


def geometric_normals(mesh):
    p = mesh.positions.astype(np.float64)[mesh.faces]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


@pytest.mark.parametrize("name", BUNDLED)
def test_bundled_mesh_is_well_formed(name):
    mesh = bundled(name)
    assert mesh.positions.dtype == np.float32 and mesh.positions.shape[1] == 3
    assert mesh.normals.dtype == np.float32 and mesh.normals.shape == mesh.positions.shape
    assert mesh.faces.dtype == np.uint32 and mesh.faces.shape[1] == 3
    assert mesh.faces.max() < len(mesh.positions)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    geometric = geometric_normals(mesh)
    assert np.all(np.linalg.norm(geometric, axis=1) > 1e-9)  # no degenerate triangles
    for corner in range(3):  # counter-clockwise seen from outside
        assert np.all(np.einsum("ij,ij->i", geometric, mesh.normals[mesh.faces[:, corner]]) > 0)


def test_bundled_path():
    for name in BUNDLED:
        assert bundled_path(name).resolve() == (MODELS / f"{name}.ply").resolve()
    with pytest.raises(ValueError, match="no bundled mesh 'teapot'; there are sphere, "):
        bundled_path("teapot")


def test_triangle_counts():
    assert 15_000 <= len(bundled("sphere").faces) <= 25_000
    assert len(bundled("sphere_lowpoly").faces) <= 200
    assert len(bundled("plane").faces) == 2
    assert len(bundled("plane_fine").faces) == 8192
    cube = bundled("cube")
    assert (len(cube.faces), len(cube.positions)) == (12, 24)


@pytest.mark.parametrize("name", ["sphere", "sphere_lowpoly"])
def test_sphere_normals_are_normalised_positions(name):
    mesh = bundled(name)
    radius = np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert np.allclose(radius, 1.0, atol=1e-6)
    assert np.abs(mesh.normals - mesh.positions / radius).max() < 1e-6


@pytest.mark.parametrize("name", ["plane", "plane_fine"])
def test_plane(name):
    mesh = bundled(name)
    assert np.all(mesh.positions[:, 1] == 0)
    assert mesh.positions[:, [0, 2]].min() == -1 and mesh.positions[:, [0, 2]].max() == 1
    assert np.all(mesh.normals == [0, 1, 0])


def test_loads_once_and_again_when_the_file_changes(tmp_path):
    path = tmp_path / "box.ply"
    path.write_bytes(trimesh.creation.box().export(file_type="ply"))
    first = load_mesh(path)
    assert load_mesh(path) is first
    assert not first.positions.flags.writeable
    os.utime(path, ns=(0, path.stat().st_mtime_ns + 10**9))
    assert load_mesh(path) is not first


def test_a_copy_that_keeps_the_modification_time_is_a_new_mesh(tmp_path):
    """`cp -p other.ply mesh.ply`: the same modification time, size and inode as the file it
    replaces (two boxes of one vertex count), yet another mesh; its change time is new."""
    import shutil
    import time

    from lighting_demo.scene import SceneObject
    path, other = tmp_path / "mesh.ply", tmp_path / "other.ply"
    path.write_bytes(trimesh.creation.box(extents=(1, 1, 1)).export(file_type="ply"))
    other.write_bytes(trimesh.creation.box(extents=(2, 2, 2)).export(file_type="ply"))
    assert path.stat().st_size == other.stat().st_size
    same = path.stat().st_mtime_ns
    os.utime(other, ns=(same, same))
    obj = SceneObject(path.name, path, "m")
    first, key = load_mesh(path), mesh_key(obj)
    inode = path.stat().st_ino
    time.sleep(0.05)   # past the kernel's clock tick, which stamps the change time
    shutil.copy2(other, path)   # what cp -p does
    assert (path.stat().st_mtime_ns, path.stat().st_ino) == (same, inode)
    assert mesh_key(obj) != key
    assert np.abs(load_mesh(path).positions).max() == 2 * np.abs(first.positions).max()


LOAD_AND_SAY = """
import sys
from lighting_demo import Renderer, default_scene
with Renderer(16, 16) as renderer:
    renderer.render(default_scene())
print("trimesh" in sys.modules)
"""


def test_a_later_process_draws_the_meshes_without_trimesh(tmp_path):
    """The processed arrays are kept in the cache folder: importing trimesh (and SciPy)
    was 0.8 s of a cold render."""
    import subprocess
    import sys
    env = {**os.environ, "XDG_CACHE_HOME": str(tmp_path)}
    said = [subprocess.run([sys.executable, "-c", LOAD_AND_SAY], env=env, capture_output=True,
                           text=True, timeout=120).stdout.split() for _ in range(2)]
    assert said == [["True"], ["False"]]
    assert len(list((tmp_path / "lighting_demo" / "meshes").glob("*.npz"))) == 3


@pytest.mark.parametrize("smooth, fit", [(True, False), (False, False), (True, True)])
def test_the_cached_arrays_are_the_parsed_ones(tmp_path, monkeypatch, smooth, fit):
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    for name in BUNDLED:
        models._load.cache_clear()
        parsed = load_mesh(bundled_path(name), smooth=smooth, fit=fit)   # and written
        models._load.cache_clear()
        cached = load_mesh(bundled_path(name), smooth=smooth, fit=fit)   # read back
        assert cached is not parsed and cached.closed == parsed.closed
        for field in ("positions", "normals", "faces"):
            a, b = getattr(cached, field), getattr(parsed, field)
            assert a.dtype == b.dtype and np.array_equal(a, b) and not a.flags.writeable


def test_an_edited_mesh_replaces_its_cached_arrays(tmp_path, monkeypatch):
    """One file in the cache folder per mesh file and options: an edit rewrites it, so the
    folder does not grow with every version of a mesh being worked on."""
    import trimesh
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    path = tmp_path / "box.ply"
    folder = tmp_path / "cache" / "lighting_demo" / "meshes"
    for side in (1.0, 2.0, 3.0):
        path.write_bytes(trimesh.creation.box(extents=(side,) * 3).export(file_type="ply"))
        models._load.cache_clear()
        assert np.abs(load_mesh(path).positions).max() == side / 2   # this version, parsed
        assert len(list(folder.iterdir())) == 1
    models._load.cache_clear()
    monkeypatch.setattr(models, "_parse", lambda *args: pytest.fail("parsed, not read back"))
    assert np.abs(load_mesh(path).positions).max() == 1.5   # the last version, from the folder
    models._load.cache_clear()


def cube_cached_in(folder: Path, monkeypatch) -> list[Path]:
    """The files that keep the bundled cube's arrays, with `folder` as XDG_CACHE_HOME."""
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(folder))
    models._load.cache_clear()
    load_mesh(bundled_path("cube"))
    written = list((folder / "lighting_demo" / "meshes").glob("*.npz"))
    assert written
    return written


@pytest.mark.parametrize("how", ["damaged", "empty", "an .npy", "unwritable"])
def test_a_damaged_or_unwritable_cache_parses_the_file_again(tmp_path, monkeypatch, how):
    from lighting_demo import models
    if how == "unwritable":
        monkeypatch.setenv("XDG_CACHE_HOME", "/proc/lighting_demo_cache")   # makes no folder
    else:
        for cached in cube_cached_in(tmp_path, monkeypatch):
            if how == "an .npy":   # np.load gives an array, not the archive's arrays
                np.save(cached.with_suffix(""), np.zeros(3))
                cached.with_suffix(".npy").replace(cached)
            else:
                cached.write_bytes(b"PK\x03\x04 not an archive" if how == "damaged" else b"")
    models._load.cache_clear()
    mesh = load_mesh(bundled_path("cube"))
    assert len(mesh.faces) == 12 and mesh.closed
    models._load.cache_clear()


def test_missing_file(tmp_path):
    with pytest.raises(SceneError) as error:
        load_mesh(tmp_path / "nothing.ply")
    assert error.value.field == "mesh" and "nothing.ply" in error.value.source


@pytest.mark.parametrize("name, content", [
    ("garbage.ply", b"ply\nthis is not a mesh\x00\xff"),
    ("garbage.stl", b"\x00\x01\x02"),
    ("garbage.xyzzy", b"what format?"),
    ("points.obj", b"v 0 0 0\nv 1 0 0\n"),
])
def test_unreadable_or_empty_file(tmp_path, name, content):
    path = tmp_path / name
    path.write_bytes(content)
    with pytest.raises(SceneError) as error:
        load_mesh(path)
    assert error.value.field == "mesh" and error.value.source == str(path.resolve())


def test_obj_without_normals_gets_smooth_normals(tmp_path):
    path = tmp_path / "ball.obj"
    path.write_text(trimesh.creation.icosphere(2).export(file_type="obj", include_normals=False))
    assert "vn " not in path.read_text()
    mesh = load_mesh(path)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=1), 1.0, atol=1e-6)
    radial = mesh.positions / np.linalg.norm(mesh.positions, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", mesh.normals, radial).min() > 0.99


@pytest.mark.parametrize("scale, offset", [(1e-12, 0.0), (1e11, 1e12)])
def test_welding_follows_the_mesh_size(tmp_path, scale, offset):
    """An STL has every triangle on its own vertices and no normals, so the loader welds them.
    At trimesh's default grid (10⁻⁸) a sphere 10⁻¹² across became one point (with no normals),
    and coordinates of 10¹² overflowed the grid's int64 (a NumPy warning, vertices welded at
    random). The grid is scaled with the mesh: each is the same smooth, closed sphere, fitted
    to size 2 (to 10⁻⁶: the STL holds float32, 3·10⁻⁷ of the second sphere's size)."""
    ball = trimesh.creation.icosphere(2)
    path = tmp_path / "ball.stl"
    ball.apply_scale(scale)
    ball.apply_translation([offset, 0.0, 0.0])
    ball.export(path)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mesh = load_mesh(path, fit=True)
    assert len(mesh.positions) == len(ball.vertices) and mesh.closed
    radius = np.linalg.norm(mesh.positions, axis=1)
    assert np.allclose(radius, 1.0, atol=1e-6)
    assert np.einsum("ij,ij->i", mesh.normals, mesh.positions / radius[:, None]).min() > 0.99


@pytest.mark.parametrize("stray, with_normals", [(1e25, False), (1e8, False), (1000.0, True)])
def test_a_vertex_no_face_uses_changes_nothing(tmp_path, stray, with_normals):
    """A stray vertex once set the welding grid (welding the sphere into 18 vertices, or into
    one point) and the fitted size (a sphere 0.004 across): it is dropped on loading."""
    ball = trimesh.creation.icosphere(2)
    vertices = np.vstack([ball.vertices, [[stray, 0.0, 0.0]]])
    path = tmp_path / "stray.ply"
    if with_normals:
        normals = np.vstack([ball.vertex_normals, [[0.0, 0.0, 1.0]]])
        trimesh.Trimesh(vertices, ball.faces, vertex_normals=normals, process=False).export(path)
    else:   # every triangle on its own vertices, as in an STL: the loader welds them
        corners = ball.faces.reshape(-1)
        trimesh.Trimesh(np.vstack([ball.vertices[corners], [[stray, 0.0, 0.0]]]),
                        np.arange(len(corners)).reshape(-1, 3), process=False).export(
            path, vertex_normal=False)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        mesh = load_mesh(path, fit=True)
    assert len(mesh.positions) == len(ball.vertices) and mesh.closed
    assert np.allclose(np.linalg.norm(mesh.positions, axis=1), 1.0, atol=1e-6)


def test_a_mesh_of_denormal_size_is_no_crash(tmp_path):
    """Coordinates near 10⁻³¹⁰ once asked trimesh for a grid of 10³¹⁸ (an OverflowError)."""
    path = tmp_path / "tiny.obj"
    path.write_text("v 0 0 0\nv 1e-310 0 0\nv 0 1e-310 0\nf 1 2 3\n")
    assert len(load_mesh(path).faces) == 1   # zero in float32: it covers no pixel


def test_fit_refuses_a_mesh_that_is_one_point(tmp_path):
    path = tmp_path / "point.obj"
    path.write_text("v 1 1 1\nv 1 1 1\nv 1 1 1\nf 1 2 3\n")
    assert len(load_mesh(path).positions)   # as it is, it loads (and covers no pixel)
    with pytest.raises(SceneError, match="every vertex is the same point"):
        load_mesh(path, fit=True)


def test_file_normals_win_and_are_made_unit(tmp_path):
    box = trimesh.creation.box()
    normals = np.tile([0.0, 0.0, 2.0], (len(box.vertices), 1))  # odd on purpose, not unit
    path = tmp_path / "box.obj"
    path.write_text(trimesh.Trimesh(box.vertices, box.faces, vertex_normals=normals,
                                    process=False).export(file_type="obj"))
    assert np.array_equal(load_mesh(path).normals, np.tile([0, 0, 1], (len(box.vertices), 1)))


def test_scene_transforms_turn_file_normals(tmp_path):
    rotate = trimesh.transformations.rotation_matrix(np.pi / 2, [0, 0, 1])  # +x -> +y
    scene = trimesh.Scene()
    for shift in (-2.0, 2.0):
        plane = trimesh.Trimesh([[0, -1, -1], [0, 1, -1], [0, 1, 1]], [[0, 1, 2]],
                                vertex_normals=np.tile([1.0, 0, 0], (3, 1)), process=False)
        scene.add_geometry(plane, transform=trimesh.transformations.translation_matrix(
            [0, 0, shift]) @ rotate)
    path = tmp_path / "planes.glb"
    path.write_bytes(scene.export(file_type="glb"))
    mesh = load_mesh(path)
    assert len(mesh.faces) == 2
    assert np.allclose(mesh.normals, [0, 1, 0], atol=1e-6)
    assert np.allclose(np.sort(np.unique(mesh.positions[:, 2])), [-3, -1, 1, 3])


def test_a_gltf_is_a_new_mesh_when_its_buffer_files_change(tmp_path, monkeypatch):
    """Its vertices are in .bin files beside it (found by review: an edited buffer, or none at
    all, still drew the cached arrays)."""
    import trimesh
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))

    def files(side: float) -> dict[str, bytes]:
        box = trimesh.creation.box(extents=(side,) * 3)
        return trimesh.exchange.gltf.export_gltf(trimesh.Scene(box))
    for name, data in files(1.0).items():
        (tmp_path / name).write_bytes(data)
    path = tmp_path / "model.gltf"
    stamp = path.stat()
    assert np.abs(load_mesh(path).positions).max() == 0.5
    for name, data in files(2.0).items():   # the buffers only: the .gltf stays as it was
        if name.endswith(".bin"):
            (tmp_path / name).write_bytes(data)
    assert (path.stat().st_mtime_ns, path.stat().st_ctime_ns) == (stamp.st_mtime_ns,
                                                                  stamp.st_ctime_ns)
    assert np.abs(load_mesh(path).positions).max() == 1.0
    models._load.cache_clear()
    for buffer in tmp_path.glob("*.bin"):
        buffer.unlink()
    with pytest.raises(SceneError) as error:
        load_mesh(path)
    assert error.value.field == "mesh" and "cannot read 'gltf_buffer_" in str(error.value)


def test_a_mesh_names_the_files_it_was_read_from(tmp_path, monkeypatch):
    """An OBJ's .mtl and the texture it names are read with the mesh (and must not be written
    over by a run that reads them): they are its side files, from the cache folder too, and an
    edited .mtl that names another texture is read anew."""
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    tmp_path = tmp_path.resolve()   # as the side files are named
    path = tmp_path / "box.obj"
    path.write_text("mtllib box.mtl\n" + trimesh.creation.box().export(file_type="obj"))
    for texture in ("a.png", "b.png"):
        (tmp_path / texture).write_bytes(b"the bytes of an image")
    (tmp_path / "box.mtl").write_text("newmtl m\nmap_Kd a.png\n")
    assert load_mesh(path).side_files == (tmp_path / "box.mtl", tmp_path / "a.png")
    models._load.cache_clear()
    assert load_mesh(path).side_files == (tmp_path / "box.mtl", tmp_path / "a.png")   # cached
    (tmp_path / "box.mtl").write_text("newmtl m\nmap_Kd b.png\n")
    models._load.cache_clear()
    assert load_mesh(path).side_files == (tmp_path / "box.mtl", tmp_path / "b.png")
    models._load.cache_clear()


def test_a_link_in_the_meshs_folder_is_followed_and_a_name_leading_out_is_not(tmp_path,
                                                                            monkeypatch):
    """A side file may be a link the user made in the mesh's folder (to a shared material
    library): it is read where it leads. A name that leads out itself (`..`) reads nothing,
    and an OBJ does without it."""
    from lighting_demo import models
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "cache"))
    tmp_path = tmp_path.resolve()
    (tmp_path / "shared").mkdir()
    for name in ("box.mtl", "other.mtl"):
        (tmp_path / "shared" / name).write_text("newmtl m\nKd 1 0 0\n")
    (tmp_path / "mesh").mkdir()
    (tmp_path / "mesh" / "box.mtl").symlink_to("../shared/box.mtl")
    box = trimesh.creation.box().export(file_type="obj")
    for mtllib, read in [("box.mtl", (tmp_path / "shared" / "box.mtl",)),
                         ("../shared/other.mtl", ())]:   # (its last part: not there)
        path = tmp_path / "mesh" / "box.obj"
        path.write_text(f"mtllib {mtllib}\n" + box)
        models._load.cache_clear()
        assert load_mesh(path).side_files == read, mtllib
    models._load.cache_clear()


LOAD_THE_CUBE = """
from lighting_demo.models import bundled_path, load_mesh
print(len(load_mesh(bundled_path("cube")).faces))
"""


@pytest.mark.slow
@pytest.mark.parametrize("what", ["a pipe", "a folder"])
def test_something_in_a_cache_files_place_is_a_miss_not_a_wait(tmp_path, monkeypatch, what):
    """A pipe where the cached arrays should be made the next process wait for ever."""
    import subprocess
    import sys
    from lighting_demo import models
    for cached in cube_cached_in(tmp_path, monkeypatch):
        cached.unlink()
        os.mkfifo(cached) if what == "a pipe" else cached.mkdir()
    result = subprocess.run([sys.executable, "-c", LOAD_THE_CUBE], capture_output=True,
                            text=True, timeout=60)   # XDG_CACHE_HOME: tmp_path, as set above
    assert result.returncode == 0 and result.stdout == "12\n" and result.stderr == "", result
    models._load.cache_clear()
