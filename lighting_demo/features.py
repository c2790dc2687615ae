"""What a scene calls for: one hashable value that decides a program variant.

`Features.from_scene` keeps only the effects that change the image: a stage that is switched
off, or that the scene gives nothing to do (no spotlight, k_s = 0 everywhere, every
attenuation [1, 0, 0]), compiles no code. The same value gives the `#define`s and is the key
of the program cache, so no flag is listed in more than one place.
"""
from __future__ import annotations

from dataclasses import dataclass

from .errors import UserError
from .lecture import STAGES
from .scene import LIGHT_TYPES, SHADINGS, SPECULAR_MODELS, VIEWERS, Light, Scene

NO_ATTENUATION = (1.0, 0.0, 0.0)


@dataclass(frozen=True)
class Features:
    shading: str                # flat | gouraud | phong: which program
    ambient: bool
    diffuse: bool
    specular: str | None        # phong | blinn, or None: no specular code
    viewer: str | None          # local | infinite, or None: nothing uses V
    radial: bool
    num_point_lights: int       # with the angular stage off, spotlights are counted here
    num_directional_lights: int
    num_spot_lights: int
    transparency: bool = False  # some object has k_t > 0: layers behind it show through
    refraction: bool = False    # and its front-most surface bends the view ray (needs transparency)
    environment: str | None = None  # what the bent ray sees: procedural | scene (with refraction)
    uber: bool = False          # the benchmark's uber-shader: the switches and counts uniforms
    # the transparent objects convex and apart on the screen: each layer is one facing, kept
    # by the depth test against the opaque depth, with no discard (gl/transparency.py)
    layers_by_facing: bool = False

    @classmethod
    def from_scene(cls, scene: Scene, stages=None, shading=None, specular=None,
                   viewer=None) -> "Features":
        return decide(scene, stages, shading, specular, viewer)[0]

    def defines(self) -> dict[str, int | str]:
        """Every name the shaders test, always present: 0/1 or a count (a 0 is never dropped).
        In the uber-shader the runtime switches name uniforms instead (programs.preamble
        declares them) and the light arrays take UBER_MAX_LIGHTS each."""
        values = {name: rule(self) for name, rule in _DEFINES.items()}
        if self.uber:
            values |= {name: f"u_{name.lower()}" for name in RUNTIME_SWITCHES}
            values |= {f"MAX_{kind}_LIGHTS": UBER_MAX_LIGHTS
                       for kind in ("POINT", "DIRECTIONAL", "SPOT")}
        return values

    @property
    def stages(self) -> tuple[str, ...]:
        """The stages this variant computes, in lecture order."""
        on = {"ambient": self.ambient, "diffuse": self.diffuse,
              "specular": self.specular is not None, "radial": self.radial,
              "angular": self.angular, "transparency": self.transparency,
              "refraction": self.refraction}
        return tuple(stage for stage in STAGES if on[stage])

    @property
    def angular(self) -> bool:
        """The spot cone and f_angatten are compiled exactly when spotlights are."""
        return self.num_spot_lights > 0

    def light_groups(self, scene: Scene) -> dict[str, list[Light]]:
        """The scene's lights in the uniform arrays of this variant: point, directional, spot."""
        groups: dict[str, list[Light]] = {kind: [] for kind in LIGHT_TYPES}
        if self.num_point_lights + self.num_directional_lights + self.num_spot_lights:
            for light in _shining(scene):
                kind = "point" if light.type == "spot" and not self.angular else light.type
                groups[kind].append(light)
        return groups


_DEFINES = {
    "STAGE_AMBIENT": lambda f: int(f.ambient),
    "STAGE_DIFFUSE": lambda f: int(f.diffuse),
    "STAGE_SPECULAR": lambda f: int(f.specular is not None),
    "SPECULAR_BLINN": lambda f: int(f.specular == "blinn"),
    "VIEWER_INFINITE": lambda f: int(f.viewer == "infinite"),
    "STAGE_RADIAL": lambda f: int(f.radial),
    "NUM_POINT_LIGHTS": lambda f: f.num_point_lights,
    "NUM_DIRECTIONAL_LIGHTS": lambda f: f.num_directional_lights,
    "NUM_SPOT_LIGHTS": lambda f: f.num_spot_lights,
    "MAX_POINT_LIGHTS": lambda f: f.num_point_lights,       # the uniform arrays' sizes
    "MAX_DIRECTIONAL_LIGHTS": lambda f: f.num_directional_lights,
    "MAX_SPOT_LIGHTS": lambda f: f.num_spot_lights,
    # set only in the transparent objects' pass (gl/renderer.py), never in the opaque one
    "STAGE_TRANSPARENCY": lambda f: int(f.transparency),
    "LAYERS_BY_FACING": lambda f: int(f.layers_by_facing),
    "STAGE_REFRACTION": lambda f: int(f.refraction),
    "ENVIRONMENT_SCENE": lambda f: int(f.environment == "scene"),
}
DEFINE_NAMES = frozenset(_DEFINES)  # the program builder rejects any other name
# what the uber-shader decides at run time (the rest, transparency included, stays compiled in)
RUNTIME_SWITCHES = ("STAGE_AMBIENT", "STAGE_DIFFUSE", "STAGE_SPECULAR", "SPECULAR_BLINN",
                    "VIEWER_INFINITE", "STAGE_RADIAL", "NUM_POINT_LIGHTS",
                    "NUM_DIRECTIONAL_LIGHTS", "NUM_SPOT_LIGHTS")
UBER_MAX_LIGHTS = 16


def parse_stages(text: str) -> tuple[str, ...]:
    """`ambient,diffuse` → a tuple in lecture order; an unknown name is a UserError. An empty
    list, `''`, is no stage, as `render.stages = []` is: every surface black."""
    if not text.strip():
        return ()
    names = [name.strip() for name in text.split(",")]
    for k, name in enumerate(names):
        if name not in STAGES:
            raise UserError(f"--stages: unknown stage {name!r}; allowed: {', '.join(STAGES)}")
        if name in names[:k]:
            raise UserError(f"--stages: {name!r} is listed twice")
    return tuple(stage for stage in STAGES if stage in names)


def idle_stages(reasons: list[str], stages) -> list[str]:
    """Of decide()'s reasons, those of the stages named in `stages` that the scene gives
    nothing to do (not compiled): asked for by name, a stage is not left out silently."""
    if stages is None:
        return []
    return [line for line in reasons
            if line.split(":", 1)[0] in stages and ": not compiled (" in line]


def _shining(scene: Scene) -> list[Light]:
    return [light for light in scene.lights if max(light.intensity) > 0.0]


def _choice(value, allowed, what):
    if value not in allowed:
        raise UserError(f"{what}: {value!r} is not one of {', '.join(allowed)}")
    return value


def decide(scene: Scene, stages=None, shading=None, specular=None, viewer=None):
    """The Features for this scene and these choices, and one line of reasons per decision.

    Choices left as None come from the scene's [render] table; stages default to all.
    """
    settings = scene.render
    shading = _choice(shading or settings.shading, SHADINGS, "shading")
    model = _choice(specular or settings.specular, SPECULAR_MODELS, "specular")
    viewer = _choice(viewer or settings.viewer, VIEWERS, "viewer")
    if stages is None:   # [render] stages = [] turns every stage off; absent means all
        stages = settings.stages if settings.stages is not None else STAGES
    elif isinstance(stages, str) or any(s not in STAGES for s in stages) \
            or len(set(stages)) != len(stages):
        raise UserError(f"stages: {stages!r} must be a list of distinct names from "
                        f"{', '.join(STAGES)}")
    stages = set(stages)
    materials = [scene.materials[obj.material] for obj in scene.objects]
    lights = _shining(scene)
    spots = [light for light in lights if light.type == "spot"]
    positional = [light for light in lights if light.type != "directional"]
    why: list[str] = [f"shading={shading}: the {shading} program"]

    def stage(name: str, needed: bool, reason_off: str) -> bool:
        if name not in stages:
            why.append(f"{name}: off (not in the chosen stages)")
            return False
        if not needed:
            why.append(f"{name}: not compiled ({reason_off})")
            return False
        why.append(f"{name}: on")
        return True

    ambient = stage("ambient", any(max(m.ka) > 0 for m in materials) and max(scene.ambient) > 0,
                    "k_a = 0 on every object or I_a = 0")
    diffuse = stage("diffuse", bool(lights) and any(max(m.kd) > 0 for m in materials),
                    "no light shines or k_d = 0 on every object")
    has_specular = stage("specular", bool(lights) and any(max(m.ks) > 0 for m in materials),
                         "no light shines or k_s = 0 on every object")
    lit = diffuse or has_specular
    unlit = "diffuse and specular are off: no light's term to attenuate"
    attenuated = any(l.attenuation != NO_ATTENUATION for l in positional)
    radial = stage("radial", lit and attenuated, unlit if attenuated else
                   "no lit point or spot light has attenuation other than [1, 0, 0]")
    angular = stage("angular", lit and bool(spots),
                    unlit if spots else "the scene has no lit spotlight")
    if has_specular:
        why.append(f"specular model={model}, viewer={viewer}")
    transparency = stage("transparency", any(max(m.kt) > 0 for m in materials),
                         "k_t = 0 on every object: every surface is opaque")
    refraction = stage("refraction", transparency,
                       "it needs the transparency stage, which is off" if "transparency" not in
                       stages else "k_t = 0 on every object: every surface is opaque")
    environment = settings.environment if refraction else None
    if environment == "scene":
        why.append("the front-most transparent surface shows the opaque scene, captured in a "
                   "cube map around it, along the bent ray T")
    elif refraction:
        why.append("the front-most transparent surface shows the procedural environment "
                   "along the bent ray T")
    elif transparency:
        why.append("transparent layers are peeled back to front and composited")
    uses_V = has_specular or refraction
    if refraction:
        why.append(f"viewer={viewer} (refraction bends V)")
    elif not has_specular:
        why.append("viewer: not compiled (only the specular term and refraction use V)")

    count = {kind: sum(l.type == kind for l in lights) if lit else 0 for kind in LIGHT_TYPES}
    if not angular:
        count["point"] += count["spot"]
        count["spot"] = 0
        if lit and spots:
            why.append("spotlights light like point lights (angular is off)")
    why.append(f"lights compiled: {count['point']} point, {count['directional']} directional, "
               f"{count['spot']} spot")
    features = Features(shading, ambient, diffuse, model if has_specular else None,
                        viewer if uses_V else None, radial, count["point"],
                        count["directional"], count["spot"], transparency, refraction,
                        environment)
    return features, why
