"""A seeded fuzzer of the command line: each case is one `lighting-demo` process, made from
(seed, number) alone, so that a case found once is found again on any machine.

The cases take turns at six kinds of attack:

- `grammar`: a shipped scene, parsed, with one to three of its keys deleted, renamed, repeated
  or given another value (another type, a number at float32's edges, an array nested hundreds
  deep, a string of megabytes);
- `bytes`: a shipped scene's text cut short, with bytes put in or taken out, or re-encoded;
- `mesh`: a scene whose mesh is a file of each format trimesh reads (OBJ with its `.mtl` and
  texture, PLY, STL, OFF, GLB, glTF with its buffers), lying or broken, and side files that are
  missing, empty, folders, pipes, links to devices, or named by an output;
- `output`: outputs at odd paths (a folder, a missing folder, an input, a link to a device or
  to an input, a pipe, a name too long) and a standard output that is closed or full;
- `signal`: SIGINT, SIGTERM or SIGHUP sent as a chosen import or call begins
  (`signal_at.py`), on a mesh cache of its own, empty;
- `extreme`: valid scenes at the edges of every limit (the brightest intensity allowed, the
  nearest near plane, the narrowest and widest field of view, huge exponents), with MSAA.

Each runs on EGL or OSMesa, chosen by the case. What every case must show is `judge`'s: exit
status 0, with every output whole and every pixel finite, or 2 with one line
`lighting-demo: error: ...`, or (a signal) the shell's status for it and one line; never a
traceback or a library's warning on standard error; a run that fails writes nothing; an input
is never written over; no temporary file is left; no run hangs.

The short round is tests/test_cli_fuzz.py. The long round:

    .venv/bin/python tests/fuzz_cli.py --cases 5000 --jobs 2

prints the counts by kind and outcome, and each finding with the command that replays it
(`--case N --keep DIR` writes that case's files to DIR and runs it alone).
"""
from __future__ import annotations

import argparse
import collections
import concurrent.futures
import dataclasses
import json
import math
import os
import random
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
import tomllib
from importlib.resources import files as package_files
from pathlib import Path

import numpy as np
import tomli_w

from lighting_demo.lecture import STAGES

sys.path.insert(0, str(Path(__file__).parent))
from signal_at import MOMENTS  # noqa: E402  (the moments the signal tests send at)

SIGNAL_AT = Path(__file__).with_name("signal_at.py")
KINDS = ("grammar", "bytes", "mesh", "output", "signal", "extreme")
WORDS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated", signal.SIGHUP: "hung up"}
TIMEOUT = 120   # seconds: a run of the largest case takes about 5; past this it hangs
# the shipped scenes: scenes/ and figures/
SCENES = sorted(Path(str(package_files("lighting_demo"))).glob("[sf]*/*.toml"))

# what a case's file may be instead of bytes
FIFO, FOLDER = "<fifo>", "<folder>"


@dataclasses.dataclass(frozen=True)
class Link:
    target: str


@dataclasses.dataclass
class Case:
    number: int
    kind: str
    what: str                                  # the attack, in words
    files: dict[str, bytes | str | Link]       # the inputs, by path in the case's folder
    argv: list[str]
    outputs: list[str]                         # what a run that succeeds writes (files)
    backend: str = "egl"
    moment: str | None = None                  # a signal case: signal_at.py's MOMENT
    signum: int = 0
    stdout: str = "pipe"                       # pipe | closed | full
    cold_cache: bool = False


@dataclasses.dataclass
class Outcome:
    case: Case
    status: int | str                          # an exit status, "hung" or "fuzzer error"
    stdout: str
    stderr: str
    fired: bool = False                        # a signal case came to its moment
    problems: list[str] = dataclasses.field(default_factory=list)


# --- the cases ------------------------------------------------------------------------------

def make_case(seed: int, number: int) -> Case:
    """Case `number` of round `seed`: the same whenever it is made."""
    rng = random.Random(f"{seed}:{number}")
    kind = KINDS[number % len(KINDS)]
    case = _MAKERS[kind](rng)
    case.number, case.kind = number, kind
    case.backend = rng.choice(["egl", "osmesa"])
    return case


def _shipped(rng: random.Random) -> tuple[str, dict]:
    path = rng.choice(SCENES)
    return path.read_text(encoding="utf-8"), tomllib.loads(path.read_text(encoding="utf-8"))


def _command(rng: random.Random, scene: str, size: str | None = None) -> tuple[list, list]:
    """A command that reads `scene`, at a small size: (argv, the outputs it writes)."""
    size = size or f"{rng.randrange(8, 33)}x{rng.randrange(8, 33)}"
    choice = rng.choices(["render", "explain", "check", "step"], [8, 2, 2, 1])[0]
    options = ["--size", size]
    if rng.random() < 0.3:
        options += ["--shading", rng.choice(["flat", "gouraud", "phong"])]
    if rng.random() < 0.2:
        options += ["--specular", "blinn", "--viewer", "infinite"]
    if rng.random() < 0.15 and choice != "step":
        stages = rng.sample([*STAGES, "specularr", ""], rng.randrange(0, 4))
        options += [f"--stages={','.join(stages)}"]
    if choice == "render":
        msaa = ["--msaa", rng.choice(["2", "4"])] if rng.random() < 0.15 else []
        return ["render", scene, "-o", "out.png", "--npy", "out.npy", *options, *msaa], \
            ["out.png", "out.npy"]
    if choice == "explain":
        width, height = (int(side) for side in size.split("x"))
        pixel = [str(rng.randrange(width)), str(rng.randrange(height))]
        return ["explain", scene, "--pixel", *pixel, *options], []
    if choice == "check":
        return ["check", scene, "--diff", "diff.png", *options], ["diff.png"]
    return ["step", scene, "-o", "slides", "--lang", rng.choice(["zh", "en"]),
            "--size", size], ["slides/"]


RAW = "@raw{}@"   # a string tomli_w writes, replaced by TOML it cannot write (deep, huge)


def _toml(data: dict, raw: list[str]) -> bytes:
    text = tomli_w.dumps(data)
    for index, fragment in enumerate(raw):
        text = text.replace(json.dumps(RAW.format(index)), fragment)
    return text.encode("utf-8", "surrogatepass")


def _odd_value(rng: random.Random, raw: list[str]):
    """Another value for a key: another type, an edge of float32, deep, long or strange."""
    pick = rng.randrange(8)
    if pick == 0:
        return rng.choice([0, -0.0, 1, -1, 0.5, 2, 7, 1e-320, 5e-324, 1.4e-45, 1.2e-38,
                           3.4e38, 3.5e38, 1e39, 1e308, -1e308, math.nan, math.inf, -math.inf,
                           2**63 - 1, -2**63, 16384, 16385, 90, 90.000001, 180, 1e-7])
    if pick == 1:
        return rng.choice(["", "sphere", "phong", "spot", "blinn", "x" * rng.randrange(1, 3000),
                           "☃", "\x00", "a\nb", "../" * 20 + "etc/passwd", "/dev/zero",
                           "ambient,diffuse", "ambient,,diffuse", "AMBIENT", "é"])
    if pick == 2:
        return rng.choice([True, False])
    if pick == 3:
        return rng.choice([[], [1, 2], [1, 2, 3, 4], [0.1, "x", 0.3], [[1, 2, 3]],
                           [1e38, 1e38, 1e38], [-1, 0, 1], [math.nan, 0, 0]])
    if pick == 4:
        return rng.choice([{}, {"x": 1}, {"type": "point"}, [{"a": 1}]])
    if pick == 5:   # nested deeper than anything reads, past where the TOML reader refuses
        depth = rng.choice([rng.randrange(2, 50), rng.randrange(300, 520)])
        raw.append("[" * depth + "1" + "]" * depth)
        return RAW.format(len(raw) - 1)
    if pick == 6:   # huge: digits past Python's limit, or megabytes of string
        raw.append(rng.choice(["9" * rng.randrange(300, 6000),
                               '"' + "z" * 10 ** rng.randrange(4, 8) + '"',
                               "1" + "0" * 400 + ".0", "0x" + "f" * 40]))
        return RAW.format(len(raw) - 1)
    import datetime
    return rng.choice([datetime.date(2026, 12, 25), datetime.time(9, 30)])


def _places(tree, path=()):
    """Every (container, key) in the parsed TOML, tables and arrays alike."""
    items = tree.items() if isinstance(tree, dict) else enumerate(tree)
    for key, value in list(items):
        yield tree, key
        if isinstance(value, (dict, list)):
            yield from _places(value, (*path, key))


def _typo(key: str, rng: random.Random) -> str:
    if len(key) > 1 and rng.random() < 0.5:
        i = rng.randrange(len(key) - 1)
        return key[:i] + key[i + 1] + key[i] + key[i + 2:]
    return rng.choice([key + "s", key.upper(), key[:-1], "colour", "emission", key + ".x"])


def _grammar(rng: random.Random) -> Case:
    _, data = _shipped(rng)
    raw: list[str] = []
    done = []
    for _ in range(rng.randrange(1, 4)):
        places = list(_places(data))
        container, key = rng.choice(places)
        action = rng.randrange(5)
        if action == 0:
            container[key] = _odd_value(rng, raw)
            done.append(f"{key} = odd value")
        elif action == 1 and isinstance(container, dict):
            del container[key]
            done.append(f"{key} deleted")
        elif action == 2 and isinstance(container, dict):
            container[_typo(str(key), rng)] = container.pop(key)
            done.append(f"{key} misspelt")
        elif action == 3:
            lists = [(c, k) for c, k in places if isinstance(c[k], list) and c[k]]
            if lists:
                owner, name = rng.choice(lists)
                owner[name] = owner[name] * rng.choice([2, 5, 33, 300])
                done.append(f"{name} repeated")
        else:
            lights = data.get("light") if isinstance(data.get("light"), list) else []
            tables = [light for light in lights if isinstance(light, dict)]
            if tables:
                rng.choice(tables)["type"] = rng.choice(["point", "directional", "spot", "sun"])
                done.append("a light's type changed")
    text = _toml(data, raw)
    argv, outputs = _command(rng, "scene.toml")
    return Case(0, "", "; ".join(done) or "unchanged", {"scene.toml": text}, argv, outputs)


BYTES = [b"\x00", b"\xff\xfe", b"\xef\xbb\xbf", b"[", b"]]", b"=", b'"', b"'''", b"\n[[light]]\n",
         b"\\u0000", b"\r", b"\n[camera]\n", b"\t", b"#", b"\xc3", b"1e9999", b"-"]


def _bytes(rng: random.Random) -> Case:
    text, _ = _shipped(rng)
    data = text.encode("utf-8")
    done = []
    for _ in range(rng.randrange(1, 4)):
        at = rng.randrange(len(data) + 1)
        action = rng.randrange(6)
        if action == 0:
            data, what = data[:at], "cut short"
        elif action == 1:
            data, what = data[:at] + rng.choice(BYTES) + data[at:], "a byte put in"
        elif action == 2:
            data, what = data[:at] + data[at + rng.randrange(1, 40):], "bytes taken out"
        elif action == 3:
            data, what = data[:at] + rng.randbytes(rng.randrange(1, 9)) + data[at:], "random bytes"
        elif action == 4:
            lines = data.split(b"\n")
            i = rng.randrange(len(lines))
            data, what = b"\n".join(lines[:i + 1] + lines[i:]), "a line twice"
        else:
            data, what = rng.choice([
                (text.encode("utf-16"), "UTF-16"), (b"\xef\xbb\xbf" + data, "a BOM"),
                (data.replace(b"\n", b"\r\n"), "CRLF"), (data.replace(b"\n", b"\r"), "CR")])
        done.append(what)
    argv, outputs = _command(rng, "scene.toml")
    return Case(0, "", "; ".join(done), {"scene.toml": data}, argv, outputs)


MESH_SCENE = """ambient = 0.2
[camera]
eye = [0.0, 0.5, 3.0]
[material.m]
kd = [0.7, 0.3, 0.2]
ks = 0.5
ns = 16.0
[[light]]
type = "point"
position = [1.0, 2.0, 3.0]
[[object]]
mesh = "{mesh}"
material = "m"
"""


MTL = b"newmtl red\nKd 0.8 0.1 0.1\nmap_Kd tex.png\n"   # an OBJ's material, naming its texture


def _obj(mesh, mtl: bool) -> bytes:
    lines = ["mtllib m.mtl", "usemtl red"] if mtl else []
    lines += [f"v {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertices]
    lines += [f"vt {u:.4f} {v:.4f}" for u, v in mesh.vertices[:, :2] * 0.5 + 0.5]
    lines += [f"vn {x:.6f} {y:.6f} {z:.6f}" for x, y, z in mesh.vertex_normals]
    lines += ["f " + " ".join(f"{i + 1}/{i + 1}/{i + 1}" for i in face) for face in mesh.faces]
    return ("\n".join(lines) + "\n").encode()


def _png() -> bytes:
    import io

    from PIL import Image
    buffer = io.BytesIO()
    Image.new("RGB", (4, 4), (200, 40, 40)).save(buffer, format="PNG")
    return buffer.getvalue()


def _mesh_files(rng: random.Random) -> tuple[str, dict]:
    """A small sphere as a file of one format with its side files: (the mesh's name, files)."""
    import trimesh
    from trimesh.exchange.gltf import export_gltf
    mesh = trimesh.creation.icosphere(subdivisions=rng.randrange(0, 3))
    form = rng.choice(["obj", "obj+mtl", "ply", "ply_ascii", "stl", "stl_ascii", "off", "glb",
                       "gltf"])
    if form.startswith("obj"):
        files = {"m.obj": _obj(mesh, form == "obj+mtl")}
        if form == "obj+mtl":
            files |= {"m.mtl": MTL, "tex.png": _png()}
        return "m.obj", files
    if form == "gltf":
        files = export_gltf(mesh)
        model = json.loads(files.pop("model.gltf"))
        renamed = {}
        for buffer in model["buffers"]:   # a buffer named as an output could be (`--npy`)
            renamed[buffer["uri"]] = buffer["uri"] = rng.choice([buffer["uri"], "out.npy"])
        files = {new: files[old] for old, new in renamed.items()}
        return "m.gltf", {"m.gltf": json.dumps(model).encode(), **files}
    if form == "ply_ascii":
        return "m.ply", {"m.ply": mesh.export(file_type="ply", encoding="ascii")}
    data = mesh.export(file_type=form)
    return f"m.{form.split('_')[0]}", {f"m.{form.split('_')[0]}": data if isinstance(data, bytes)
                                       else data.encode()}


NUMBER = re.compile(rb"-?\d+(\.\d+)?(e-?\d+)?")


def _break_file(data: bytes, rng: random.Random) -> tuple[bytes, str]:
    """A mesh file with one lie or break in it."""
    action = rng.randrange(6)
    if action == 0:
        return data[:rng.randrange(len(data) + 1)], "cut short"
    if action == 1 and data:
        data = bytearray(data)
        for _ in range(rng.randrange(1, 9)):
            data[rng.randrange(len(data))] = rng.randrange(256)
        return bytes(data), "bytes flipped"
    numbers = list(NUMBER.finditer(data))
    if action == 2 and numbers:
        found = rng.choice(numbers)
        new = rng.choice([b"nan", b"inf", b"-inf", b"1e39", b"-0", b"1.4e-45", b"99999999",
                          b"-7", b"0", b"4294967296"])
        return data[:found.start()] + new + data[found.end():], "a number replaced"
    if action == 3:
        return b"", "empty"
    if action == 4 and b'"uri"' in data:
        model = json.loads(data)
        model["buffers"][0]["uri"] = rng.choice(["buf\x00.bin", "../../../etc/passwd",
                                                 "/dev/zero", "data:application/octet-stream;"
                                                 "base64,@@@", "missing.bin", ""])
        return json.dumps(model).encode(), "a buffer's name changed"
    lines = data.split(b"\n")
    i = rng.randrange(len(lines))
    return b"\n".join(lines[:i] + lines[i + 1:]), "a line taken out"


def _break_side_file(name: str, rng: random.Random) -> tuple[bytes | str | Link | None, str]:
    return rng.choice([(None, "missing"), (b"", "empty"), (FOLDER, "a folder"),
                       (FIFO, "a pipe"), (Link("/dev/zero"), "a link to /dev/zero"),
                       (Link(name), "a link to itself"), (b"\x89PNG\r\n garbage", "garbage")])


def _mesh(rng: random.Random) -> Case:
    mesh, files = _mesh_files(rng)
    done = [mesh]
    for _ in range(rng.randrange(0, 3)):
        name = rng.choice(sorted(files))
        if name == mesh or rng.random() < 0.4:
            files[mesh], what = _break_file(files[mesh], rng)
            done.append(f"{mesh}: {what}")
        else:
            side, what = _break_side_file(name, rng)
            if side is None:
                del files[name]
            else:
                files[name] = side
            done.append(f"{name}: {what}")
    files["scene.toml"] = MESH_SCENE.format(mesh=mesh).encode()
    argv, outputs = _command(rng, "scene.toml")
    # an output over a side file (one the run reads: the texture its intact .mtl names)
    if rng.random() < 0.2 and "tex.png" in files and files.get("m.mtl") == MTL:
        argv = ["render", "scene.toml", "-o", "tex.png", "--size", "16x16"]
        outputs, done = ["tex.png"], [*done, "-o tex.png"]
    return Case(0, "", "; ".join(done), files, argv, outputs)


def _small_scene(rng: random.Random) -> dict[str, bytes]:
    """A valid scene of a bundled sphere, or of a mesh file beside it (m.ply)."""
    if rng.random() < 0.5:
        return {"scene.toml": MESH_SCENE.format(mesh="sphere").encode()}
    import trimesh
    return {"scene.toml": MESH_SCENE.format(mesh="m.ply").encode(),
            "m.ply": trimesh.creation.box().export(file_type="ply")}


ODD_OUTPUTS = {   # -o PATH: (the files it needs there, in words[, the file written: a link's])
    "out.png": ({}, "a plain name"),
    "new/folder/out.png": ({}, "in a missing folder"),
    "taken": ({"taken": FOLDER}, "a folder"),
    "taken/": ({"taken": FOLDER}, "a folder, with a slash"),
    "scene.toml": ({}, "the scene itself"),
    "m.ply": ({}, "the mesh"),
    "a\nb.png": ({}, "a newline in the name"),
    "x" * 300 + ".png": ({}, "a name too long"),
    "null.png": ({"null.png": Link("/dev/null")}, "a link to /dev/null"),
    "full.png": ({"full.png": Link("/dev/full")}, "a link to /dev/full"),
    "pipe.png": ({"pipe.png": FIFO}, "a pipe"),
    "link.png": ({"link.png": Link("scene.toml")}, "a link to the scene"),
    "dangling.png": ({"dangling.png": Link("gone/x.png")}, "a dangling link"),
    "other.png": ({"other.png": Link("real.png")}, "a link to another file", "real.png"),
    "scene.toml/x.png": ({}, "under a file"),
    "out.PNG": ({}, "upper case"),
    "out.jpg": ({}, "another extension"),
    "-": ({}, "a dash"),
    "": ({}, "empty"),
    " ": ({}, "a space"),
}


def _output(rng: random.Random) -> Case:
    files = _small_scene(rng)
    path = rng.choice(sorted(ODD_OUTPUTS))
    extra, what, *written = ODD_OUTPUTS[path]
    files |= extra
    choice = rng.choice(["-o", "--npy", "both", "same", "step", "check"])
    size = ["--size", "16x16"]
    if choice == "-o":
        argv, outputs = ["render", "scene.toml", "-o", path, *size], [path]
    elif choice == "--npy":
        argv, outputs = ["render", "scene.toml", "--npy", path, *size], [path]
    elif choice == "both":
        argv, outputs = ["render", "scene.toml", "-o", path, "--npy", "out.npy", *size], \
            [path, "out.npy"]
    elif choice == "same":
        argv, outputs = ["render", "scene.toml", "-o", path, "--npy", path, *size], [path]
    elif choice == "step":
        argv = ["step", "scene.toml", "-o", path, "--lang", "en", *size]
        outputs = [path.rstrip("/") + "/"]
    else:
        argv, outputs = ["check", "scene.toml", "--diff", path, *size], [path]
    outputs = [written[0] if name == path and written else name for name in outputs]
    stdout = rng.choices(["pipe", "closed", "full"], [6, 1, 1])[0]
    return Case(0, "", f"{choice} {what}; stdout {stdout}", files, argv, outputs,
                stdout=stdout)


SIGNALS = [signal.SIGINT, signal.SIGTERM, signal.SIGHUP]
# beside the moments where a signal once went astray, one in each part of a run
MOMENTS_OF_A_RUN = [*MOMENTS, "import:lighting_demo.scene",
                    "call:lighting_demo.scene:load_scene", "import:trimesh",
                    "call:lighting_demo.models:load_mesh", "import:lighting_demo.gl.renderer",
                    "call:lighting_demo.gl.renderer:Renderer.render",
                    "call:lighting_demo.oracle.render:render", "import:matplotlib",
                    "call:lighting_demo.images:write_together"]


def _signal(rng: random.Random) -> Case:
    files = _small_scene(rng)
    if rng.random() < 0.5:   # a mesh file of each format: trimesh at work on a cold cache
        mesh, mesh_files = _mesh_files(rng)
        files = {**mesh_files, "scene.toml": MESH_SCENE.format(mesh=mesh).encode()}
    argv, outputs = _command(rng, "scene.toml")
    signum = rng.choice(SIGNALS)
    moment = rng.choice(MOMENTS_OF_A_RUN)
    # a cache of its own, empty: which moments come (trimesh's imports) must not depend on
    # what other cases, run before or beside it, left in a shared one
    return Case(0, "", f"{signal.Signals(signum).name} at {moment}", files, argv, outputs,
                moment=moment, signum=signum, cold_cache=True)


def _extreme(rng: random.Random) -> Case:
    """A scene at the edges of the limits, most of them valid: it renders, finite, or is
    refused in one line naming the limit. One object of size `size` at the origin, the eye
    `distance` away, the near plane as near as the limits let it be or touching the object."""
    from lighting_demo.scene import MAX_FAR_OVER_NEAR, MIN_DISTANCE, MIN_FOV_Y, brightest_allowed
    size = rng.choice([1e-12, 1e-6, 1.0, 1e6, 1e12])
    distance = size * rng.choice([1.0001, 1.02, 3.0, 100.0])
    reach = (distance + 3 ** 0.5 * size) * 1.001   # past the farthest corner of its box
    nearest = max(reach / MAX_FAR_OVER_NEAR, MIN_DISTANCE)
    near = max(nearest, rng.choice([nearest, (distance - size) * rng.choice([0.5, 0.9999])]))
    far = min(rng.choice([near * MAX_FAR_OVER_NEAR, reach]), near * MAX_FAR_OVER_NEAR)
    # the lit sum at a share of the brightest allowed: past 1 it must be refused
    brightest = brightest_allowed(near) * rng.choice([1e-9, 0.5, 0.999, 1.0, 1.001, 1e6, 1e15])
    share = rng.choice([0.0, 0.5, 1.0])   # of it the ambient's; the lights' the rest
    light_type = rng.choice(["point", "directional", "spot"])
    light = {"type": light_type, "intensity": brightest * (1 - share) / 2e6}
    if light_type != "directional":
        light |= {"position": [size * rng.choice([0.0, 1.5, 1e3]), size * 2, size * 3],
                  "attenuation": rng.choice([[1.0, 0.0, 0.0], [1e-6, 0.0, 0.0],
                                             [0.0, 0.0, 1e30], [1e-30, 1e-30, 1e-30]])}
    if light_type != "point":
        light |= {"direction": [0.0, -1.0, rng.choice([0.0, -1e-30, -1.0])]}
    if light_type == "spot":
        light |= {"cutoff": rng.choice([1e-30, 1e-6, 45.0, 89.999999, 90.0]),
                  "exponent": rng.choice([0.0, 1.0, 128.0, 1e6, 1e38])}
    material = {"ka": rng.choice([0.0, 1.0]), "kd": rng.choice([0.0, 1e-30, 1.0]),
                "ks": rng.choice([0.0, 1.0]),
                "ns": rng.choice([0.0, 1e-30, 1.0, 128.0, 1e6, 3e38])}
    if rng.random() < 0.3:
        material |= {"kt": rng.choice([1e-7, 0.5, 0.99999, 1.0]),
                     "eta": rng.choice([1e-30, 0.5, 1.0, 1.5, 1e30])}
    scene = {
        "ambient": brightest * share,
        "render": {"shading": rng.choice(["flat", "gouraud", "phong"]),
                   "specular": rng.choice(["phong", "blinn"]),
                   "viewer": rng.choice(["local", "infinite"]),
                   "background": [rng.choice([0.0, brightest])] * 3,
                   "environment": rng.choice(["procedural", "scene"])},
        "camera": {"eye": [0.0, 0.0, distance], "target": [0.0, 0.0, 0.0], "near": near,
                   "far": far, "fov_y": rng.choice([MIN_FOV_Y, 1.0, 50.0, 179.999])},
        "light": [light],
        "material": {"m": material},
        "object": [{"mesh": rng.choice(["sphere", "cube", "plane", "torus"]), "material": "m",
                    "scale": [size, size * rng.choice([1.0, 1e-6]), size]}],
    }
    width, height = rng.randrange(8, 49), rng.randrange(8, 49)
    msaa = ["--msaa", rng.choice(["2", "4"])] if rng.random() < 0.2 else []
    argv = ["render", "scene.toml", "-o", "out.png", "--npy", "out.npy", "--size",
            f"{width}x{height}", *msaa]
    what = (f"size {size:g}, eye at {distance:g}, near {near:.4g}, the lit sum "
            f"{brightest:.3g} ({share:g} ambient), {light_type}")
    return Case(0, "", what, {"scene.toml": tomli_w.dumps(scene).encode()}, argv,
                ["out.png", "out.npy"])


_MAKERS = {"grammar": _grammar, "bytes": _bytes, "mesh": _mesh, "output": _output,
           "signal": _signal, "extreme": _extreme}


# --- running one ----------------------------------------------------------------------------

def write_case(case: Case, folder: Path) -> None:
    """The case's files in `folder`, and an old version of each output a run may replace."""
    folder.mkdir(parents=True)
    for name, content in case.files.items():
        path = folder / name
        path.parent.mkdir(parents=True, exist_ok=True)
        if isinstance(content, Link):
            path.symlink_to(content.target)
        elif content == FIFO:
            os.mkfifo(path)
        elif content == FOLDER:
            path.mkdir()
        else:
            path.write_bytes(content)
    for name in case.outputs:
        path = folder / name
        if name.endswith("/"):
            continue
        try:
            if not os.path.lexists(path) and path.parent.is_dir():
                path.write_bytes(b"the previous " + name.encode())
        except OSError:   # a name too long, or no file's
            pass


def snapshot(folder: Path) -> dict[str, tuple]:
    """Every entry under folder: a file's bytes, a link's target, a pipe or a folder as such
    (never opened: a pipe would wait)."""
    entries = {}
    for root, folders, names in os.walk(folder):
        for name in folders + names:
            path = Path(root, name)
            mode = path.lstat().st_mode
            key = str(path.relative_to(folder))
            if stat.S_ISLNK(mode):
                entries[key] = ("link", os.readlink(path))
            elif stat.S_ISREG(mode):
                entries[key] = ("file", path.read_bytes())
            else:
                entries[key] = ("folder" if stat.S_ISDIR(mode) else "special",)
    return entries


def run_case(case: Case, folder: Path, cache: Path) -> Outcome:
    write_case(case, folder)
    before = snapshot(folder)
    fired = folder.parent / f"{folder.name}.fired"
    command = [sys.executable, "-m", "lighting_demo.cli", *case.argv]
    if case.moment:
        command = [sys.executable, str(SIGNAL_AT), case.moment,
                   signal.Signals(case.signum).name, str(fired), *case.argv]
    if case.stdout == "closed":
        command = ["sh", "-c", 'exec "$@" >&-', "sh", *command]
    env = {**os.environ, "LIGHTING_DEMO_BACKEND": case.backend, "XDG_CACHE_HOME": str(cache)}
    stdout = open("/dev/full", "w") if case.stdout == "full" else subprocess.PIPE
    process = subprocess.Popen(command, cwd=folder, env=env, stdout=stdout,
                               stderr=subprocess.PIPE, start_new_session=True)
    try:
        out, err = process.communicate(timeout=TIMEOUT)
        status = process.returncode
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        out, err = process.communicate()
        status = "hung"
    finally:
        if stdout is not subprocess.PIPE:
            stdout.close()
    outcome = Outcome(case, status, (out or b"").decode(errors="replace"),
                      err.decode(errors="replace"), fired=fired.exists())
    fired.unlink(missing_ok=True)
    outcome.problems = judge(outcome, before, snapshot(folder), folder)
    return outcome


# --- what every run must show ---------------------------------------------------------------

ONE_LINE_MAX = 2000   # characters: a quoted value is cut to 100; a case's paths are short


def judge(outcome: Outcome, before: dict, after: dict, folder: Path) -> list[str]:
    """What is wrong with this run, in words: nothing, when it kept every promise."""
    case, status, err = outcome.case, outcome.status, outcome.stderr
    if status == "hung":
        return [f"no end in {TIMEOUT} s"]
    old = [name for name in case.outputs if name in before and name not in case.files]
    inputs = {name: entry for name, entry in before.items() if name not in old}
    problems = [f"changed or removed an input: {name!r}" for name, entry in inputs.items()
                if after.get(name) != entry]
    problems += [f"left a temporary file: {name!r}" for name in after if name.endswith(".tmp")]
    new = [name for name in after if name not in before]
    renamed = [name for name in old if after.get(name) != before[name]]
    strays = [f"wrote {name!r}, not an output" for name in new
              if not _within_outputs(name, case.outputs)]

    def all_written() -> list[str]:
        """Every output new and whole, and nothing else written."""
        return strays + [f"kept the old {name!r}" for name in old if name not in renamed] \
            + _outputs_whole(case, folder)

    if outcome.fired and status == 128 + case.signum:
        if err != f"lighting-demo: {WORDS[case.signum]}\n":
            problems.append(f"a signal's status but not its one line: {err!r:.300}")
        # nothing written, or (the signal came during the renames, which then all happen)
        # every output new and whole
        return problems + (all_written() if renamed or new else [])
    if outcome.fired:
        problems.append(f"sent {signal.Signals(case.signum).name}, exit status {status}")
    if status == 0:
        if err:
            problems.append(f"exit 0 with standard error: {err!r:.300}")
        if re.search(r"\b(nan|inf)\b", outcome.stdout, re.IGNORECASE):
            problems.append(f"printed a value that is not finite: {outcome.stdout!r:.300}")
        return problems + all_written()
    if status == 1 and case.argv[0] == "check" and not err \
            and outcome.stdout.rstrip().endswith("NOT within the bound"):
        # a verdict on the scene, not a mistake of the run (counted apart): its heat map new
        return problems + all_written()
    if status != 2:
        return problems + [f"exit status {status}: {err!r:.300}"]
    if not (err.startswith("lighting-demo: error: ") and err.count("\n") == 1
            and err.endswith("\n")):
        problems.append(f"exit 2 but not one error line: {err!r:.300}")
    elif len(err) > ONE_LINE_MAX:
        problems.append(f"an error line of {len(err)} characters")
    if case.stdout == "full" and "cannot write to standard output" in err and (renamed or new):
        return problems + all_written()   # written before the line that could not be
    if renamed or new:
        problems.append(f"exit 2 but wrote: {', '.join(map(repr, renamed + new))}")
    return problems


def _within_outputs(name: str, outputs: list[str]) -> bool:
    """`name` is an output, a folder on the way to one, or in an output folder ("DIR/")."""
    return any(name == output.rstrip("/") or output.startswith(name + "/")
               or (output.endswith("/") and name.startswith(output)) for output in outputs)


def _outputs_whole(case: Case, folder: Path, names: list[str] | None = None) -> list[str]:
    """A run that succeeded: each output it names (or each of `names`) is a new file, whole,
    its pixels finite; an output folder (step's) holds a whole page and whole pictures."""
    from PIL import Image
    problems = []
    for name in case.outputs if names is None else names:
        paths = sorted((folder / name).glob("*")) if name.endswith("/") else [folder / name]
        if name.endswith("/") and not any(p.name == "steps.html" for p in paths):
            problems.append(f"exit 0 without {name}steps.html")
        for path in paths:
            shown = str(path.relative_to(folder))
            if path.is_symlink() or not path.is_file():
                problems.append(f"exit 0, and its output {shown!r} is not a file")
                continue
            try:
                if path.suffix == ".npy":
                    image = np.load(path)
                    if image.dtype != np.float32 or image.ndim != 3 or image.shape[2] != 3:
                        problems.append(f"{shown}: an array of {image.dtype} {image.shape}")
                    elif not np.isfinite(image).all():
                        problems.append(f"{shown}: {np.count_nonzero(~np.isfinite(image))} "
                                        f"values not finite")
                elif path.suffix == ".html":
                    if not path.read_bytes().rstrip().endswith(b"</html>"):
                        problems.append(f"{shown}: not a whole page")
                else:
                    with Image.open(path) as image:
                        image.load()
            except Exception as error:   # whatever the reader says: the file is not whole
                problems.append(f"{shown}: unreadable ({type(error).__name__}: {error})")
    return problems


# --- a round --------------------------------------------------------------------------------

def run_round(seed: int, numbers, jobs: int, keep: Path | None = None, progress=None):
    """Run the cases; returns their Outcomes. Failing cases' folders stay under `keep`."""
    root = Path(tempfile.mkdtemp(prefix="fuzz_cli."))
    warm = root / "cache"

    def one(number: int) -> Outcome:
        case = Case(number, KINDS[number % len(KINDS)], "not made", {}, [], [])
        try:
            case = make_case(seed, number)
            cache = root / f"cache.{number}" if case.cold_cache else warm
            try:
                return run_case(case, root / f"case{number}", cache)
            finally:
                if cache != warm:
                    _remove(cache)
        except Exception as error:   # the fuzzer's own mistake: a finding, and the round goes on
            return Outcome(case, "fuzzer error", "", "", problems=[f"the fuzzer's own error: "
                                                                   f"{error!r}"])

    outcomes = []
    pool = concurrent.futures.ThreadPoolExecutor(jobs)
    try:
        for outcome in pool.map(one, numbers):
            outcomes.append(outcome)
            folder = root / f"case{outcome.case.number}"
            if keep and (outcome.problems or len(numbers) == 1):
                shutil.copytree(folder, keep / folder.name, symlinks=True,
                                ignore_dangling_symlinks=True, dirs_exist_ok=True)
                (keep / f"{folder.name}.txt").write_text(_told(outcome), errors="replace")
            _remove(folder)
            if progress:
                progress(outcome)
    except KeyboardInterrupt:   # Ctrl-C or SIGTERM: the cases run so far are the round
        pass
    finally:
        pool.shutdown(cancel_futures=True)   # the two running end; the rest never start
        _remove(root)
    return outcomes


def _remove(path: Path) -> None:
    shutil.rmtree(path, ignore_errors=True)


def outcome_name(outcome: Outcome) -> str:
    if isinstance(outcome.status, str):   # hung, or the fuzzer's own error
        return outcome.status
    if outcome.case.moment and not outcome.fired:
        return f"exit {outcome.status} (moment not reached)"
    return f"exit {outcome.status}"


def report(outcomes: list[Outcome], seed: int) -> str:
    counts = collections.Counter((o.case.kind, outcome_name(o)) for o in outcomes)
    backends = collections.Counter(o.case.backend for o in outcomes)
    lines = [f"seed {seed}: {len(outcomes)} processes "
             f"({', '.join(f'{n} on {b}' for b, n in sorted(backends.items()))})", ""]
    for kind in KINDS:
        row = {name: n for (k, name), n in counts.items() if k == kind}
        if row:
            lines.append(f"{kind:8} {sum(row.values()):5}  "
                         + ", ".join(f"{name}: {n}" for name, n in sorted(row.items())))
    failed = [o for o in outcomes if o.problems]
    lines += ["", f"findings: {len(failed)}"]
    for o in failed:
        lines.append(f"case {o.case.number} ({o.case.kind}, {o.case.backend}: {o.case.what}; "
                     f"{' '.join(o.case.argv)!r:.200}): {'; '.join(o.problems)}")
        lines.append(f"  replay: .venv/bin/python tests/fuzz_cli.py --seed {seed} "
                     f"--case {o.case.number} --keep /tmp/case{o.case.number}")
    return "\n".join(lines)


def _told(o: Outcome) -> str:
    """A case's run as a user would replay it, and what was wrong with it."""
    return (f"case {o.case.number} ({o.case.kind}: {o.case.what})\n$ LIGHTING_DEMO_BACKEND="
            f"{o.case.backend} lighting-demo {' '.join(map(repr, o.case.argv))}"
            + (f"  # {signal.Signals(o.case.signum).name} at {o.case.moment}" if o.case.moment
               else "") + (f"  # stdout {o.case.stdout}" if o.case.stdout != "pipe" else "")
            + f"\nexit {o.status}\n--- stdout\n{o.stdout}--- stderr\n{o.stderr}--- problems\n"
            + "".join(f"{problem}\n" for problem in o.problems))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--cases", type=int, default=5000, help="how many, from case 0")
    parser.add_argument("--case", type=int, help="this case alone")
    parser.add_argument("--jobs", type=int, default=os.cpu_count())
    parser.add_argument("--keep", type=Path, help="copy the failing cases' folders here")
    args = parser.parse_args(argv)
    numbers = [args.case] if args.case is not None else list(range(args.cases))
    signal.signal(signal.SIGTERM, signal.default_int_handler)   # stopped: report what ran
    from tqdm import tqdm
    with tqdm(total=len(numbers), unit="process", file=sys.stderr) as bar:
        outcomes = run_round(args.seed, numbers, args.jobs, args.keep,
                             progress=lambda outcome: bar.update())
    print(report(outcomes, args.seed)
          + (f"\n(stopped after {len(outcomes)} of {len(numbers)} cases)"
             if len(outcomes) < len(numbers) else ""))
    if args.case is not None:
        print(f"\n{_told(outcomes[0])}")
    return 1 if any(o.problems for o in outcomes) else 0


if __name__ == "__main__":
    sys.exit(main())
