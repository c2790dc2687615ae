"""`lighting-demo bench`'s rows as bench.md, the table with the targets' ratios beneath it,
and as bench.csv, one line a row (apps/bench.py measures them).
"""
from __future__ import annotations

import csv
import io

COLUMNS = ("group", "configuration", "shading", "triangles", "lights", "width", "height",
           "specular", "ns", "viewer", "frame_ms", "error_max", "error_mean", "error_p99",
           "vs_reference_max", "vs_reference_mean", "measured_as")
# (measured_as: the row a configuration that several groups list was measured under; its
# other rows show that measurement)


def targets(ratios: dict[str, float], pyrender_problem: str) -> list[str]:
    """The speed targets: each a ratio of frame times measured side by side."""
    lines = [f"Phong, 4 point lights, 20k triangles / pass-through: "
             f"{ratios['phong / pass-through']:.2f} (target ≤ 1.5)",
             f"  - the naive Phong shader / pass-through: {ratios['naive / pass-through']:.2f}, "
             f"what the lighting itself costs here; Phong / naive: "
             f"{ratios['phong / naive']:.2f}, what the stages' structure and the guards cost",
             f"  - the naive Phong shader at the rate of full blocks of pixels / pass-through: "
             f"{ratios['full-block / pass-through']:.2f}, an estimate of the least a Phong shader "
             "could take here: the pass-through plus the lighting of each covered pixel where "
             "no block of pixels is shared (measured on 80 large triangles; a fine mesh shares "
             "blocks among small triangles, each shaded whole)",
             f"uber-shader / specialised variant, ambient + diffuse: "
             f"{ratios['uber / specialised']:.2f}× (target ≥ 3)"]
    if "pyrender / phong" in ratios:
        lines += [f"pyrender / Phong: {ratios['pyrender / phong']:.2f}× (target ≥ 4)",
                  f"  - pyrender always draws with 4× MSAA (its renderer fixes it); against "
                  f"our Phong at --msaa 4: {ratios['pyrender / phong, both 4× MSAA']:.2f}×"]
    else:
        lines.append(f"pyrender: not measured: {pyrender_problem}")
    return lines


def table_markdown(rows: list[dict], header: dict) -> str:
    lines = [f"Machine: {header['machine']}; GL renderer: {header['renderer']}; backend: "
             f"{header['backend']}.", "",
             "| group | configuration | size | frame (ms) | error max | error mean | error p99 | vs reference max | vs reference mean |",
             "|---|---|---|---|---|---|---|---|---|"]
    number = lambda v: f"{v:.1e}" if isinstance(v, float) else "–"
    for r in rows:
        lines.append(f"| {r['group']} | {r['configuration']} | {r['width']}×{r['height']} | "
                     f"{r['frame_ms']:.2f} | " + " | ".join(number(r[k]) for k in (
                         "error_max", "error_mean", "error_p99", "vs_reference_max",
                         "vs_reference_mean")) + " |")
    lines += ["", f"The oracle itself (float64 NumPy on the CPU), {header['oracle_configuration']}: "
                  f"{header['oracle_ms']:.0f} ms.", ""]
    beside = header["beside_pyrender_ms"]
    lines += ["The rows above are timed side by side, all of them frame by frame in turn"
              + (f", except pyrender's two rows, timed in pyrender's own process beside our "
                 f"Phong ({beside:.2f} ms there)" if beside else "")
              + ". The ratios below are of those times, but for the full-block estimate, "
                "timed in a round of its own:", ""]
    lines += [line if line.startswith("  - ") else f"- {line}"
              for line in targets(header["ratios"], header["pyrender_problem"])] + [""]
    return "\n".join(lines)


def table_csv(rows: list[dict]) -> str:
    buffer = io.StringIO()
    writer = csv.DictWriter(buffer, fieldnames=COLUMNS, lineterminator="\n")
    writer.writeheader()
    for row in rows:
        writer.writerow({k: (f"{v:.6g}" if isinstance(v, float) else v) for k, v in row.items()})
    return buffer.getvalue()
