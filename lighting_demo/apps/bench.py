"""`lighting-demo bench`: what accuracy costs in time, on the same scenes, side by side.

Every configuration is timed on the GPU: the median of FRAMES frames after a warm-up, each
bracketed by ctx.finish() (timer queries mean nothing on llvmpipe), all of them side by side,
frame by frame in turn, so that every row compares with every other. Each is also
compared with the oracle twice: against its own oracle render (the error `check` reports:
max, mean and the 99th percentile over the compared pixels) and against a reference, the
oracle's Phong render of the finest sphere with the local viewer and Phong's specular, which
is what each trade-off (Gouraud for Phong, N·H for V·R, a fixed V, fewer triangles) gives up.
"""
from __future__ import annotations

import csv
import io
import os
import platform
import tempfile
import textwrap
import time
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from .. import oracle
from ..features import Features
from ..gl.renderer import Renderer
from ..images import output_folder, write_files
from ..models import bundled_path
from ..scene import Camera, Light, Material, Scene, SceneObject
from .check import compare_render
from .timing import side_by_side

FRAMES = 20
PYRENDER_TIMEOUT = 300   # seconds for pyrender's process, which takes a few here
# The groups that are trade-offs of accuracy for time: the same picture (the standard scene at
# the standard size, every stage), rendered in other ways
TRADE_OFFS = ("shading × mesh", "specular", "viewer")
# The speed baselines (Renderer.render_baseline): the standard configuration's mesh, transforms
# and readback without lighting, and with the lecture's sum for its point lights as one plain
# loop, no stages and no guards (what the lighting itself costs)
SPEED_BASELINES = {"pass-through shader": "passthrough",
                   "naive Phong shader (one loop, no stages, no guards)": "naive_phong"}
COLUMNS = ("group", "configuration", "shading", "triangles", "lights", "width", "height",
           "specular", "ns", "viewer", "frame_ms", "error_max", "error_mean", "error_p99",
           "vs_reference_max", "vs_reference_mean", "measured_as")
# (measured_as: the row a configuration that several groups list was measured under; its
# other rows show that measurement)


@dataclass
class Configuration:
    group: str
    label: str
    scene: Scene
    features: Features
    size: tuple[int, int]
    triangles: int
    picture: Scene | None = None   # the scene it stands in for (the reference's), if not its own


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


def targets(ratios: dict[str, float], pyrender_problem: str) -> list[str]:
    """The issue's targets: each a ratio of frame times measured side by side."""
    lines = [f"Phong, 4 point lights, 20k triangles / pass-through: "
             f"{ratios['phong / pass-through']:.2f} (target ≤ 1.5)",
             f"  - the naive Phong shader / pass-through: {ratios['naive / pass-through']:.2f}, "
             f"what the lighting itself costs here; Phong / naive: "
             f"{ratios['phong / naive']:.2f}, what the stages' structure and the guards cost",
             f"  - the naive Phong shader at the rate of full blocks of pixels / pass-through: "
             f"{ratios['full-block / pass-through']:.2f}, an estimate of the least a Phong shader "
             "could take here: the pass-through plus the lighting of each covered pixel where "
             "no block of pixels is shared (measured on 80 large triangles; a fine mesh shares "
             "blocks among small triangles, each shaded whole)",
             f"uber-shader / specialised variant, ambient + diffuse: "
             f"{ratios['uber / specialised']:.2f}× (target ≥ 3)"]
    if "pyrender / phong" in ratios:
        lines += [f"pyrender / Phong: {ratios['pyrender / phong']:.2f}× (target ≥ 4)",
                  f"  - pyrender always draws with 4× MSAA (its renderer fixes it); against "
                  f"our Phong at --msaa 4: {ratios['pyrender / phong, both 4× MSAA']:.2f}×"]
    else:
        lines.append(f"pyrender: not measured: {pyrender_problem}")
    return lines


def table_markdown(rows: list[dict], header: dict) -> str:
    lines = [f"Machine: {header['machine']}; GL renderer: {header['renderer']}; backend: "
             f"{header['backend']}.", "",
             "| group | configuration | size | frame (ms) | error max | error mean | error p99 | vs reference max | vs reference mean |",
             "|---|---|---|---|---|---|---|---|---|"]
    number = lambda v: f"{v:.1e}" if isinstance(v, float) else "–"
    for r in rows:
        lines.append(f"| {r['group']} | {r['configuration']} | {r['width']}×{r['height']} | "
                     f"{r['frame_ms']:.2f} | " + " | ".join(number(r[k]) for k in (
                         "error_max", "error_mean", "error_p99", "vs_reference_max",
                         "vs_reference_mean")) + " |")
    lines += ["", f"The oracle itself (float64 NumPy on the CPU), {header['oracle_configuration']}: "
                  f"{header['oracle_ms']:.0f} ms.", ""]
    beside = header["beside_pyrender_ms"]
    lines += ["The rows above are timed side by side, all of them frame by frame in turn"
              + (f", except pyrender's two rows, timed in pyrender's own process beside our "
                 f"Phong ({beside:.2f} ms there)" if beside else "")
              + ". The ratios below are of those times, but for the full-block estimate, "
                "timed in a round of its own:", ""]
    lines += [line if line.startswith("  - ") else f"- {line}"
              for line in targets(header["ratios"], header["pyrender_problem"])] + [""]
    return "\n".join(lines)


def table_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()


def plots(rows: list[dict]) -> dict[str, bytes]:
    from .step import _pyplot
    pyplot = _pyplot()
    return {"pareto.png": _png(pareto_figure(rows, pyplot), pyplot),
            "scaling.png": _png(scaling_figure(rows, pyplot), pyplot)}


def pareto_figure(rows: list[dict], pyplot):
    """Error against time, one labelled point per configuration, and the trade-offs' front."""
    points = distinct_points(rows)
    figure, axes = pyplot.subplots(figsize=(8, 6))
    xs, ys = [r["frame_ms"] for *_, r in points], [r["vs_reference_mean"] for *_, r in points]
    axes.scatter(xs, ys, s=18, c=[f"C{i}" for i in range(len(points))])
    # placed after the layout, which moves the points under them, and left out of it, so
    # that the layout of the saved figure moves nothing
    names = [axes.text(x, y, textwrap.fill(" = ".join(labels), 48), fontsize=6,
                       in_layout=False) for (labels, *_), x, y in zip(points, xs, ys)]
    # the front of the trade-offs: the groups that render one picture in other ways (the
    # others change the picture: its lights, its size, its stages)
    front = pareto_front([r for _, groups, r in points if set(groups) & set(TRADE_OFFS)])
    axes.step([r["frame_ms"] for r in front], [r["vs_reference_mean"] for r in front],
              where="post", color="grey", linestyle="--", linewidth=0.8,
              label="Pareto front of " + ", ".join(TRADE_OFFS) +
                    ":\nnothing to its left is more accurate")
    axes.legend(fontsize=7, loc="center right")
    axes.set_xlabel("frame time (ms)")
    axes.set_ylabel("mean |GPU − reference| (Phong, finest sphere)")
    axes.set_yscale("symlog", linthresh=1e-6)
    axes.set_title("What accuracy costs in time")
    figure.tight_layout()
    place_labels(axes, names, xs, ys)
    return figure


def place_labels(axes, names, xs, ys, gap: float = 4.0) -> None:
    """Each label at the nearest free place round its point, searched outwards in rings a few
    pixels apart: inside the axes, overlapping no point, the legend or a label placed before
    it (where no place is free, the one overlapping fewest). A label off its point's first
    ring is tied to it by a line. (adjustText's forces left labels on one another where
    several configurations share a point.)"""
    from matplotlib.transforms import Bbox
    axes.set_autoscale_on(False)   # the leader lines must not move the limits
    renderer = axes.figure.canvas.get_renderer()
    to_pixels, to_data = axes.transData, axes.transData.inverted()
    inside = axes.get_window_extent(renderer)
    points = [to_pixels.transform((x, y)) for x, y in zip(xs, ys)]
    taken = [Bbox.from_extents(px - gap, py - gap, px + gap, py + gap) for px, py in points]
    if axes.get_legend():
        taken.append(axes.get_legend().get_window_extent(renderer))
    first_ring = 1.5 * gap   # at 45° a corner there just clears its own point's box
    places = [(r, a) for r in np.arange(first_ring, 40 * gap, 1.5 * gap)
              for a in np.radians(np.arange(45, 405, 30))]

    def put(name, px, py, radius, angle):
        """The label at that place: its box, and how many things it clashes with there."""
        dx, dy = radius * np.cos(angle), radius * np.sin(angle)
        name.set_position(to_data.transform((px + dx, py + dy)))
        name.set_horizontalalignment("left" if dx >= 0 else "right")
        name.set_verticalalignment("bottom" if dy >= 0 else "top")
        box = name.get_window_extent(renderer)
        fits = inside.x0 <= box.x0 and box.x1 <= inside.x1 and \
            inside.y0 <= box.y0 and box.y1 <= inside.y1
        return box, (not fits) + sum(box.overlaps(other) for other in taken)

    for name, (px, py) in zip(names, points):
        best = None   # (clashes, place)
        for place in places:
            box, clashes = put(name, px, py, *place)
            if best is None or clashes < best[0]:
                best = (clashes, place)
            if clashes == 0:
                break
        radius, angle = best[1]
        if best[1] != place:   # none was free: back to the one of fewest clashes
            box, _ = put(name, px, py, radius, angle)
        taken.append(box)
        if radius > first_ring:
            end = (px + radius * np.cos(angle), py + radius * np.sin(angle))
            axes.plot(*zip(to_data.transform((px, py)), to_data.transform(end)),
                      color="grey", linewidth=0.5)


def scaling_figure(rows: list[dict], pyplot):
    """Phong's frame time against pixels, triangles and lights, beside linear growth."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter
    figure, axes = pyplot.subplots(1, 3, figsize=(12, 3.8))
    for axis, group, x, tick, label in (
            (axes[0], "resolution", lambda r: r["width"] * r["height"],
             lambda r: f"{r['width']}×{r['height']}", "pixels"),
            (axes[1], "shading × mesh", lambda r: r["triangles"], lambda r: str(r["triangles"]),
             "triangles"),
            (axes[2], "lights", lambda r: r["lights"], lambda r: str(r["lights"]), "point lights")):
        chosen = [r for r in rows if r["group"] == group and (group != "shading × mesh"
                                                              or r["shading"] == "phong")]
        xs, ys = [x(r) for r in chosen], [r["frame_ms"] for r in chosen]
        axis.plot(xs, ys, "o-", label="Phong")
        # on log-log axes linear growth is a line of slope 1: the target's limit, drawn
        # through the first point (a curve under it grows more slowly)
        axis.plot([xs[0], xs[-1]], [ys[0], ys[0] * xs[-1] / xs[0]], "--", color="grey",
                  linewidth=0.8, label=f"linear in {label}")
        axis.set_xlabel(label)
        axis.set_ylabel("frame time (ms)")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xticks(xs, [tick(r) for r in chosen], minor=False)
        axis.set_xticks([], minor=True)
        axis.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))   # 1, 2, 5, 10, 20 ms
        axis.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        axis.yaxis.set_minor_formatter(NullFormatter())
        axis.legend(fontsize=7)
    figure.suptitle("Scaling (Phong)")
    return figure


def distinct_points(rows: list[dict]) -> list[tuple[list[str], list[str], dict]]:
    """The configurations (not the baselines) once each, as measured: the labels and the
    groups of all their rows, and the measurement."""
    points: dict[str, tuple[list[str], list[str], dict]] = {}
    for r in rows:
        if r["group"] != "baseline":
            labels, groups, _ = points.setdefault(r["measured_as"], ([], [], r))
            labels.append(r["configuration"])
            groups.append(r["group"])
    return list(points.values())


def pareto_front(rows: list[dict]) -> list[dict]:
    """The rows no other row beats in both frame time and error against the reference, by
    time: each more accurate than every faster one."""
    front = []
    for r in sorted(rows, key=lambda r: (r["frame_ms"], r["vs_reference_mean"])):
        if not front or r["vs_reference_mean"] < front[-1]["vs_reference_mean"]:
            front.append(r)
    return front


def _png(figure, pyplot) -> bytes:
    figure.tight_layout()
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=100, metadata={"Software": None})
    pyplot.close(figure)
    return buffer.getvalue()


def bench(folder="bench", *, quick: bool = False, say=print, progress: bool = True) -> list[dict]:
    folder = output_folder(folder)
    rows, header = run(quick, progress)
    outputs = {"bench.md": table_markdown(rows, header).encode("utf-8"),
               "bench.csv": table_csv(rows).encode("utf-8"), **plots(rows)}
    write_files(folder, outputs)
    say(f"wrote {folder / 'bench.md'}, bench.csv, pareto.png and scaling.png "
        f"({len(rows)} configurations on {header['renderer']})")
    return rows
