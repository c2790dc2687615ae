"""`lighting-demo explain --pixel X Y`: the printed quantities add up to the oracle's
pixel, and the GPU's value beside it is within the bound."""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from lighting_demo import Features, default_scene, oracle
from lighting_demo.cli import main

NUMBER = r"-?\d+(?:\.\d+)?(?:e[-+]?\d+)?"


def vectors(line: str) -> list[np.ndarray]:
    return [np.array([float(x) for x in re.findall(NUMBER, group)])
            for group in re.findall(r"\(([^()]*)\)", line)]


def run(capsys, *args) -> tuple[int, str, str]:
    status = main(["explain", *args])
    out, err = capsys.readouterr()
    return status, out, err


# where the docs show `explain` of the default scene, and the command shown
DOCUMENTED = {"docs/teaching.md": ("--pixel", "200", "300"),
              "README.md": ("--pixel", "200", "300", "--stages", "ambient,diffuse")}


@pytest.mark.parametrize("page", DOCUMENTED)
def test_the_documented_example_is_what_explain_prints(capsys, monkeypatch, backend,
                                                       renderer_of, page):
    """The docs show `lighting-demo explain` of the default scene: every line as printed, but
    for the GPU's own digits (llvmpipe's there; another GPU's differ within the bound), where
    the oracle's value and the verdict are compared, and the bound where the GPU samples with
    llvmpipe's 8 sub-pixel bits, which the bound depends on."""
    args = DOCUMENTED[page]
    text = (Path(__file__).parents[1] / page).read_text(encoding="utf-8")
    block = text.split(f"$ lighting-demo explain {' '.join(args)}\n", 1)[1].split("```", 1)[0]
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)   # the backend whose bits are read below
    status, out, _ = run(capsys, *args)
    assert status == 0
    shown, printed = block.splitlines(), out.splitlines()
    assert len(shown) == len(printed)
    documented_bits = renderer_of(8, 8).ctx.info["GL_SUBPIXEL_BITS"] == 8
    for a, b in zip(shown, printed):
        if a.startswith("GPU "):
            a, b = a.split("oracle")[1], b.split("oracle")[1]
        elif a.startswith("|GPU − oracle|"):
            a, b = a.split("bound")[1], b.split("bound")[1]
            if not documented_bits:
                a, b = a.split(":")[-1], b.split(":")[-1]
        assert a == b


@pytest.mark.parametrize("column, row", [(200, 300), (300, 420), (420, 260)])
def test_the_printed_terms_add_up_to_the_oracles_pixel(capsys, monkeypatch, backend, column, row):
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)
    status, out, _ = run(capsys, "--pixel", str(column), str(row))
    assert status == 0
    lines = out.splitlines()
    scene = default_scene()
    expected = oracle.render(scene, Features.from_scene(scene), 512, 512).image[row, column]
    total = vectors(next(line for line in lines if line.lstrip().startswith("sum I")))[-1]
    assert np.allclose(total, expected, rtol=1e-6, atol=1e-7)   # printed to 7 digits
    # the sum is the ambient term plus each light's share, as printed
    shares = [vectors(line)[-1] for line in lines if "f_angatten [diffuse + specular]" in line]
    ambient = [vectors(line)[-1] for line in lines if line.lstrip().startswith("ambient")]
    assert np.allclose(sum(ambient + shares), total, rtol=1e-6, atol=1e-7)
    assert "GPU (" in out and "within the bound" in out


@pytest.mark.parametrize("column, row, inside", [(200, 300, False), (400, 300, False),
                                                 (330, 450, True), (400, 400, True)])
def test_a_spot_lights_cosine_is_shown_against_its_cone(capsys, column, row, inside):
    """V_obj·V_light beside cos θ_l = cos 25°, so that a student sees why the cone gives 0:
    the side it is on says what f_angatten is (0 outside, above 0 inside)."""
    status, out, _ = run(capsys, "--pixel", str(column), str(row))
    assert status == 0
    lines = out.splitlines()
    k = next(i for i, line in enumerate(lines) if line.lstrip().startswith("V_obj·V_light"))
    cosine = float(lines[k].split()[1])
    edge = np.cos(np.radians(default_scene().lights[2].cutoff))
    assert f"cos θ_l = {edge:.7g}" in lines[k]
    assert (cosine >= edge) == inside
    said = "≥ cos θ_l" if inside else "< cos θ_l"
    assert said in lines[k] and ("inside the cone" in lines[k]) == inside
    f_angatten = float(lines[k + 1].split()[-1])
    assert (f_angatten > 0) == inside


def test_a_pixel_outside_the_image_is_a_clear_error(capsys):
    status, _, err = run(capsys, "--pixel", "512", "0")
    assert status == 2
    assert "--pixel 512 0: the column must be in [0, 511]" in err


def test_transparency_and_refraction_are_explained(capsys, tmp_path, monkeypatch):
    path = tmp_path / "glass.toml"
    path.write_text("""
        ambient = 0.3
        [render]
        width = 32
        height = 32
        [camera]
        eye = [0.0, 0.0, 1.6]
        fov_y = 40.0
        near = 0.05
        [material.glass]
        kd = [0.2, 0.4, 0.9]
        kt = 0.6
        eta = 1.5
        [[object]]
        mesh = "sphere"
        material = "glass"
        [[light]]
        type = "directional"
        direction = [0.0, 0.0, -1.0]
    """, encoding="utf-8")
    status, out, _ = run(capsys, str(path), "--pixel", "16", "16")
    assert status == 0 and "T = ((η_i/η_r) cos θ_i − cos θ_r) N − (η_i/η_r) V" in out
    assert "I_trans, the environment along T" in out
    status, out, _ = run(capsys, str(path), "--pixel", "16", "16", "--stages",
                         "ambient,diffuse,transparency")
    assert status == 0 and "layer 2 behind it: object[0] (sphere)" in out
    assert "composited back to front" in out


@pytest.mark.parametrize("column, row", [(50, 75), (0, 0), (127, 127), (45, 31)])
def test_the_window_round_the_pixel_explains_it_as_the_whole_image_would(
        capsys, monkeypatch, backend, column, row):
    """`explain` runs the oracle on the pixel and its neighbours only (the whole image took
    22 s at 2048²). What it prints is what the whole image's oracle and comparison say,
    at pixels inside, at the image's corners and on the sphere's silhouette (excluded)."""
    from lighting_demo.apps.explain import explain_lines
    from lighting_demo.compare import compare_with_oracle
    from lighting_demo.gl.renderer import Renderer
    monkeypatch.setenv("LIGHTING_DEMO_BACKEND", backend)
    status, out, _ = run(capsys, "--pixel", str(column), str(row), "--size", "128x128")
    assert status == 0
    scene = default_scene()
    features = Features.from_scene(scene)
    with Renderer(128, 128, backend=backend) as renderer:
        gpu, depth = renderer.render_features(scene, features), renderer.read_depth()
    whole = oracle.render(scene, features, 128, 128)
    comparison = compare_with_oracle(gpu, depth, whole)
    assert out.splitlines() == explain_lines(scene, features, whole, gpu, comparison, column, row)
    if (column, row) == (45, 31):
        assert comparison.excluded[row, column] and "excluded" in out


def test_a_pixel_of_an_image_larger_than_the_oracles_whole_limit_is_explained(capsys):
    """The whole-image oracle stops at 2048² (its memory); the window round a pixel does not."""
    status, out, err = run(capsys, "--pixel", "1500", "1100", "--size", "2100x2100")
    assert status == 0, err
    assert out.startswith("pixel (1500, 1100) of 2100x2100") and "within the bound" in out
