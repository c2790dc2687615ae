"""A fuzzer of `check`'s bound: random valid scenes, each checked on the GPU against the
oracle under random choices, in one process. A correct render has no pixel outside the bound
and no coverage difference away from a silhouette; a scene that has one is a false alarm (or
a real fault of the renderer), written out with its choices to replay it.

A scene is made from its seed and number alone, so a finding replays anywhere:

    .venv/bin/python tests/fuzz_check.py --scenes 2000 --keep fuzz-findings
    .venv/bin/python tests/fuzz_check.py --scene 1234       # one scene alone

The scenes are like the kept ones of tests/fuzzed/: up to four objects of every bundled
mesh, turned, and squashed or stretched up to 1000 times, up to six lights of every type,
the eye grazing planes or inside objects, near planes that clip, every stage (transparency
and refraction in both environments), odd sizes from 24 to 96 pixels. Scenes alternate
between EGL and OSMesa.
"""
from __future__ import annotations

import argparse
import random
import sys
import time
import warnings
from pathlib import Path

import numpy as np

from lighting_demo import SceneError
from lighting_demo.apps.check import check_scene
from lighting_demo.gl.renderer import Renderer
from lighting_demo.scene import SHADINGS, SPECULAR_MODELS, STAGES, VIEWERS, parse_scene

MESHES = ("sphere", "sphere_lowpoly", "torus", "cube", "plane", "plane_fine", "cylinder")
BACKENDS = ("egl", "osmesa")


def _rgb(rng: random.Random, zero_channels=True):
    if rng.random() < 0.3:
        return round(rng.uniform(0.0, 1.0), 4)
    return [0.0 if zero_channels and rng.random() < 0.15 else round(rng.uniform(0.0, 1.0), 4)
            for _ in range(3)]


def _vector(rng: random.Random, reach: float):
    return [round(rng.uniform(-reach, reach), 4) for _ in range(3)]


def _light(rng: random.Random) -> dict:
    kind = rng.choice(("point", "directional", "spot"))
    light = {"type": kind, "intensity": _rgb(rng)}
    if kind != "directional":
        light["position"] = _vector(rng, 5.0)
        light["attenuation"] = rng.choice(([1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.2, 0.1],
                                           [0.0, 0.3, 0.05], [0.01, 0.0, 0.0]))
    if kind != "point":
        direction = _vector(rng, 1.0)
        light["direction"] = direction if max(map(abs, direction)) > 0.05 else [0.0, -1.0, 0.0]
    if kind == "spot":
        light["cutoff"] = rng.choice((0.5, 5.0, 14.0, 25.0, 45.0, 89.0, 90.0))
        light["exponent"] = rng.choice((0.0, 1.0, 2.0, 8.0, 64.0))
    return light


def _material(rng: random.Random, transparent: bool) -> dict:
    material = {"ka": _rgb(rng), "kd": _rgb(rng), "ks": _rgb(rng),
                "ns": rng.choice((0.0, 0.5, 1.0, 5.0, 24.0, 100.0, 1000.0, 1e4, 1e6))}
    if transparent and rng.random() < 0.5:
        material["kt"] = _rgb(rng)
        material["eta"] = rng.choice((1.0, 0.7, 1.16, 1.5, 2.0))
    return material


def _object(rng: random.Random, materials: list[str]) -> dict:
    scale = round(rng.uniform(0.3, 2.0), 4)
    obj = {"mesh": rng.choice(MESHES), "material": rng.choice(materials),
           "translate": _vector(rng, 1.5),
           "rotate": [round(rng.uniform(-180.0, 180.0), 2) for _ in range(3)],
           "scale": scale}
    if rng.random() < 0.3:   # squashed or stretched: slivers, edge-on faces
        obj["scale"] = [round(scale * rng.choice((1.0, 1e-3, 0.1, 10.0, 1000.0)) *
                              rng.uniform(0.5, 1.5), 6) for _ in range(3)]
    if rng.random() < 0.15:
        obj["smooth"] = False
    return obj


def make_scene(seed: int, number: int) -> tuple[dict, tuple[str, str, str]]:
    """Scene `number` of round `seed` as tomllib would read it, and its choices (shading,
    specular, viewer)."""
    rng = random.Random(f"{seed}:{number}")
    transparent = rng.random() < 0.25
    names = [f"m{k}" for k in range(rng.randint(1, 3))]
    eye = _vector(rng, 4.0)
    if rng.random() < 0.2:   # grazing: the eye just above the floor's plane, or inside things
        eye[1] = round(rng.uniform(-0.1, 0.1), 4)
    near = rng.choice((0.01, 0.1, 0.5, 1.0))
    render = {"width": rng.randint(24, 96), "height": rng.randint(24, 96)}
    if rng.random() < 0.4:
        render["background"] = _rgb(rng)
    stages = [s for s in STAGES[:5] if rng.random() < 0.8] or ["ambient"]
    if transparent:
        stages.append("transparency")
        if rng.random() < 0.5:
            stages.append("refraction")
            render["environment"] = rng.choice(("procedural", "scene"))
    if rng.random() < 0.5:
        render["stages"] = stages
    scene = {
        "ambient": _rgb(rng),
        "render": render,
        "camera": {"eye": eye, "target": _vector(rng, 1.0),
                   "fov_y": rng.choice((10.0, 40.0, 75.0, 110.0, 150.0)),
                   "near": near, "far": near * rng.choice((10.0, 1e3, 1e5))},
        "light": [_light(rng) for _ in range(rng.randint(1, 6))],
        "material": {name: _material(rng, transparent) for name in names},
        "object": [_object(rng, names) for _ in range(rng.randint(1, 4))],
    }
    choices = (rng.choice(SHADINGS), rng.choice(SPECULAR_MODELS), rng.choice(VIEWERS))
    return scene, choices


def toml_text(scene: dict) -> str:
    """The scene as a TOML file (tests/fuzzed/'s form)."""
    def value(v):
        if isinstance(v, str):
            return f'"{v}"'
        if isinstance(v, bool):
            return "true" if v else "false"
        if isinstance(v, list):
            return "[" + ", ".join(value(x) for x in v) + "]"
        return repr(float(v)) if isinstance(v, float) else str(v)

    lines = [f"ambient = {value(scene['ambient'])}", "", "[render]"]
    lines += [f"{k} = {value(v)}" for k, v in scene["render"].items()]
    lines += ["", "[camera]"] + [f"{k} = {value(v)}" for k, v in scene["camera"].items()]
    for light in scene["light"]:
        lines += ["", "[[light]]"] + [f"{k} = {value(v)}" for k, v in light.items()]
    for name, material in scene["material"].items():
        lines += ["", f"[material.{name}]"] + [f"{k} = {value(v)}" for k, v in material.items()]
    for obj in scene["object"]:
        lines += ["", "[[object]]"] + [f"{k} = {value(v)}" for k, v in obj.items()]
    return "\n".join(lines) + "\n"


def check_one(seed: int, number: int, renderers: dict) -> tuple[str, list[str]]:
    """('refused' | 'passed' | 'too few compared' | 'FALSE ALARM', what was wrong)."""
    data, (shading, specular, viewer) = make_scene(seed, number)
    try:
        scene = parse_scene(data, f"scene{number}.toml", Path("."))
    except SceneError:
        return "refused", []
    backend = BACKENDS[number % 2]
    size = (scene.render.width, scene.render.height)
    if (backend, size) not in renderers:
        renderers[(backend, size)] = Renderer(*size, backend=backend)
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)   # the oracle's NumPy warnings
        try:
            report = check_scene(renderers[(backend, size)], scene, shading=shading,
                                 specular=specular, viewer=viewer)
        except RuntimeWarning as warning:
            return "FALSE ALARM", [f"a NumPy warning: {warning}"]
    wrong = [c.summary() for c in report.comparisons
             if c.outside.any() or c.coverage_mismatch.any() or not c.finite]
    if wrong:
        return "FALSE ALARM", wrong
    return ("passed" if report.passed else "too few compared"), []


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--scenes", type=int, default=100, help="how many (default 100)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--first", type=int, default=0, help="the first scene's number")
    parser.add_argument("--scene", type=int, help="check this scene alone")
    parser.add_argument("--keep", type=Path, help="write each finding's scene here")
    args = parser.parse_args(argv)
    numbers = [args.scene] if args.scene is not None else \
        range(args.first, args.first + args.scenes)
    counts: dict[str, int] = {}
    renderers: dict = {}
    start = time.monotonic()
    for number in numbers:
        outcome, wrong = check_one(args.seed, number, renderers)
        counts[outcome] = counts.get(outcome, 0) + 1
        if wrong:
            _, choices = make_scene(args.seed, number)
            print(f"scene {number} {BACKENDS[number % 2]} {choices}: " + "\n  ".join(wrong),
                  flush=True)
            if args.keep:
                args.keep.mkdir(parents=True, exist_ok=True)
                text = toml_text(make_scene(args.seed, number)[0])
                (args.keep / f"f{number}.toml").write_text(
                    f"# {BACKENDS[number % 2]}, shading, specular, viewer = {choices}\n" + text)
        if number % 50 == 0:
            print(f"[{number}] {counts} {time.monotonic() - start:.0f} s", flush=True)
    for renderer in renderers.values():
        renderer.release()
    print(f"seed {args.seed}: {sum(counts.values())} scenes, {counts}, "
          f"{time.monotonic() - start:.0f} s")
    return 1 if counts.get("FALSE ALARM") else 0


if __name__ == "__main__":
    sys.exit(main())
