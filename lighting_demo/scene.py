"""The scene file: dataclasses with the lecture's symbols, loaded from TOML and validated.

Every vector is a tuple of floats; every colour-like quantity (I_a, I_l, k_a, k_d, k_s, k_t)
is an RGB triple, a single number in the file meaning the same value in all three channels.
A scene is immutable once loaded; nothing downstream re-validates it.
"""
from __future__ import annotations

import difflib
import importlib.resources
import json
import os
import math
import re
import tomllib
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Callable, Mapping

from .display import ENCODINGS, MAX_EXPOSURE
from .errors import SceneError, UserError, clipped, shown
from .lecture import STAGES
from .models import FLOAT32_MAX, bundled_models, object_mesh

Vec3 = tuple[float, float, float]

SHADINGS = ("flat", "gouraud", "phong")
SPECULAR_MODELS = ("phong", "blinn")
VIEWERS = ("local", "infinite")
LIGHT_TYPES = ("point", "directional", "spot")
ENVIRONMENTS = ("procedural", "scene")   # what a refracted ray sees
ENVIRONMENT_MAP_SIZE = 128   # environment = "scene": texels along a side of each cube face


@dataclass(frozen=True)
class RenderSettings:
    width: int = 512
    height: int = 512
    shading: str = "phong"
    specular: str = "phong"
    viewer: str = "local"
    background: Vec3 = (0.0, 0.0, 0.0)
    environment: str = "procedural"   # what refraction sees: procedural | scene (a cube map)
    stages: tuple[str, ...] | None = None  # None: every stage the scene calls for
    display: str = "linear"   # how PNGs, slides, figures and the window show it (display.py)
    exposure: float = 0.0     # stops, before the display's encoding


@dataclass(frozen=True)
class Camera:
    """gluLookAt(eye, target, up) and gluPerspective(fov_y, width/height, near, far)."""
    eye: Vec3 = (0.0, 1.0, 5.0)
    target: Vec3 = (0.0, 0.0, 0.0)
    up: Vec3 = (0.0, 1.0, 0.0)
    fov_y: float = 45.0
    near: float = 0.1
    far: float = 100.0


@dataclass(frozen=True)
class Light:
    type: str                              # point | directional | spot
    intensity: Vec3 = (1.0, 1.0, 1.0)      # I_l
    position: Vec3 | None = None           # point and spot
    direction: Vec3 | None = None          # directional: the way light travels; spot: V_light
    attenuation: Vec3 = (1.0, 0.0, 0.0)    # a0, a1, a2 (point and spot)
    cutoff: float = 45.0                   # θ_l in degrees (spot)
    exponent: float = 0.0                  # a_l (spot)


@dataclass(frozen=True)
class Material:
    name: str
    ka: Vec3 = (0.1, 0.1, 0.1)
    kd: Vec3 = (0.7, 0.7, 0.7)
    ks: Vec3 = (0.0, 0.0, 0.0)
    ns: float = 32.0
    kt: Vec3 = (0.0, 0.0, 0.0)
    eta: float = 1.5


@dataclass(frozen=True)
class SceneObject:
    mesh: str                  # as written in the file: a bundled model name or a path
    mesh_path: Path            # resolved: the bundled file, or relative to the scene file
    material: str              # a key of Scene.materials
    translate: Vec3 = (0.0, 0.0, 0.0)
    rotate: Vec3 = (0.0, 0.0, 0.0)   # degrees about x, then y, then z: M = T · Rz · Ry · Rx · S
    scale: Vec3 = (1.0, 1.0, 1.0)
    smooth: bool = True        # false: faceted, each face its own normal
    fit: bool = False          # true: centred, its largest side scaled to 2 (as the bundled ones)


class Materials(dict):
    """A scene's materials by name, read-only: the renderer and the oracle look each object's
    material up there, so a change would have to be checked again (dataclasses.replace a
    Scene with other materials instead). A dict, so that a Scene pickles, deep-copies and
    goes through dataclasses.asdict as any dataclass of dicts does."""

    def _read_only(self, *args, **kwargs):
        raise TypeError("a scene's materials are read-only: make a new Scene with "
                        "dataclasses.replace(scene, materials={...})")

    __setitem__ = __delitem__ = __ior__ = _read_only
    clear = pop = popitem = setdefault = update = _read_only

    def __reduce__(self):   # pickle would fill a new one item by item, through __setitem__
        return (Materials, (dict(self),))


# the built-in scene's file (the package is installed as files, never zipped)
DEFAULT_SCENE_FILE = Path(str(importlib.resources.files("lighting_demo.scenes") / "default.toml"))
PREVIEW = 256   # pixels along the longer side of a scene shown in a notebook


def preview_size(width: int, height: int) -> tuple[int, int]:
    """width x height scaled down to PREVIEW pixels along the longer side (never up)."""
    scale = min(1.0, PREVIEW / max(width, height))
    return max(1, round(width * scale)), max(1, round(height * scale))


@dataclass(frozen=True, repr=False)
class Scene:
    ambient: Vec3 = (0.0, 0.0, 0.0)          # I_a
    render: RenderSettings = field(default_factory=RenderSettings)
    camera: Camera = field(default_factory=Camera)
    lights: tuple[Light, ...] = ()
    materials: Mapping[str, Material] = field(default_factory=dict)   # read-only once made
    objects: tuple[SceneObject, ...] = ()
    source: str = "<scene>"                  # the file it came from, for messages

    def __post_init__(self):
        """Every object's material in `materials`, checked wherever a scene is made (a file,
        dataclasses.replace, the Python API), which is then read-only: the renderer and the
        oracle look each object's material up there."""
        for i, obj in enumerate(self.objects):
            if obj.material not in self.materials:
                raise ValueError(f"object[{i}].material: no material '{clipped(obj.material)}' "
                                 f"in this scene (it has: "
                                 f"{clipped(', '.join(self.materials)) or 'none'})")
        object.__setattr__(self, "materials", Materials(self.materials))

    @property
    def builtin(self) -> bool:
        """The built-in scene, which a command reads when given no scene file."""
        return Path(self.source) == DEFAULT_SCENE_FILE

    @property
    def name(self) -> str:
        """What a report or a page calls it: "default scene" for the built-in one (its file
        is deep in the installed package), otherwise its file. Errors name the file."""
        return "default scene" if self.builtin else self.source

    def __repr__(self) -> str:   # a line: the dataclass's would print every field
        count = lambda n, what: f"{n} {what}" + ("" if n == 1 else "s")
        return (f"Scene({self.name!r}: {count(len(self.objects), 'object')}, "
                f"{count(len(self.lights), 'light')}, {self.render.width}x{self.render.height} "
                f"{self.render.shading})")

    def _repr_png_(self) -> bytes:
        """In a notebook: the scene rendered as `render` draws it, PREVIEW pixels a side at
        most (its aspect kept)."""
        from .gl.renderer import Renderer
        from .display import Display
        from .images import png_bytes
        with Renderer(*preview_size(self.render.width, self.render.height)) as renderer:
            return png_bytes(renderer.render(self), Display.of(self.render))

    def save(self, path) -> Path:
        """Write this scene as a scene file that load_scene reads back to an equal scene
        (and so `render` to the same image); checked and written atomically, as the images
        are (a UserError for a folder that is not there, or one of the scene's own files)."""
        from .images import output_file, write_atomically
        path = output_file(path, "save", ".toml", self.files)
        return write_atomically(path, scene_text(self, path.parent).encode())

    @property
    def files(self) -> tuple[Path, ...]:
        """The files this scene is read from: its own (when it has one), its meshes' and the
        files those name (a glTF's buffers, an OBJ's .mtl and textures: MeshData.side_files)."""
        own = (Path(self.source),) if Path(self.source).is_file() else ()
        return own + tuple(file for obj in self.objects
                           for file in (obj.mesh_path, *object_mesh(obj).side_files))


# --------------------------------------------------------------------------------------------
# Loading and validation.
#
# Each key of the file is read by a small typed reader (_number, _integer, _triple, _choice,
# _string, _stages) listed declaratively per section in the _RENDER, _CAMERA, ... tables below.
# A reader takes (value, field) and returns the stored value or raises _Invalid(field, message);
# parse_scene turns that into one SceneError naming the file. Checks that relate two keys
# (far > near, a light's type and its keys, an object's material) follow the per-key reads.
# --------------------------------------------------------------------------------------------

Reader = Callable[[Any, str], Any]  # (value from the file, its field name) -> stored value


class _Invalid(Exception):
    """One bad field, before we know the file name; parse_scene turns it into a SceneError."""

    def __init__(self, field: str, message: str):
        super().__init__(field, message)
        self.field, self.message = field, message


@dataclass(frozen=True)
class _Range:
    """An interval of allowed numbers; str() gives the words an error message uses."""
    lo: float = -math.inf
    hi: float = math.inf
    lo_open: bool = False
    hi_open: bool = False

    def __contains__(self, x: float) -> bool:
        above = x > self.lo if self.lo_open else x >= self.lo
        below = x < self.hi if self.hi_open else x <= self.hi
        return above and below

    def __str__(self) -> str:
        if self.hi == math.inf:
            return f"{'>' if self.lo_open else '>='} {self.lo:g}"
        return (f"in {'(' if self.lo_open else '['}{self.lo:g}, "
                f"{self.hi:g}{')' if self.hi_open else ']'}")


MIN_FOV_Y = 0.01   # degrees; see _CAMERA
ANY = _Range()                          # any finite number (only for _triple's default)
NON_NEGATIVE = _Range(0.0)              # >= 0
POSITIVE = _Range(0.0, lo_open=True)    # > 0
UNIT = _Range(0.0, 1.0)                 # in [0, 1]
UNIT_ROUNDING = 1e-15   # |v| - 1 of a normalised float64 v is at most an ulp of 1 (2.2e-16)


def did_you_mean(word: str, options) -> str:
    """'; did you mean 'x'?' for the nearest option, or '' if none is close."""
    close = difflib.get_close_matches(clipped(word), list(options), n=1)
    return f"; did you mean '{clipped(close[0])}'?" if close else ""


def _join(parent: str, key: str) -> str:
    """The dotted path of key inside parent, quoting keys that are not TOML bare keys."""
    bare = re.fullmatch(r"[A-Za-z0-9_-]+", key)
    key = clipped(key)
    if not bare:
        key = json.dumps(key, ensure_ascii=False)
    return f"{parent}.{key}" if parent else key


def _finite(value: Any, field: str, expected: str, whole: Any) -> float:
    """A finite float from an int or float (never a bool); `whole` is what 'got' quotes."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise _Invalid(field, f"must be {expected}, got {shown(whole)}")
    try:
        x = float(value)
    except OverflowError:  # a TOML integer too large for a float
        x = math.inf
    if not math.isfinite(x):
        raise _Invalid(field, f"must be finite, got {shown(whole)}")
    if abs(x) > FLOAT32_MAX:   # the GPU holds it as a float32
        raise _Invalid(field, f"must be finite in float32 (at most {FLOAT32_MAX:.3g} in size), "
                              f"got {shown(whole)}")
    return x


# --- the readers ----------------------------------------------------------------------------

def _number(allowed: _Range, why: str = "") -> Reader:
    """A finite number (int or float, not bool) in `allowed`, stored as a float; `why`, the
    words after the range in the error message, says why it ends there."""
    def read(value, field):
        x = _finite(value, field, f"a number {allowed}", value)
        if x not in allowed:
            raise _Invalid(field, f"must be {allowed}{why}, got {shown(value)}")
        return x
    return read


def _integer(allowed: _Range) -> Reader:
    """An integer (not a float such as 512.0, not a bool) in `allowed`."""
    def read(value, field):
        if isinstance(value, bool) or not isinstance(value, int) or value not in allowed:
            raise _Invalid(field, f"must be an integer {allowed}, got {shown(value)}")
        return value
    return read


def _boolean(value, field) -> bool:
    if not isinstance(value, bool):
        raise _Invalid(field, f"must be true or false, got {shown(value)}")
    return value


def _triple(shape: str = "[x, y, z]", allowed: _Range = ANY, *, scalar: bool = False,
            nonzero: bool = False, normalise: bool = False) -> Reader:
    """Three finite numbers, each in `allowed`, stored as a tuple of 3 floats.

    scalar: a single number also does and means that value three times.
    nonzero: the zero vector is refused; normalise: it is stored as a unit vector.
    """
    expected = f"a number or {shape}" if scalar else f"{shape} (3 numbers)"

    def read(value, field):
        if isinstance(value, list) and len(value) == 3:
            items = value
        elif scalar and not isinstance(value, list):
            items = [value] * 3
        else:
            raise _Invalid(field, f"must be {expected}, got {shown(value)}")
        v = tuple(_finite(x, field, expected, value) for x in items)
        if any(x not in allowed for x in v):
            raise _Invalid(field, f"each value must be {allowed}, got {shown(value)}")
        length = math.hypot(*v)
        if nonzero and length == 0.0:
            raise _Invalid(field, f"must not be the zero vector, got {shown(value)}")
        # a vector unit to within rounding (as one this normalised is) is kept as it is, so
        # that a saved scene reads back equal
        return tuple(x / length for x in v) if normalise and abs(length - 1) > UNIT_ROUNDING \
            else v
    return read


def _rgb(allowed: _Range) -> Reader:
    """A colour-like quantity: a number (grey) or [r, g, b], each channel in `allowed`."""
    return _triple("[r, g, b]", allowed, scalar=True)


def _choice(options: tuple[str, ...]) -> Reader:
    """One of `options`, suggesting the nearest on a typo."""
    def read(value, field):
        if value not in options or not isinstance(value, str):
            hint = did_you_mean(value, options) if isinstance(value, str) else ""
            raise _Invalid(field, f"must be one of {', '.join(options)}; "
                                  f"got {shown(value)}{hint}")
        return value
    return read


def _string(what: str) -> Reader:
    """A non-empty string; `what` says what it names, for the message."""
    def read(value, field):
        if not isinstance(value, str) or not value:
            raise _Invalid(field, f"must be {what} (a non-empty string), got {shown(value)}")
        return value
    return read


def _stages(value, field) -> tuple[str, ...]:
    """A list of stage names without repeats, stored in the lecture's order (STAGES)."""
    if not isinstance(value, list):
        raise _Invalid(field, f"must be a list of stage names from {', '.join(STAGES)}, "
                              f"got {shown(value)}")
    name = _choice(STAGES)
    seen = [name(v, field) for v in value]
    for s in seen:
        if seen.count(s) > 1:
            raise _Invalid(field, f"lists '{s}' twice; each of {', '.join(STAGES)} at most once")
    return tuple(s for s in STAGES if s in seen)


# --- tables ---------------------------------------------------------------------------------

def _as_table(value, field: str) -> dict:
    if not isinstance(value, dict):
        raise _Invalid(field or "<top level>",
                       f"must be a table{f' ([{field}])' if field else ''}, got {shown(value)}")
    return value


def _check_keys(table: dict, field: str, spec: dict[str, Reader]) -> None:
    for key in table:
        if key not in spec:
            hint = did_you_mean(key, spec) or f"; valid keys: {', '.join(spec)}"
            raise _Invalid(_join(field, key), f"unknown key '{clipped(key)}'{hint}")


def _table(value, field: str, spec: dict[str, Reader], required=()) -> dict[str, Any]:
    """Check a table's keys against `spec` and read each key present: {key: stored value}."""
    table = _as_table(value, field)
    _check_keys(table, field, spec)
    for key in required:
        if key not in table:
            raise _Invalid(_join(field, key), "is required but missing")
    return {key: spec[key](v, _join(field, key)) for key, v in table.items()}


def _section(spec: dict[str, Reader], make: Callable = dict, required=()) -> Reader:
    """A reader for a whole table: make(**its keys), e.g. a dataclass with those fields."""
    return lambda value, field: make(**_table(value, field, spec, required))


def _array_of(item: Reader, most: int | None = None, why: str = "") -> Reader:
    """An array of tables, [[name]] in the file: a tuple of item(table, 'name[i]'), at most
    `most` of them."""
    def read(value, field):
        if not isinstance(value, list):
            raise _Invalid(field, f"must be an array of tables: write [[{field}]] for each one, "
                                  f"not [{field}]")
        if most is not None and len(value) > most:
            raise _Invalid(field, f"at most {most} are allowed ({why}), got {len(value)}")
        return tuple(item(v, f"{field}[{i}]") for i, v in enumerate(value))
    return read


# The shaders hold every light in uniform arrays; OpenGL 3.3 guarantees 1024 fragment uniform
# components (256 vec4), and a spotlight takes 6 vec4: 32 lights of any kind always fit.
MAX_LIGHTS = 32
MAX_OBJECTS = 256   # an untrusted file cannot ask for unbounded work
MAX_FAR_OVER_NEAR = 1e6   # 2^24 depth steps: beyond this, what is 1 unit away becomes depth 1.0
MIN_DISTANCE = 1e-18   # eye to target, and near: below it, float32 squares of distances underflow
MAX_DISTANCE = 1e18   # from the eye (its messages say 10¹⁸): a float32 sum of three squares
                      # of 2·10¹⁸ (a light to a point, both this far) stays finite
READBACK_LIMIT = 2**30   # bytes of float32 RGBA a render may hold: 8192² with no MSAA


# --- the sections ---------------------------------------------------------------------------

_RENDER = {
    "width": _integer(_Range(1, 16384)),
    "height": _integer(_Range(1, 16384)),
    "shading": _choice(SHADINGS),
    "specular": _choice(SPECULAR_MODELS),
    "viewer": _choice(VIEWERS),
    "background": _rgb(NON_NEGATIVE),
    "environment": _choice(ENVIRONMENTS),
    "stages": _stages,
    "display": _choice(ENCODINGS),
    "exposure": _number(_Range(-MAX_EXPOSURE, MAX_EXPOSURE), " stops"),
}

_CAMERA = {
    "eye": _triple(),
    "target": _triple(),
    "up": _triple(nonzero=True, normalise=True),   # a unit vector: no underflow in look-at
    # measured: at 10⁻⁷° (a pixel of 10⁻¹¹ rad) llvmpipe's coverage is wrong far from any edge;
    # down to 10⁻⁶° check passes, silhouettes in view too; a real lens's narrowest is about 1°
    "fov_y": _number(_Range(MIN_FOV_Y, 180.0, hi_open=True),
                     f" degrees (below {MIN_FOV_Y}°, float32's rounding of the positions, "
                     f"magnified, makes the GPU draw wrong pixels)"),
    "near": _number(POSITIVE),
    "far": _number(POSITIVE),
}

_LIGHT = {
    "type": _choice(LIGHT_TYPES),
    "intensity": _rgb(NON_NEGATIVE),
    "position": _triple(),
    "direction": _triple(nonzero=True, normalise=True),
    "attenuation": _triple("[a0, a1, a2]", NON_NEGATIVE),
    "cutoff": _number(_Range(0.0, 90.0, lo_open=True)),
    "exponent": _number(NON_NEGATIVE),
}

_NO_CONE = "only a spot light has a cone"
_DISTANT = "it is infinitely distant: f_radatten = 1"
# type: (keys it needs, {key it cannot have: why})
_LIGHT_RULES = {
    "point": (("position",), {"direction": "it shines every way; use type = \"spot\" for a cone",
                              "cutoff": _NO_CONE, "exponent": _NO_CONE}),
    "directional": (("direction",), {"position": _DISTANT, "attenuation": _DISTANT,
                                     "cutoff": _NO_CONE, "exponent": _NO_CONE}),
    "spot": (("position", "direction"), {}),
}



def light_keys(kind: str) -> tuple[str, ...]:
    """The keys a light of this type has in a file (its type among them)."""
    return tuple(key for key in _LIGHT if key not in _LIGHT_RULES[kind][1])


_MATERIAL = {
    "ka": _rgb(UNIT),
    "kd": _rgb(UNIT),
    "ks": _rgb(UNIT),
    "ns": _number(NON_NEGATIVE),
    "kt": _rgb(UNIT),
    "eta": _number(POSITIVE),
}

_OBJECT = {
    "mesh": _string("a bundled model name or a mesh file relative to the scene file"),
    "material": _string("the name of a [material.NAME] table"),
    "translate": _triple(),
    "rotate": _triple("[rx, ry, rz]"),
    "scale": _triple("[sx, sy, sz]", POSITIVE, scalar=True),
    "smooth": _boolean,
    "fit": _boolean,
}


def readback_problem(width: int, height: int, msaa: int = 0) -> str | None:
    """Why a float32 RGBA image of width x height (with msaa samples) is larger than a
    readback may be (READBACK_LIMIT), or None: for the scene's size and the renderer's."""
    samples = max(msaa, 1)
    needed = width * height * 16 * samples
    if needed <= READBACK_LIMIT:
        return None
    side = int((READBACK_LIMIT / 16 / samples) ** 0.5)
    with_msaa = f" with --msaa {msaa}" if msaa else ""
    # in MiB, where GiB to one decimal would read as the limit itself (8193² needs 1.0002 GiB)
    amounts = (f"{needed / 2**30:.1f} GiB", f"{READBACK_LIMIT / 2**30:.0f} GiB") \
        if needed >= 1.05 * READBACK_LIMIT else \
        (f"{needed / 2**20:.1f} MiB", f"{READBACK_LIMIT / 2**20:.0f} MiB")
    return (f"{width}x{height}{with_msaa}: its float32 RGBA image needs {amounts[0]}; at most "
            f"{amounts[1]} (e.g. {side}x{side}{with_msaa})")


def _render(value, field) -> RenderSettings:
    settings = _section(_RENDER, RenderSettings)(value, field)
    problem = readback_problem(settings.width, settings.height)
    if problem:
        raise _Invalid(f"{field}.width", problem)
    return settings


def _camera(value, field) -> Camera:
    table = _as_table(value, field)
    cam = _section(_CAMERA, Camera)(table, field)
    if cam.near < MIN_DISTANCE:   # what is seen lies past near: its distance squared stays normal
        raise _Invalid(f"{field}.near", f"must be at least 10⁻¹⁸ (float32 squares of nearer "
                       f"eye-space distances underflow), got {cam.near:g}")
    if not cam.far > cam.near:
        raise _Invalid(f"{field}.far" if "far" in table else f"{field}.near",
                       f"far must be > near, got near = {cam.near:g}, far = {cam.far:g}")
    if cam.far > MAX_FAR_OVER_NEAR * cam.near:
        raise _Invalid(f"{field}.near" if "near" in table else f"{field}.far",
                       f"far / near must be at most {MAX_FAR_OVER_NEAR:g} (the 24-bit depth "
                       f"buffer cannot tell depths apart beyond that), got near = "
                       f"{cam.near:g}, far = {cam.far:g}")
    view = tuple(t - e for t, e in zip(cam.target, cam.eye))
    # apart by more than rounding at their distance from the origin (then look-at is exact),
    # relative, so that a small scene may be seen, down to where float32 squares underflow
    if math.hypot(*view) <= max(1e-9 * max(math.hypot(*cam.eye), math.hypot(*cam.target)),
                                MIN_DISTANCE):
        raise _Invalid(f"{field}.target" if "target" in table else f"{field}.eye",
                       f"eye and target must differ by more than 10⁻⁹ of their distance from "
                       f"the origin and by more than 10⁻¹⁸, got eye = {shown(list(cam.eye))}, "
                       f"target = {shown(list(cam.target))}")
    u, d = (tuple(x / math.hypot(*v) for x in v) for v in (cam.up, view))
    cross = (u[1] * d[2] - u[2] * d[1], u[2] * d[0] - u[0] * d[2], u[0] * d[1] - u[1] * d[0])
    if math.hypot(*cross) < 1e-6:
        raise _Invalid(f"{field}.up", f"must not be parallel to the view direction "
                                      f"target - eye = {shown(list(view))}")
    return cam


def _light(value, field) -> Light:
    table = _as_table(value, field)
    _check_keys(table, field, _LIGHT)
    if "type" not in table:
        raise _Invalid(f"{field}.type", f"is required: one of {', '.join(LIGHT_TYPES)}")
    kind = _LIGHT["type"](table["type"], f"{field}.type")
    needs, forbids = _LIGHT_RULES[kind]
    for key in table:
        if key in forbids:
            raise _Invalid(f"{field}.{key}", f"a {kind} light cannot have '{key}' "
                                             f"({forbids[key]})")
    for key in needs:
        if key not in table:
            raise _Invalid(f"{field}.{key}", f"is required for a {kind} light")
    light = Light(**_table(table, field, _LIGHT))
    if not any(light.attenuation):
        raise _Invalid(f"{field}.attenuation",
                       "must not be all zero: a0 = a1 = a2 = 0 would make f_radatten = 1/0")
    return light


def _materials(value, field) -> dict[str, Material]:
    """[material.NAME] tables: {NAME: Material(name=NAME, ...)}."""
    if isinstance(value, list):
        raise _Invalid(field, "must be named tables: write [material.NAME], not [[material]]")
    if not isinstance(value, dict):
        raise _Invalid(field, f"must be named tables: write [material.NAME] with its keys "
                              f"below it; got {shown(value)}")
    table = value
    materials = {}
    for name, body in table.items():
        where = _join(field, name)
        if not isinstance(body, dict):
            raise _Invalid(where, f"must be a table: write [{where}] with its keys "
                                  f"({', '.join(_MATERIAL)}) below it; got {shown(body)}")
        materials[name] = Material(name=name, **_table(body, where, _MATERIAL))
    return materials


_TOP = {
    "ambient": _rgb(NON_NEGATIVE),
    "render": _render,
    "camera": _camera,
    "light": _array_of(_light, MAX_LIGHTS, "the shaders hold the lights in uniforms"),
    "material": _materials,
    "object": _array_of(_section(_OBJECT, required=("mesh", "material")), MAX_OBJECTS,
                        "a bound on the work one file can ask for"),
    # a figure's panels (lighting-demo figures reads them; a render ignores them)
    "figure": _as_table,
}


# --- meshes ---------------------------------------------------------------------------------

def resolve_mesh(name: str, base_dir: Path, source, field: str, root=None) -> Path:
    """A bundled model's file if `name` is one, else `name` relative to base_dir (the scene
    file's directory), which must be an existing file, inside `root` when one is given (an
    untrusted scene file then reads no mesh outside it, links followed)."""
    bundled = bundled_models()
    if name in bundled:
        return bundled[name]
    candidate = Path(base_dir) / name
    quoted, looked = f"'{clipped(name)}'", clipped(str(candidate))   # for the messages
    try:
        if root is not None and not candidate.resolve().is_relative_to(Path(root).resolve()):
            raise SceneError(source, field, f"{quoted} is outside the allowed folder {root}")
        if candidate.is_file():
            return candidate.resolve()
        if candidate.exists():   # a folder, a FIFO, a device: nothing a mesh can be read from
            what = "a folder" if candidate.is_dir() else "a pipe, socket or device"
            raise SceneError(source, field, f"{quoted} is {what}, not a mesh file "
                                            f"(looked for {looked})")
    except (OSError, RuntimeError, ValueError) as exc:   # too long, a link loop, a NUL byte
        reason = getattr(exc, "strerror", None) or exc
        raise SceneError(source, field,
                         f"{clipped(repr(name))} is not a usable file name ({reason})") from None
    names = ", ".join(sorted(bundled)) or "(none installed)"
    raise SceneError(source, field,
                     f"{quoted} is neither a bundled model ({names}) nor a file "
                     f"(looked for {looked}){did_you_mean(name, bundled)}")


def _with_its_mesh(obj: SceneObject, source: str, where: str) -> SceneObject:
    """The object, once its mesh has loaded (cached for the render): a bad mesh file is the
    scene's error, found before any work, naming the scene file, the field and the mesh."""
    try:
        object_mesh(obj)
    except SceneError as e:
        raise SceneError(source, f"{where}.mesh", f"'{clipped(obj.mesh)}': {e.message}") from None
    return obj


# --- the public functions -------------------------------------------------------------------

RENDER_CHOICES = ("stages", "shading", "specular", "viewer")


def read_render_choices(table: dict, source: str, field: str) -> dict[str, Any]:
    """The stage and shading choices present in `table` (a figure's or one of its panels'),
    read as [render] reads them: {key: stored value}, or a SceneError naming the field."""
    try:
        return {key: _RENDER[key](table[key], _join(field, key))
                for key in RENDER_CHOICES if key in table}
    except _Invalid as e:
        raise SceneError(source, e.field, e.message) from None


def parse_scene(data: dict, source: str, base_dir: Path, root=None) -> Scene:
    """Validate a scene as tomllib read it; mesh paths are resolved relative to base_dir.
    `source` names the file in error messages (SceneError: "source: field: message")."""
    source = str(source)
    try:
        top = _table(data, "", _TOP)
    except _Invalid as e:
        raise SceneError(source, e.field, e.message) from None
    materials = top.get("material", {})
    objects = []
    for i, obj in enumerate(top.get("object", ())):
        where = f"object[{i}]"
        if obj["material"] not in materials:
            defined = (f"defined: {clipped(', '.join(materials))}" if materials
                       else "this file defines no [material.NAME]")
            raise SceneError(source, f"{where}.material",
                             f"no material '{clipped(obj['material'])}' ({defined})"
                             f"{did_you_mean(obj['material'], materials)}")
        path = resolve_mesh(obj["mesh"], base_dir, source, f"{where}.mesh", root)
        objects.append(_with_its_mesh(SceneObject(mesh_path=path, **obj), source, where))
    sections = {"ambient": "ambient", "render": "render", "camera": "camera", "light": "lights"}
    scene = Scene(**{attr: top[key] for key, attr in sections.items() if key in top},
                  materials=materials, objects=tuple(objects), source=source)
    _check_reach(scene)
    _check_brightest(scene)
    return scene


# The brightest value a render may hold. Every value the GPU computes from the scene's
# intensities is at most B, the larger of the lit sum I_a + Σ_l 2·10⁶ I_l (every k ≤ 1, every
# cosine and power ≤ 1, f_radatten ≤ 10⁶, its guard; directional lights are not attenuated,
# but the bound need not be tight), the background (the clear colour, and so a cube map's
# texels) and the procedural environment's 1; the blend (1 − k_t) I_refl + k_t I_trans of two
# such values is at most the larger up to rounding, 2B loosely. Three operations go past it:
#   the rasteriser interpolates every attribute a (Gouraud's colour among them) as a plane of
#   a·q, q = 1/w, and w ≥ near (what is drawn lies past the near plane): a·q ≤ 2B / near;
#   llvmpipe sets that plane up at the framebuffer's origin, where its terms reach a·q times
#   oracle/raster.py's _origin_lever: 5.7·10⁴ at most in the default scene at 512², 1.5·10⁴
#   at a sphere's silhouette at 128²; ORIGIN_LEVER allows 2²⁴ times the first;
#   the MSAA resolve sums up to MAX_SAMPLES samples of at most 2B before dividing.
# So every value stays finite in float32 where B ≤ FLOAT32_MAX / max(2 (1 + ORIGIN_LEVER) /
# min(near, 1), 2 MAX_SAMPLES): 1.5·10²⁶ × min(near, 1), at least 1.5·10⁸ (near = 10⁻¹⁸).
ORIGIN_LEVER = 2.0**40
MAX_SAMPLES = 128   # the most --msaa samples a renderer takes


def brightest_allowed(near: float) -> float:
    """The largest intensity B (lit sum or background) a scene with camera.near = near may
    reach: the derivation is above."""
    return FLOAT32_MAX / max(2 * (1 + ORIGIN_LEVER) / min(near, 1.0), 2 * MAX_SAMPLES)


def _check_brightest(scene: Scene) -> None:
    """The lit sum and the background within brightest_allowed(near), so that the render's
    every value is finite in float32, whatever the shading, MSAA and environment."""
    near = scene.camera.near
    limit = brightest_allowed(near)
    allowed = (f"at most {limit:.3g} = {brightest_allowed(1.0):.3g} × min(camera.near = "
               f"{near:g}, 1) (the GPU interpolates I/w in float32 with w ≥ near, its planes "
               f"reaching up to 2⁴⁰ times further)")
    background = max(scene.render.background)
    if background > limit:
        raise SceneError(scene.source, "render.background",
                         f"each value must be {allowed}, got {background:.3g}")
    lights = 2e6 * sum(max(light.intensity) for light in scene.lights)
    brightest = max(scene.ambient) + lights
    if brightest > limit:
        raise SceneError(scene.source, "light" if lights > max(scene.ambient) else "ambient",
                         f"the intensities are too large: the lit sum could reach "
                         f"{brightest:.3g} (I_a + Σ 2·10⁶ I_l, with f_radatten ≤ 10⁶); it must "
                         f"be {allowed}")


def _check_reach(scene: Scene) -> None:
    """Every light and object within MAX_DISTANCE of the eye: the shaders square eye-space
    distances in float32, and past about 1.8·10¹⁹ the squares are inf (a point light that far
    would light nothing, and every Gouraud vertex that far would be inf). And every object
    within MAX_FAR_OVER_NEAR · near, past which no far plane reaches: the GPU clips triangles
    at the near plane in float32, placing the new corners to about 10⁻⁷ of the triangle's
    size, and a floor 10⁷ times near across lost pieces of itself (holes, without an error)."""
    eye, near = scene.camera.eye, scene.camera.near
    why = (f"must lie within 10¹⁸ of the eye, camera.eye = {shown(list(eye))} (the shaders "
           f"square eye-space distances in float32), got")
    for i, light in enumerate(scene.lights):
        if light.position is not None and math.dist(light.position, eye) > MAX_DISTANCE:
            raise SceneError(scene.source, f"light[{i}].position",
                             f"{why} {math.dist(light.position, eye):.3g}")
    for i, obj in enumerate(scene.objects):
        # at most the distance to its origin plus its largest scale times its farthest corner
        corner = max(math.hypot(*c) for c in object_mesh(obj).box_corners)
        reach = math.dist(obj.translate, eye) + max(abs(k) for k in obj.scale) * corner
        if reach > MAX_DISTANCE:
            raise SceneError(scene.source, f"object[{i}]", f"{why} points {reach:.3g} away")
        if reach > MAX_FAR_OVER_NEAR * near:
            raise SceneError(scene.source, f"object[{i}]", f"must lie within 10⁶ × camera.near "
                             f"= {MAX_FAR_OVER_NEAR * near:.3g} of the eye, got points "
                             f"{reach:.3g} away (the GPU clips triangles at the near plane in "
                             f"float32, and would misplace these: holes); make it smaller, or "
                             f"camera.near larger")


_TOML_POSITION = re.compile(r"^(?P<what>.*) \(at line (?P<line>\d+), column (?P<col>\d+)\)$")


def load_scene(path, root=None) -> Scene:
    """Read and validate a scene file; every mistake is one SceneError naming file and field.
    With `root`, mesh files must lie inside that folder (LIGHTING_DEMO_ROOT for the command
    line)."""
    path = Path(path)
    return parse_scene(read_toml(path), str(path), path.parent,
                       root if root is not None else environment_root())


def environment_root() -> str | None:
    """LIGHTING_DEMO_ROOT, the folder mesh files must lie in, or None where it is not set."""
    root = os.environ.get("LIGHTING_DEMO_ROOT")
    if root and not Path(root).is_dir():
        raise UserError(f"LIGHTING_DEMO_ROOT={root}: must be an existing folder (the one "
                        "mesh files must lie in)")
    return root or None


def read_toml(path: Path) -> dict:
    """A scene file's TOML as a dict; an unreadable file or invalid TOML is a SceneError."""
    try:
        if path.exists() and not path.is_dir() and not path.is_file():
            # a pipe or a device would block or never end
            raise SceneError(path, "<file>", "is not a regular file (a pipe or a device)")
        raw = path.read_bytes()
    except FileNotFoundError:
        raise SceneError(path, "<file>", "no such file") from None
    except IsADirectoryError:
        raise SceneError(path, "<file>", "is a directory, not a scene file") from None
    except OSError as e:
        raise SceneError(path, "<file>", f"cannot be read: {e.strerror or e}") from None
    except ValueError as e:   # a NUL byte in the name
        raise SceneError(repr(str(path)), "<file>", f"not a usable file name ({e})") from None
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise SceneError(path, "<file>", f"is not UTF-8 text (byte {e.start})") from None
    try:
        data = tomllib.loads(text)
    except RecursionError:
        raise SceneError(path, "<toml>", "invalid TOML: arrays or tables nested too deeply") \
            from None
    except tomllib.TOMLDecodeError as e:
        m = _TOML_POSITION.match(str(e))
        where = f" at line {m['line']}, column {m['col']}" if m else ""
        what = m["what"] if m else str(e)
        raise SceneError(path, "<toml>", f"invalid TOML{where}: {what}") from None
    except ValueError as e:   # after TOMLDecodeError (one too): an integer of > 4300 digits
        raise SceneError(path, "<toml>", f"invalid TOML: {e}") from None
    return data


def scene_table(scene: Scene, folder: Path) -> dict[str, Any]:
    """The scene as the file's tables, every key written (none left to a default) but those a
    light of its type cannot have (_LIGHT_RULES); meshes as bundled names or paths from
    `folder`, where the file goes."""
    render = {key: value for key, value in asdict(scene.render).items() if value is not None}
    lights = [{key: value for key, value in asdict(light).items()
               if key in light_keys(light.type)} for light in scene.lights]
    materials = {name: {key: value for key, value in asdict(m).items() if key != "name"}
                 for name, m in scene.materials.items()}
    bundled = bundled_models()
    objects = []
    for obj in scene.objects:
        table = {key: value for key, value in asdict(obj).items() if key != "mesh_path"}
        if bundled.get(obj.mesh) != obj.mesh_path:   # a file: found from where this one is
            table["mesh"] = os.path.relpath(obj.mesh_path, folder) \
                if obj.mesh_path.is_relative_to(folder) else str(obj.mesh_path)
        objects.append(table)
    return {"ambient": list(scene.ambient), "render": render, "camera": asdict(scene.camera),
            "light": lights, "material": materials, "object": objects}


def scene_text(scene: Scene, folder: Path) -> str:
    """The scene file's TOML, each vector on one line as in the bundled scenes (a writer such
    as tomli-w puts each number of an array on a line of its own)."""
    top = scene_table(scene, folder)
    lines = [f"ambient = {_toml(top['ambient'])}"]

    def table(header: str, keys: dict) -> None:
        lines.extend(["", header] + [f"{key} = {_toml(value)}" for key, value in keys.items()])

    table("[render]", top["render"])
    table("[camera]", top["camera"])
    for light in top["light"]:
        table("[[light]]", light)
    for name, material in top["material"].items():   # whole: _join clips a long name
        key = name if re.fullmatch(r"[A-Za-z0-9_-]+", name) else _toml(name)
        table(f"[material.{key}]", material)
    for obj in top["object"]:
        table("[[object]]", obj)
    return "\n".join(lines) + "\n"


def _toml(value) -> str:
    """A value of a scene as TOML: a float as its shortest repr, which reads back exactly."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):   # NumPy's too, whose repr would name its type
        return repr(float(value))
    if isinstance(value, str):   # a TOML basic string, which may not hold DEL as it is
        return json.dumps(value, ensure_ascii=False).replace("\x7f", "\\u007f")
    return "[" + ", ".join(_toml(item) for item in value) + "]"


def default_scene() -> Scene:
    """The built-in scene, lighting_demo/scenes/default.toml: every stage of the lecture."""
    return load_scene(DEFAULT_SCENE_FILE)
