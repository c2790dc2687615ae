"""Run one function of shaders/lighting.glsl on N inputs and read the results back exactly.

The dEQP ShaderExecutor idea, for the per-formula tier of tests (tier 2 of docs/checking.md):

- fragment stage: one GL_POINTS point per input, each on its own pixel of an RGBA32F
  framebuffer; a trivial vertex shader hands the inputs on in `flat` varyings and the fragment
  shader calls the function. Alpha carries the vertex index, so a point that missed its pixel
  (a gap or a duplicate) is caught rather than read as a result.
- vertex stage: the vertex shader calls the function and transform feedback captures it.

The wrapper shader is generated from the function's prototype, parsed out of the very text
the renderer compiles (`programs.expand("lighting.glsl")`); `source=` replaces that text,
so a test can hand in a deliberately broken copy, or (`with_functions`) one with an extra
function appended, e.g. a wrapper of GLSL's refract() to run on the same inputs.

`Harness.check()` runs a function and hands its results to
`formula_bounds.compare_with_twin()`, which checks them against the float64 NumPy twin within
a bound derived from float32 precision.
"""
from __future__ import annotations

import math

import moderngl
import numpy as np

from ..formula_bounds import compare_with_twin
from ..interrupts import deferred
from . import programs
from .programs import ShaderError
from .prototypes import COMPONENTS, Signature, signature

STAGES = ("fragment", "vertex")
WIDTH = 256  # framebuffer width of the fragment stage; the height is ceil(N / WIDTH)
# the wrapper's #line source numbers, numbered as programs.py numbers a program's files
# (source N from line N·LINE_BASE + 1), so that a compile error names its file and line
_SOURCE_NAMES = ["lighting.glsl", "harness"]
_HARNESS_LINE = f"#line {programs.LINE_BASE + 1} 1"


# -- the function's source ----------------------------------------------------------------

def lighting_source(source: str | None = None) -> str:
    """lighting.glsl as the renderer splices it (or `source` in its place), with #line 1 0."""
    return programs.expand("lighting.glsl")[0] if source is None else "#line 1 0\n" + source


def with_functions(extra: str, source: str | None = None) -> str:
    """lighting.glsl (or `source`) with the GLSL functions `extra` appended: a `source=` for
    running, through the same machinery, a function that is not a lecture formula, such as a
    wrapper of a built-in on the same inputs (`refract(-V, N, eta_i / eta_r)`)."""
    return (programs.chunk("lighting.glsl") if source is None else source) + "\n" + extra


# -- the GPU side --------------------------------------------------------------------------

class Harness:
    """`Harness(ctx).run("diffuse", [kd, Il, NoL], stage="vertex")` → float32 results.

    Programs are cached per (function, stage, source) and released by `release()`; every
    other GL object lives for one run only. A compile error names lighting.glsl as `label`
    calls it (a student's copy: its path).
    """

    def __init__(self, ctx: moderngl.Context, width: int = WIDTH, label=str):
        self.ctx, self.width, self.label = ctx, width, label
        self._programs: dict[tuple[str, str, str | None], moderngl.Program] = {}

    def run(self, name: str, inputs, stage: str = "fragment", source: str | None = None) -> np.ndarray:
        """`name` evaluated on each row of `inputs` (one array per argument, float32, rows
        broadcast against each other; a vecN argument has a last axis of N). Returns float32,
        shaped like the rows (plus a last axis for a vector result)."""
        if stage not in STAGES:
            raise ValueError(f"stage {stage!r}: allowed {', '.join(STAGES)}")
        sig = signature(name, source)
        columns, rows = _columns(sig, inputs)
        n = math.prod(rows)
        if n == 0:
            return np.zeros(rows + ((sig.components,) if sig.components > 1 else ()), np.float32)
        with self.ctx:
            program = self._program(sig, stage, source)
            buffers = [self.ctx.buffer(column.tobytes()) for column in columns]
            # an input the function ignores is optimised out of the program: bind only the rest
            content = [(buffer, f"{COMPONENTS[type_]}f", f"in_{pname}")
                       for buffer, (type_, pname) in zip(buffers, sig.params) if f"in_{pname}" in program]
            vao = self.ctx.vertex_array(program, content)
            try:
                run = self._fragment if stage == "fragment" else self._vertex
                result = run(program, vao, n, sig.components)
            finally:
                vao.release()
                for buffer in buffers:
                    buffer.release()
            error = self.ctx.error
        if error != "GL_NO_ERROR":
            raise RuntimeError(f"harness: {name} ({stage} stage) left {error}")
        return result.reshape(rows + ((sig.components,) if sig.components > 1 else ()))

    def check(self, name: str, inputs, twin, stage: str = "fragment",
              source: str | None = None) -> float:
        """run() then compare_with_twin() against `twin` (the NumPy function) on the same
        float32 inputs."""
        inputs = [np.asarray(x, np.float32) for x in inputs]
        gpu = self.run(name, inputs, stage, source)
        expected = twin(*[x.astype(np.float64) for x in inputs])
        return compare_with_twin(name, inputs, gpu, expected, stage=stage)

    def _fragment(self, program, vao, n: int, k: int) -> np.ndarray:
        ctx = self.ctx
        width = min(self.width, n)
        height = -(-n // width)
        target = ctx.renderbuffer((width, height), 4, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[target])
        scope = ctx.scope(fbo, enable_only=moderngl.NOTHING)  # no blending/depth; restored after
        try:
            with scope:
                fbo.clear(0.0, 0.0, 0.0, -1.0)  # alpha -1: no point landed on this pixel
                ctx.point_size = 1.0
                program["u_size"] = (width, height)
                vao.render(moderngl.POINTS, vertices=n)
                # row 0 of the readback is GL's bottom row, where point 0 sits: no flip
                pixels = np.frombuffer(fbo.read(components=4, dtype="f4"), np.float32)
        finally:
            for resource in (scope, fbo, target):
                resource.release()
        pixels = pixels.reshape(-1, 4)[:n]
        if not np.array_equal(pixels[:, 3], np.arange(n, dtype=np.float32)):
            missed = int(np.argmax(pixels[:, 3] != np.arange(n)))
            raise RuntimeError(f"harness: pixel {missed} holds point {pixels[missed, 3]:g}, "
                               "not its own (points must land one per pixel)")
        return pixels[:, :k].copy()

    def _vertex(self, program, vao, n: int, k: int) -> np.ndarray:
        ctx = self.ctx
        out = ctx.buffer(reserve=n * k * 4)
        # nothing is rasterised, but a draw still needs a complete framebuffer bound (an EGL
        # context without a surface has none: GL_INVALID_FRAMEBUFFER_OPERATION)
        target = ctx.renderbuffer((1, 1), 4, dtype="f4")
        fbo = ctx.framebuffer(color_attachments=[target])
        scope = ctx.scope(fbo, enable_only=moderngl.NOTHING)
        try:
            with scope:
                vao.transform(out, mode=moderngl.POINTS, vertices=n)
            return np.frombuffer(out.read(), np.float32).reshape(n, k).copy()
        finally:
            for resource in (scope, fbo, target, out):
                resource.release()

    def _program(self, sig: Signature, stage: str, source: str | None) -> moderngl.Program:
        key = (sig.name, stage, source)
        if key not in self._programs:
            shaders = wrapper_source(sig, stage, source)
            try:
                with deferred():   # moderngl calls Python from C here (see interrupts.py)
                    self._programs[key] = (self.ctx.program(**shaders, varyings=["result"])
                                           if stage == "vertex" else self.ctx.program(**shaders))
            except moderngl.Error as exc:
                sources = {stage: (text, _SOURCE_NAMES) for stage, text in shaders.items()}
                message = programs.name_files(str(exc), sources, self.label)
                raise ShaderError(f"harness for {sig.name} ({stage} stage) failed to build:\n"
                                  + message) from None
        return self._programs[key]

    def release(self) -> None:
        with self.ctx:
            for program in self._programs.values():
                program.release()
        self._programs.clear()

    def __enter__(self) -> "Harness":
        return self

    def __exit__(self, *exc) -> None:
        self.release()


def wrapper_source(sig: Signature, stage: str, source: str | None = None) -> dict[str, str]:
    """{'vertex_shader': ..., 'fragment_shader': ...} calling `sig.name` on the inputs."""
    lighting = lighting_source(source)
    pad = ", 0.0" * (3 - sig.components)  # the fragment stage writes vec4(result, pad, index)
    attributes = "\n".join(f"in {type_} in_{pname};" for type_, pname in sig.params)
    if stage == "vertex":
        call = f"{sig.name}({', '.join(f'in_{p}' for _, p in sig.params)})"
        vertex = (f"{programs.VERSION}\n{lighting}\n{_HARNESS_LINE}\n{attributes}\n"
                  f"out {sig.returns} result;\n"
                  f"void main() {{\n    result = {call};\n}}\n")
        return {"vertex_shader": vertex}
    flat_out = "\n".join(f"flat out {type_} v_{pname};" for type_, pname in sig.params)
    flat_in = "\n".join(f"flat in {type_} v_{pname};" for type_, pname in sig.params)
    copies = "\n".join(f"    v_{p} = in_{p};" for _, p in sig.params)
    call = f"{sig.name}({', '.join(f'v_{p}' for _, p in sig.params)})"
    vertex = f"""{programs.VERSION}
{_HARNESS_LINE}
uniform vec2 u_size;  // framebuffer width and height in pixels
{attributes}
{flat_out}
flat out float v_index;
void main() {{
{copies}
    v_index = float(gl_VertexID);
    // point i on the centre of pixel (i % width, i / width)
    int width = int(u_size.x);
    vec2 centre = vec2(gl_VertexID % width, gl_VertexID / width) + 0.5;
    gl_Position = vec4(2.0 * centre / u_size - 1.0, 0.0, 1.0);
}}
"""
    fragment = f"""{programs.VERSION}
{lighting}
{_HARNESS_LINE}
{flat_in}
flat in float v_index;
out vec4 f_result;
void main() {{
    f_result = vec4({call}{pad}, v_index);
}}
"""
    return {"vertex_shader": vertex, "fragment_shader": fragment}


def _columns(sig: Signature, inputs) -> tuple[list[np.ndarray], tuple[int, ...]]:
    """One contiguous float32 (n, components) array per argument, and the shape of the rows."""
    if len(inputs) != len(sig.params):
        names = ", ".join(p for _, p in sig.params)
        raise TypeError(f"{sig.name}({names}) takes {len(sig.params)} inputs, got {len(inputs)}")
    arrays, shapes = [], []
    for (type_, pname), value in zip(sig.params, inputs):
        array, k = np.asarray(value, np.float32), COMPONENTS[type_]
        if k > 1 and array.shape[-1:] != (k,):
            raise ValueError(f"{sig.name}: {pname} is a {type_}, so its last axis must be {k}")
        arrays.append((array, k))
        shapes.append(array.shape[:-1] if k > 1 else array.shape)
    rows = np.broadcast_shapes(*shapes)
    columns = [np.ascontiguousarray(np.broadcast_to(a, rows + ((k,) if k > 1 else ())).reshape(-1, k))
               for a, k in arrays]
    return columns, rows
