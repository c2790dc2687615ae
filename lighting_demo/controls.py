"""What a key, a drag or a control does to a live view: one home for `view`'s window and the
notebook's Widget, which only translate their own events into these calls.

    1 … 7           toggle ambient, diffuse, specular, radial, angular, transparency, refraction
    F  G  P         flat, Gouraud, Phong shading
    B               Phong (V·R) ↔ Blinn (N·H) specular
    I               local ↔ infinite viewer (V = (0, 0, 1))
    Tab             select the next light;  arrows, PageUp/PageDown: move it in x, z and y
    +  −            n_s of every material × 1.5, ÷ 1.5
    D               the display: linear ↔ sRGB;  [  ]: exposure − ½, + ½ stop
    R               the camera back where it started
    drag            orbit the camera about its target, 0.5° per pixel, the way the hand
                    moves (right: the eye goes right; up: it rises), never below the lowest
                    object's bottom (the floor);  wheel: nearer, farther, never below it either

Keys are named as a browser's KeyboardEvent.key names them ("1", "f", "Tab", "ArrowLeft").
The scene is immutable: each change makes a new one (dataclasses.replace).
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from . import lecture
from .display import MAX_EXPOSURE, Display
from .features import Features
from .scene import SHADINGS, SPECULAR_MODELS, VIEWERS, Scene

LIGHT_STEP = 0.25   # world units an arrow key moves the selected light
MOVES = {"ArrowLeft": (-1, 0, 0), "ArrowRight": (1, 0, 0), "ArrowUp": (0, 0, -1),
         "ArrowDown": (0, 0, 1), "PageUp": (0, 1, 0), "PageDown": (0, -1, 0)}
NS_FACTOR = 1.5
NS_KEYS = {"+": NS_FACTOR, "=": NS_FACTOR, "-": 1 / NS_FACTOR}
DEGREES_PER_PIXEL = 0.5   # of a drag, about the target
EXPOSURE_STEP = 0.5       # stops, per [ or ]
ABOVE_FLOOR = 0.01        # the eye's least height over the floor, in its distances to the target
ZOOM_PER_STEP = 0.9       # the eye's distance to the target, per wheel step nearer
COLOURS = ("ka", "kd", "ks", "kt", "intensity")   # RGB triples: a control sets their strength


def sum_formula(features: Features) -> str:
    """The lecture's sum as the stages on make it, of their pieces (lecture.TABLE's in_sum)."""
    piece = {name: row.in_sum for name, row in lecture.TABLE.items()}
    bracket = [piece["diffuse"]] if features.diffuse else []
    if features.specular:
        bracket.append(lecture.specular_term(lecture.SPECULAR_SHAPES[features.specular][0]))
    parts = [piece["ambient"]] if features.ambient else []
    if bracket:
        factors = [piece[s] for s in ("radial", "angular") if s in features.stages]
        parts.append("Σ_l " + " ".join(factors + [f"[{' + '.join(bracket)}]"]))
    text = "I = " + (" + ".join(parts) or "0")
    if features.transparency:
        text += ";  " + lecture.TABLE["transparency"].formula
    return text


def strength(rgb) -> float:
    """What one control shows of an RGB triple: its largest channel."""
    return max(rgb)


@dataclass
class Controls:
    """The edited scene and the choices a live view draws it with.

    `Controls.of(scene)` starts from the scene's own choices ([render]); a choice given
    overrides it. Every choice is one field here, so another (a display transform, say) is
    one more field, read by `features` or by whoever draws."""
    scene: Scene
    stages: set[str]
    shading: str
    specular: str
    viewer: str
    display: Display = Display()
    selected: int = 0   # the light that Tab selected and the arrows move
    start: Scene = field(default=None, repr=False)   # as given: the colours' hues come from it

    @classmethod
    def of(cls, scene: Scene, *, shading=None, specular=None, viewer=None,
           stages=None, encoding=None, exposure=None) -> "Controls":
        settings = scene.render
        called_for = Features.from_scene(scene).stages
        return cls(scene, set(stages if stages is not None else called_for),
                   shading or settings.shading, specular or settings.specular,
                   viewer or settings.viewer, Display.of(settings, encoding, exposure),
                   start=scene)

    def __post_init__(self):
        self.start = self.start or self.scene

    # -- what is drawn ----------------------------------------------------------------------

    @property
    def features(self) -> Features:
        return Features.from_scene(self.scene, tuple(self.stages), self.shading, self.specular,
                                   self.viewer)

    @property
    def formula(self) -> str:
        return sum_formula(self.features)

    @property
    def light_label(self) -> str:
        """Which light the arrow keys move, and where it is (a directional light has no place)."""
        lights = self.scene.lights
        if not lights:
            return "no light"
        light = lights[self.selected]
        where = "cannot move" if light.position is None else \
            "at (" + ", ".join(f"{c:.2f}" for c in light.position) + ")"
        return f"light {self.selected + 1}/{len(lights)}: {light.type} {where}"

    def scene_file(self, width: int, height: int) -> Scene:
        """The scene with these choices and this size as its [render]: what `render` of its
        saved file draws is what the live view shows."""
        stages = tuple(s for s in lecture.STAGES if s in self.stages)
        return replace(self.scene, render=replace(
            self.scene.render, width=width, height=height, shading=self.shading,
            specular=self.specular, viewer=self.viewer, stages=stages,
            display=self.display.encoding, exposure=self.display.exposure))

    # -- keys -------------------------------------------------------------------------------

    def key(self, name: str) -> bool:
        """Do what the key does (see the module's table); whether it did anything."""
        name = name.lower() if len(name) == 1 else name
        if len(name) == 1 and name in "1234567":
            self.toggle(lecture.STAGES[int(name) - 1])
        elif name in ("f", "g", "p"):
            self.shading = SHADINGS[("f", "g", "p").index(name)]
        elif name == "b":
            self.specular = "blinn" if self.specular == "phong" else "phong"
        elif name == "i":
            self.viewer = "infinite" if self.viewer == "local" else "local"
        elif name == "Tab" and self.scene.lights:
            self.selected = (self.selected + 1) % len(self.scene.lights)
        elif name in MOVES:
            self.move_light(LIGHT_STEP * np.array(MOVES[name], dtype=np.float64))
        elif name == "d":
            self.set_display(encoding="linear" if self.display.encoding == "srgb" else "srgb")
        elif name in ("[", "]"):
            self.set_display(exposure=self.display.exposure
                             + (EXPOSURE_STEP if name == "]" else -EXPOSURE_STEP))
        elif name == "r":
            self.scene = replace(self.scene, camera=self.start.camera)
        elif name in NS_KEYS:
            self.scene = replace(self.scene, materials={
                key: replace(m, ns=m.ns * NS_KEYS[name]) for key, m in self.scene.materials.items()})
        else:
            return False
        return True

    def set_display(self, encoding: str | None = None, exposure: float | None = None) -> None:
        """The display's encoding and exposure (None: as it is), the exposure held to the
        scene files' range."""
        exposure = self.display.exposure if exposure is None else exposure
        self.display = Display(encoding or self.display.encoding,
                               float(np.clip(exposure, -MAX_EXPOSURE, MAX_EXPOSURE)))

    def toggle(self, stage: str) -> None:
        self.set_stage(stage, stage not in self.stages)

    def set_stage(self, stage: str, on: bool) -> None:
        self.stages = self.stages | {stage} if on else self.stages - {stage}

    def move_light(self, step: np.ndarray) -> None:
        light = self.scene.lights[self.selected] if self.scene.lights else None
        if light is not None and light.position is not None:   # a directional light has none
            self.set_light(self.selected, "position", tuple(np.add(light.position, step)))

    # -- the mouse --------------------------------------------------------------------------

    def orbit(self, dx: float, dy: float) -> None:
        """Move the eye about the target the way the hand moves: dx pixels to the right, dy
        up. It stops at the floor: its height stays above the lowest object's bottom (by a
        hundredth of its distance), unless it started lower."""
        camera = self.scene.camera
        target, eye = np.asarray(camera.target), np.asarray(camera.eye)
        offset = eye - target
        radius = np.linalg.norm(offset)
        azimuth = np.arctan2(offset[0], offset[2]) + np.radians(DEGREES_PER_PIXEL * dx)
        elevation = np.arcsin(np.clip(offset[1] / radius, -1.0, 1.0))
        floor = np.arcsin(np.clip((self.floor - target[1]) / radius + ABOVE_FLOOR, -1.0, 1.0))
        elevation = np.clip(elevation + np.radians(DEGREES_PER_PIXEL * dy),
                            min(max(floor, -1.5), elevation), 1.5)   # ±1.5: not over a pole
        eye = target + radius * np.array([np.cos(elevation) * np.sin(azimuth), np.sin(elevation),
                                          np.cos(elevation) * np.cos(azimuth)])
        self.scene = replace(self.scene, camera=replace(camera, eye=tuple(eye)))

    @cached_property
    def floor(self) -> float:
        """The lowest height of any object (its world bounding box's bottom); the objects
        never move here."""
        from .gl.transforms import model_matrix
        from .models import object_mesh
        lowest = np.inf
        for obj in self.scene.objects:
            model = model_matrix(obj.translate, obj.rotate, obj.scale)
            lowest = min(lowest, (object_mesh(obj).box_corners @ model[:3, :3].T
                                  + model[:3, 3])[:, 1].min())
        return float(lowest) if np.isfinite(lowest) else -np.inf

    def zoom(self, steps: float) -> None:
        """Move the eye `steps` wheel steps nearer the target (negative: farther). Farther
        along a line that goes down, it stops where an orbit would, at the floor."""
        camera = self.scene.camera
        target = np.asarray(camera.target)
        offset = (np.asarray(camera.eye) - target) * ZOOM_PER_STEP ** steps
        lowest = self.floor + ABOVE_FLOOR * np.linalg.norm(offset)
        if target[1] + offset[1] < min(lowest, camera.eye[1]):
            return   # below the floor, and lower than it was
        self.scene = replace(self.scene, camera=replace(camera, eye=tuple(target + offset)))

    # -- the controls (a notebook's sliders) ------------------------------------------------

    def choose(self, choice: str, value: str) -> None:
        """shading, specular or viewer, to one of its options."""
        options = {"shading": SHADINGS, "specular": SPECULAR_MODELS, "viewer": VIEWERS}[choice]
        if value not in options:
            raise ValueError(f"{choice}: one of {', '.join(options)}, not {value!r}")
        setattr(self, choice, value)

    def set_material(self, name: str, quantity: str, value) -> None:
        """A material's k_a, k_d, k_s, k_t (as a strength: see `_colour`), n_s or eta."""
        material = self.scene.materials[name]
        if quantity in COLOURS:
            value = _colour(getattr(self.start.materials[name], quantity), value)
        self.scene = replace(self.scene, materials={
            **self.scene.materials, name: replace(material, **{quantity: value})})

    def set_light(self, index: int, quantity: str, value) -> None:
        """A light's intensity (a strength), position, attenuation, cutoff or exponent."""
        if quantity in COLOURS:
            value = _colour(self.start.lights[index].intensity, value)
        elif quantity in ("position", "attenuation"):
            value = tuple(float(v) for v in value)
        lights = list(self.scene.lights)
        lights[index] = replace(lights[index], **{quantity: value})
        self.scene = replace(self.scene, lights=tuple(lights))


def _colour(start, value: float) -> tuple[float, float, float]:
    """The starting colour's hue at this strength (grey where it started black), so that a
    control dragged to 0 and back gives the colour back."""
    top = strength(start)
    hue = np.asarray(start, dtype=np.float64) / top if top > 0 else np.ones(3)
    return tuple(float(c) for c in hue * float(value))
