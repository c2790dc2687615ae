"""The GPU path: a scene and its Features → a float32 (H, W, 3) image, read from RGBA32F.

Lights, camera and objects are put in eye space on the CPU (float64); the program variant
for the Features lights them; the image is read back unclamped with row 0 at the top.
"""
from __future__ import annotations

import numbers
import os
from collections import OrderedDict
from dataclasses import replace

import moderngl
import numpy as np

from ..display import LINEAR, Display
from ..errors import UserError
from ..features import UBER_MAX_LIGHTS, Features
from ..models import MeshData, mesh_key, object_mesh
from ..scene import ENVIRONMENT_MAP_SIZE, MAX_OBJECTS, MAX_SAMPLES, Scene, readback_problem
from .context import GLContext, create_context
from .display_pass import DisplayPass
from .programs import ProgramCache, ShaderFiles, build
from .transparency import DepthPeeling
from .transforms import gl_matrix, look_at, model_matrix, normal_matrix, perspective

_ATTRIBUTES = ("in_position", "in_normal")  # interleaved 3f position, 3f normal
BASELINES = ("passthrough", "naive_phong")   # render_baseline's programs
MESH_CAPACITY = MAX_OBJECTS   # meshes kept on the GPU: one scene's worth never evicts itself


class Renderer:
    """`with Renderer(512, 512) as r: image = r.render(scene, shading="phong")`.

    `shaders`: a folder whose files replace the package's shaders of the same name (or a
    ShaderFiles), read and checked here, before any GL work."""

    def __init__(self, width: int = 512, height: int = 512, *, msaa: int = 0,
                 backend: str | None = None, context: GLContext | None = None,
                 shaders: str | os.PathLike | ShaderFiles | None = None):
        for name, value in (("width", width), ("height", height), ("msaa", msaa)):
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise UserError(f"Renderer {name}: must be an integer, got {value!r}")
        self.shaders = shaders if isinstance(shaders, ShaderFiles) else ShaderFiles(shaders)
        self.gl = context or create_context(backend)   # a window's context, for `view`
        self.ctx = ctx = self.gl.ctx
        problem = _size_problem(ctx, width, height, msaa)
        if problem:
            self.release()
            raise UserError(problem)
        self.width, self.height, self.msaa = width, height, msaa
        self.cull = True   # skip the back faces of closed meshes seen from outside (exact)
        self.programs = ProgramCache(ctx, shaders=self.shaders)
        self._meshes: OrderedDict[tuple, tuple[MeshData, moderngl.Buffer, moderngl.Buffer]] = \
            OrderedDict()   # least recently used first, at most MESH_CAPACITY
        self._vertex_arrays: dict[tuple[object, tuple], moderngl.VertexArray] = {}
        self._baselines: dict[tuple[str, int], moderngl.Program] = {}   # render_baseline's
        self._peeling: DepthPeeling | None = None   # made by the first transparent render
        self._display_pass: DisplayPass | None = None   # and by the first draw through one
        self._cube_target: moderngl.Framebuffer | None = None   # and by the first cube map
        self._readback: np.ndarray | None = None   # and by the first read
        self._make_targets()

    def _make_targets(self) -> None:
        """The framebuffers of this size: the one drawn into, and the one read."""
        ctx, size, msaa = self.ctx, (self.width, self.height), self.msaa
        self._resolved = ctx.framebuffer(ctx.renderbuffer(size, 4, dtype="f4"),
                                         ctx.depth_renderbuffer(size))
        self._target = self._resolved if not msaa else ctx.framebuffer(
            ctx.renderbuffer(size, 4, samples=msaa, dtype="f4"),
            ctx.depth_renderbuffer(size, samples=msaa))

    def resize(self, width: int, height: int) -> None:
        """Render at a new size from now on (a window gone full screen): what depends on
        the size is made again, the compiled programs and the meshes are kept."""
        problem = _size_problem(self.ctx, width, height, self.msaa)
        if problem:
            raise UserError(problem)
        with self._current():
            old = {id(f): f for f in (self._target, self._resolved)}.values()
            sized = (self._peeling, self._display_pass)
            self._peeling = self._display_pass = self._readback = None
            self.width, self.height = width, height
            self._make_targets()
            # bound before the old are released: moderngl binds again the framebuffer it
            # last bound after making one, and a released one is GL_INVALID_OPERATION
            self._target.use()
            for framebuffer in old:
                for attachment in (*framebuffer.color_attachments,
                                   framebuffer.depth_attachment):
                    attachment.release()
                framebuffer.release()
            for made in sized:
                if made is not None:
                    made.release()

    @property
    def backend(self) -> str:
        return self.gl.backend

    # -- the public renders ---------------------------------------------------------------

    def render(self, scene: Scene, *, shading=None, specular=None, viewer=None,
               stages=None) -> np.ndarray:
        """The lecture's lighting of `scene` with these choices (None: the scene's own)."""
        return self.render_features(scene, Features.from_scene(scene, stages, shading,
                                                               specular, viewer))

    def render_features(self, scene: Scene, features: Features) -> np.ndarray:
        with self._current():
            self._render_features(scene, features, self._target)
            return self._read()

    def draw(self, scene: Scene, features: Features, target: moderngl.Framebuffer,
             display: Display = LINEAR) -> None:
        """Render into `target` (a window's screen) without reading anything back, shown
        through `display` (linear at exposure 0: drawn into `target` itself)."""
        with self._current():
            if display == LINEAR:
                self._render_features(scene, features, target)
                return
            if self._display_pass is None:
                self._display_pass = DisplayPass(self.ctx, (self.width, self.height),
                                                 self.shaders)
            self._render_features(scene, features, self._display_pass.framebuffer)
            self._display_pass.show(target, display)

    def finish(self) -> None:
        """Wait until every command given so far has run. The context is current only inside
        `with self.ctx` (EGL releases it on leaving), so a bare ctx.finish() reaches no
        context and returns at once, while the frame is still being drawn."""
        with self._current():
            self.ctx.finish()

    def _render_features(self, scene: Scene, features: Features, target) -> None:
        view = look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
        if not features.transparency:
            self._begin(scene, target)
            self._draw_objects(scene, self._lit_program(scene, features, view), features, view,
                               scene.objects, per_object=_set_material)
            return
        opaque = [o for o in scene.objects if max(scene.materials[o.material].kt) == 0]
        clear = [o for o in scene.objects if max(scene.materials[o.material].kt) > 0]
        if self.msaa:   # depth peeling reads back single-sampled layers
            what = f"object[{scene.objects.index(clear[0])}] is transparent (material " \
                f"{clear[0].material!r}, k_t > 0)" if clear else "the transparency stage is on"
            raise UserError(f"{scene.source}: {what}, which --msaa cannot draw; render "
                            f"without --msaa")
        opaque_features = replace(features, transparency=False, refraction=False)
        if features.refraction:
            # the front-most transparent surface in front of the opaque scene overwrites it
            # (the depth test keeps the nearest) with its blend of I_refl and the environment
            maps = {id(o): self._capture(scene, o, opaque, opaque_features) for o in clear} \
                if features.environment == "scene" else {}
            self._begin(scene, target)
            self._draw_objects(scene, self._lit_program(scene, opaque_features, view),
                               opaque_features, view, opaque, per_object=_set_material)
            program = self._lit_program(scene, features, view)
            _set_matrix(program, "u_eye_to_world", view[:3, :3].T)
            for obj in clear:
                if maps:
                    maps[id(obj)].use(location=0)
                    program["u_environment_map"] = 0
                self._draw_objects(scene, program, features, view, [obj],
                                   per_object=_set_transparent_material, cull=False)
            for cube in maps.values():
                cube.release()
            return
        if self._peeling is None:
            self._peeling = DepthPeeling(self.ctx, (self.width, self.height), self.shaders)
        peeling = self._peeling
        for _ in peeling.opaque_passes(scene, clear, view, target):
            self._draw_objects(scene, self._lit_program(scene, opaque_features, view),
                               opaque_features, view, opaque, per_object=_set_material)
        features = replace(features, layers_by_facing=peeling.by_facing)
        program = self._lit_program(scene, features, view)
        while peeling.begin_layer(program):
            with peeling.counting():
                self._draw_objects(scene, program, features, view, clear,
                                   per_object=_set_transparent_material, cull=False,
                                   culled=peeling.culled)
            peeling.composite()
        peeling.present(target)

    def _capture(self, scene: Scene, obj, opaque, features: Features) -> moderngl.TextureCube:
        """The opaque scene seen from the centre of `obj`'s bounding box, in a cube map of
        ENVIRONMENT_MAP_SIZE² texels a face (GL's faces +x, −x, +y, −y, +z, −z; nearest
        texel), lit as the opaque objects are lit from there."""
        ctx, size = self.ctx, ENVIRONMENT_MAP_SIZE
        if self._cube_target is None:
            self._cube_target = ctx.framebuffer(ctx.renderbuffer((size, size), 4, dtype="f4"),
                                                ctx.depth_renderbuffer((size, size)))
        centre = object_centre(obj)
        faces = []
        for axis, up in CUBE_FACES:
            camera = replace(scene.camera, eye=tuple(centre), target=tuple(centre + axis),
                             up=up, fov_y=90.0)
            face = replace(scene, camera=camera)
            view = look_at(camera.eye, camera.target, camera.up)
            self._cube_target.use()
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.clear(*scene.render.background, 1.0, depth=1.0)
            self._draw_objects(face, self._lit_program(face, features, view), features, view,
                               opaque, per_object=_set_material, aspect=1.0)
            # GL's bottom row first: the cube map's t = 0 row, as the face's up vector makes it
            faces.append(self._cube_target.read(components=4, dtype="f4"))
        cube = ctx.texture_cube((size, size), 4, dtype="f4")
        for i, data in enumerate(faces):
            cube.write(i, data)
        cube.filter = (moderngl.NEAREST, moderngl.NEAREST)
        return cube

    def _lit_program(self, scene: Scene, features: Features, view) -> moderngl.Program:
        """The variant for `features`, with the scene's light and ambient uniforms set."""
        program, evicted = self.programs.get(features)
        if evicted is not None:
            self._forget_vertex_arrays(evicted)
        _set(program, "u_Ia", scene.ambient)
        _set_lights(program, features.light_groups(scene), view,
                    UBER_MAX_LIGHTS if features.uber else None)
        if features.uber:   # the switches a variant compiles in, as uniforms
            compiled = replace(features, uber=False).defines()
            for name, value in features.defines().items():
                if isinstance(value, str) and _uses(program, value):
                    program[value].value = int(compiled[name])
        return program

    def render_baseline(self, scene: Scene, program: str = "passthrough") -> np.ndarray:
        """The same meshes, transforms, culling and readback through a speed baseline:
        "passthrough" (no lighting) or "naive_phong" (the point lights' Phong sum as one plain
        loop, no switches, no guards; the scene's other lights are left out)."""
        if program not in BASELINES:
            raise ValueError(f"no baseline {program!r}; there are {', '.join(BASELINES)}")
        points = [light for light in scene.lights if light.type == "point"]
        count = len(points) if program == "naive_phong" else 0
        with self._current():
            key = (program, count)
            if key not in self._baselines:
                self._baselines[key] = build(self.ctx, program, {"NUM_POINT_LIGHTS": count}
                                             if count else {}, self.shaders)
            baseline = self._baselines[key]
            view = look_at(scene.camera.eye, scene.camera.target, scene.camera.up)
            _set(baseline, "u_Ia", scene.ambient)
            _set_lights(baseline, {"point": points}, view)
            self._begin(scene, self._target)
            self._draw_objects(scene, baseline, key, view, scene.objects,
                               per_object=_set_material)
            return self._read()

    # -- drawing --------------------------------------------------------------------------

    def _begin(self, scene: Scene, target) -> None:
        target.use()
        self.ctx.enable(moderngl.DEPTH_TEST)
        self.ctx.clear(*scene.render.background, 1.0, depth=1.0)

    def _draw_objects(self, scene: Scene, program, key, view, objects, per_object,
                      cull: bool = True, aspect: float | None = None,
                      culled: str | None = None) -> None:
        """Draw `objects` into the framebuffer in use, with `program`; `culled`: the faces
        every object leaves out ("front", "back"), or None."""
        camera = scene.camera
        aspect = aspect or self.width / self.height
        projection = perspective(camera.fov_y, aspect, camera.near, camera.far)
        _set_matrix(program, "u_projection", projection)
        for obj in objects:
            model = model_matrix(obj.translate, obj.rotate, obj.scale)
            modelview = view @ model
            _set_matrix(program, "u_modelview", modelview)
            _set_matrix(program, "u_normal_matrix", normal_matrix(modelview))
            per_object(program, scene.materials[obj.material])
            if cull and self.cull and back_faces_hidden(self._mesh(obj)[0], model, view, camera,
                                                        aspect):
                self.ctx.enable(moderngl.CULL_FACE)   # half the fragments, the same image
            if culled is not None:
                self.ctx.cull_face = culled
                self.ctx.enable(moderngl.CULL_FACE)
            self._vertex_array(program, key, obj).render(moderngl.TRIANGLES)
            self.ctx.disable(moderngl.CULL_FACE)
        self.ctx.cull_face = "back"   # GL's default, which the opaque passes cull

    def _read(self) -> np.ndarray:
        if self._target is not self._resolved:  # a multisampled target cannot be read
            self.ctx.copy_framebuffer(self._resolved, self._target)
        # RGB read by GL into memory kept for it, then one flipping copy: half the time of
        # reading RGBA into new memory (whose pages fault in) and copying it strided
        if self._readback is None:
            self._readback = np.empty((self.height, self.width, 3), dtype=np.float32)
        self._resolved.read_into(self._readback, components=3, dtype="f4")
        return self._readback[::-1].copy()  # GL's row 0 is the bottom

    def read_depth(self) -> np.ndarray:
        """The last render's depth buffer, (H, W) in [0, 1] (1.0: nothing drawn), row 0 on top.

        Without MSAA only: a multisampled depth buffer has no single value per pixel."""
        if self._target is not self._resolved:
            raise UserError("the depth buffer of a multisampled render cannot be read")
        with self._current():
            data = self._resolved.read(components=1, attachment=-1, dtype="f4")
        depth = np.frombuffer(data, dtype=np.float32).reshape(self.height, self.width)
        return np.ascontiguousarray(depth[::-1])

    def _vertex_array(self, program, key, obj) -> moderngl.VertexArray:
        mesh = mesh_key(obj)
        if (key, mesh) not in self._vertex_arrays:
            _, vertices, indices = self._mesh(obj)
            # attributes a program does not read are optimised out: skip them as padding
            layout = " ".join("3f" if _uses(program, name) else "3x4" for name in _ATTRIBUTES)
            used = [name for name in _ATTRIBUTES if _uses(program, name)]
            self._vertex_arrays[key, mesh] = self.ctx.vertex_array(
                program, [(vertices, layout, *used)], indices)
        return self._vertex_arrays[key, mesh]

    def _mesh(self, obj) -> tuple[MeshData, moderngl.Buffer, moderngl.Buffer]:
        """An object's mesh, with its vertex and index buffers (loaded once per renderer)."""
        key = mesh_key(obj)
        if key in self._meshes:
            self._meshes.move_to_end(key)
            return self._meshes[key]
        mesh = object_mesh(obj)
        interleaved = np.hstack([mesh.positions, mesh.normals]).astype(np.float32)
        self._meshes[key] = (mesh, self.ctx.buffer(interleaved.tobytes()),
                             self.ctx.buffer(mesh.faces.astype(np.uint32).tobytes()))
        if len(self._meshes) > MESH_CAPACITY:   # a long session of many mesh files
            old, (_, vertices, indices) = self._meshes.popitem(last=False)
            for cached in [k for k in self._vertex_arrays if k[1] == old]:
                self._vertex_arrays.pop(cached).release()
            vertices.release()
            indices.release()
        return self._meshes[key]

    def _forget_vertex_arrays(self, key) -> None:
        for cached in [k for k in self._vertex_arrays if k[0] == key]:
            self._vertex_arrays.pop(cached).release()

    # -- lifetime -------------------------------------------------------------------------

    def _current(self) -> moderngl.Context:
        """The context, for `with`: current on this thread, even when other contexts exist.
        Every public method draws or reads through it, so that after release each says so
        (moderngl's released objects raise AttributeError: 'InvalidObject' ...)."""
        if self.gl.ctx is None:
            raise RuntimeError("this Renderer has been released (by `with` or release()); "
                               "make a new one")
        return self.ctx

    def release(self) -> None:
        self._peeling = self._display_pass = None
        if self.gl.ctx is not None:
            self.gl.release()  # the context's objects go with it

    def __enter__(self) -> "Renderer":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


# GL's cube map faces in order (+x, −x, +y, −y, +z, −z), each as the camera that renders it:
# the direction it looks and its up vector, so that the rendered rows and columns are the
# face's t and s coordinates (the GL specification's table of cube map face selection)
CUBE_FACES = tuple((np.array(axis, dtype=np.float64), up) for axis, up in (
    ((1, 0, 0), (0, -1, 0)), ((-1, 0, 0), (0, -1, 0)), ((0, 1, 0), (0, 0, 1)),
    ((0, -1, 0), (0, 0, -1)), ((0, 0, 1), (0, -1, 0)), ((0, 0, -1), (0, -1, 0))))


def _size_problem(ctx: moderngl.Context, width: int, height: int, msaa: int) -> str | None:
    """Why this context cannot render width x height with msaa samples, or None."""
    limit = min(ctx.info["GL_MAX_RENDERBUFFER_SIZE"], *ctx.info["GL_MAX_VIEWPORT_DIMS"])
    if not (1 <= width <= limit and 1 <= height <= limit):
        return (f"size {width}x{height}: each side must be in [1, {limit}] on "
                f"{ctx.info['GL_RENDERER']}")
    counts = [0] + [2**k for k in range(1, MAX_SAMPLES.bit_length())
                    if 2**k <= ctx.max_samples]
    if msaa not in counts:   # before the size it would need: no other size makes it right
        return f"--msaa {msaa}: allowed {', '.join(map(str, counts))} (0: off)"
    too_large = readback_problem(width, height, msaa)
    if too_large:
        return f"size {too_large}"
    return None


def object_centre(obj) -> np.ndarray:
    """The centre of an object's bounding box in world space."""
    model = model_matrix(obj.translate, obj.rotate, obj.scale)
    corners = object_mesh(obj).box_corners @ model[:3, :3].T + model[:3, 3]
    return (corners.min(axis=0) + corners.max(axis=0)) / 2


def back_faces_hidden(mesh, model: np.ndarray, view: np.ndarray, camera, aspect: float) -> bool:
    """Whether culling this object's back faces cannot change the image: the mesh is closed,
    and its bounding box lies wholly beyond the near plane, or the eye is farther from the box
    than the corners of the near plane's rectangle. Either way the eye is outside it and the
    near plane cuts nothing open, so every back face lies behind a front face of the same
    mesh. (The oracle counts on the first: a mesh squashed flat there shows its front.)"""
    if not mesh.closed:
        return False
    world = mesh.box_corners @ model[:3, :3].T + model[:3, 3]
    if (-(world @ view[:3, :3].T + view[:3, 3])[:, 2]).min() >= camera.near:
        return True
    gap = np.maximum(np.maximum(world.min(axis=0) - camera.eye, camera.eye - world.max(axis=0)), 0)
    tan_y = np.tan(np.radians(camera.fov_y) / 2)
    near_corner = camera.near * np.sqrt(1 + tan_y**2 * (1 + aspect**2))
    return bool(np.linalg.norm(gap) > near_corner)


def _uses(program: moderngl.Program, name: str) -> bool:
    """Whether the variant has this uniform or attribute (a dict lookup: `name in program`
    would walk every member, moderngl's Program having no __contains__)."""
    return program.get(name, None) is not None


def _set(program: moderngl.Program, name: str, value) -> None:
    """Write a uniform the variant uses; the compiler drops those the variant does not read."""
    if _uses(program, name):
        program[name].write(np.asarray(value, dtype=np.float32).tobytes())


def _set_matrix(program: moderngl.Program, name: str, matrix: np.ndarray) -> None:
    if _uses(program, name):
        program[name].write(gl_matrix(matrix))


def _set_material(program: moderngl.Program, material) -> None:
    for name in ("ka", "kd", "ks", "ns"):
        _set(program, f"u_{name}", getattr(material, name))


def _set_transparent_material(program: moderngl.Program, material) -> None:
    _set_material(program, material)
    _set(program, "u_kt", material.kt)
    _set(program, "u_eta", material.eta)


def _set_lights(program: moderngl.Program, groups, view: np.ndarray, size=None) -> None:
    """Each group's uniform arrays, positions and directions turned into eye space (padded
    with zeros to `size` for the uber-shader's fixed arrays)."""
    rotation = view[:3, :3]

    def eye_point(p):
        return rotation @ np.asarray(p) + view[:3, 3]

    def eye_direction(d):
        d = rotation @ np.asarray(d)
        return d / np.linalg.norm(d)

    columns = {
        "position": lambda l: eye_point(l.position),
        "direction": lambda l: eye_direction(l.direction),
        "intensity": lambda l: l.intensity,
        "attenuation": lambda l: l.attenuation,
        "cos_cutoff": lambda l: np.cos(np.radians(l.cutoff)),
        "exponent": lambda l: l.exponent,
    }
    for kind, lights in groups.items():
        if lights:
            if size is not None and len(lights) > size:
                raise UserError(f"the uber-shader holds at most {size} {kind} lights")
            for column, value in columns.items():
                name = f"u_{kind}_{column}"
                if _uses(program, name):  # a point light has no direction, etc.
                    values = np.array([value(light) for light in lights], dtype=np.float64)
                    if size is not None:
                        values = np.concatenate([values, np.zeros((size - len(lights),)
                                                                  + values.shape[1:])])
                    _set(program, name, values)
