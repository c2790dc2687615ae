"""The procedural environment a refracted ray sees: the twin of shaders/environment.glsl.

A latitude–longitude checker of 15° cells in two greys, with the world's axes marked where
the direction is within 10° of them: +x red, +y green, +z blue (the south pole is grey).
"""
from __future__ import annotations

import numpy as np

AXIS = np.cos(np.radians(10.0))
CELL = np.radians(15.0)
AXES = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
COLOURS = (np.array([1.0, 0.1, 0.1]), np.array([0.1, 1.0, 0.1]), np.array([0.1, 0.1, 1.0]))
LIGHT, DARK = np.full(3, 0.8), np.full(3, 0.25)
# every colour it returns lies in [LOWEST, HIGHEST] per channel
LOWEST, HIGHEST = 0.1, 1.0
# GLSL's asin and atan, with dEQP's highp bound of 4096 ulp on results up to π
TRIG_ERROR = 4096 * 2.0**-23 * np.pi


def environment(d):
    """The colour seen along unit world-space directions d, (..., 3) → (..., 3)."""
    d = np.asarray(d, dtype=np.float64)
    latitude = np.arcsin(np.clip(d[..., 1], -1.0, 1.0))
    longitude = np.arctan2(d[..., 2], d[..., 0])
    parity = np.mod(np.floor(latitude / CELL) + np.floor(longitude / CELL), 2.0)
    out = np.where((parity < 0.5)[..., None], LIGHT, DARK)
    out = np.where((d[..., 1] <= -AXIS)[..., None], DARK, out)   # guard: the south pole
    for axis, colour in reversed(list(zip(AXES, COLOURS))):      # x is tested first in GLSL
        out = np.where((d @ axis >= AXIS)[..., None], colour, out)
    return out


def near_an_edge(d, radius):
    """Whether the colour may change within `radius` (radians) of d, plus the GPU's trig
    error: d is that close to a cell's edge or an axis mark's rim."""
    d = np.asarray(d, dtype=np.float64)
    radius = np.asarray(radius) + TRIG_ERROR
    latitude = np.arcsin(np.clip(d[..., 1], -1.0, 1.0))
    longitude = np.arctan2(d[..., 2], d[..., 0])
    rims = [np.abs(np.arccos(np.clip(d @ a, -1.0, 1.0)) - np.radians(10.0)) for a in AXES]
    rims.append(np.abs(np.arccos(np.clip(-d[..., 1], -1.0, 1.0)) - np.radians(10.0)))
    to_parallel = np.abs(latitude - CELL * np.round(latitude / CELL))
    to_meridian = np.abs(longitude - CELL * np.round(longitude / CELL)) * np.cos(latitude)
    return (np.minimum.reduce(rims + [to_parallel, to_meridian]) <= radius)
