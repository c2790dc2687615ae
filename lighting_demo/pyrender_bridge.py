"""`from_pyrender(scene)`: a pyrender.Scene as a lighting_demo Scene, in the lecture's terms.

    meshes          each primitive with its node's pose baked in (written once as a PLY into
                    the cache folder, named by its content)
    PointLight      a point light, I_l = colour · intensity, a = (0, 0, 1): pyrender's 1/d²
    DirectionalLight  a directional light along the node's −z, I_l = colour · intensity
    SpotLight       a spot along the node's −z: θ_l = the outer cone; a_l makes (V_obj·V_light)^a_l
                    equal pyrender's smoothstep-squared fall-off halfway between the cones, 1/4
                    (lost: pyrender is flat inside the inner cone and fades to 0 at the outer
                    one; the lecture's cone falls from the axis and ends in a step)
    PBR material    k_d = base colour · (1 − metallic), k_a = base colour, k_s = the Fresnel
                    colour at normal incidence (0.04 for dielectrics, the base colour for
                    metals), n_s = 2/α² − 2 with α = roughness² (the Blinn exponent of a GGX
                    lobe of that width); lost: the energy terms of the BRDF (1/π, G, F)
    camera          the main camera's pose, y field of view, near and far
    ambient_light   I_a
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np

from .interrupts import deferred
from .models import cache_folder
from .scene import Camera, Light, Material, RenderSettings, Scene, SceneObject


def import_pyrender():
    """pyrender 0.1.45 as the project installs it: it still names `np.infty`, which NumPy 2
    removed, and its offscreen renderer needs PyOpenGL told its platform (EGL) before the
    first import of OpenGL."""
    os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
    if not hasattr(np, "infty"):
        np.infty = np.inf
    try:
        with deferred():   # it imports trimesh and pyglet, whose imports catch Ctrl-C too
            import pyrender
    except ImportError:
        from .errors import UserError
        raise UserError("this needs pyrender: pip install 'lighting-demo[pyrender]' "
                        "(or pip install pyrender)") from None
    return pyrender


@deferred()   # trimesh catches BaseException in its imports and code: a signal waits for it
def _mesh_file(positions: np.ndarray, normals: np.ndarray | None, faces: np.ndarray) -> Path:
    import trimesh
    mesh = trimesh.Trimesh(positions, faces, vertex_normals=normals, process=False)
    data = mesh.export(file_type="ply", vertex_normal=normals is not None)
    path = cache_folder("pyrender") / f"{hashlib.sha256(data).hexdigest()[:20]}.ply"
    if not path.exists():
        temporary = path.with_suffix(f".{os.getpid()}.tmp")
        temporary.write_bytes(data)
        temporary.replace(path)
    return path


def _material(name: str, material) -> Material:
    base = np.asarray(getattr(material, "baseColorFactor", None)
                      if getattr(material, "baseColorFactor", None) is not None else [1, 1, 1, 1],
                      dtype=np.float64)[:3]
    metallic = float(getattr(material, "metallicFactor", 0.0) or 0.0)
    roughness = float(getattr(material, "roughnessFactor", 1.0) if
                      getattr(material, "roughnessFactor", None) is not None else 1.0)
    alpha = max(roughness**2, 1e-3)
    ks = 0.04 * (1 - metallic) + base * metallic
    clip = lambda v: tuple(float(x) for x in np.clip(v, 0.0, 1.0))
    return Material(name, ka=clip(base), kd=clip(base * (1 - metallic)), ks=clip(ks),
                    ns=float(max(2 / alpha**2 - 2, 1.0)))


def from_pyrender(scene, width: int = 512, height: int = 512) -> Scene:
    """The lighting_demo Scene of a pyrender.Scene (see the module's mapping)."""
    pyrender = import_pyrender()

    objects, materials, lights = [], {}, []
    for node in scene.mesh_nodes:
        pose = scene.get_pose(node)
        rotation = pose[:3, :3]
        for k, primitive in enumerate(node.mesh.primitives):
            positions = primitive.positions @ rotation.T + pose[:3, 3]
            normals = None
            if primitive.normals is not None:
                normals = primitive.normals @ np.linalg.inv(rotation)
                normals /= np.linalg.norm(normals, axis=1, keepdims=True)
            faces = primitive.indices if primitive.indices is not None else \
                np.arange(len(positions)).reshape(-1, 3)
            name = f"{node.name or 'mesh'}_{len(objects)}"
            materials[name] = _material(name, primitive.material)
            path = _mesh_file(positions, normals, np.asarray(faces).reshape(-1, 3))
            objects.append(SceneObject(str(path), path, name))

    for node in scene.light_nodes:
        light, pose = node.light, scene.get_pose(node)
        intensity = tuple(float(c) for c in np.asarray(light.color)[:3] * light.intensity)
        axis = tuple(float(c) for c in pose[:3, :3] @ np.array([0.0, 0.0, -1.0]))
        position = tuple(float(c) for c in pose[:3, 3])
        if isinstance(light, pyrender.DirectionalLight):
            lights.append(Light("directional", intensity, direction=axis))
        elif isinstance(light, pyrender.SpotLight):
            inner, outer = float(light.innerConeAngle), float(light.outerConeAngle)
            middle = (inner + outer) / 2
            exponent = float(np.log(0.25) / np.log(np.cos(middle))) if outer > inner else 0.0
            lights.append(Light("spot", intensity, position, axis, (0.0, 0.0, 1.0),
                                cutoff=float(np.degrees(outer)), exponent=exponent))
        else:
            lights.append(Light("point", intensity, position, attenuation=(0.0, 0.0, 1.0)))

    camera = Camera()
    if scene.main_camera_node is not None:
        node = scene.main_camera_node
        pose = scene.get_pose(node)
        eye = pose[:3, 3]
        camera = Camera(eye=tuple(float(c) for c in eye),
                        target=tuple(float(c) for c in eye + pose[:3, :3] @ [0.0, 0.0, -1.0]),
                        up=tuple(float(c) for c in pose[:3, :3] @ [0.0, 1.0, 0.0]),
                        fov_y=float(np.degrees(node.camera.yfov)),
                        near=float(node.camera.znear),
                        far=float(node.camera.zfar or 1000.0))
    ambient = tuple(float(c) for c in np.asarray(scene.ambient_light, dtype=np.float64)[:3])
    return Scene(ambient=ambient, render=RenderSettings(width=width, height=height),
                 camera=camera, lights=tuple(lights), materials=materials,
                 objects=tuple(objects), source="<pyrender scene>")


@deferred()   # trimesh and pyrender code throughout (see _mesh_file)
def to_pyrender(scene: Scene):
    """The other way, for `lighting-demo compare`: the nearest pyrender.Scene (PBR). Lost:
    attenuation other than 1/d² (pyrender has none), the spot's exponent (pyrender fades
    linearly from the axis to the cone), and every stage switch: pyrender lights all of it."""
    import trimesh

    from .gl.transforms import look_at, model_matrix
    from .models import object_mesh
    pyrender = import_pyrender()
    out = pyrender.Scene(ambient_light=np.asarray(scene.ambient, dtype=np.float64),
                         bg_color=np.append(np.asarray(scene.render.background), 1.0))
    for obj in scene.objects:
        mesh = object_mesh(obj)
        m = scene.materials[obj.material]
        alpha = np.sqrt(2.0 / (m.ns + 2.0))   # n_s = 2/α² − 2, α = roughness²
        material = pyrender.MetallicRoughnessMaterial(
            baseColorFactor=np.append(np.asarray(m.kd), 1.0), metallicFactor=0.0,
            roughnessFactor=float(np.clip(np.sqrt(alpha), 0.05, 1.0)))
        shape = trimesh.Trimesh(mesh.positions, mesh.faces, vertex_normals=mesh.normals,
                                process=False)
        out.add(pyrender.Mesh.from_trimesh(shape, material=material),
                pose=model_matrix(obj.translate, obj.rotate, obj.scale))

    def facing(position, direction):
        """A pose at `position` whose −z is `direction`."""
        target = np.asarray(position) + np.asarray(direction)
        up = (0.0, 1.0, 0.0) if abs(direction[1]) < 0.99 else (1.0, 0.0, 0.0)
        return np.linalg.inv(look_at(position, target, up))

    for light in scene.lights:
        colour, strength = np.asarray(light.intensity), max(light.intensity)
        colour = colour / strength if strength > 0 else colour
        if light.type == "directional":
            out.add(pyrender.DirectionalLight(color=colour, intensity=strength),
                    pose=facing((0.0, 0.0, 0.0), light.direction))
        elif light.type == "spot":
            out.add(pyrender.SpotLight(color=colour, intensity=strength, innerConeAngle=0.0,
                                       outerConeAngle=float(np.radians(light.cutoff))),
                    pose=facing(light.position, light.direction))
        else:
            pose = np.eye(4)
            pose[:3, 3] = light.position
            out.add(pyrender.PointLight(color=colour, intensity=strength), pose=pose)
    c = scene.camera
    out.add(pyrender.PerspectiveCamera(yfov=float(np.radians(c.fov_y)), znear=c.near, zfar=c.far,
                                       aspectRatio=scene.render.width / scene.render.height),
            pose=np.linalg.inv(look_at(c.eye, c.target, c.up)))
    return out
