"""The three shading methods as the GPU path defines them: where the lighting is evaluated,
and how the evaluations reach the pixels, with the float32 interval each adds on the way.

    flat     one evaluation per triangle at its centroid with the face normal (P1−P0)×(P2−P0)
    gouraud  one evaluation per vertex with its normal; colours interpolated perspective-correctly
    phong    position and normal interpolated perspective-correctly, the normal renormalised,
             one evaluation per pixel centre

The lighting sum at each evaluation point is shade.py's. Geometry keeps what renders of one
scene's geometry share, the interpolation's parts among them.
"""
from __future__ import annotations

from typing import Callable

import numpy as np

from ..features import Features
from ..float32 import TINY, U
from ..scene import Scene
from . import error
from .error import INTERPOLATE, ORIGIN_INTERPOLATE, TRANSFORM
from .raster import EyeMesh, Fragments, edge_planes, origin_distances, ray_weights, view_matrix
from .shade import Evaluation, Points, eye_lights, illuminate, refracted
from .terms import NORMAL_FLOOR, shading_normal


class Geometry:
    """What renders of one scene's geometry share, whatever their lights and stages: the
    eye-space meshes, the rays' hits, the front-most fragments and what their interpolation
    takes from the geometry: for Phong shading the positions and normals there, for Gouraud
    the vertices at each pixel's corners, their depths and the triangles across the edges
    near it. `check` passes one Geometry to its renders of each stage set and of each light
    alone, `figures --check` to a figure's panels. It keeps one geometry: a render of other
    objects, another camera or size starts it anew."""

    def __init__(self) -> None:
        self._of = None   # the objects, camera, size, … that the parts kept are of
        self._parts: dict = {}

    def serve(self, of: tuple) -> None:
        """Ready for a render of `of`: the parts kept, if they are of it, else none."""
        if self._of != of:
            self._of, self._parts = of, {}

    def part(self, key, make: Callable):
        """The part named `key`, made by `make()` the first time it is asked for, its arrays
        made read-only: a render that wrote into one would change the next render's."""
        if key not in self._parts:
            self._parts[key] = _read_only(make())
        return self._parts[key]


def _read_only(value):
    """`value` with its arrays, and those of the objects and sequences in it, read-only."""
    if isinstance(value, np.ndarray):
        value.setflags(write=False)
    elif isinstance(value, (tuple, list)):
        for item in value:
            _read_only(item)
    elif hasattr(value, "__dict__"):
        for item in vars(value).values():
            if isinstance(item, (np.ndarray, tuple, list)):
                _read_only(item)
    return value


def _materials(scene: Scene, owner: np.ndarray):
    materials = [scene.materials[obj.material] for obj in scene.objects]
    table = {name: np.array([getattr(m, name) for m in materials], dtype=np.float64)
             for name in ("ka", "kd", "ks", "ns", "kt", "eta")}
    return {"owner": owner} | {name: values[owner] for name, values in table.items()}


def _evaluate(scene: Scene, features: Features, points: Points, maps=None) -> Evaluation:
    """The lecture's sum at the points, and for the refraction stage the blend with the
    environment along the bent ray (`maps`: each transparent object's CubeMap, for
    environment = "scene")."""
    evaluation = illuminate(points, eye_lights(scene, features), scene.ambient, features)
    if features.refraction:
        evaluation = refracted(points, evaluation, features,
                               view_matrix(scene.camera)[:3, :3].T, maps)
    return evaluation


def _back_facing(corners: np.ndarray) -> np.ndarray:
    """(n, 3, 3) eye-space triangles → which face away from the eye at the origin (their
    winding normal points away: what the GPU's gl_FrontFacing says of the projection)."""
    winding = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    return _dot(winding, corners[:, 0]) > 0


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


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
    change_x, change_y = np.linalg.norm(dx, axis=1), np.linalg.norm(dy, axis=1)
    return value, _interpolation_rounding(fragments, largest, change_x, change_y) + \
        shift * (change_x + change_y)


FLUSHABLE_COLOUR = TINY * 2.0**14   # a difference over 2¹³ pixels (8192²) below 2⁻¹²⁶, twice


def _interpolation_rounding(fragments: Fragments, largest: np.ndarray, change_x: np.ndarray,
                            change_y: np.ndarray) -> np.ndarray:
    """The rounding of the GPU's interpolation at each pixel, for vertex values of at most
    `largest` ((n,) or (n, channels)) that change by `change_x` and `change_y` (the same
    shape) a pixel: more where the barycentrics change fast, and more where the planes'
    terms are large at the framebuffer's origin, from which llvmpipe evaluates them: there
    with the attribute's own slopes, and with any vertex values' on a triangle the GPU may
    clip (error.py)."""
    def per_pixel(values):
        return values.reshape((-1,) + (1,) * (largest.ndim - 1))

    slopes = np.abs(fragments.bary_dx).sum(axis=1) + np.abs(fragments.bary_dy).sum(axis=1)
    x, y = origin_distances(np.flatnonzero(fragments.covered), fragments.view)
    own = largest * per_pixel(fragments.q_lever + fragments.anchor_lever) \
        + change_x * per_pixel(x) + change_y * per_pixel(y)
    any_values = largest * per_pixel(fragments.origin_lever + fragments.anchor_lever)
    return largest * per_pixel(INTERPOLATE * (1.0 + slopes)) + ORIGIN_INTERPOLATE * np.where(
        per_pixel(fragments.clippable), any_values, own)


def _near_a_corner(fragments: Fragments, shift: float) -> np.ndarray:
    """Pixels within a sub-pixel unit of two edges of their triangle: the GPU's vertex,
    snapped to its sub-pixel grid, may put the centre in any triangle of the corner's fan, not
    only in those across the edges. Left open (Gouraud and flat shading)."""
    return np.count_nonzero(fragments.edge_distance <= shift, axis=1) > 1


def _seam_ambiguity(meshes, fragments: Fragments, shift: float) -> np.ndarray:
    """Pixels within a sub-pixel unit of an edge where the attributes jump (split normals)."""
    obj = fragments.object[fragments.covered]
    near = fragments.edge_distance <= shift
    seam = np.zeros_like(near)
    for k, mesh in enumerate(meshes):
        mine = obj == k
        seam[mine] = mesh.seam[fragments.triangle[mine]]
    return np.any(near & seam, axis=1)


def phong_geometry(features, meshes, fragments, shift) -> tuple:
    """Phong's interpolated position and unit normal at each covered pixel, with their
    radii, and the pixels where the GPU may take either normal or either side of a seam:
    what does not depend on the lights."""
    P_corner = _pixel_corners(meshes, fragments, "positions")
    scale = _pixel_corners(meshes, fragments, "position_scale")
    n_corner = _pixel_corners(meshes, fragments, "normals")
    n_corner_radius = _pixel_corners(meshes, fragments, "normal_radius")
    P, P_radius = _interpolate(fragments, P_corner, shift)
    P_radius += np.sum(fragments.bary * TRANSFORM * scale, axis=1)
    n, n_radius = _interpolate(fragments, n_corner, shift)
    n_radius += np.sum(fragments.bary * n_corner_radius, axis=1)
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
    if features.transparency:   # a transparent back face is lit from the viewer's side
        N = np.where(_back_facing(P_corner)[:, None], -N, N)
    fallback = length**2 < NORMAL_FLOOR
    N_radius = np.where(fallback, geometric_radius, error.unit_radius(n_radius, length))
    # where |n|² is within its error of the floor, the GPU may take either normal
    undecided = np.abs(length**2 - NORMAL_FLOOR) <= 2 * length * n_radius + n_radius**2
    return P, P_radius, N, N_radius, _seam_ambiguity(meshes, fragments, shift) | undecided


def phong(scene, features, meshes, fragments, shift, maps, interpolated):
    P, P_radius, N, N_radius, ambiguous = interpolated   # phong_geometry's
    points = Points(P, P_radius, N, N_radius,
                    **_materials(scene, fragments.object[fragments.covered]))
    evaluation = _evaluate(scene, features, points, maps)
    return evaluation, lambda values: values, evaluation.lo, evaluation.hi, ambiguous


def gouraud_geometry(features, meshes, fragments, shift) -> tuple:
    """What Gouraud's interpolation at each covered pixel takes from the geometry alone, not
    from the lights: the vertex at each corner (the turned one of a transparent back face),
    the corners' depths, and the triangles across the edges within a sub-pixel unit."""
    P = np.concatenate([m.positions for m in meshes])
    offsets = np.cumsum([0] + [len(m.positions) for m in meshes])
    obj = fragments.object[fragments.covered]
    corners = np.zeros((len(obj), 3), dtype=np.int64)   # global vertex index of each corner
    for k, mesh in enumerate(meshes):
        mine = obj == k
        corners[mine] = mesh.faces[fragments.triangle[mine]] + offsets[k]
    if features.transparency:   # a back-facing triangle takes the turned vertices' colours
        corners += np.where(_back_facing(P[corners]), len(P), 0)[:, None]
    depth = -P[corners % len(P)][..., 2]   # a turned vertex (transparency) is where it was
    nearest, farthest = _corner_reduce(np.minimum, depth), _corner_reduce(np.maximum, depth)
    ratio = np.minimum(np.where(nearest > 0, farthest / np.maximum(nearest, 1e-300), 2.0**20),
                       2.0**20)
    x, y = origin_distances(np.flatnonzero(fragments.covered), fragments.view)
    w = np.abs(np.sum(fragments.bary * depth, axis=1))   # eye-space depth is linear in b
    across = []   # for each edge k: the pixels near it, and the triangle across it there
    for k in range(3):
        rows = np.flatnonzero(fragments.edge_distance[:, k] <= shift)
        face = np.full(len(rows), -1)
        for m, mesh in enumerate(meshes):
            mine = obj[rows] == m
            face[mine] = mesh.neighbour[fragments.triangle[rows[mine]], k]
        rows, face, owners = rows[face >= 0], face[face >= 0], obj[rows][face >= 0]
        if not len(rows):
            continue
        vertex = np.concatenate([meshes[m].faces[f][None] for m, f in zip(owners, face)]) \
            + offsets[owners][:, None]
        corners_P = P[vertex]
        b, b_dx, b_dy = _barycentrics(corners_P, fragments, rows)
        if features.transparency:
            vertex = vertex + np.where(_back_facing(corners_P), len(P), 0)[:, None]
        across.append((rows, vertex, b, b_dx, b_dy))
    return (corners, np.maximum(depth, 1.0), ratio, TINY * (x + y) * w, across,
            _seam_ambiguity(meshes, fragments, shift) | _near_a_corner(fragments, shift))


def _corner_reduce(ufunc, values: np.ndarray) -> np.ndarray:
    """`ufunc` (np.minimum, np.maximum) over the three corners, axis 1 of `values`: the same
    as .min(axis=1) or .max(axis=1), several times faster across so short an axis."""
    return ufunc(ufunc(values[:, 0], values[:, 1]), values[:, 2])


def gouraud(scene, features, meshes, fragments, shift, maps, interpolation):
    corners, depth_at_least_1, ratio, drift, across, ambiguous = interpolation
    # every vertex of every object is lit once (the vertex stage does the same)
    P = np.concatenate([m.positions for m in meshes])
    owner = np.concatenate([np.full(len(m.positions), k) for k, m in enumerate(meshes)])
    # a vertex has no triangle: a zero normal (unit_normal keeps it 0) lights nothing but the
    # ambient term
    points = Points(P, TRANSFORM * np.concatenate([m.position_scale for m in meshes]),
                    np.concatenate([m.normals for m in meshes]),
                    np.concatenate([m.normal_radius for m in meshes]),
                    **_materials(scene, owner))
    if features.transparency:   # each vertex also lit with its normal turned, for back faces
        points = Points(*[np.concatenate([v, -v if name == "N" else v])
                          for name, v in vars(points).items()])
    evaluation = _evaluate(scene, features, points, maps)
    # a vertex colour that pow's error leaves unbounded above (a_l or n_s past about 2.7·10⁸)
    # leaves every pixel it is interpolated into unbounded: worked out with 0 in its place
    # (0 · inf would be NaN), then set to ±inf
    unbounded = np.isinf(evaluation.hi)
    v_lo, v_hi = evaluation.lo, np.where(unbounded, 0.0, evaluation.hi)
    width = v_hi - v_lo

    def to_pixels(values):
        """Σ b_k values[corner k], summed from 0 in corner order as np.sum(axis=1) would (a
        sum of −0s is +0), without an (n, 3, …) array"""
        b = fragments.bary.reshape(fragments.bary.shape + (1,) * (values.ndim - 1))
        return (0.0 + b[:, 0] * values[corners[:, 0]] + b[:, 1] * values[corners[:, 1]]
                + b[:, 2] * values[corners[:, 2]])

    def change(slopes, vertex):
        """|∂colour| a pixel along each of `slopes`, the barycentrics' slopes, for vertex
        colours anywhere in their bounds (a light at a vertex: 10⁶ there, where the value is
        0.01)."""
        value, spread = evaluation.value[vertex], width[vertex]
        return sum(np.abs(np.einsum("nk,nkc->nc", slope, value))
                   + np.einsum("nk,nkc->nc", np.abs(slope), spread) for slope in slopes)

    # per channel: the interpolation's rounding and the sub-pixel shift of the colour, both
    # for vertex colours anywhere in their bounds
    moved = shift * change((fragments.bary_dx, fragments.bary_dy), corners)
    # (each of its ~16 operations may also flush a denormal: 16 · 2⁻¹²⁶)
    magnitude = np.maximum(np.abs(v_lo), np.abs(v_hi))[corners]  # (n, 3, c)
    largest = _corner_reduce(np.maximum, magnitude)
    spread = _interpolation_rounding(fragments, largest, change((fragments.bary_dx,), corners),
                                     change((fragments.bary_dy,), corners)) + moved + 16 * TINY
    # where the vertex colours over w (at w ≤ 1 the colours themselves) are this small, the
    # plane of colour/w changes by less than 2⁻¹²⁶ a pixel, a denormal the GPU may flush: the
    # plane may be flat, and times the pixel's w the colour reaches the largest times the
    # triangle's ratio of depths; or the plane's slope may be off by 2⁻¹²⁶ a pixel from the
    # framebuffer's origin, times the pixel's w (none of it visible: such colours are below
    # 2·10⁻³⁴ w)
    flushable = _corner_reduce(np.maximum, magnitude / depth_at_least_1[..., None]) \
        < FLUSHABLE_COLOUR
    flat = ratio[:, None] * largest + drift[:, None]
    spread = np.where(flushable, np.maximum(spread, flat), spread)
    lo, hi = to_pixels(v_lo) - spread, to_pixels(v_hi) + spread
    # within a sub-pixel unit of an edge the GPU may interpolate in the triangle across it,
    # whose far vertex may differ a lot (a checker edge of the environment between them)
    for rows, vertex, b, b_dx, b_dy in across:
        # its colour, too, at a sample up to a sub-pixel unit from the centre
        moved = shift * change((b_dx, b_dy), vertex)
        # the far vertex's bound on the side that lowers (raises) the sum: b < 0 outside
        ahead = b[..., None] >= 0
        low = np.einsum("nk,nkc->nc", b, np.where(ahead, v_lo[vertex], v_hi[vertex]))
        high = np.einsum("nk,nkc->nc", b, np.where(ahead, v_hi[vertex], v_lo[vertex]))
        lo[rows] = np.minimum(lo[rows], low - (spread[rows] + moved))
        hi[rows] = np.maximum(hi[rows], high + (spread[rows] + moved))
    if unbounded.any():
        reached = _corner_reduce(np.logical_or, unbounded[corners])
        for rows, vertex, *_ in across:
            reached[rows] |= _corner_reduce(np.logical_or, unbounded[vertex])
        lo, hi = np.where(reached, -np.inf, lo), np.where(reached, np.inf, hi)
    return evaluation, to_pixels, lo, hi, ambiguous


def _barycentrics(corners: np.ndarray, fragments: Fragments, rows: np.ndarray):
    """(n, 3) perspective-correct barycentrics of the covered pixels `rows` in the eye-space
    triangles `corners` (n, 3, 3), outside the triangle too (a negative weight); and their
    change per pixel in x and in y."""
    pixel = np.flatnonzero(fragments.covered)[rows]
    _, _, bary, _, _, bary_dx, bary_dy = ray_weights(fragments.view, pixel, edge_planes(corners))
    return bary, bary_dx, bary_dy


def flat(scene, features, meshes, fragments, shift, maps=None):
    # every triangle of every object is lit once, at its centroid with its face normal
    corners = np.concatenate([m.positions[m.faces] for m in meshes])          # (T, 3, 3)
    scale = np.concatenate([m.position_scale[m.faces] for m in meshes])        # (T, 3)
    owner = np.concatenate([np.full(len(m.faces), k) for k, m in enumerate(meshes)])
    radius = TRANSFORM * scale
    P = corners.mean(axis=1)
    P_radius = radius.mean(axis=1) + 4 * U * np.linalg.norm(P, axis=1)
    e1, e2 = corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0]
    l1, l2 = np.linalg.norm(e1, axis=1), np.linalg.norm(e2, axis=1)
    # each edge: its vertices' errors, its subtraction (u), and its division by its largest
    # component (2.5 ulp = 5u per component: flat.geom scales it so at any scale)
    r1 = radius[:, 0] + radius[:, 1] + 6 * U * l1
    r2 = radius[:, 0] + radius[:, 2] + 6 * U * l2
    cross = np.cross(e1, e2)
    length = np.linalg.norm(cross, axis=1)
    N = cross / np.maximum(length, 1e-300)[:, None]
    if features.transparency:   # a transparent back face is lit from the viewer's side
        N = np.where((_dot(N, P) > 0)[:, None], -N, N)
    N_radius = error.unit_radius(l1 * r2 + l2 * r1 + 3 * U * l1 * l2, length)
    points = Points(P, P_radius, N, N_radius, **_materials(scene, owner))
    evaluation = _evaluate(scene, features, points, maps)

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
    # near a border, or a corner, more triangles are candidates: left open
    ambiguous = _near_a_corner(fragments, shift) | np.any(near & (neighbour < 0), axis=1)
    return evaluation, lambda values: values[face], lo, hi, ambiguous
