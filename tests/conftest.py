"""Shared fixtures. Every GL test through `backend` or `renderer_of` runs on EGL and on
OSMesa (the commands' own tests run on the default, EGL), and none skips: CI has Mesa.

`--backends egl` deselects the OSMesa half (the everyday loop); the markers `slow`, `browser`
and `display` (pyproject.toml) let `-m` deselect the rest. Nothing is ever skipped.
"""
from __future__ import annotations

import os
import shutil
import tempfile
import textwrap

import pytest

# the caches (processed meshes, pyrender's PLY files) in a folder of this run's own, for
# this process and every one it starts: nothing from a user's ~/.cache, nothing left in it,
# and the folder itself removed when the run ends (pytest_unconfigure)
_CACHE = tempfile.mkdtemp(prefix="lighting_demo_test_cache_")
os.environ["XDG_CACHE_HOME"] = _CACHE

from lighting_demo import Renderer, load_scene

BACKENDS = ("egl", "osmesa")
_renderers: dict[tuple[str, int, int], Renderer] = {}
_harnesses: dict = {}   # by backend (the `harness` fixture)


def pytest_addoption(parser):
    parser.addoption("--backends", default=",".join(BACKENDS),
                     help="the GL backends the `backend` fixture runs on, comma-separated "
                          f"(default: {','.join(BACKENDS)}); the others' tests are deselected")


def pytest_configure(config):
    chosen = config.getoption("--backends").split(",")
    unknown = [repr(name) for name in chosen if name not in BACKENDS]
    if unknown:
        raise pytest.UsageError(f"--backends: unknown {', '.join(unknown)}; name one or more "
                                f"of {', '.join(BACKENDS)}, comma-separated")


def pytest_collection_modifyitems(config, items):
    """Deselect (never skip) the tests of a backend that --backends leaves out."""
    chosen = set(config.getoption("--backends").split(","))
    kept, dropped = [], []
    for item in items:
        spec = getattr(item, "callspec", None)
        on = spec.params.get("backend") if spec is not None else None
        (dropped if on is not None and on not in chosen else kept).append(item)
    if dropped:
        config.hook.pytest_deselected(items=dropped)
        items[:] = kept


@pytest.fixture(scope="session", params=BACKENDS)
def backend(request) -> str:
    return request.param


@pytest.fixture
def renderer_of(backend):
    """renderer_of(width, height) → a Renderer on this test's backend, shared by the session.

    After the test the context must hold no GL error (as in moderngl's own test suite).
    """
    used = []

    def get(width: int = 64, height: int = 64) -> Renderer:
        key = (backend, width, height)
        if key not in _renderers:
            _renderers[key] = Renderer(width, height, backend=backend)
        used.append(_renderers[key])
        return _renderers[key]

    yield get
    for renderer in used:
        assert renderer.ctx.error == "GL_NO_ERROR"


@pytest.fixture
def harness(renderer_of, backend):
    """A Harness (gl/harness.py) per backend on the shared 32×32 renderer's context, kept for
    the test module (its programs, cached per function and source, are released after it)."""
    from lighting_demo.gl.harness import Harness
    ctx = renderer_of(32, 32).ctx
    if backend not in _harnesses or _harnesses[backend].ctx is not ctx:
        _harnesses[backend] = Harness(ctx)
    return _harnesses[backend]


@pytest.fixture
def scene_from(tmp_path):
    """scene_from(toml_text) → the loaded Scene (the file is written to tmp_path)."""
    def load(text: str, name: str = "scene.toml"):
        path = tmp_path / name
        path.write_text(textwrap.dedent(text), encoding="utf-8")
        return load_scene(path)
    return load


@pytest.fixture
def broken_shaders(monkeypatch):
    """broken_shaders(old, new, file="lighting.glsl"): the renderer's shader `file` with `old`
    replaced by `new` (a mistake a student might make), for renderers made after the call."""
    from lighting_demo.gl import programs
    original = programs.chunk

    def install(old: str, new: str, file: str = "lighting.glsl"):
        def chunk(name: str) -> str:
            text = original(name)
            if name == file:
                assert old in text, f"{old!r} is not in {file}"
                text = text.replace(old, new)
            return text
        monkeypatch.setattr(programs, "chunk", chunk)
    return install


@pytest.fixture
def chromium_page(tmp_path):
    """A page of headless Debian Chromium, driven by Playwright through a pipe (no DevTools
    port, so no origin check to trip on), at 1000×800. The system's browser is used as it is:
    nothing is downloaded. Its temporary files go to the test's folder (Chromium leaves a
    singleton folder in $TMPDIR)."""
    from playwright.sync_api import sync_playwright
    executable = shutil.which("chromium") or shutil.which("chromium-browser")
    assert executable, "CI installs Debian's chromium (.ci/run); Ubuntu's is chromium-browser"
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=executable, headless=True,
                                             args=["--disable-gpu"],
                                             env={**os.environ, "TMPDIR": str(tmp_path)})
        try:
            yield browser.new_page(viewport={"width": 1000, "height": 800})
        finally:
            browser.close()


@pytest.fixture(scope="module", autouse=True)
def _release_harnesses():
    yield
    for harness in _harnesses.values():
        harness.release()
    _harnesses.clear()


def pytest_sessionfinish(session, exitstatus):
    for renderer in _renderers.values():
        renderer.release()
    _renderers.clear()


def pytest_unconfigure(config):
    shutil.rmtree(_CACHE, ignore_errors=True)
