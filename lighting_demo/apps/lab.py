"""`lighting-demo lab`: students write the lecture's formulas, the oracle grades them.

`lab new DIR` writes a lab: the package's lighting.glsl with the chosen functions' bodies
replaced by a stub that compiles and returns 0 (the comment above each, the slide's formula,
kept), an exercise sheet and lab.toml (the exercises, their points, the scenes that grade
them). `lab grade DIR` grades a submission: each exercise alone against its NumPy twin on the
harness's inputs (lighting_demo/formula_inputs.py) within formula_bounds' float32 bound, then
whole renders of the lab's scenes against the oracle, as `check` does (check_scene).

What is wrong in the submission (a compile error, a changed prototype, an #include leading
out of DIR) loses points and is told, exit status 1; what is wrong in the command or in
lab.toml and the scenes is the teacher's, a UserError, exit 2.
"""
from __future__ import annotations

import html
import json
import re
from importlib.resources import files
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from .. import lecture
from ..errors import SceneError, UserError, clipped, shown
from ..formula_bounds import twin_comparison
from ..formula_inputs import inputs_for
from ..gl import programs
from ..gl.harness import Harness
from ..gl.programs import ShaderError, ShaderFiles
from ..gl.prototypes import signature
from ..gl.renderer import Renderer
from ..images import (data_uri, output_file, output_folder, png_bytes, write_atomically,
                      write_files)
from ..oracle.terms import FORMULAS
from ..scene import load_scene, read_toml
from .check import check_scene, heat_map

# The lecture's formulas in lighting.glsl, in the file's order, and the stage of
# lecture.TABLE each belongs to (its name and its slide there). power, unit_normal and
# shading_normal are helpers, not formulas of the lecture.
EXERCISES = {
    "ambient": "ambient", "f_radatten": "radial", "f_angatten": "angular",
    "diffuse": "diffuse", "reflection_R": "specular", "specular_phong": "specular",
    "halfway_H": "specular", "specular_blinn": "specular", "transmit": "transparency",
    "refraction_T": "refraction"}
# The exercise of illuminate.glsl, the sum over the lights: no twin grades it alone, the
# scenes do (lab new writes it only when --exercises names it)
SUM = "illuminate"
SUM_FILE = "illuminate.glsl"
POINTS = 10           # each exercise's and each scene's, as lab new writes lab.toml
MOST_POINTS = 1000    # what lab.toml may give one exercise or scene
MOST_SOURCE_BYTES = 1 << 20   # a submission's shader file (the package's lighting.glsl: 5 KB)
STAGE = "fragment"    # the harness's stage a student's function runs in
STUDENT_FILE = "lighting.glsl"
LAB_FILE = "lab.toml"
SHEET_FILE = "README.md"
LANGS = ("zh", "en")

# The scenes lab new writes, each the built-in scene (every stage but transparency) with its
# [render] table replaced: small enough to grade in seconds, large enough that the package's
# own shaders pass (every stage has pixels to compare).
SCENE_SIZE = 128
SCENES = {"phong.toml": "phong", "blinn.toml": "blinn"}   # file: its specular model
SCENE_FILES = (*SCENES, "glass.toml")
_RENDER_TABLE = re.compile(r"^\[render\]\n(?:(?!\[).*\n)*", re.MULTILINE)
GLASS_SCENE = f"""# A glass sphere in front of a wall: transparency and refraction (the built-in scene has
# neither). k_t blends the sphere's own light with the environment along the bent ray T.
ambient = 0.3

[render]
width = {SCENE_SIZE}
height = {SCENE_SIZE}
stages = ["ambient", "diffuse", "specular", "transparency", "refraction"]

[camera]
eye = [0.0, 0.0, 3.4]
fov_y = 45.0

[[light]]
type = "point"
position = [2.0, 2.0, 4.0]

[material.glass]
ka = 0.1
kd = [0.2, 0.3, 0.5]
ks = 0.8
ns = 60.0
kt = 0.6
eta = 1.5

[[object]]
mesh = "sphere"
material = "glass"
"""

# The sheet's own words; the formulas, names and stages are lighting.glsl's and lecture.py's.
SHEET = {
    "en": {
        "title": "Lab: the lighting model's formulas",
        "intro": ("Write each function marked TODO in `lighting.glsl`. The comment above it is "
                  "the lecture's formula; vectors are unit vectors, intensities and "
                  "coefficients RGB. Until you write it, a function returns 0."),
        "grade": "Grade your functions (from this folder):",
        "how": ("Each function is run on the GPU on more than 10,000 inputs and compared with "
                "the oracle's float64 value, within the error float32 allows; then the "
                "scenes of `lab.toml` are rendered with your shaders and compared pixel by "
                "pixel. The grader shows the first input where a function is wrong."),
        "points": "points", "formula": "Formula", "prototype": "Prototype",
        "scenes": "Scenes rendered with your shaders",
        "sum": "The sum over the lights, graded by the scenes",
    },
    "zh": {
        "title": "实验：光照模型的公式",
        "intro": ("在 `lighting.glsl` 中写出每个标有 TODO 的函数。函数上方的注释就是课上的公式；"
                  "向量都是单位向量，光强和系数都是 RGB。写好之前，函数返回 0。"),
        "grade": "评分（在本文件夹中运行）：",
        "how": ("每个函数在 GPU 上对一万多组输入运行，与 oracle 的 float64 结果比较，误差须在 "
                "float32 允许的范围内；然后用你的着色器渲染 `lab.toml` 中的场景，逐像素比较。"
                "评分会给出函数第一次出错的输入。"),
        "points": "分", "formula": "公式", "prototype": "函数原型",
        "scenes": "用你的着色器渲染的场景",
        "sum": "对所有光源求和（由场景评分）",
    },
}


# -- lighting.glsl's functions -------------------------------------------------------------

def _function_span(text: str, name: str) -> tuple[int, int]:
    """Where `name`'s definition, from its prototype to its closing brace, lies in `text`
    (lighting.glsl's functions start at the line's start and end with a line `}`)."""
    match = re.search(rf"^(?:float|vec[234]) {re.escape(name)}\([^)]*\) \{{$", text, re.MULTILINE)
    end = text.find("\n}", match.end()) if match else -1
    if end < 0:
        raise ValueError(f"lighting.glsl has no function {name}(...) {{ ... }}")
    return match.start(), end + 2


def file_of(name: str) -> str:
    """The shader file that holds the exercise `name`."""
    return SUM_FILE if name == SUM else STUDENT_FILE


def formula_comment(name: str) -> str:
    """The comment above `name` in the package's file (the slide's formula), as text; for the
    sum, with the sum itself from the file's first comment."""
    text = programs.chunk(file_of(name))
    start, _ = _function_span(text, name)
    lines = []
    for line in reversed(text[:start].splitlines()):
        if not line.startswith("//"):
            break
        lines.insert(0, line.removeprefix("//").strip())
    if name == SUM:
        lines.append(next(line.removeprefix("//").strip() for line in text.splitlines()
                          if line.startswith("//   I = ")))
    return " ".join(lines)


def prototype(name: str) -> str:
    sig = signature(name, programs.chunk(file_of(name)))
    return f"{sig.returns} {name}({', '.join(f'{t} {p}' for t, p in sig.params)})"


def stub(name: str) -> str:
    """A definition of `name` that compiles and returns 0, marked TODO, keeping the comments
    and the preprocessor's lines of the package's body: a comment says what a guard must do
    in a hard case (docs/numerics.md), which the grader's inputs include; the sum's `#if`s
    which kinds of light a program has."""
    returns = signature(name, programs.chunk(file_of(name))).returns
    zero = "0.0" if returns == "float" else f"{returns}(0.0)"
    kept = [line for line in packaged_function(name).splitlines()
            if line.lstrip().startswith(("//", "#"))]
    return "\n".join([f"{prototype(name)} {{", "    // TODO: write the formula in the comment "
                      "above (lighting-demo lab grade checks it)", *kept,
                      f"    return {zero};", "}"])


def with_function(text: str, name: str, definition: str) -> str:
    """`text` (a lighting.glsl) with the definition of `name` replaced by `definition`."""
    start, end = _function_span(text, name)
    return text[:start] + definition + text[end:]


def packaged_function(name: str) -> str:
    """The package's own definition of `name` (the solution)."""
    text = programs.chunk(file_of(name))
    start, end = _function_span(text, name)
    return text[start:end]


def stubbed(names, file: str = STUDENT_FILE) -> str:
    """The package's `file` with those of the functions `names` that it holds stubbed."""
    text = programs.chunk(file)
    for name in names:
        if file_of(name) == file:
            text = with_function(text, name, stub(name))
    return text


# -- lab new ------------------------------------------------------------------------------

def parse_exercises(text: str) -> tuple[str, ...]:
    """`--exercises diffuse,reflection_R`: a comma-separated choice of EXERCISES, in
    lighting.glsl's order."""
    names = [name.strip() for name in text.split(",") if name.strip()]
    unknown = [name for name in names if name not in (*EXERCISES, SUM)]
    if unknown or not names:
        raise UserError(f"--exercises {shown(text)}: " + (
            f"{shown(unknown[0])} is not an exercise" if unknown else "names no exercise")
            + f"; choose from {','.join((*EXERCISES, SUM))}")
    return tuple(name for name in (*EXERCISES, SUM) if name in names)


def lab_toml(names) -> str:
    exercises = "\n".join(f"{name} = {POINTS}" for name in names)
    files = ", ".join(f'"{name}"' for name in SCENE_FILES)
    return f"""# What `lighting-demo lab grade` grades, and the points of each.
#
# [exercises]: the functions of lighting.glsl that are exercises, each with its points,
# earned when the function agrees with the oracle on every input within the float32 bound
# (illuminate, the sum in illuminate.glsl: when every scene does).
# [scenes]: scene files rendered with the submission's shaders and compared with the oracle
# (as `lighting-demo check` does), each worth `points`; paths are relative to this folder.
# `lab grade --scenes FILE ...` adds scenes the students never see, each worth as much.

[exercises]
{exercises}

[scenes]
points = {POINTS}
files = [{files}]
"""


def sheet(names, lang: str) -> str:
    words = SHEET[lang]
    lines = [f"# {words['title']}", "", words["intro"], "", words["grade"], "",
             "```sh", "lighting-demo lab grade .", "```", "", words["how"], ""]
    for k, name in enumerate(names, start=1):
        title = words["sum"] if name == SUM else getattr(lecture.TABLE[EXERCISES[name]], lang)
        lines += [f"## {k}. `{name}`: {title} ({POINTS} {words['points']})", "",
                  f"{words['prototype']} ({file_of(name)}): `{prototype(name)}`", "",
                  f"{words['formula']}: {formula_comment(name)}", ""]
    lines += [f"## {words['scenes']}", ""]
    lines += [f"- `{name}`" for name in SCENE_FILES] + [""]
    return "\n".join(lines)


def lab_scenes() -> dict[str, str]:
    """The scene files lab new writes."""
    default = files("lighting_demo.scenes").joinpath("default.toml").read_text(encoding="utf-8")
    assert len(_RENDER_TABLE.findall(default)) == 1, "default.toml's [render] table moved"
    scenes = {}
    for name, specular in SCENES.items():
        table = (f"[render]\nwidth = {SCENE_SIZE}\nheight = {SCENE_SIZE}\nshading = \"phong\"\n"
                 f"specular = \"{specular}\"\nviewer = \"local\"\n\n")
        scenes[name] = _RENDER_TABLE.sub(table, default)
    scenes["glass.toml"] = GLASS_SCENE
    return scenes


def new(folder, *, exercises: tuple[str, ...] | None = None, lang: str = "zh",
        say=print) -> None:
    """Write a lab into `folder`, a new or empty folder (never over a student's work)."""
    names = tuple(EXERCISES) if exercises is None else exercises
    folder = output_folder(folder, "lab new")
    if folder.is_dir() and any(folder.iterdir()):
        raise UserError(f"lab new {folder}: the folder is not empty; a lab is written into a "
                        "new or empty folder (nothing is written over)")
    outputs = {STUDENT_FILE: stubbed(names), SHEET_FILE: sheet(names, lang),
               LAB_FILE: lab_toml(names), **lab_scenes()}
    if SUM in names:
        outputs[SUM_FILE] = stubbed(names, SUM_FILE)
    write_files(folder, {name: text.encode("utf-8") for name, text in outputs.items()})
    say(f"wrote {folder}: {', '.join(outputs)} ({len(names)} exercises: {', '.join(names)})")


# -- lab.toml -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Lab:
    folder: Path
    exercises: dict[str, float]      # function: points
    scene_points: float
    scenes: tuple[Path, ...]


def _points(path: Path, where: str, value) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not 0 <= value <= MOST_POINTS:
        raise SceneError(path, where, f"must be a number of points in [0, {MOST_POINTS}], got "
                                      f"{shown(value)}")
    return float(value)


def _folder(folder, what: str = "lab grade") -> Path:
    folder = Path(folder)
    if not folder.is_dir():
        raise UserError(f"{what} {folder}: " + ("is not a folder" if folder.exists()
                                               else "no such folder"))
    return folder


def read_lab(folder, what: str = "lab grade") -> Lab:
    """DIR/lab.toml, validated: each mistake one SceneError naming the file and field."""
    folder = _folder(folder, what)
    path = folder / LAB_FILE
    data = read_toml(path)
    for key in data:
        if key not in ("exercises", "scenes"):
            raise SceneError(path, clipped(key), "unknown key; allowed: exercises, scenes")
    exercises = data.get("exercises")
    if not isinstance(exercises, dict) or not exercises:
        raise SceneError(path, "exercises", "must be a table of function = points, at least "
                                            f"one of {', '.join(EXERCISES)}")
    for name, value in exercises.items():
        if name not in (*EXERCISES, SUM):
            raise SceneError(path, f"exercises.{clipped(name)}", "not an exercise; allowed: "
                                                               + ", ".join((*EXERCISES, SUM)))
        _points(path, f"exercises.{name}", value)
    scenes = data.get("scenes", {})
    if not isinstance(scenes, dict):
        raise SceneError(path, "scenes", "must be a table with points and files")
    for key in scenes:
        if key not in ("points", "files"):
            raise SceneError(path, f"scenes.{clipped(key)}", "unknown key; allowed: points, files")
    files = scenes.get("files", [])
    if not isinstance(files, list) or not all(isinstance(f, str) and f for f in files):
        raise SceneError(path, "scenes.files", f"must be a list of file names, got {shown(files)}")
    for name in files:   # the lab's own files, as a mesh's side files are the mesh's
        inside = (folder / name).resolve().is_relative_to(folder.resolve())
        if Path(name).is_absolute() or ".." in Path(name).parts or not inside:
            raise SceneError(path, "scenes.files", f"{shown(name)}: a scene of the lab is a "
                             f"file in its folder, named from there, without '..'")
    if SUM in exercises and not files:
        raise SceneError(path, f"exercises.{SUM}", "is graded by the scenes, and scenes.files "
                                                   "names none")
    return Lab(folder, {name: float(value) for name, value in exercises.items()},
               _points(path, "scenes.points", scenes.get("points", POINTS)),
               tuple(folder / f for f in files))


# -- lab grade ----------------------------------------------------------------------------

@dataclass
class Result:
    """One graded item, as Gradescope's results.json has a test."""
    name: str
    max_score: float
    passed: bool
    output: str
    image: np.ndarray | None = field(default=None, repr=False)   # a failing render's heat map

    @property
    def score(self) -> float:
        return self.max_score if self.passed else 0.0

    @property
    def first_line(self) -> str:
        """The output's verdict (a scene's stage sets follow it)."""
        return self.output.split("\n", 1)[0]


def _number(value: float) -> str:
    return f"{value:g}"


def _value(v) -> str:
    v = np.asarray(v, np.float64)
    text = [f"{float(e):.6g}" for e in v.ravel()]
    return text[0] if v.ndim == 0 else "(" + ", ".join(text) + ")"


def grade_function(harness: Harness, name: str, source: str) -> tuple[bool, str]:
    """`name` of the student's `source` against its NumPy twin on the harness's inputs."""
    def types(sig):   # a parameter renamed is the student's to choose
        return sig.returns, [type_ for type_, _ in sig.params]
    try:
        theirs = types(signature(name, source))
    except ValueError:
        theirs = None
    if theirs != types(signature(name)):
        return False, (f"{STUDENT_FILE} has no function {prototype(name)} {{ ... }}: keep the "
                       "prototype as the lab gives it")
    inputs = [np.asarray(x, np.float32) for x in inputs_for(name)]
    gpu = harness.run(name, inputs, STAGE, source)
    expected = FORMULAS[name](*[x.astype(np.float64) for x in inputs])
    c = twin_comparison(name, inputs, gpu, expected)
    rows = c.failing_rows
    if not rows.any():
        return True, f"within the float32 bound on all {len(rows):,} inputs"
    row = int(np.argmax(rows))
    return False, (f"wrong on {int(rows.sum()):,} of {len(rows):,} inputs; the first: "
                   f"{name}({c.inputs_at(row)}) returned {_value(c.gpu[row])}; expected "
                   f"{_value(c.expected[row])}, within {_value(c.tolerance[row])} (the float32 "
                   f"bound). The formula: {formula_comment(name)}")


def scene_names(paths) -> list[str]:
    """Each scene's test name: its file's name, with as many of its folders before it as
    tell it from another scene of the same name (hidden/a/phong.toml, hidden/b/phong.toml)."""
    paths = [Path(p).absolute() for p in paths]
    names = []
    for path in paths:
        k = 1
        while k < len(path.parts) and any(
                other != path and other.parts[-k:] == path.parts[-k:] for other in paths):
            k += 1
        names.append("scene " + "/".join(path.parts[-k:]))
    return names


def grade_scene(name: str, scene, shaders: ShaderFiles, backend) -> Result:
    try:
        with Renderer(scene.render.width, scene.render.height, backend=backend,
                      shaders=shaders) as renderer:
            report = check_scene(renderer, scene)
    except UserError as exc:   # the student's shaders do not build
        return Result(name, 0.0, False, str(exc))
    if report.passed:
        return Result(name, 0.0, True, "within the bound in every stage set: " + ", ".join(
            c.label for c in report.comparisons))
    lines = ([f"NOT within the bound: {report.findings[0]}"]
             + [c.summary() for c in report.comparisons] + [f"  {line}" for line in report.findings])
    return Result(name, 0.0, False, "\n".join(lines), heat_map(report.first_failure))


def grade_submission(lab: Lab, scenes, backend=None) -> list[Result]:
    """Every exercise, then every scene ((path, Scene) pairs), of the submission in
    lab.folder."""
    results = [Result(name, points, False, "") for name, points in lab.exercises.items()]
    own = lab.folder / STUDENT_FILE
    try:
        if not own.is_file():
            raise UserError(f"{own}: no such file; the submission is the lab's {STUDENT_FILE} "
                            "with its functions written")
        for name in programs.packaged_names():
            path = lab.folder / name
            if path.is_file() and path.stat().st_size > MOST_SOURCE_BYTES:
                raise UserError(f"{path}: {path.stat().st_size:,} bytes; a shader file of a "
                                f"submission has at most {MOST_SOURCE_BYTES:,}")
        shaders = ShaderFiles(lab.folder)
        source = shaders.text(STUDENT_FILE)
    except UserError as exc:   # the submission's files: each item fails, told why
        return _all_failed(results, lab, scenes, str(exc))
    with Renderer(1, 1, backend=backend) as renderer:
        harness = Harness(renderer.ctx, label=shaders.label)
        try:
            for result in results:
                if result.name == SUM:
                    continue   # below, by the scenes
                try:
                    result.passed, result.output = grade_function(harness, result.name, source)
                except ShaderError as exc:   # every function, where lighting.glsl is wrong
                    result.output = str(shaders.compile_error("the harness", str(exc)))
                except RuntimeError as exc:   # a point that never landed (a discard)
                    result.output = f"could not be run: {exc}"
        finally:
            harness.release()
    rendered = []
    for name, (_, scene) in zip(scene_names(p for p, _ in scenes), scenes):
        rendered.append(grade_scene(name, scene, shaders, backend))
        rendered[-1].max_score = lab.scene_points
    for result in results:
        if result.name == SUM:
            failed = next((r for r in rendered if not r.passed), None)
            result.passed = failed is None
            result.output = ("every scene within the bound" if failed is None else
                             f"{failed.name}: {failed.first_line}")
    return results + rendered


def _all_failed(results, lab, scenes, why: str) -> list[Result]:
    return [Result(r.name, r.max_score, False, why) for r in results] + [
        Result(name, lab.scene_points, False, why)
        for name in scene_names(path for path, _ in scenes)]


def gradescope(results: list[Result]) -> dict:
    """Gradescope's results.json: the total, and each item as a test."""
    score = sum(r.score for r in results)
    return {"score": score,
            "output": f"{_number(score)} of {_number(sum(r.max_score for r in results))} points",
            "tests": [{"name": r.name, "score": r.score, "max_score": r.max_score,
                       "status": "passed" if r.passed else "failed", "output": r.output}
                      for r in results]}


def report_html(folder: Path, results: list[Result]) -> str:
    total = gradescope(results)["output"]
    rows = []
    for r in results:
        image = "" if r.image is None else (
            '<p>error/bound of the failing render (cyan: outside the bound)</p><img src="'
            f'{data_uri(png_bytes(r.image, display=None))}" width="256">')   # false colour
        rows.append(f"<h2>{html.escape(r.name)}: {_number(r.score)} / {_number(r.max_score)}"
                    f"</h2>\n<pre>{html.escape(r.output)}</pre>{image}")
    return (f"<!doctype html>\n<meta charset=\"utf-8\">\n<title>{html.escape(str(folder))}"
            f"</title>\n<h1>{html.escape(str(folder))}: {total}</h1>\n" + "\n".join(rows) + "\n")


def grade(folder, *, lab_folder=None, json_out=None, html_out=None, scenes=(), backend=None,
          say=print) -> bool:
    """Grade the submission in `folder` by its lab.toml, or by `lab_folder`'s (the teacher's
    copy: its exercises, points and scenes)."""
    lab = read_lab(folder) if lab_folder is None else read_lab(lab_folder, "--lab")
    if lab_folder is not None:
        lab = replace(lab, folder=_folder(folder))
    paths = lab.scenes + tuple(Path(p) for p in scenes)
    loaded = [(path, load_scene(path)) for path in paths]   # every scene checked first
    outputs = {}
    if json_out is not None:
        outputs[output_file(json_out, "--json", ".json", inputs=paths)] = "json"
    if html_out is not None:
        outputs[output_file(html_out, "--html", ".html", inputs=paths)] = "html"
    results = grade_submission(lab, loaded, backend)
    for r in results:   # each item's first line; a scene's stage sets are in --json, --html
        say(f"{r.name}: {_number(r.score)}/{_number(r.max_score)}: {r.first_line}")
    data = gradescope(results)
    for path, kind in outputs.items():
        text = (json.dumps(data, indent=2, ensure_ascii=False) + "\n" if kind == "json"
                else report_html(lab.folder, results))
        write_atomically(path, text.encode("utf-8"))
        say(f"wrote {path}")
    say(f"score: {data['output']}")
    return all(r.passed for r in results)
