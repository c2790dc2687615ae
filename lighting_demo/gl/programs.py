"""GLSL program variants: the preamble built from Features, the chunks from shaders/, a cache.

A variant's source is `#version 330 core`, one `#define` per Features name, then the stage's
file with its `#include "chunk"` lines replaced by the chunks (each once). A `#line` before
each chunk makes the compiler's messages point at the right file, which `ShaderError` names;
one after it, and after each `#else`/`#elif`/`#endif`, at the right line.
The files are the package's, or a folder's of the user's in their place (`ShaderFiles`).
"""
from __future__ import annotations

import os
import re
from collections import OrderedDict
from functools import lru_cache
from importlib.resources import files
from pathlib import Path, PurePosixPath

import moderngl

from ..errors import UserError
from ..features import DEFINE_NAMES, Features
from ..interrupts import deferred

VERSION = "#version 330 core"
# Which files make each program; stages absent from a program are None.
PROGRAMS = {
    "phong": ("phong.vert", None, "phong.frag"),
    "gouraud": ("gouraud.vert", None, "gouraud.frag"),
    "flat": ("flat.vert", "flat.geom", "flat.frag"),
    # the benchmark's baselines (Renderer.render_baseline)
    "passthrough": ("passthrough.vert", None, "passthrough.frag"),
    "naive_phong": ("phong.vert", None, "naive_phong.frag"),
    # the transparency stage's full-screen passes (gl/renderer.py)
    "composite": ("screen.vert", None, "composite.frag"),
    "present": ("screen.vert", None, "present.frag"),
    # the live window's display transform (gl/display_pass.py), text and light markers
    # (gl/overlay.py)
    "display": ("screen.vert", None, "display.frag"),
    "overlay": ("screen.vert", None, "overlay.frag"),
    "marker": ("marker.vert", None, "marker.frag"),
}
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# Source N's lines are numbered from N·LINE_BASE + 1, so that the line alone names the file:
# Mesa gives an error inside an expression source number 0 whatever the #line said.
LINE_BASE = 100_000
SHADER_SUFFIXES = (".glsl", ".vert", ".geom", ".frag")   # the package's shader files
_BRANCH_END = re.compile(r"^\s*#\s*(?:else|elif|endif)\b")
# illuminate.glsl's sum over one kind of light, a one-line loop up to a light count:
#   for (int i = 0; i < NUM_POINT_LIGHTS; ++i) I += point_light(i, P, N, V);
_LIGHT_LOOP = re.compile(r"^([ \t]*)for \(int i = 0; i < (NUM_[A-Z]+_LIGHTS); \+\+i\) ([^{}\n]*;)$",
                         re.MULTILINE)
RUN = 4  # lights per loop in a variant (split_light_loops)


class ShaderError(RuntimeError):
    """A GLSL compile or link error, with file names in place of source-string numbers."""


@lru_cache(maxsize=None)
def chunk(name: str) -> str:
    """The text of one file of shaders/ (installed as the package lighting_demo.shaders)."""
    return files("lighting_demo.shaders").joinpath(name).read_text(encoding="utf-8")


def package_folder() -> str:
    """Where the package's shaders are read from (in an editable install, the checkout's)."""
    return str(files("lighting_demo.shaders"))


@lru_cache(maxsize=None)
def packaged_names() -> tuple[str, ...]:
    return tuple(sorted(f.name for f in files("lighting_demo.shaders").iterdir()
                        if f.name.endswith(SHADER_SUFFIXES)))


class ShaderFiles:
    """Where the programs' files are read: the package's shaders/, or a folder of the user's
    (`--shaders DIR`) whose files replace the package's of the same name, every other file
    being the package's. An #include resolves in the folder first, then in the package.

    Every file the programs include is found and read when this is made: a mistake in the
    folder is named before any work, and every program built from one ShaderFiles is built
    from one text (an edit made later takes effect in a new Renderer)."""

    def __init__(self, folder: str | os.PathLike | None = None):
        self.folder = None if folder is None else os.fspath(folder)   # as the user typed it
        self._texts: dict[str, str] = {}   # every file the programs include, by name
        self._own: list[str] = []   # those read from the user's folder
        if self.folder is not None:
            self._root = self._check_folder()
        for stages in PROGRAMS.values():
            for name in filter(None, stages):
                expand(name, self)

    def _check_folder(self) -> Path:
        folder = Path(self.folder)
        if not folder.is_dir():
            raise UserError(f"--shaders {self.folder}: " + (
                "is not a folder" if os.path.lexists(folder) else "no such folder"))
        if not any(os.path.lexists(folder / name) for name in packaged_names()):
            raise UserError(f"--shaders {self.folder}: holds none of the package's shader "
                            f"files; expected one or more of {', '.join(packaged_names())}")
        return folder.resolve()

    def text(self, name: str, included_by: tuple[str, int] | None = None) -> str:
        """The text of the file `name`, included at (file name, line) `included_by`."""
        if name in self._texts:
            return self._texts[name]
        path = None if self.folder is None else self._find(name, included_by)
        if path is None:
            self._texts[name] = chunk(name)
            return self._texts[name]
        try:
            self._texts[name] = Path(path).read_text(encoding="utf-8")
        except (OSError, UnicodeDecodeError) as exc:
            why = exc.strerror if isinstance(exc, OSError) else "it is not UTF-8 text"
            raise UserError(f"{path}: cannot read the shader file ({why})") from None
        self._own.append(name)
        return self._texts[name]

    def _find(self, name: str, included_by: tuple[str, int] | None) -> str | None:
        """The folder's file `name`, or None where the package's is used."""
        path = os.path.join(self.folder, name)   # as the user typed the folder
        where = (f"{self.label(included_by[0])}: line {included_by[1]}: #include \"{name}\""
                 if included_by else path)
        if PurePosixPath(name).is_absolute() or ".." in PurePosixPath(name).parts:
            raise UserError(f"{where} names a file outside --shaders {self.folder}; an "
                            "#include names a file in that folder or one of the package's")
        if os.path.lexists(path):
            target = Path(path).resolve()
            if not target.is_relative_to(self._root):
                raise UserError(f"{where}: {path} is a link leading outside --shaders "
                                f"{self.folder} (to {target}); put the file itself in the "
                                "folder")
            return path
        if name in packaged_names():
            return None
        raise UserError(f"{where}: no such file in --shaders {self.folder}, nor among the "
                        "package's shaders")

    def own(self, name: str) -> bool:
        """Whether `name` is read from the user's folder."""
        return name in self._own

    def label(self, name: str) -> str:
        """The file as messages name it: its path in the user's folder as typed, else its
        name among the package's shaders."""
        return os.path.join(self.folder, name) if self.own(name) else name

    @property
    def where(self) -> str:
        """Which copy of the shaders is used, for `render --explain` and `check`: the user's
        files that differ from the package's (a whole copied folder names only those)."""
        package = f"the package's, {package_folder()}"
        if self.folder is None:
            return package
        changed = [self.label(name) for name in self._own
                   if name not in packaged_names() or self._texts[name] != chunk(name)]
        if not changed:
            return f"--shaders {self.folder}: no file differs from the package's; {package}"
        return ", ".join(changed) + f"; every other file as {package}"

    def compile_error(self, program: str, message: str) -> UserError:
        """A failed build of a program that uses a file of the user's, as one line: the file
        and line of the compiler's first error, and what it says."""
        errors = [line.strip() for line in message.splitlines() if "error" in line]
        first = re.match(r"(.+?):(\d+)\(\d+\): (?:error: )?(.*)", errors[0]) if errors else None
        if first is None:   # a link error names no line
            what = errors[0] if errors else message.strip().splitlines()[-1]
            return UserError(f"--shaders {self.folder}: the {program} program does not build: "
                             f"{what}")
        file, line, what = first.groups()
        if file not in map(self.label, self._own):
            file = f"{file} (the package's, built with --shaders {self.folder})"
        return UserError(f"{file}: line {line}: GLSL compile error: {what}")


def expand(name: str, shaders: ShaderFiles | None = None) -> tuple[str, list[str]]:
    """A file with its includes spliced in (each once), and the file of each source number."""
    shaders = ShaderFiles() if shaders is None else shaders
    names: list[str] = []

    def splice(current: str, included_by: tuple[str, int] | None = None) -> str:
        names.append(current)
        number = len(names) - 1
        first = number * LINE_BASE   # the line before the file's first
        out = [f"#line {first + 1} {number}"]
        for line_number, line in enumerate(shaders.text(current, included_by).splitlines(),
                                           start=1):
            included = _INCLUDE.match(line)
            if not included:
                out.append(line)
                # an #include in a block the preprocessor skips has its `#line`s skipped
                # too: after the block's end, say again where this file is
                if _BRANCH_END.match(line):
                    out.append(f"#line {first + line_number + 1} {number}")
                continue
            if included.group(1) not in names:
                out.append(splice(included.group(1), (current, line_number)))
            out.append(f"#line {first + line_number + 1} {number}")
        return "\n".join(out)

    return splice(name), names


def split_light_loops(source: str, defines: dict[str, int | str]) -> str:
    """Each light loop whose count is a constant split into runs of at most RUN lights, each
    its own loop with constant bounds, all on the loop's own line (the lines after it keep
    their numbers, so the `#line` directives stay true):
        for (int i = 0; i < 4; ++i) I += point_light(i, P, N, V); for (int i = 4; i < 6; ...

    Mesa's compiler unrolls a loop only while its trip count times its body stays small, and
    a loop it keeps made every light cost about 1.7 times as much on llvmpipe (from 10 point
    lights or 8 spotlights in one loop); a run of 4 lights of any kind is unrolled. Only the
    runs the count needs are written: runs past it, left to Mesa's loop passes as empty
    loops, made the depth-peeling Phong variant take a minute to compile, and written out
    light by light it took four times as long to compile as in runs. The uber-shader, whose
    counts are uniforms (their names, in `defines`), keeps the one loop: split at bounds
    known only at run time, its lights cost four times as much.
    """
    def split(loop: re.Match) -> str:
        indent, name, body = loop.groups()
        count = defines.get(name)
        if not isinstance(count, int):
            return loop[0]
        return indent + " ".join(f"for (int i = {first}; i < {min(count, first + RUN)}; ++i) {body}"
                                 for first in range(0, count, RUN))
    return _LIGHT_LOOP.sub(split, source)


def preamble(defines: dict[str, int | str]) -> str:
    """`#version`, then one `#define` per name; a name whose value is a uniform's name (the
    uber-shader) gets that uniform declared first."""
    unknown = sorted(set(defines) - DEFINE_NAMES)
    if unknown:  # a misspelt name would silently select the wrong code
        raise ValueError(f"unknown shader defines: {', '.join(unknown)}")
    lines = [VERSION]
    for name, value in defines.items():
        if isinstance(value, str):
            lines.append(f"uniform int {value};")
        lines.append(f"#define {name} {value}")
    return "\n".join(lines)


def program_source(program: str, defines: dict[str, int], shaders: ShaderFiles | None = None
                   ) -> dict[str, tuple[str, list[str]]]:
    """{'vertex_shader': (source, file names), ...} for moderngl's ctx.program."""
    head = preamble(defines)
    sources = {}
    for stage, name in zip(("vertex_shader", "geometry_shader", "fragment_shader"),
                           PROGRAMS[program]):
        if name is not None:
            body, names = expand(name, shaders)
            sources[stage] = (head + "\n" + split_light_loops(body, defines), names)
    return sources


def build(ctx: moderngl.Context, program: str, defines: dict[str, int],
          shaders: ShaderFiles | None = None) -> moderngl.Program:
    """The program, or ShaderError: a UserError where it uses a file of the user's folder
    (their code, not ours)."""
    shaders = ShaderFiles() if shaders is None else shaders
    sources = program_source(program, defines, shaders)
    try:
        with deferred():   # moderngl's C code calls Python here: an exception would crash it
            return ctx.program(**{stage: text for stage, (text, _) in sources.items()})
    except moderngl.Error as exc:
        message = name_files(str(exc), sources, shaders.label)
    if any(shaders.own(name) for _, names in sources.values() for name in names):
        raise shaders.compile_error(program, message)
    raise ShaderError(f"{program} program failed to build:\n" + message)


def name_files(message: str, sources, label) -> str:
    """Mesa writes `N:line(col)`: put the chunk's file (as `label` names it) and its own line
    in their place."""
    names = next((names for stage, (_, names) in sources.items() if stage in message),
                 next(iter(sources.values()))[1])

    def place(match) -> str:
        number, line = divmod(int(match[2]), LINE_BASE)
        return f"{label(names[number])}:{line}" if number < len(names) else match[0]
    return re.sub(r"(?m)^(\d+):(\d+)", place, message)


class ProgramCache:
    """Program variants keyed by Features, least recently used released beyond `capacity`.
    All are built from one ShaderFiles, whose text is fixed: no two texts' variants mix."""

    def __init__(self, ctx: moderngl.Context, capacity: int = 32,
                 shaders: ShaderFiles | None = None):
        self.ctx, self.capacity = ctx, capacity
        self.shaders = ShaderFiles() if shaders is None else shaders
        self._programs: OrderedDict[Features, moderngl.Program] = OrderedDict()
        self.builds = 0  # how many variants were compiled (the cache's misses)

    def get(self, features: Features) -> tuple[moderngl.Program, Features | None]:
        """The variant for `features`, and the Features of a variant evicted to make room."""
        if features in self._programs:
            self._programs.move_to_end(features)
            return self._programs[features], None
        program = build(self.ctx, features.shading, features.defines(), self.shaders)
        self.builds += 1
        self._programs[features] = program
        evicted = None
        if len(self._programs) > self.capacity:
            evicted, old = self._programs.popitem(last=False)
            old.release()
        return program, evicted

    def __len__(self) -> int:
        return len(self._programs)

    def release(self) -> None:
        for program in self._programs.values():
            program.release()
        self._programs.clear()
