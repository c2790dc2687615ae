"""`lighting-demo bench`: what accuracy costs in time, on the same scenes, side by side.

Every configuration is timed on the GPU: the median of FRAMES frames after a warm-up, each
bracketed by ctx.finish() (timer queries mean nothing on llvmpipe), all of them side by side,
frame by frame in turn, so that every row compares with every other. Each is also
compared with the oracle twice: against its own oracle render (the error `check` reports:
max, mean and the 99th percentile over the compared pixels) and against a reference, the
oracle's Phong render of the finest sphere with the local viewer and Phong's specular, which
is what each trade-off (Gouraud for Phong, N·H for V·R, a fixed V, fewer triangles) gives up.

This module measures; the rows become bench.md and bench.csv in bench_table.py, pareto.png
and scaling.png in bench_plots.py.
"""
from __future__ import annotations

import os
import platform
import tempfile
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import oracle
from ..features import Features
from ..gl.renderer import Renderer
from ..images import output_folder, write_files
from ..interrupts import deferred
from ..models import bundled_path
from ..scene import Camera, Light, Material, Scene, SceneObject
from .bench_plots import plots
from .bench_table import table_csv, table_markdown
from .check import compare_render
from .timing import side_by_side

FRAMES = 20
PYRENDER_TIMEOUT = 300   # seconds for pyrender's process, which takes a few here
# The speed baselines (Renderer.render_baseline): the standard configuration's mesh, transforms
# and readback without lighting, and with the lecture's sum for its point lights as one plain
# loop, no stages and no guards (what the lighting itself costs)
SPEED_BASELINES = {"pass-through shader": "passthrough",
                   "naive Phong shader (one loop, no stages, no guards)": "naive_phong"}


@dataclass
class Configuration:
    group: str
    label: str
    scene: Scene
    features: Features
    size: tuple[int, int]
    triangles: int
    picture: Scene | None = None   # the scene it stands in for (the reference's), if not its own


@deferred()   # trimesh catches BaseException in its imports and code: a signal waits for it
def fine_sphere(folder: Path) -> Path:
    """An 81,920-triangle icosphere (trimesh), made once into `folder`."""
    import trimesh
    path = folder / "sphere_81920.ply"
    if not path.exists():
        trimesh.creation.icosphere(subdivisions=6).export(path)
    return path


def bench_scene(mesh: Path, lights: int = 4, ns: float = 32.0) -> Scene:
    """A red plastic sphere seen from 3 units with `lights` point lights round it."""
    angles = np.linspace(0.0, 2 * np.pi, lights, endpoint=False) + 0.4
    return Scene(
        ambient=(0.1, 0.1, 0.1),
        camera=Camera(eye=(0.0, 0.0, 3.0)),
        lights=tuple(Light("point", position=(3.0 * np.cos(a), 2.0 * np.sin(2 * a), 3.0 + np.sin(a)),
                           intensity=(0.8 / lights ** 0.5,) * 3, attenuation=(1.0, 0.05, 0.01))
                     for a in angles),
        materials={"m": Material("m", kd=(0.8, 0.2, 0.2), ks=(0.5, 0.5, 0.5), ns=ns)},
        objects=(SceneObject(mesh.stem, mesh, "m"),),
    )


def configurations(folder: Path, quick: bool) -> list[Configuration]:
    from ..models import load_mesh
    meshes = [bundled_path("sphere_lowpoly"), bundled_path("sphere")] + \
        ([] if quick else [fine_sphere(folder)])
    count = {m: len(load_mesh(m).faces) for m in meshes}
    size = (96, 96) if quick else (512, 512)
    standard = bundled_path("sphere")
    out = []

    def add(group, label, scene, size, shading="phong", specular="phong", viewer="local",
            stages=None, uber=False, picture=None):
        mesh = scene.objects[0].mesh_path
        features = Features.from_scene(scene, stages, shading, specular, viewer)
        out.append(Configuration(group, label, scene, replace(features, uber=uber), size,
                                 count[mesh], picture))

    for mesh in meshes:
        for shading in ("flat", "gouraud", "phong"):
            add("shading × mesh", f"{shading}, {count[mesh]} triangles", bench_scene(mesh), size,
                shading)
    add("specular", "Phong (V·R)^32", bench_scene(standard), size)
    add("specular", "Blinn (N·H)^32", bench_scene(standard), size, specular="blinn")
    # (4 n_s: Blinn's highlight as wide as Phong's (V·R)^32, which it stands in for)
    add("specular", "Blinn (N·H)^128 (≈ Phong's width)", bench_scene(standard, ns=128.0), size,
        specular="blinn", picture=bench_scene(standard))
    add("viewer", "local V", bench_scene(standard), size)
    add("viewer", "fixed V = (0, 0, 1)", bench_scene(standard), size, viewer="infinite")
    for n in (1, 2, 4) if quick else (1, 2, 4, 8, 16):
        add("lights", f"{n} point light{'s' if n > 1 else ''}", bench_scene(standard, lights=n), size)
    for side in (64, 96) if quick else (256, 512, 1024):
        add("resolution", f"{side}²", bench_scene(standard), (side, side))
    # what "simulate only what the scene calls for" saves: the same stages, decided at run
    # time by uniforms in one uber-shader with arrays for UBER_MAX_LIGHTS lights of each type
    for stages in (("ambient", "diffuse"), ("ambient", "diffuse", "specular"),
                   ("ambient", "diffuse", "specular", "radial")):
        name = "+".join(stages)
        add("uber-shader", f"specialised: {name}", bench_scene(standard), size, stages=stages)
        add("uber-shader", f"uber-shader: {name}", bench_scene(standard), size, stages=stages,
            uber=True)
    return out


def same_configuration(a: Configuration, b: Configuration) -> bool:
    """The same scene, variant and size: the same frames, whatever the rows are called."""
    return a.scene == b.scene and a.features == b.features and a.size == b.size


def _frame(renderer: Renderer, scene: Scene, features: Features):
    """One frame, ended by the float readback and bracketed by finish()."""
    return lambda: (renderer.finish(), renderer.render_features(scene, features),
                    renderer.finish())


def _baseline_frame(renderer: Renderer, scene: Scene, program: str):
    """One frame of a speed baseline (Renderer.render_baseline), bracketed the same way."""
    return lambda: (renderer.finish(), renderer.render_baseline(scene, program),
                    renderer.finish())


def _row(c: Configuration, ms: float, renderer: Renderer, references: dict,
         reference_mesh: Path, geometries: tuple[oracle.Geometry, oracle.Geometry]) -> dict:
    """A configuration's row: its frame time, its error against its own oracle render (what
    `check` reports) and against the reference (the oracle's Phong on the finest sphere).
    `geometries`: the oracle's, for its render and for the reference's, shared with the
    rows before (those of the same mesh and size, whose lights or stages differ)."""
    comparison = compare_render(renderer, c.scene, c.features, c.label, geometries[0])
    errors = comparison.error[comparison.compared & comparison.expected.covered]
    picture = c.picture or c.scene
    key = (c.size, len(picture.lights), picture.materials["m"].ns)
    if key not in references:
        exact = replace(picture, objects=(replace(picture.objects[0], mesh_path=reference_mesh),))
        references[key] = oracle.render(
            exact, Features.from_scene(exact, None, "phong", "phong", "local"), *c.size,
            geometry=geometries[1]).image
    versus = np.abs(comparison.gpu - references[key])[comparison.expected.covered]
    return {"group": c.group, "configuration": c.label, "shading": c.features.shading,
            "triangles": c.triangles, "lights": len(c.scene.lights),
            "width": c.size[0], "height": c.size[1],
            "specular": c.features.specular, "ns": c.scene.materials["m"].ns,
            "viewer": c.features.viewer, "frame_ms": ms,
            "error_max": comparison.max_error, "error_mean": comparison.mean_error,
            "error_p99": float(np.percentile(errors, 99)) if errors.size else 0.0,
            "vs_reference_max": float(versus.max()) if versus.size else 0.0,
            "vs_reference_mean": float(versus.mean()) if versus.size else 0.0,
            "measured_as": c.label}


def run(quick: bool = False, progress: bool = True, say=print) -> tuple[list[dict], dict]:
    """Every configuration's row, and the header (machine, GL renderer, backend)."""
    from tqdm import tqdm
    rows = []
    renderers: dict[tuple[int, int], Renderer] = {}
    references: dict[tuple, np.ndarray] = {}
    with tempfile.TemporaryDirectory() as scratch:
        folder = Path(scratch)
        reference_mesh = bundled_path("sphere") if quick else fine_sphere(folder)
        all_configurations = configurations(folder, quick)
        try:
            for c in all_configurations:
                if c.size not in renderers:
                    renderers[c.size] = Renderer(*c.size)
            # progress on a terminal only (disable=None): a log or a pipe gets the result lines
            disable = None if progress else True
            # a configuration several groups list (the standard one is in six) is timed and
            # compared once, and each of its rows shows that one time and those errors
            distinct, index = [], []   # index: each configuration's place in distinct
            for c in all_configurations:
                k = next((k for k, d in enumerate(distinct) if same_configuration(c, d)),
                         len(distinct))
                if k == len(distinct):
                    distinct.append(c)
                index.append(k)
            standard = next(c for c in all_configurations if c.group == "specular")
            renderer = renderers[standard.size]
            # all of them timed side by side, so that every row compares with every other,
            # and the speed baselines beside them, on the standard configuration's mesh
            works = {k: _frame(renderers[c.size], c.scene, c.features)
                     for k, c in enumerate(distinct)}
            works |= {label: _baseline_frame(renderer, standard.scene, program)
                      for label, program in SPEED_BASELINES.items()}
            ms = side_by_side(works, FRAMES, lambda n: tqdm(range(n), desc="bench: timing",
                                                            unit="round", disable=disable))
            geometries = (oracle.Geometry(), oracle.Geometry())
            measured = [_row(c, ms[k], renderers[c.size], references, reference_mesh,
                             geometries)
                        for k, c in enumerate(tqdm(distinct, desc="bench: errors",
                                                   unit="configuration", disable=disable))]
            for c, k in zip(all_configurations, index):
                rows.append(measured[k] | {"group": c.group, "configuration": c.label})
            rows += [_baseline_row(standard, label, ms[label]) for label in SPEED_BASELINES]
            time_of = {r["configuration"]: r["frame_ms"] for r in rows}
            phong, passthrough, naive = (time_of[label] for label in (standard.label,
                                                                       *SPEED_BASELINES))
            ratios = {"phong / pass-through": phong / passthrough,
                      "naive / pass-through": naive / passthrough,
                      "phong / naive": phong / naive,
                      "uber / specialised": time_of["uber-shader: ambient+diffuse"]
                      / time_of["specialised: ambient+diffuse"],
                      "full-block / pass-through":
                          full_block_phong_over_pass_through(renderer, standard.scene, FRAMES)}
            pyrender_rows, pyrender_ratios, beside_pyrender_ms, pyrender_problem = \
                against_pyrender(standard)
            rows += pyrender_rows
            ratios |= pyrender_ratios
            # the oracle's own time, float64 on the CPU, for the Phong 20k configuration
            start = time.perf_counter()
            oracle.render(standard.scene, standard.features, *standard.size)
            oracle_seconds = time.perf_counter() - start
            gl = next(iter(renderers.values())).gl
            header = {"machine": f"{platform.platform()}, {os.cpu_count()} CPUs",
                      "renderer": gl.renderer, "backend": gl.backend,
                      "oracle_ms": oracle_seconds * 1e3, "ratios": ratios,
                      "beside_pyrender_ms": beside_pyrender_ms,
                      "pyrender_problem": pyrender_problem,
                      "oracle_configuration": f"{standard.label}, {standard.size[0]}²"}
        finally:
            for renderer in renderers.values():
                renderer.release()
    return rows, header


def _baseline_row(standard: Configuration, label: str, ms: float) -> dict:
    """A speed baseline's row: the standard configuration's mesh, lights and size; no errors."""
    return {"group": "baseline", "configuration": label, "shading": "",
            "triangles": standard.triangles, "lights": len(standard.scene.lights),
            "width": standard.size[0], "height": standard.size[1], "specular": "", "ns": "",
            "viewer": "", "frame_ms": ms, "error_max": "", "error_mean": "", "error_p99": "",
            "vs_reference_max": "", "vs_reference_mean": "", "measured_as": label}


def against_pyrender(standard: Configuration) -> tuple[list[dict], dict[str, float], float, str]:
    """pyrender's OffscreenRenderer on the standard configuration's mesh, lights and size
    (time only: it shades with PBR), timed in its own process frame by frame in turn with our
    Phong, without MSAA and at pyrender's fixed 4× MSAA: their rows, the ratios, our Phong's
    time there, and ''. Where it could not be timed: nothing, 0 ms and why."""
    import importlib.util
    import subprocess
    import sys
    if importlib.util.find_spec("pyrender") is None:
        return [], {}, 0.0, "not installed (pip install pyrender)"
    try:
        result = subprocess.run([sys.executable, "-m", "lighting_demo.apps.pyrender_speed",
                                 str(standard.scene.objects[0].mesh_path), str(standard.size[0]),
                                 str(standard.size[1]), str(len(standard.scene.lights)),
                                 str(FRAMES)], capture_output=True, text=True,
                                timeout=PYRENDER_TIMEOUT)
    except subprocess.TimeoutExpired:   # a GL context that hangs: the rest of the bench stands
        return [], {}, 0.0, f"timed out after {PYRENDER_TIMEOUT} s"
    if result.returncode != 0:   # its own GL context failed, say: its last words say why
        last = (result.stderr.strip().splitlines() or [f"exit status {result.returncode}"])[-1]
        return [], {}, 0.0, f"failed ({last})"
    ours_ms, multisampled_ms, pyrender_ms = map(float, result.stdout.split()[-3:])
    return ([_baseline_row(standard, "Phong at 4× MSAA, as pyrender draws", multisampled_ms),
             _baseline_row(standard, "pyrender OffscreenRenderer (PBR, 4× MSAA)", pyrender_ms)],
            {"pyrender / phong": pyrender_ms / ours_ms,
             "pyrender / phong, both 4× MSAA": pyrender_ms / multisampled_ms}, ours_ms, "")


def full_block_phong_over_pass_through(renderer: Renderer, scene: Scene, frames: int) -> float:
    """An estimate of the least time a Phong shader could take for `scene` (one object), over
    the pass-through's: the pass-through's frame plus the lighting of each pixel the object
    covers, at the rate the naive Phong shader lights them where the rasteriser's blocks of
    pixels are full (the same object as the 80 large triangles of the low-polygon sphere; on
    a fine mesh a block is shared by several small triangles and shaded for each). An estimate,
    not a bound: a cleverer shader than the naive one could do less arithmetic per pixel."""
    if len(scene.objects) != 1:
        raise ValueError("the full-block estimate is for a scene of one object")
    coarse = replace(scene, objects=(replace(scene.objects[0], mesh="sphere_lowpoly",
                                             mesh_path=bundled_path("sphere_lowpoly")),))

    def covered(scene: Scene) -> int:
        renderer.render_baseline(scene)
        return int(np.count_nonzero(renderer.read_depth() < 1.0))
    ms = side_by_side({"pass-through": _baseline_frame(renderer, scene, "passthrough"),
                       "coarse pass-through": _baseline_frame(renderer, coarse, "passthrough"),
                       "coarse naive Phong": _baseline_frame(renderer, coarse, "naive_phong")},
                      frames)
    per_pixel = (ms["coarse naive Phong"] - ms["coarse pass-through"]) / covered(coarse)
    return 1.0 + per_pixel * covered(scene) / ms["pass-through"]


def bench(folder="bench", *, quick: bool = False, say=print, progress: bool = True) -> list[dict]:
    folder = output_folder(folder)
    rows, header = run(quick, progress)
    outputs = {"bench.md": table_markdown(rows, header).encode("utf-8"),
               "bench.csv": table_csv(rows).encode("utf-8"), **plots(rows)}
    write_files(folder, outputs)
    say(f"wrote {folder / 'bench.md'}, bench.csv, pareto.png and scaling.png "
        f"({len(rows)} configurations on {header['renderer']})")
    return rows
