"""Frame times measured side by side: these machines are shared and noisy, so what is compared
is timed in one process, frame by frame in turn, and reported as medians (and their ratios).

Each work item must include its own synchronisation (ctx.finish(), or a readback): timer
queries mean nothing on llvmpipe.
"""
from __future__ import annotations

import statistics
import time
from typing import Callable, Hashable, Iterable

WARM_UP = 3


def side_by_side(works: dict[Hashable, Callable[[], object]], frames: int,
                 rounds: Callable[[int], Iterable[int]] = range) -> dict[Hashable, float]:
    """{name: median milliseconds of one call}: after a warm-up of each, `frames` rounds in
    which every work runs once, in turn, so that a slow moment of the machine falls on all.
    `rounds(frames)` counts the rounds (a progress bar may wrap them)."""
    for work in works.values():
        for _ in range(WARM_UP):
            work()
    times: dict[Hashable, list[float]] = {name: [] for name in works}
    for _ in rounds(frames):
        for name, work in works.items():
            start = time.perf_counter()
            work()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) * 1e3 for name, t in times.items()}

