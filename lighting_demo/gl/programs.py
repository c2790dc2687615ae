"""GLSL program variants: the preamble built from Features, the chunks from shaders/, a cache.

A variant's source is `#version 330 core`, one `#define` per Features name, then the stage's
file with its `#include "chunk"` lines replaced by the chunks (each once). A `#line` before
each chunk makes the compiler's messages point at the right file, which `ShaderError` names.
"""
from __future__ import annotations

import re
from collections import OrderedDict
from functools import lru_cache
from importlib.resources import files

import moderngl

from ..features import DEFINE_NAMES, Features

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
}
_INCLUDE = re.compile(r'^\s*#include\s+"([^"]+)"\s*$')
# Source N's lines are numbered from N·LINE_BASE + 1, so that the line alone names the file:
# Mesa gives an error inside an expression source number 0 whatever the #line said.
LINE_BASE = 100_000


class ShaderError(RuntimeError):
    """A GLSL compile or link error, with file names in place of source-string numbers."""


@lru_cache(maxsize=None)
def chunk(name: str) -> str:
    """The text of one file of shaders/ (installed as the package lighting_demo.shaders)."""
    return files("lighting_demo.shaders").joinpath(name).read_text(encoding="utf-8")


def expand(name: str) -> tuple[str, list[str]]:
    """A file with its includes spliced in (each once), and the file of each source number."""
    names: list[str] = []

    def splice(current: str) -> str:
        names.append(current)
        number = len(names) - 1
        first = number * LINE_BASE   # the line before the file's first
        out = [f"#line {first + 1} {number}"]
        for line_number, line in enumerate(chunk(current).splitlines(), start=1):
            included = _INCLUDE.match(line)
            if not included:
                out.append(line)
                continue
            if included.group(1) not in names:
                out.append(splice(included.group(1)))
            out.append(f"#line {first + line_number + 1} {number}")
        return "\n".join(out)

    return splice(name), names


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


def program_source(program: str, defines: dict[str, int]) -> dict[str, tuple[str, list[str]]]:
    """{'vertex_shader': (source, file names), ...} for moderngl's ctx.program."""
    head = preamble(defines)
    sources = {}
    for stage, name in zip(("vertex_shader", "geometry_shader", "fragment_shader"),
                           PROGRAMS[program]):
        if name is not None:
            body, names = expand(name)
            sources[stage] = (head + "\n" + body, names)
    return sources


def build(ctx: moderngl.Context, program: str, defines: dict[str, int]) -> moderngl.Program:
    sources = program_source(program, defines)
    try:
        return ctx.program(**{stage: text for stage, (text, _) in sources.items()})
    except moderngl.Error as exc:
        raise ShaderError(f"{program} program failed to build:\n" + _name_files(str(exc), sources)) from None


def _name_files(message: str, sources) -> str:
    """Mesa writes `N:line(col)`: put the chunk's file name and its own line in their place."""
    names = next((names for stage, (_, names) in sources.items() if stage in message),
                 next(iter(sources.values()))[1])

    def place(match) -> str:
        number, line = divmod(int(match[2]), LINE_BASE)
        return f"{names[number]}:{line}" if number < len(names) else match[0]
    return re.sub(r"(?m)^(\d+):(\d+)", place, message)


class ProgramCache:
    """Program variants keyed by Features, least recently used released beyond `capacity`."""

    def __init__(self, ctx: moderngl.Context, capacity: int = 32):
        self.ctx, self.capacity = ctx, capacity
        self._programs: OrderedDict[Features, moderngl.Program] = OrderedDict()
        self.builds = 0  # how many variants were compiled (the cache's misses)

    def get(self, features: Features) -> tuple[moderngl.Program, Features | None]:
        """The variant for `features`, and the Features of a variant evicted to make room."""
        if features in self._programs:
            self._programs.move_to_end(features)
            return self._programs[features], None
        program = build(self.ctx, features.shading, features.defines())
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
