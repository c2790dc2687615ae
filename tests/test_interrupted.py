"""Nothing half-written: an interrupted write or a killed render leaves the previous
file whole."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lighting_demo import images
from lighting_demo.images import write_atomically
from signal_at import MOMENTS

SIGNAL_AT = Path(__file__).with_name("signal_at.py")
WORDS = {signal.SIGINT: "interrupted", signal.SIGTERM: "terminated", signal.SIGHUP: "hung up"}


def _render(size: str = "64x64") -> list[str]:
    """The command line of a render into out/, PNG and .npy."""
    return ["render", "-o", "out/render.png", "--npy", "out/render.npy", "--size", size]


def test_an_interrupted_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    path = write_atomically(tmp_path / "out.png", b"the old picture")

    def interrupted(source, destination):
        raise KeyboardInterrupt   # Ctrl-C just before the rename
    monkeypatch.setattr(images.os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_atomically(path, b"half of the new one")
    assert path.read_bytes() == b"the old picture"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"]


@pytest.mark.parametrize("delay", [0.3, 0.8, 1.5])
def test_a_killed_render_leaves_the_old_png_whole(tmp_path, delay):
    """Killed (SIGKILL: no cleanup at all) at some moment of a large render: the PNG there is
    the old one, byte for byte, or the new one, complete; never a part of either."""
    out = tmp_path / "out.png"
    old = b"\x89PNG the previous render"
    out.write_bytes(old)
    process = subprocess.Popen([sys.executable, "-m", "lighting_demo.cli", "render", "-o",
                                str(out), "--size", "2048x2048"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    time.sleep(delay)
    process.send_signal(signal.SIGKILL)
    _, errors = process.communicate()
    data = out.read_bytes()
    if data == old:   # the kill came first, not an error of its own (which would test nothing)
        assert process.returncode == -signal.SIGKILL, errors
    else:   # it finished first: then the new PNG is whole
        from PIL import Image
        assert Image.open(out).size == (2048, 2048)
        Image.open(out).load()


def _interrupt_the_first_rename(monkeypatch, into: Path) -> list:
    """Ctrl-C at the first rename into the folder `into`; returns the list it puts the
    destination in. (os.replace is the os module's, which the mesh cache renames with too.)"""
    renamed = []
    real = images.os.replace

    def interrupted(source, destination):
        if Path(destination).parent != into:
            return real(source, destination)
        renamed.append(Path(destination))
        raise KeyboardInterrupt
    monkeypatch.setattr(images.os, "replace", interrupted)
    return renamed


@pytest.mark.parametrize("command, written", [
    (["step", "-o", "{out}", "--size", "16x16"], ["steps.html", "contact_sheet.png"]),
    (["figures", "-o", "{out}"], ["index.html", "index.md"]),
    (["bench", "-o", "{out}", "--quick"], ["bench.md", "bench.csv", "pareto.png"]),
    (["check", "--size", "16x16", "--diff", "{out}/diff.png"], ["diff.png"]),
    (["compare", "--size", "16x16", "-o", "{out}/compare.png"], ["compare.png"]),
])
@pytest.mark.slow
def test_every_command_interrupted_while_writing_leaves_the_old_outputs(tmp_path, monkeypatch,
                                                                        capsys, command, written):
    """Ctrl-C as the first output is renamed into place: the previous outputs (HTML, figures,
    reports, heat maps) are still there, byte for byte, and no temporary file is left."""
    from lighting_demo.apps import figures
    from lighting_demo.cli import main
    if command[0] == "figures":   # the first figure is enough to reach the writing
        real = figures.figures
        monkeypatch.setattr(figures, "figures", lambda *a, **k: real(*a, **k, only={1}))
    out = tmp_path / "out"
    out.mkdir()
    for name in written:
        (out / name).write_bytes(b"the previous " + name.encode())
    renamed = _interrupt_the_first_rename(monkeypatch, out)
    assert main([part.format(out=out) for part in command]) == 130
    assert renamed, "it was writing its outputs when interrupted"
    assert "interrupted" in capsys.readouterr().err
    assert sorted(p.name for p in out.iterdir()) == sorted(written)
    for name in written:
        assert (out / name).read_bytes() == b"the previous " + name.encode()


def _command_line_ready() -> float:
    """Seconds until a new process has imported lighting_demo.cli (which then takes charge of
    Ctrl-C): a SIGINT before that is the interpreter's own, a traceback from its start-up."""
    started = time.perf_counter()
    subprocess.run([sys.executable, "-c", "import lighting_demo.cli"], check=True)
    return time.perf_counter() - started


@pytest.mark.parametrize("delay", ["early", 0.3, 0.7])
def test_ctrl_c_at_any_moment_is_one_line_and_leaves_the_old_png(tmp_path, delay):
    """Ctrl-C (SIGINT) early, while the modules are still importing (trimesh's imports would
    swallow it), or later while rendering: one line, exit status 130, the old PNG whole and
    no temporary file. Only a run that finished first may have replaced it, whole. (Early is
    just after the command line is ready: a fixed 0.05 s came before it on a slow moment.)"""
    if delay == "early":
        delay = 1.5 * _command_line_ready()
    out = tmp_path / "out.png"
    old = b"\x89PNG the previous render"
    out.write_bytes(old)
    process = subprocess.Popen([sys.executable, "-m", "lighting_demo.cli", "render", "-o",
                                str(out), "--size", "2048x2048"],
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    process.send_signal(signal.SIGINT)
    stdout, stderr = process.communicate(timeout=60)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.png"], "no temporary file"
    if out.read_bytes() == old:
        assert process.returncode == 130, stderr
        assert stderr == "lighting-demo: interrupted\n"
    else:   # it finished first
        assert stdout.startswith("wrote ")
        from PIL import Image
        Image.open(out).load()


def test_ctrl_c_while_the_command_line_is_parsed_is_one_line(monkeypatch, capsys):
    """The moment between the imports and the command's work (argparse building the parser)
    is covered too: it once gave a traceback, seen when the test above's early Ctrl-C fell
    there."""
    from lighting_demo import cli

    def interrupted():
        raise KeyboardInterrupt
    monkeypatch.setattr(cli, "build_parser", interrupted)
    try:
        status = cli.main(["info"])
    except KeyboardInterrupt:   # (not let through: it would stop the whole test run)
        pytest.fail("Ctrl-C while parsing escaped main(): a traceback")
    assert status == 130
    assert capsys.readouterr().err == "lighting-demo: interrupted\n"


def _signalled(tmp_path, moment: str, signum, command, **env) -> subprocess.CompletedProcess:
    """`lighting-demo COMMAND` run in tmp_path, on a cold mesh cache (trimesh imported and at
    work), sent `signum` as `moment` begins (see signal_at.py)."""
    fired = tmp_path / "fired"
    fired.unlink(missing_ok=True)
    result = subprocess.run(
        [sys.executable, str(SIGNAL_AT), moment, signum.name, str(fired), *command],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache"), **env})
    assert fired.exists(), f"the run never came to {moment}: {result.stderr}"
    return result


def _old_outputs(folder: Path) -> dict[str, bytes]:
    folder.mkdir()
    old = {"render.png": b"the previous PNG", "render.npy": b"the previous array"}
    for name, data in old.items():
        (folder / name).write_bytes(data)
    return old


def _contents(folder: Path) -> dict[str, bytes]:
    return {path.name: path.read_bytes() for path in folder.iterdir()}


def _assert_stopped(result, signum) -> None:
    assert result.returncode == 128 + signum, result.stderr   # the shell's 130, 143, 129
    assert result.stderr == f"lighting-demo: {WORDS[signum]}\n"   # no traceback, no warning


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
@pytest.mark.parametrize("moment", MOMENTS)
def test_a_signal_at_any_moment_stops_with_one_line_and_writes_nothing(tmp_path, moment,
                                                                       signum):
    """Ctrl-C (SIGTERM alike) as an import or a call begins, at each moment where a signal
    once went astray (swallowed by trimesh, a crash in moderngl, a traceback): the shell's
    status for it, one line, and the old outputs as they were, with no temporary file."""
    old = _old_outputs(tmp_path / "out")
    _assert_stopped(_signalled(tmp_path, moment, signum, _render()), signum)
    assert _contents(tmp_path / "out") == old


@pytest.mark.slow
@pytest.mark.parametrize("backend, moment", [
    ("egl", "call:glcontext:_egl.<locals>.create"),   # called from moderngl's C code
    ("osmesa", "call:lighting_demo.gl.context:OSMesaLoader.load_opengl_function"),   # as well
])
def test_a_signal_while_the_context_is_made_stops_with_one_line(tmp_path, backend, moment):
    old = _old_outputs(tmp_path / "out")
    result = _signalled(tmp_path, moment, signal.SIGINT, _render(),
                        LIGHTING_DEMO_BACKEND=backend)
    _assert_stopped(result, signal.SIGINT)
    assert _contents(tmp_path / "out") == old


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_as_the_outputs_are_renamed_waits_for_the_last(tmp_path, signum):
    """The renames into place are not cut short: every output is new (a signal before them:
    every one old), never the PNG new beside the old array."""
    subprocess.run([sys.executable, "-m", "lighting_demo.cli", "render", "-o", "warm.png",
                    "--size", "8x8"], cwd=tmp_path, check=True, capture_output=True,
                   env={**os.environ, "XDG_CACHE_HOME": str(tmp_path / "cache")})
    old = _old_outputs(tmp_path / "out")   # (the mesh cache warm: the first rename is theirs)
    result = _signalled(tmp_path, "call:posix:replace", signum, _render())
    _assert_stopped(result, signum)
    new = _contents(tmp_path / "out")
    assert sorted(new) == sorted(old), "no temporary file"
    assert all(new[name] != old[name] for name in old), "every output renamed into place"


def test_a_killed_runs_temporary_files_are_removed_by_the_next_write(tmp_path):
    """Only files named as this module names its temporaries of that output, and only those
    of a process that has ended: a running writer's stays, as does another output's."""
    out = write_atomically(tmp_path / "out.png", b"the old picture")
    ended = subprocess.Popen([sys.executable, "-c", "pass"])
    ended.wait()
    stale = tmp_path / f".out.png.{ended.pid}.k3_9abcd.tmp"
    running = tmp_path / f".out.png.{os.getpid()}.k3_9abcd.tmp"
    others = [tmp_path / f".other.png.{ended.pid}.k3_9abcd.tmp",   # another output's
              tmp_path / f".out.png.{ended.pid}.tmp",              # not a name it makes
              tmp_path / "out.png.tmp"]
    for path in (stale, running, *others):
        path.write_bytes(b"part of a render")
    write_atomically(out, b"the new picture")
    assert out.read_bytes() == b"the new picture"
    assert sorted(tmp_path.iterdir()) == sorted([out, running, *others])


@pytest.mark.slow
@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP, signal.SIGINT, signal.SIGKILL],
                         ids=["SIGTERM", "SIGHUP", "SIGINT", "SIGKILL"])
def test_a_large_render_signalled_while_writing_leaves_no_temporary_file(tmp_path, signum):
    """A 4096² render with --npy (201 MB) signalled as soon as a temporary file appears: the
    old outputs stay, and no temporary file either; one killed (SIGKILL: no cleanup at all)
    leaves its own, which the next run writing there removes."""
    old = _old_outputs(tmp_path / "out")
    process = subprocess.Popen([sys.executable, "-m", "lighting_demo.cli",
                                *_render("4096x4096")], cwd=tmp_path,
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while not any(p.suffix == ".tmp" for p in (tmp_path / "out").iterdir()):
        assert process.poll() is None, "it ended before writing"
        time.sleep(0.001)
    process.send_signal(signum)
    _, stderr = process.communicate(timeout=120)
    if signum == signal.SIGKILL:
        assert process.returncode == -signal.SIGKILL
        subprocess.run([sys.executable, "-m", "lighting_demo.cli", *_render()], cwd=tmp_path,
                       check=True, capture_output=True)
        assert sorted(_contents(tmp_path / "out")) == sorted(old)
    else:
        assert process.returncode == 128 + signum, stderr
        assert stderr == f"lighting-demo: {WORDS[signum]}\n"
        assert _contents(tmp_path / "out") == old


HELD_BACK = """
import sys, time
from lighting_demo.interrupts import Stopped, deferred, stopping_on_signals
with stopping_on_signals():
    try:
        with deferred():
            print("held", flush=True)
            time.sleep(float(sys.argv[1]))
            print("done", flush=True)
    except Stopped as stopped:
        print("stopped", stopped.exit_status, flush=True)
"""


@pytest.mark.slow
@pytest.mark.parametrize("signals", [1, 2])
def test_a_signal_held_back_waits_for_the_block_and_a_second_ends_at_once(signals):
    """One Ctrl-C during a deferred block (a mesh's parse) is acted on when the block ends;
    a second one while it waits ends the process at once, as SIGINT would with no handler."""
    child = subprocess.Popen([sys.executable, "-c", HELD_BACK, "3"], stdout=subprocess.PIPE,
                             text=True)
    assert child.stdout.readline() == "held\n"
    start = time.monotonic()
    for _ in range(signals):
        child.send_signal(signal.SIGINT)
        time.sleep(0.2)
    out, _ = child.communicate(timeout=30)
    if signals == 1:
        assert (child.returncode, out) == (0, "done\nstopped 130\n")
    else:
        assert child.returncode == -signal.SIGINT and out == ""
        assert time.monotonic() - start < 2.5, "it did not wait for the block's 3 s"
