"""examples/classroom.ipynb: run by a kernel (nbclient), and served by JupyterLab to headless
Chromium, where a slider and a stage's toggle are worked through the page and the widget's
picture changes as the renders predict.

Everything Jupyter writes (connection files, settings, workspaces) goes to the test's folder:
HOME and the JUPYTER_* and IPYTHONDIR folders point there.
"""
from __future__ import annotations

import io
import os
import re
import shutil
import socket
import subprocess
import sys
import time
import urllib.request
from dataclasses import replace
from pathlib import Path

import nbclient
import nbformat
import numpy as np
import PIL.Image
import pytest

from lighting_demo import Renderer, default_scene
from lighting_demo.images import to_8bit

NOTEBOOK = Path(__file__).parent.parent / "examples" / "classroom.ipynb"
WIDTH, HEIGHT = 640, 480   # the notebook's Widget(scene, 640, 480)


@pytest.fixture
def jupyter_home(tmp_path, monkeypatch) -> Path:
    """The notebook copied into a folder of the test's, which is also every folder Jupyter
    and IPython write to, for this process and the ones it starts."""
    home = tmp_path / "home"
    home.mkdir()
    for name, folder in (("HOME", home), ("JUPYTER_CONFIG_DIR", home / "config"),
                         ("JUPYTER_DATA_DIR", home / "data"),
                         ("JUPYTER_RUNTIME_DIR", home / "runtime"),
                         ("IPYTHONDIR", home / "ipython"), ("MPLCONFIGDIR", home / "mpl")):
        monkeypatch.setenv(name, str(folder))
    shutil.copy(NOTEBOOK, tmp_path / NOTEBOOK.name)
    return tmp_path


def outputs(cell) -> dict[str, str]:
    """A cell's outputs by MIME type (its printed text under "stdout")."""
    found = {}
    for output in cell.outputs:
        if output.output_type == "stream":
            found[output.name] = found.get(output.name, "") + output.text
        elif "data" in output:
            found.update(output.data)
    return found


@pytest.mark.slow
def test_the_classroom_notebook_runs_from_top_to_bottom(jupyter_home):
    notebook = nbformat.read(jupyter_home / NOTEBOOK.name, as_version=4)
    nbclient.NotebookClient(notebook, timeout=300, kernel_name="python3",
                            resources={"metadata": {"path": str(jupyter_home)}}).execute()
    code = [cell for cell in notebook.cells if cell.cell_type == "code"]
    assert "image/png" in outputs(code[0]), "the scene shows a render"
    assert outputs(code[1])["text/html"].count("<h2>step ") == \
        len(outputs(code[2])["stdout"].splitlines()) == 5, "five steps, shown and printed"
    row = outputs(code[3])["text/html"]
    assert row.count("<img") == 5 and "<figcaption>Ambient light</figcaption>" in row
    shown = [o for o in code[4].outputs if o.output_type == "execute_result"]   # the cell's value
    assert "application/vnd.jupyter.widget-view+json" in shown[0].data, "the widget, live"
    assert outputs(code[5])["stdout"].startswith("pixel (320, 240) of 640x480, phong shading")
    assert "image/png" in outputs(code[6]) and (jupyter_home / "edited.toml").is_file()


def free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return probe.getsockname()[1]


@pytest.fixture
def jupyterlab(jupyter_home):
    """JupyterLab serving the notebook's folder on a free localhost port, with a token and no
    browser of its own: (the notebook's URL, a function reading the server's log). A server
    that does not answer within a minute fails the test with its log."""
    port, token = free_port(), os.urandom(16).hex()
    # no toast asking whether to fetch Jupyter's news, over what the test clicks
    settings = Path(os.environ["JUPYTER_CONFIG_DIR"], "lab", "user-settings", "@jupyterlab",
                    "apputils-extension")
    settings.mkdir(parents=True)
    (settings / "notification.jupyterlab-settings").write_text('{"fetchNews": "false"}')
    log = (jupyter_home / "jupyterlab.log").open("w+", encoding="utf-8")
    server = subprocess.Popen(
        [sys.executable, "-m", "jupyterlab", "--no-browser", "--ip=127.0.0.1",
         f"--port={port}", "--ServerApp.port_retries=0", f"--IdentityProvider.token={token}",
         f"--ServerApp.root_dir={jupyter_home}",
         "--LabApp.check_for_updates_class=jupyterlab.NeverCheckForUpdate",
         "--LabApp.extension_manager=readonly",   # asks no package index
         "--allow-root"],   # CI runs as root
        stdout=log, stderr=subprocess.STDOUT, cwd=jupyter_home)
    read_log = lambda: (log.flush(), (jupyter_home / "jupyterlab.log").read_text())[1]
    try:
        deadline = time.monotonic() + 60
        while True:
            assert server.poll() is None, f"JupyterLab exited ({server.returncode}):\n{read_log()}"
            assert time.monotonic() < deadline, f"JupyterLab did not answer:\n{read_log()}"
            try:
                urllib.request.urlopen(f"http://127.0.0.1:{port}/api/status?token={token}",
                                       timeout=2)
                break
            except OSError:
                time.sleep(0.25)
        yield f"http://127.0.0.1:{port}/lab/tree/{NOTEBOOK.name}?token={token}", read_log
    finally:
        server.terminate()
        try:
            server.wait(timeout=20)
        except subprocess.TimeoutExpired:
            server.kill()
        log.close()


def picture(page) -> np.ndarray:
    """The widget's picture as the page shows it, once it has stopped changing (jupyter_rfb
    sends a JPEG while things move and a PNG 0.3 s after). The screenshot is of the image's
    box at whole pixels, where the page draws an image whose layout puts it between pixels."""
    image = page.locator(".renderview-wrapper img").first
    image.scroll_into_view_if_needed()
    box = image.bounding_box()
    clip = {"x": round(box["x"]), "y": round(box["y"]), "width": round(box["width"]),
            "height": round(box["height"])}
    shots = [page.screenshot(clip=clip)]
    for _ in range(40):
        page.wait_for_timeout(500)
        shots.append(page.screenshot(clip=clip))
        if shots[-1] == shots[-2]:
            break
    return np.asarray(PIL.Image.open(io.BytesIO(shots[-1])).convert("RGB")).astype(int)


@pytest.mark.slow
@pytest.mark.browser
def test_a_slider_and_a_stage_worked_in_jupyterlab_change_the_picture(jupyterlab,
                                                                       chromium_page):
    """Run the notebook in JupyterLab; type n_s = 4 into red_plastic's slider, then switch
    the specular stage off. The renders of those scenes say where the picture must change:
    the highlight spreads, then goes. Each change on the page must be at least half the
    predicted one where the prediction changes by more than 8 levels (the rest is JPEG's and
    the page's scaling's, well under that), and nothing may change where it predicts none."""
    url, server_log = jupyterlab
    page = chromium_page
    page.set_viewport_size({"width": 1400, "height": 1000})
    page.goto(url)
    # the notebook open and its kernel started (before that, the Run menu has no Run All)
    page.locator(".jp-Notebook-ExecutionIndicator[data-status=idle]").wait_for(timeout=60_000)
    page.get_by_role("menuitem", name="Run", exact=True).click()
    page.locator(".lm-Menu-itemLabel").filter(has_text=re.compile("^Run All Cells$")).click()
    page.locator(".renderview-wrapper img").first.wait_for(timeout=120_000)
    shown = [picture(page)]
    assert shown[0].shape == (HEIGHT, WIDTH, 3), server_log()

    page.get_by_text("red_plastic", exact=True).click()
    slider = [s for s in page.locator(".widget-slider", has_text="n_s").all() if s.is_visible()]
    readout = slider[0].locator(".widget-readout")
    readout.click()
    page.keyboard.press("Control+A")
    page.keyboard.type("4")
    page.keyboard.press("Enter")
    shown.append(picture(page))

    page.get_by_role("button", name="specular", exact=True).click()
    shown.append(picture(page))

    scene = default_scene()
    edited = replace(scene, materials={**scene.materials, "red_plastic": replace(
        scene.materials["red_plastic"], ns=4.0)})
    every = ("ambient", "diffuse", "specular", "radial", "angular")
    with Renderer(WIDTH, HEIGHT) as renderer:
        predicted = [to_8bit(renderer.render(s, stages=stages)).astype(int) for s, stages in (
            (scene, every), (edited, every), (edited, tuple(x for x in every if x != "specular")))]
    for k in (1, 2):
        change, seen = predicted[k] - predicted[k - 1], shown[k] - shown[k - 1]
        region = np.abs(change).max(axis=2) > 8
        assert region.sum() > 100, "the prediction changes a region of the picture"
        assert (np.sign(change[region]) * seen[region]).mean() >= \
            0.5 * np.abs(change[region]).mean(), f"step {k}: the picture does not change so"
        assert np.abs(seen[~np.any(change != 0, axis=2)]).mean() < 1.0, \
            f"step {k}: the picture changes where nothing should"
