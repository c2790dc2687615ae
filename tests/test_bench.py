"""`lighting-demo bench --quick`: the table, the CSV and the plots, with the columns
the bench promises; the errors are those `check` reports for the same configuration. No
timing is asserted (speed is measured in benchmarks, not in tests)."""
from __future__ import annotations

import csv

import pytest
from PIL import Image

from lighting_demo import Features, Renderer
from lighting_demo.apps.bench import bench, bench_scene
from lighting_demo.apps.bench_table import COLUMNS
from lighting_demo.apps.check import compare_render
from lighting_demo.models import bundled_path


@pytest.fixture(scope="module")
def rounds():
    """The number of works in each side-by-side round of the report's bench."""
    return []


@pytest.fixture(scope="module")
def report_rows():
    """The rows the report's bench returned."""
    return []


@pytest.fixture(scope="module")
def report(tmp_path_factory, rounds, report_rows):
    from lighting_demo.apps import bench as module
    real = module.side_by_side

    def recording(works, frames, *args):
        rounds.append(len(works))
        return real(works, frames, *args)
    folder = tmp_path_factory.mktemp("bench")
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(module, "side_by_side", recording)
        report_rows += bench(folder, quick=True, progress=False)
    return folder


@pytest.mark.slow
def test_the_report_has_the_table_the_csv_and_the_plots(report):
    rows = list(csv.DictReader((report / "bench.csv").open(encoding="utf-8")))
    assert tuple(rows[0]) == COLUMNS
    assert {r["group"] for r in rows} == {"shading × mesh", "specular", "viewer", "lights",
                                          "resolution", "baseline", "uber-shader"}
    baselines = {r["configuration"] for r in rows if r["group"] == "baseline"}
    assert baselines == {"pass-through shader", "pyrender OffscreenRenderer (PBR, 4× MSAA)",
                         "Phong at 4× MSAA, as pyrender draws",
                         "naive Phong shader (one loop, no stages, no guards)"}
    assert all(float(r["frame_ms"]) > 0 for r in rows)
    table = (report / "bench.md").read_text(encoding="utf-8")
    assert "GL renderer:" in table and "backend:" in table and "The oracle itself" in table
    assert "pyrender / Phong:" in table and "/ pass-through:" in table
    assert "against our Phong at --msaa 4:" in table
    assert "Phong / naive:" in table and "the least a Phong shader could take" in table
    assert "uber-shader / specialised variant, ambient + diffuse:" in table
    assert table.count("\n| ") == len(rows) + 1   # a row per configuration, and the header
    for plot in ("pareto.png", "scaling.png"):
        assert Image.open(report / plot).size[0] > 400


@pytest.mark.slow
def test_the_errors_are_what_check_reports(report):
    rows = {r["configuration"]: r for r in csv.DictReader((report / "bench.csv").open(encoding="utf-8"))}
    row = rows["phong, 20480 triangles"]
    scene = bench_scene(bundled_path("sphere"))
    features = Features.from_scene(scene, None, "phong", "phong", "local")
    with Renderer(int(row["width"]), int(row["height"])) as renderer:
        comparison = compare_render(renderer, scene, features)
    # the CSV holds 6 significant digits (bench_table.table_csv's .6g): at most 5·10⁻⁶ relative
    assert float(row["error_max"]) == pytest.approx(comparison.max_error, rel=5e-6)
    assert float(row["error_mean"]) == pytest.approx(comparison.mean_error, rel=5e-6)


def test_the_baselines_draw_the_same_pixels_and_the_naive_phong_the_same_image(backend):
    """The baselines compare like with like: the pass-through covers exactly the Phong
    variant's pixels, and the naive Phong shader is within `check`'s bound of the oracle on the
    bench scene (no hard case there for its missing guards to matter). At this size the
    sphere's silhouette band is more than check's 2% of its pixels, for the variant as well:
    every other condition of `check` is asserted."""
    from lighting_demo import oracle
    from lighting_demo.compare import compare_with_oracle
    scene = bench_scene(bundled_path("sphere"))
    features = Features.from_scene(scene, None, "phong", "phong", "local")
    size = 128
    with Renderer(size, size, backend=backend) as renderer:
        phong = renderer.render_features(scene, features)
        naive = renderer.render_baseline(scene, "naive_phong")
        depth = renderer.read_depth()
        passthrough = renderer.render_baseline(scene, "passthrough")
        assert renderer.ctx.error == "GL_NO_ERROR"
    assert ((passthrough > 0).all(axis=-1) == (phong > 0).any(axis=-1)).all()
    expected = oracle.render(scene, features, size, size)
    comparison = compare_with_oracle(naive, depth, expected)
    assert comparison.finite and comparison.covered.any(), comparison.summary()
    assert not comparison.outside.any() and not comparison.coverage_mismatch.any(), \
        comparison.summary()
    assert (comparison.excluded == compare_with_oracle(phong, depth, expected).excluded).all()


@pytest.mark.slow
def test_every_configuration_is_timed_once_in_one_round(report, rounds):
    """So that every row compares with every other. Timed a group at a time, the standard
    configuration, which six groups list, read 13.9–23.7 ms in its six rows of one run, as
    the shared machine's load came and went. The quick grid has 22 configurations, the
    standard one among them six times: 17 to time, all in the first round, with the two
    speed baselines."""
    rows = list(csv.DictReader((report / "bench.csv").open(encoding="utf-8")))
    assert len([r for r in rows if r["group"] != "baseline"]) == 22
    assert rounds[0] == 17 + 2


@pytest.mark.slow
def test_a_configuration_several_groups_list_has_one_time_and_one_error(report):
    rows = {r["configuration"]: r for r in csv.DictReader((report / "bench.csv").open(encoding="utf-8"))}
    standard = ("phong, 20480 triangles", "Phong (V·R)^32", "local V", "4 point lights", "96²",
                "specialised: ambient+diffuse+specular+radial")
    values = {tuple(v for k, v in rows[label].items() if k not in ("group", "configuration"))
              for label in standard}
    assert len(values) == 1
    # the same stages through the uber-shader are another configuration, timed on its own
    uber = rows["uber-shader: ambient+diffuse+specular+radial"]
    assert uber["frame_ms"] != rows[standard[0]]["frame_ms"]
    assert uber["measured_as"] == uber["configuration"]


def test_the_pareto_front_keeps_what_nothing_faster_beats():
    from lighting_demo.apps.bench_plots import pareto_front
    rows = [{"frame_ms": ms, "vs_reference_mean": error, "name": name} for name, ms, error in (
        ("fast, coarse", 1.0, 0.1), ("slow, fine", 9.0, 0.001), ("beaten", 5.0, 0.2),
        ("middle", 4.0, 0.01), ("no better", 6.0, 0.01))]
    assert [r["name"] for r in pareto_front(rows)] == ["fast, coarse", "middle", "slow, fine"]


@pytest.mark.slow
def test_blinn_at_four_times_ns_is_measured_against_phongs_picture(report):
    """(N·H)^128 stands in for (V·R)^32: its `vs reference` is its distance from the Phong
    render of n_s = 32 (it was measured against n_s = 128's, which it does not stand in for)."""
    import numpy as np
    from lighting_demo import oracle
    rows = {r["configuration"]: r for r in csv.DictReader((report / "bench.csv").open(encoding="utf-8"))}
    row = rows["Blinn (N·H)^128 (≈ Phong's width)"]
    size = int(row["width"]), int(row["height"])
    blinn = bench_scene(bundled_path("sphere"), ns=128.0)
    with Renderer(*size) as renderer:
        gpu = renderer.render_features(blinn, Features.from_scene(blinn, None, "phong", "blinn",
                                                                  "local"))
    phong = bench_scene(bundled_path("sphere"))   # --quick's reference mesh is this sphere
    reference = oracle.render(phong, Features.from_scene(phong, None, "phong", "phong", "local"),
                              *size)
    versus = np.abs(gpu - reference.image)[reference.covered]
    assert float(row["vs_reference_mean"]) == pytest.approx(versus.mean(), rel=5e-6)   # .6g


def test_a_pyrender_that_fails_is_reported_with_its_last_words(monkeypatch, tmp_path):
    """On a machine where pyrender is installed but its own context fails (a GPU machine
    without the right EGL vendor, say), the report says why, not "not installed"."""
    import subprocess

    from lighting_demo.apps.bench import against_pyrender, configurations
    from lighting_demo.apps.bench_table import targets
    standard = configurations(tmp_path, quick=True)[0]
    failed = subprocess.CompletedProcess([], 1, "", "Traceback (most recent call last):\n"
                                                     "RuntimeError: no EGL device\n")
    monkeypatch.setattr(subprocess, "run", lambda *args, **kwargs: failed)
    rows, ratios, ours_ms, problem = against_pyrender(standard)
    assert (rows, ratios, ours_ms) == ([], {}, 0.0)
    assert problem == "failed (RuntimeError: no EGL device)"
    lines = targets({"phong / pass-through": 2.0, "naive / pass-through": 2.0, "phong / naive": 1.0,
                     "full-block / pass-through": 1.5, "uber / specialised": 3.0}, problem)
    assert lines[-1] == "pyrender: not measured: failed (RuntimeError: no EGL device)"


@pytest.mark.slow
def test_the_pareto_plots_labels_overlap_nothing(report, report_rows):
    """Each configuration's label is placed where it overlaps no other label, no point and
    not the legend, inside the axes, so every one can be read: here the quick grid's
    configurations put in heaps, several on one point (as the quick grid's do at zero
    error), at times and errors fixed so that the test does not depend on the machine's
    speed; checked after the saved figure's own layout."""
    from lighting_demo.apps.bench_plots import distinct_points, pareto_figure
    from lighting_demo.apps import plotting
    heaped = {r["measured_as"]: k for k, (*_, r) in enumerate(distinct_points(report_rows))}
    rows = [r | {"frame_ms": 2.0 + heaped[r["measured_as"]] % 4,
                 "vs_reference_mean": 0.0 if heaped[r["measured_as"]] % 2 == 0
                 else 10.0 ** -(2 + heaped[r["measured_as"]] % 3)}
            for r in report_rows if r["group"] != "baseline"]
    pyplot = plotting.pyplot()
    figure = pareto_figure(rows, pyplot)
    figure.tight_layout()   # as bench_plots.plots does before saving
    figure.canvas.draw()
    renderer = figure.canvas.get_renderer()
    axes = figure.axes[0]
    labels = axes.texts
    assert len(labels) == len(heaped)
    boxes = [t.get_window_extent(renderer) for t in labels]
    overlapping = [(a.get_text(), b.get_text()) for i, (a, box) in enumerate(zip(labels, boxes))
                   for b, other in zip(labels[:i], boxes[:i]) if box.overlaps(other)]
    points = axes.collections[0].get_offsets()
    on_a_point = [t.get_text() for t, box in zip(labels, boxes)
                  if any(box.contains(*axes.transData.transform(p)) for p in points)]
    legend = axes.get_legend().get_window_extent(renderer)
    frame = axes.get_window_extent(renderer)
    outside = [t.get_text() for t, box in zip(labels, boxes)
               if box.overlaps(legend) or not (frame.x0 <= box.x0 and box.x1 <= frame.x1
                                               and frame.y0 <= box.y0 and box.y1 <= frame.y1)]
    pyplot.close(figure)
    assert not overlapping and not on_a_point and not outside
