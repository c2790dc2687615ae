"""`lighting-demo bench`'s rows as plots (matplotlib): pareto.png, error against frame time,
and scaling.png, Phong's frame time against pixels, triangles and lights (apps/bench.py
measures them).
"""
from __future__ import annotations

import textwrap

import numpy as np

# The groups that are trade-offs of accuracy for time: the same picture (the standard scene at
# the standard size, every stage), rendered in other ways
TRADE_OFFS = ("shading × mesh", "specular", "viewer")


def plots(rows: list[dict]) -> dict[str, bytes]:
    from .plotting import png_bytes_of, pyplot
    figures = {"pareto.png": pareto_figure(rows, pyplot()),
               "scaling.png": scaling_figure(rows, pyplot())}
    for figure in figures.values():
        figure.tight_layout()
    return {name: png_bytes_of(figure) for name, figure in figures.items()}


def pareto_figure(rows: list[dict], pyplot):
    """Error against time, one labelled point per configuration, and the trade-offs' front."""
    points = distinct_points(rows)
    figure, axes = pyplot.subplots(figsize=(8, 6))
    xs, ys = [r["frame_ms"] for *_, r in points], [r["vs_reference_mean"] for *_, r in points]
    axes.scatter(xs, ys, s=18, c=[f"C{i}" for i in range(len(points))])
    # placed after the layout, which moves the points under them, and left out of it, so
    # that the layout of the saved figure moves nothing
    names = [axes.text(x, y, textwrap.fill(" = ".join(labels), 48), fontsize=6,
                       in_layout=False) for (labels, *_), x, y in zip(points, xs, ys)]
    # the front of the trade-offs: the groups that render one picture in other ways (the
    # others change the picture: its lights, its size, its stages)
    front = pareto_front([r for _, groups, r in points if set(groups) & set(TRADE_OFFS)])
    axes.step([r["frame_ms"] for r in front], [r["vs_reference_mean"] for r in front],
              where="post", color="grey", linestyle="--", linewidth=0.8,
              label="Pareto front of " + ", ".join(TRADE_OFFS) +
                    ":\nnothing to its left is more accurate")
    axes.legend(fontsize=7, loc="center right")
    axes.set_xlabel("frame time (ms)")
    axes.set_ylabel("mean |GPU − reference| (Phong, finest sphere)")
    axes.set_yscale("symlog", linthresh=1e-6)
    axes.set_title("What accuracy costs in time")
    figure.tight_layout()
    place_labels(axes, names, xs, ys)
    return figure


def place_labels(axes, names, xs, ys, gap: float = 4.0) -> None:
    """Each label at the nearest free place round its point, searched outwards in rings a few
    pixels apart: inside the axes, overlapping no point, the legend or a label placed before
    it (where no place is free, the one overlapping fewest). A label off its point's first
    ring is tied to it by a line. (adjustText's forces left labels on one another where
    several configurations share a point.)"""
    from matplotlib.transforms import Bbox
    axes.set_autoscale_on(False)   # the leader lines must not move the limits
    renderer = axes.figure.canvas.get_renderer()
    to_pixels, to_data = axes.transData, axes.transData.inverted()
    inside = axes.get_window_extent(renderer)
    points = [to_pixels.transform((x, y)) for x, y in zip(xs, ys)]
    taken = [Bbox.from_extents(px - gap, py - gap, px + gap, py + gap) for px, py in points]
    if axes.get_legend():
        taken.append(axes.get_legend().get_window_extent(renderer))
    first_ring = 1.5 * gap   # at 45° a corner there just clears its own point's box
    places = [(r, a) for r in np.arange(first_ring, 40 * gap, 1.5 * gap)
              for a in np.radians(np.arange(45, 405, 30))]

    def put(name, px, py, radius, angle):
        """The label at that place: its box, and how many things it clashes with there."""
        dx, dy = radius * np.cos(angle), radius * np.sin(angle)
        name.set_position(to_data.transform((px + dx, py + dy)))
        name.set_horizontalalignment("left" if dx >= 0 else "right")
        name.set_verticalalignment("bottom" if dy >= 0 else "top")
        box = name.get_window_extent(renderer)
        fits = inside.x0 <= box.x0 and box.x1 <= inside.x1 and \
            inside.y0 <= box.y0 and box.y1 <= inside.y1
        return box, (not fits) + sum(box.overlaps(other) for other in taken)

    for name, (px, py) in zip(names, points):
        best = None   # (clashes, place)
        for place in places:
            box, clashes = put(name, px, py, *place)
            if best is None or clashes < best[0]:
                best = (clashes, place)
            if clashes == 0:
                break
        radius, angle = best[1]
        if best[1] != place:   # none was free: back to the one of fewest clashes
            box, _ = put(name, px, py, radius, angle)
        taken.append(box)
        if radius > first_ring:
            end = (px + radius * np.cos(angle), py + radius * np.sin(angle))
            axes.plot(*zip(to_data.transform((px, py)), to_data.transform(end)),
                      color="grey", linewidth=0.5)


def scaling_figure(rows: list[dict], pyplot):
    """Phong's frame time against pixels, triangles and lights, beside linear growth."""
    from matplotlib.ticker import FormatStrFormatter, LogLocator, NullFormatter
    figure, axes = pyplot.subplots(1, 3, figsize=(12, 3.8))
    for axis, group, x, tick, label in (
            (axes[0], "resolution", lambda r: r["width"] * r["height"],
             lambda r: f"{r['width']}×{r['height']}", "pixels"),
            (axes[1], "shading × mesh", lambda r: r["triangles"], lambda r: str(r["triangles"]),
             "triangles"),
            (axes[2], "lights", lambda r: r["lights"], lambda r: str(r["lights"]), "point lights")):
        chosen = [r for r in rows if r["group"] == group and (group != "shading × mesh"
                                                              or r["shading"] == "phong")]
        xs, ys = [x(r) for r in chosen], [r["frame_ms"] for r in chosen]
        axis.plot(xs, ys, "o-", label="Phong")
        # on log-log axes linear growth is a line of slope 1: the target's limit, drawn
        # through the first point (a curve under it grows more slowly)
        axis.plot([xs[0], xs[-1]], [ys[0], ys[0] * xs[-1] / xs[0]], "--", color="grey",
                  linewidth=0.8, label=f"linear in {label}")
        axis.set_xlabel(label)
        axis.set_ylabel("frame time (ms)")
        axis.set_xscale("log")
        axis.set_yscale("log")
        axis.set_xticks(xs, [tick(r) for r in chosen], minor=False)
        axis.set_xticks([], minor=True)
        axis.yaxis.set_major_locator(LogLocator(subs=(1.0, 2.0, 5.0)))   # 1, 2, 5, 10, 20 ms
        axis.yaxis.set_major_formatter(FormatStrFormatter("%g"))
        axis.yaxis.set_minor_formatter(NullFormatter())
        axis.legend(fontsize=7)
    figure.suptitle("Scaling (Phong)")
    return figure


def distinct_points(rows: list[dict]) -> list[tuple[list[str], list[str], dict]]:
    """The configurations (not the baselines) once each, as measured: the labels and the
    groups of all their rows, and the measurement."""
    points: dict[str, tuple[list[str], list[str], dict]] = {}
    for r in rows:
        if r["group"] != "baseline":
            labels, groups, _ = points.setdefault(r["measured_as"], ([], [], r))
            labels.append(r["configuration"])
            groups.append(r["group"])
    return list(points.values())


def pareto_front(rows: list[dict]) -> list[dict]:
    """The rows no other row beats in both frame time and error against the reference, by
    time: each more accurate than every faster one."""
    front = []
    for r in sorted(rows, key=lambda r: (r["frame_ms"], r["vs_reference_mean"])):
        if not front or r["vs_reference_mean"] < front[-1]["vs_reference_mean"]:
            front.append(r)
    return front


