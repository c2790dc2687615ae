"""Nothing half-written: an interrupted write or a killed render leaves the previous
file whole."""
from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from lighting_demo import images
from lighting_demo.images import write_atomically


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
