"""The procedural environment a refracted ray sees: the twin of shaders/environment.glsl.

A latitude–longitude checker of 15° cells in two greys, with the world's axes marked where
the direction is within 10° of them: +x red, +y green, +z blue (the south pole is grey).
"""
from __future__ import annotations

import numpy as np

from ..float32 import U, ULP

AXIS = np.cos(np.radians(10.0))
CELL = np.radians(15.0)
AXES = (np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0]))
COLOURS = (np.array([1.0, 0.1, 0.1]), np.array([0.1, 1.0, 0.1]), np.array([0.1, 0.1, 1.0]))
LIGHT, DARK = np.full(3, 0.8), np.full(3, 0.25)
# every colour it returns lies in [LOWEST, HIGHEST] per channel
LOWEST, HIGHEST = 0.1, 1.0
# GLSL's asin and atan, with dEQP's highp bound of 4096 ulp on results up to π
TRIG_ERROR = 4096 * ULP * np.pi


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


# -- environment = "scene": the opaque scene in a cube map around a transparent object ---------

# The GL specification's cube map face selection: for the major axis of d (faces +x, −x, +y,
# −y, +z, −z in order), the face coordinates sc, tc, as (component, sign) pairs; then
# s = (sc/|ma| + 1)/2, t = (tc/|ma| + 1)/2, and texel (floor(s·S), floor(t·S)), t = 0 the
# first row of the face's data.
FACE_COORDINATES = (((2, -1), (1, -1)), ((2, 1), (1, -1)), ((0, 1), (2, 1)),
                    ((0, 1), (2, -1)), ((0, 1), (1, -1)), ((0, -1), (1, -1)))


def face_directions(size: int) -> np.ndarray:
    """(6, S, S, 3) the unit direction through the centre of each texel, rows by t."""
    centre = (np.arange(size) + 0.5) / size * 2 - 1
    out = np.zeros((6, size, size, 3))
    for face, ((s_axis, s_sign), (t_axis, t_sign)) in enumerate(FACE_COORDINATES):
        major = face // 2
        out[face, ..., major] = 1.0 if face % 2 == 0 else -1.0
        out[face, :, :, s_axis] = s_sign * centre[None, :]
        out[face, :, :, t_axis] = t_sign * centre[:, None]
    return out / np.linalg.norm(out, axis=-1, keepdims=True)


class CubeMap:
    """Six faces of values with their float32 intervals, looked up by nearest texel. A
    texel whose own render is unsure (a silhouette in it) spans its neighbours' values."""

    def __init__(self, value: np.ndarray, lo: np.ndarray, hi: np.ndarray, unsure: np.ndarray):
        self.value, self.size = value, value.shape[1]
        pad = lambda a: np.pad(a, ((0, 0), (1, 1), (1, 1), (0, 0)), mode="edge")
        near_lo, near_hi = pad(lo), pad(hi)
        # the lowest and highest value of each texel's 3×3 neighbourhood
        S = self.size
        around = [(near_lo[:, 1 + a:S + 1 + a, 1 + b:S + 1 + b], near_hi[:, 1 + a:S + 1 + a, 1 + b:S + 1 + b])
                  for a in (-1, 0, 1) for b in (-1, 0, 1)]
        self.around_lo = np.minimum.reduce([l for l, _ in around])
        self.around_hi = np.maximum.reduce([h for _, h in around])
        self.lo = np.where(unsure[..., None], self.around_lo, lo)
        self.hi = np.where(unsure[..., None], self.around_hi, hi)
        self.lowest, self.highest = lo.min(axis=(0, 1, 2)), hi.max(axis=(0, 1, 2))

    def lookup(self, d: np.ndarray, radius: np.ndarray):
        """(value, lo, hi) seen along directions d (n, 3) known to within `radius` radians:
        a neighbouring texel within reach widens the interval to the neighbourhood, another
        face within reach to the whole map."""
        d = np.asarray(d, dtype=np.float64)
        magnitude = np.abs(d)
        major = np.argmax(magnitude, axis=1)
        face = 2 * major + (d[np.arange(len(d)), major] < 0)
        ma = magnitude[np.arange(len(d)), major]
        coords = np.zeros((len(d), 2))
        for f, pairs in enumerate(FACE_COORDINATES):
            mine = face == f
            for k, (axis, sign) in enumerate(pairs):
                coords[mine, k] = (sign * d[mine, axis] / ma[mine] + 1) / 2 * self.size
        texel = np.clip(np.floor(coords), 0, self.size - 1).astype(int)
        s, t = texel[:, 0], texel[:, 1]
        value, lo, hi = (a[face, t, s] for a in (self.value, self.lo, self.hi))
        # √3 e S bounds how far (in texels) an error e in the direction moves (s, t)·S
        reach = np.sqrt(3) * (np.asarray(radius) + 8 * U) * self.size + 1e-4
        frac = coords - np.floor(coords)
        crossing = np.minimum(frac, 1 - frac).min(axis=1) <= reach
        lo = np.where(crossing[:, None], self.around_lo[face, t, s], lo)
        hi = np.where(crossing[:, None], self.around_hi[face, t, s], hi)
        second = np.sort(magnitude, axis=1)[:, 1]
        other_face = ma - second <= 2 * (np.asarray(radius) + 8 * U)
        lo = np.where(other_face[:, None], self.lowest, lo)
        hi = np.where(other_face[:, None], self.highest, hi)
        return value, lo, hi
