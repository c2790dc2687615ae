"""A whole render in float64: rasterise, evaluate as the shading method defines, map to pixels.

    flat     one evaluation per triangle at its centroid with the face normal (P1−P0)×(P2−P0)
    gouraud  one evaluation per vertex with its normal; colours interpolated perspective-correctly
    phong    position and normal interpolated perspective-correctly, the normal renormalised,
             one evaluation per pixel centre
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from ..features import Features
from ..scene import Scene
from . import error
from .error import INTERPOLATE, TINY, TRANSFORM, U
from .raster import EyeMesh, Fragments, View, eye_meshes, rasterise
from .shade import Evaluation, Points, eye_lights, illuminate
from .terms import NORMAL_FLOOR, shading_normal


@dataclass
class OracleImage:
    """The oracle's render: the image, the float32 interval around it, and every term."""
    scene: Scene
    features: Features
    image: np.ndarray        # (H, W, 3) float64
    lo: np.ndarray           # (H, W, 3): a float32 GPU's value lies in [lo, hi]
    hi: np.ndarray
    fragments: Fragments
    ambiguous: np.ndarray    # (H, W) bool: the centre is within a sub-pixel unit of an edge
                             # across which the shading jumps (which side the GPU takes is open)
    _evaluation: Evaluation
    _to_pixels: Callable[[np.ndarray], np.ndarray]

    @property
    def covered(self) -> np.ndarray:
        return self.fragments.covered

    @property
    def term_names(self) -> list[str]:
        return list(self._evaluation.terms)

    def term(self, name: str) -> np.ndarray:
        """One term as an image, (H, W) or (H, W, 3), NaN where nothing is hit. Gouraud's
        terms are interpolated from the vertices and flat's are the triangle's."""
        values = self._to_pixels(self._evaluation.terms[name])
        H, W = self.image.shape[:2]
        out = np.full((H * W,) + values.shape[1:], np.nan)
        out[np.flatnonzero(self.covered)] = values
        return out.reshape((H, W) + values.shape[1:])

    def terms_at(self, column: int, row: int) -> dict[str, np.ndarray]:
        """Every term at one pixel (empty where nothing is hit)."""
        if not self.covered[row, column]:
            return {}
        k = int(np.count_nonzero(self.covered.reshape(-1)[:row * self.image.shape[1] + column]))
        return {name: self._to_pixels(values)[k] for name, values in self._evaluation.terms.items()}


def render(scene: Scene, features: Features, width: int, height: int,
           subpixel_bits: int = 8) -> OracleImage:
    """The oracle's image of `scene` as the GPU would render it with these Features.

    `subpixel_bits` is the GPU's GL_SUBPIXEL_BITS: how far from the exact pixel centre its
    rasteriser may sample (see error.py)."""
    view = View.of(scene.camera, width, height)
    meshes = eye_meshes(scene)
    fragments = rasterise(meshes, view)
    shift = 2.0**-subpixel_bits
    shade = {"phong": _phong, "gouraud": _gouraud, "flat": _flat}[features.shading]
    evaluation, to_pixels, lo, hi, ambiguous = shade(scene, features, meshes, fragments, shift)

    background = np.asarray(scene.render.background, dtype=np.float64)
    index = np.flatnonzero(fragments.covered)
    image = np.broadcast_to(background, (height * width, 3)).copy()
    low, high = image * (1 - U), image * (1 + U)     # the clear colour, stored as float32
    image[index], low[index], high[index] = to_pixels(evaluation.value), lo, hi
    shape = (height, width, 3)
    flags = np.zeros(height * width, dtype=bool)
    flags[index] = ambiguous
    return OracleImage(scene, features, image.reshape(shape), low.reshape(shape),
                       high.reshape(shape), fragments, flags.reshape(height, width),
                       evaluation, to_pixels)


# -- the three shading methods: evaluation points, and how they reach the pixels -------------

def _materials(scene: Scene, owner: np.ndarray):
    materials = [scene.materials[obj.material] for obj in scene.objects]
    table = {name: np.array([getattr(m, name) for m in materials], dtype=np.float64)
             for name in ("ka", "kd", "ks", "ns")}
    return {name: values[owner] for name, values in table.items()}


def _pixel_corners(meshes: list[EyeMesh], fragments: Fragments, attribute: str):
    """(n, 3, …) the attribute at the three corners of each covered pixel's triangle."""
    obj = fragments.object[fragments.covered]
    out = None
    for k, mesh in enumerate(meshes):
        mine = obj == k
        values = getattr(mesh, attribute)[mesh.faces[fragments.triangle[mine]]]
        if out is None:
            out = np.zeros((len(obj),) + values.shape[1:])
        out[mine] = values
    return out if out is not None else np.zeros((0, 3, 3))


def _interpolate(fragments: Fragments, corners: np.ndarray, shift: float):
    """Σ b_i a_i of a vector attribute at each pixel, and the radius (on its norm) that the
    GPU's interpolation adds: rounding, and the sub-pixel shift of the sample (error.py)."""
    value = np.einsum("nk,nkj->nj", fragments.bary, corners)
    dx = np.einsum("nk,nkj->nj", fragments.bary_dx, corners)
    dy = np.einsum("nk,nkj->nj", fragments.bary_dy, corners)
    largest = np.linalg.norm(np.abs(corners).max(axis=1), axis=1)
    return value, INTERPOLATE * largest + shift * (np.linalg.norm(dx, axis=1) + np.linalg.norm(dy, axis=1))


def _seam_ambiguity(meshes, fragments: Fragments, shift: float) -> np.ndarray:
    """Pixels within a sub-pixel unit of an edge where the attributes jump (split normals)."""
    obj = fragments.object[fragments.covered]
    near = fragments.edge_distance <= shift
    seam = np.zeros_like(near)
    for k, mesh in enumerate(meshes):
        mine = obj == k
        seam[mine] = mesh.seam[fragments.triangle[mine]]
    return np.any(near & seam, axis=1)


def _phong(scene, features, meshes, fragments, shift):
    P_corner = _pixel_corners(meshes, fragments, "positions")
    scale = _pixel_corners(meshes, fragments, "position_scale")
    n_corner = _pixel_corners(meshes, fragments, "normals")
    n_scale = _pixel_corners(meshes, fragments, "normal_scale")
    P, P_radius = _interpolate(fragments, P_corner, shift)
    P_radius += np.sum(fragments.bary * TRANSFORM * scale, axis=1)
    n, n_radius = _interpolate(fragments, n_corner, shift)
    n_radius += np.sum(fragments.bary * TRANSFORM * n_scale, axis=1)
    length = np.linalg.norm(n, axis=1)
    # the triangle's winding normal, which the GPU finds from cross(dFdx P, dFdy P): each
    # derivative is a difference of two interpolated positions
    dPdx = np.einsum("nk,nkj->nj", fragments.bary_dx, P_corner)
    dPdy = np.einsum("nk,nkj->nj", fragments.bary_dy, P_corner)
    winding = np.cross(P_corner[:, 1] - P_corner[:, 0], P_corner[:, 2] - P_corner[:, 0])
    geometric = winding / np.maximum(np.linalg.norm(winding, axis=1), 1e-300)[:, None]
    geometric_radius = error.unit_radius(
        2 * P_radius * (np.linalg.norm(dPdx, axis=1) + np.linalg.norm(dPdy, axis=1)),
        np.linalg.norm(np.cross(dPdx, dPdy), axis=1))
    N = shading_normal(n, geometric)
    fallback = length**2 < NORMAL_FLOOR
    N_radius = np.where(fallback, geometric_radius, error.unit_radius(n_radius, length))
    # where |n|² is within its error of the floor, the GPU may take either normal
    undecided = np.abs(length**2 - NORMAL_FLOOR) <= 2 * length * n_radius + n_radius**2
    points = Points(P, P_radius, N, N_radius,
                    **_materials(scene, fragments.object[fragments.covered]))
    evaluation = illuminate(points, eye_lights(scene, features), scene.ambient, features)
    return (evaluation, lambda values: values, evaluation.lo, evaluation.hi,
            _seam_ambiguity(meshes, fragments, shift) | undecided)


def _gouraud(scene, features, meshes, fragments, shift):
    # every vertex of every object is lit once (the vertex stage does the same)
    P = np.concatenate([m.positions for m in meshes])
    n = np.concatenate([m.normals for m in meshes])
    length = np.linalg.norm(n, axis=1)
    owner = np.concatenate([np.full(len(m.positions), k) for k, m in enumerate(meshes)])
    # a vertex has no triangle: a zero normal lights nothing but the ambient term
    points = Points(P, TRANSFORM * np.concatenate([m.position_scale for m in meshes]),
                    shading_normal(n, np.zeros(3)),
                    error.unit_radius(TRANSFORM * np.concatenate([m.normal_scale for m in meshes]), length),
                    **_materials(scene, owner))
    evaluation = illuminate(points, eye_lights(scene, features), scene.ambient, features)

    offsets = np.cumsum([0] + [len(m.positions) for m in meshes])
    obj = fragments.object[fragments.covered]
    corners = np.zeros((len(obj), 3), dtype=np.int64)   # global vertex index of each corner
    for k, mesh in enumerate(meshes):
        mine = obj == k
        corners[mine] = mesh.faces[fragments.triangle[mine]] + offsets[k]

    def to_pixels(values):
        v = values[corners]
        b = fragments.bary.reshape(fragments.bary.shape + (1,) * (v.ndim - 2))
        return np.sum(b * v, axis=1)

    # per channel: the interpolation's rounding and the sub-pixel shift of the colour
    colours = evaluation.value[corners]
    dx = np.abs(np.einsum("nk,nkc->nc", fragments.bary_dx, colours))
    dy = np.abs(np.einsum("nk,nkc->nc", fragments.bary_dy, colours))
    # (each of its ~16 operations may also flush a denormal: 16 · 2⁻¹²⁶)
    spread = INTERPOLATE * np.abs(colours).max(axis=1) + shift * (dx + dy) + 16 * TINY
    lo, hi = to_pixels(evaluation.lo) - spread, to_pixels(evaluation.hi) + spread
    return evaluation, to_pixels, lo, hi, _seam_ambiguity(meshes, fragments, shift)


def _flat(scene, features, meshes, fragments, shift):
    # every triangle of every object is lit once, at its centroid with its face normal
    corners = np.concatenate([m.positions[m.faces] for m in meshes])          # (T, 3, 3)
    scale = np.concatenate([m.position_scale[m.faces] for m in meshes])        # (T, 3)
    owner = np.concatenate([np.full(len(m.faces), k) for k, m in enumerate(meshes)])
    radius = TRANSFORM * scale
    P = corners.mean(axis=1)
    P_radius = radius.mean(axis=1) + 4 * U * np.linalg.norm(P, axis=1)
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    l1, l2 = np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)
    r1 = radius[:, 0] + radius[:, 1] + U * l1
    r2 = radius[:, 0] + radius[:, 2] + U * l2
    cross = np.cross(e1, e2)
    length = np.linalg.norm(cross, axis=1)
    N = cross / np.maximum(length, 1e-300)[:, None]
    N_radius = error.unit_radius(l1 * r2 + l2 * r1 + 3 * U * l1 * l2, length)
    points = Points(P, P_radius, N, N_radius, **_materials(scene, owner))
    evaluation = illuminate(points, eye_lights(scene, features), scene.ambient, features)

    offsets = np.cumsum([0] + [len(m.faces) for m in meshes])
    obj = fragments.object[fragments.covered]
    face = fragments.triangle + offsets[obj] if len(obj) else np.zeros(0, dtype=np.int64)
    neighbour = np.full((len(obj), 3), -1)
    for k, mesh in enumerate(meshes):
        mine = obj == k
        across = mesh.neighbour[fragments.triangle[mine]]
        neighbour[mine] = np.where(across >= 0, across + offsets[k], -1)

    lo, hi = evaluation.lo[face], evaluation.hi[face]
    # within a sub-pixel unit of one edge the GPU may take the triangle across it
    near = fragments.edge_distance <= shift
    for k in range(3):
        other = near[:, k] & (neighbour[:, k] >= 0)
        lo[other] = np.minimum(lo[other], evaluation.lo[neighbour[other, k]])
        hi[other] = np.maximum(hi[other], evaluation.hi[neighbour[other, k]])
    # near a corner (two edges) or a border, more triangles are candidates: left open
    ambiguous = (near.sum(axis=1) > 1) | np.any(near & (neighbour < 0), axis=1)
    return evaluation, lambda values: values[face], lo, hi, ambiguous
