"""A whole render in float64: rasterise, evaluate as the shading method defines, map to pixels.

    flat     one evaluation per triangle at its centroid with the face normal (P1−P0)×(P2−P0)
    gouraud  one evaluation per vertex with its normal; colours interpolated perspective-correctly
    phong    position and normal interpolated perspective-correctly, the normal renormalised,
             one evaluation per pixel centre
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..errors import UserError
from ..features import Features
from ..scene import Scene
from . import error
from ..float32 import TINY, U
from .error import DEPTH_PRECISION, INTERPOLATE, ORIGIN_INTERPOLATE, TRANSFORM
from ..models import object_mesh
from ..scene import ENVIRONMENT_MAP_SIZE
from .environment import FACE_COORDINATES, CubeMap
from .raster import (EyeMesh, Fragments, Hits, View, cast, edge_planes, edges, eye_meshes,
                     fragments, object_matrix, origin_distances, ray_weights, view_matrix)
from .shade import Evaluation, Points, eye_lights, illuminate, refracted, transmit_interval
from .terms import NORMAL_FLOOR, shading_normal, transmit


@dataclass
class Surface:
    """One surface per pixel (the front-most opaque one, or one transparent layer), shaded:
    its values, their float32 interval and its terms, over the covered pixels of `fragments`."""
    fragments: Fragments
    evaluation: Evaluation
    to_pixels: Callable[[np.ndarray], np.ndarray]   # evaluation points → covered pixels
    lo: np.ndarray
    hi: np.ndarray
    ambiguous: np.ndarray

    @property
    def index(self) -> np.ndarray:
        return np.flatnonzero(self.fragments.covered)

    @property
    def value(self) -> np.ndarray:
        return self.to_pixels(self.evaluation.value)


@dataclass
class OracleImage:
    """The oracle's render: the image, the float32 interval around it, and every term."""
    scene: Scene
    features: Features
    image: np.ndarray        # (H, W, 3) float64
    lo: np.ndarray           # (H, W, 3): a float32 GPU's value lies in [lo, hi]
    hi: np.ndarray
    fragments: Fragments     # the front-most surface of all (coverage, depth, objects)
    ambiguous: np.ndarray    # (H, W) bool: which of two values the GPU takes is open here
                             # (an edge where the shading jumps, a tie in depth, ...)
    edges: np.ndarray        # (H, W) bool: near a silhouette or depth step of a surface seen
                             # through a transparent one (the front-most's are in `fragments`)
    surfaces: list[Surface]  # front to back: transparent layers, then the opaque surface

    @property
    def covered(self) -> np.ndarray:
        return self.fragments.covered

    @property
    def term_names(self) -> list[str]:
        return list(dict.fromkeys(n for s in self.surfaces for n in s.evaluation.terms))

    def term(self, name: str) -> np.ndarray:
        """One term of the front-most surface as an image, (H, W) or (H, W, 3), NaN where no
        surface has it. Gouraud's terms are interpolated from the vertices, flat's are the
        triangle's."""
        H, W = self.image.shape[:2]
        out = None
        for surface in reversed(self.surfaces):   # nearer surfaces overwrite farther ones
            if name in surface.evaluation.terms:
                values = surface.to_pixels(surface.evaluation.terms[name])
                if out is None:
                    out = np.full((H * W,) + values.shape[1:], np.nan)
                out[surface.index] = values
        if out is None:
            raise KeyError(f"no term {name!r}; " + (f"there are {', '.join(self.term_names)}"
                           if self.term_names else "this render keeps none (without_terms)"))
        return out.reshape((H, W) + out.shape[1:])

    def without_terms(self) -> OracleImage:
        """This render with no terms (its image, bounds and fragments kept): what `check`
        keeps of a render that passed, whose terms nothing explains. A check at 2048² holds
        the terms of one render at a time, not of every stage set's."""
        return replace(self, surfaces=[replace(s, evaluation=replace(s.evaluation, terms={}))
                                       for s in self.surfaces])

    def terms_at(self, column: int, row: int) -> dict[str, np.ndarray]:
        """Every term of the front-most surface at one pixel (empty where nothing is hit)."""
        pixel = row * self.image.shape[1] + column
        for surface in self.surfaces:
            if surface.fragments.covered.reshape(-1)[pixel]:
                k = int(np.searchsorted(surface.index, pixel))
                return {name: surface.to_pixels(values)[k]
                        for name, values in surface.evaluation.terms.items()}
        return {}


MAX_PIXELS = 2048 * 2048   # the memory: a check of the default scene took 7.3 GB (and 58 s) here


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


def require_size(width: int, height: int) -> None:
    """A UserError unless the oracle can render width x height (checked before any work)."""
    if width * height > MAX_PIXELS:
        raise UserError(f"size {width}x{height}: the oracle works in float64 on the CPU, with "
                        f"about 2 KB per pixel for a check (more with many lights); at most "
                        f"{MAX_PIXELS} pixels (e.g. 2048x2048)")


def render(scene: Scene, features: Features, width: int, height: int,
           subpixel_bits: int = 8, window: tuple[int, int, int, int] | None = None,
           geometry: Geometry | None = None) -> OracleImage:
    """The oracle's image of `scene` as the GPU would render it with these Features.

    `subpixel_bits` is the GPU's GL_SUBPIXEL_BITS: how far from the exact pixel centre its
    rasteriser may sample (see error.py). `window` = (column, row, width, height): only those
    pixels of the width x height image, each as in the whole image, except that an edge
    just outside the window is not seen from its border pixels. `geometry`: what it shares
    with other renders of the same objects, camera and size (Geometry)."""
    clear = np.array([max(scene.materials[o.material].kt) > 0 for o in scene.objects], bool)
    shared = geometry if geometry is not None else Geometry()
    shared.serve((scene.objects, scene.camera, tuple(clear), width, height, window,
                  subpixel_bits))
    view = View.of(scene.camera, width, height)
    if window is not None:
        view = view.window(*window)
        width, height = view.width, view.height
    require_size(width, height)
    meshes = shared.part("meshes", lambda: eye_meshes(scene))
    # as the renderer draws them: the opaque ones beyond the near plane with back faces culled
    hits = shared.part(("hits", features.transparency), lambda: cast(
        meshes, view, np.array([m.beyond_near for m in meshes], bool)
        & ~(clear & features.transparency)))
    shift = 2.0**-subpixel_bits

    maps = _environment_maps(scene, features, subpixel_bits) \
        if features.environment == "scene" else None

    def shade(these: Fragments, with_features, shared_as=None) -> Surface:
        """`shared_as`: the name under which `these` fragments are kept in `shared`, so that
        what their Phong or Gouraud interpolation takes from the geometry is kept there too"""
        if features.shading == "flat":
            return Surface(these, *_flat(scene, with_features, meshes, these, shift, maps))
        interpolate, light = {"phong": (_phong_geometry, _phong),
                              "gouraud": (_gouraud_geometry, _gouraud)}[features.shading]
        at = (lambda: interpolate(with_features, meshes, these, shift))
        interpolated = at() if shared_as is None else \
            shared.part((features.shading, shared_as, with_features.transparency), at)
        return Surface(these, *light(scene, with_features, meshes, these, shift, maps,
                                     interpolated))

    background = np.asarray(scene.render.background, dtype=np.float64)
    image = np.broadcast_to(background, (height * width, 3)).copy()
    low, high = image * (1 - U), image * (1 + U)     # the clear colour, stored as float32
    flags = np.zeros(height * width, dtype=bool)
    front = shared.part(("front", features.transparency),
                        lambda: fragments(hits, hits.nearest()))
    if not meshes:   # a scene with no objects: the background everywhere
        surfaces = []
    elif not features.transparency:
        surfaces = [shade(front, features, shared_as="front")]
    else:
        is_clear = clear[hits.owner[hits.triangle]]
        opaque_hit = hits.nearest(~is_clear)
        t_opaque = np.full(len(opaque_hit), np.inf)   # no opaque surface: nothing behind
        t_opaque[opaque_hit >= 0] = hits.t[opaque_hit[opaque_hit >= 0]]
        layers, ties = _layers(hits, is_clear, t_opaque)
        flags |= ties
        if features.refraction:
            layers = layers[:1]   # only the front-most transparent surface bends the ray
        surfaces = [shade(fragments(hits, layer), features) for layer in layers]
        surfaces.append(shade(fragments(hits, opaque_hit),
                              replace(features, transparency=False, refraction=False)))
    # back to front: the opaque surface, then each transparent layer over what lies behind
    for k, surface in enumerate(reversed(surfaces)):
        i = surface.index
        if k == 0 or features.refraction:
            image[i], low[i], high[i] = surface.value, surface.lo, surface.hi
        else:
            kt = _kt(scene, surface.fragments)
            image[i] = transmit(kt, surface.value, image[i])
            low[i], high[i] = transmit_interval(kt, surface.lo, surface.hi, low[i], high[i])
        flags[i] |= surface.ambiguous
    seen_through = np.zeros((height, width), dtype=bool)
    for surface in surfaces[1:] if features.transparency and not features.refraction else ():
        seen_through |= edges(surface.fragments)
    shape = (height, width, 3)
    _require_own_bound(image, low, high, width)
    return OracleImage(scene, features, image.reshape(shape), low.reshape(shape),
                       high.reshape(shape), front, flags.reshape(height, width), seen_through,
                       surfaces)


def _require_own_bound(image: np.ndarray, low: np.ndarray, high: np.ndarray, width: int) -> None:
    """Every value lies in its own [lo, hi]. Each term's value and its bound come from the
    same functions of terms.py; where they part (a formula written twice), the bound no
    longer tests the formula that the value shows: an error in the oracle, not the GPU's."""
    outside = ~((low <= image) & (image <= high)).all(axis=1)
    if outside.any():
        i = int(np.argmax(outside))
        rgb = lambda v: "(" + ", ".join(f"{x:.6g}" for x in v) + ")"
        raise RuntimeError(f"the oracle's value at pixel ({i % width}, {i // width}), "
                           f"{rgb(image[i])}, lies outside its own bound [{rgb(low[i])}, "
                           f"{rgb(high[i])}]: a formula of lighting_demo.oracle disagrees "
                           "with itself")


def _kt(scene: Scene, fragments: Fragments) -> np.ndarray:
    table = np.array([scene.materials[o.material].kt for o in scene.objects], dtype=np.float64)
    return table[fragments.object[fragments.covered]]


def _layers(hits: Hits, is_clear: np.ndarray, t_opaque: np.ndarray):
    """The transparent hits (`is_clear`) in front of the opaque surface as layers, front to
    back: a list of (H·W,) hit indices (−1: no such layer), and the pixels where the GPU's
    depth order is open (two layers, or a transparent and the opaque surface, within the
    depth buffer's precision).

    One surface hit twice (a centre on an edge shared by two of its triangles) is one layer;
    of two copies of one triangle (an object drawn twice in one place) only the first listed
    is kept, as the GPU's depth test keeps the one drawn first: their depths are bit for bit
    the same. Different triangles at exactly the same float64 depth are two layers and a tie,
    as near ones are: the GPU's float32 depths of them may come in either order."""
    view = hits.view
    behind = t_opaque[hits.pixel[is_clear]]
    # nothing opaque behind: the depth buffer's cleared 1.0 (window_depth(∞) is f/(f − n)),
    # which a layer at the far plane may round to, and be peeled away as already drawn
    opaque_depth = np.where(np.isfinite(behind), view.window_depth(behind), 1.0)
    ties = np.zeros(view.width * view.height, dtype=bool)
    ties[hits.pixel[is_clear][np.abs(view.window_depth(hits.t[is_clear]) - opaque_depth)
                              <= DEPTH_PRECISION]] = True
    idx = np.flatnonzero(is_clear & (hits.t < t_opaque[hits.pixel]))
    owner = hits.owner[hits.triangle[idx]]
    order = np.lexsort((owner, hits.t[idx], hits.pixel[idx]))
    idx, owner = idx[order], owner[order]
    pixel, t, facing = hits.pixel[idx], hits.t[idx], hits.facing[hits.triangle[idx]]
    same_pixel = pixel[1:] == pixel[:-1]
    # (facing the same way: a front and a back face at one depth, of a mesh squashed flat,
    # are two layers, which the peeling may or may not tell apart: a tie, below)
    twice = same_pixel & (owner[1:] == owner[:-1]) & (facing[1:] == facing[:-1]) & \
        (t[1:] - t[:-1] <= 1e-9 * t[1:])
    triangle = hits.triangle[idx]
    copy = same_pixel & (t[1:] == t[:-1]) & \
        np.all(hits.corners[triangle[1:]] == hits.corners[triangle[:-1]], axis=(1, 2))
    keep = np.ones(len(idx), dtype=bool)   # the first hit of each pixel, and any that differ
    keep[1:] = ~(twice | copy)
    idx, pixel, t = idx[keep], pixel[keep], t[keep]
    depth = view.window_depth(t)
    close = (pixel[1:] == pixel[:-1]) & (depth[1:] - depth[:-1] <= DEPTH_PRECISION)
    ties[pixel[1:][close]] = True
    start = np.ones(len(idx), dtype=bool)
    start[1:] = pixel[1:] != pixel[:-1]
    rank = np.arange(len(idx)) - np.maximum.accumulate(np.where(start, np.arange(len(idx)), 0))
    layers = []
    for k in range(int(rank.max()) + 1 if len(rank) else 0):
        layer = np.full(view.width * view.height, -1)
        layer[pixel[rank == k]] = idx[rank == k]
        layers.append(layer)
    return layers, ties


# -- the three shading methods: evaluation points, and how they reach the pixels -------------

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


def _environment_maps(scene: Scene, features: Features, subpixel_bits: int) -> dict:
    """Each transparent object's CubeMap: the opaque objects rendered by the oracle from the
    centre of its bounding box, one 90° square view per face, its up vector the face's
    direction of increasing t (FACE_COORDINATES), rows turned to t order."""
    opaque = tuple(o for o in scene.objects if max(scene.materials[o.material].kt) == 0)
    lit = replace(features, transparency=False, refraction=False, environment=None)
    size = ENVIRONMENT_MAP_SIZE
    maps = {}
    for k, obj in enumerate(scene.objects):
        if max(scene.materials[obj.material].kt) == 0:
            continue
        model = object_matrix(obj.translate, obj.rotate, obj.scale)
        world = object_mesh(obj).box_corners @ model[:3, :3].T + model[:3, 3]
        centre = (world.min(axis=0) + world.max(axis=0)) / 2
        faces = []
        for f, (_, (t_axis, t_sign)) in enumerate(FACE_COORDINATES):
            axis, up = np.zeros(3), np.zeros(3)
            axis[f // 2], up[t_axis] = (1.0 if f % 2 == 0 else -1.0), t_sign
            camera = replace(scene.camera, eye=tuple(centre), target=tuple(centre + axis),
                             up=tuple(up), fov_y=90.0)
            faces.append(render(replace(scene, camera=camera, objects=opaque), lit, size, size,
                                subpixel_bits))
        flip = lambda a: a[::-1]
        maps[k] = CubeMap(np.stack([flip(f.image) for f in faces]),
                          np.stack([flip(f.lo) for f in faces]),
                          np.stack([flip(f.hi) for f in faces]),
                          np.stack([flip(f.ambiguous | f.edges | edges(f.fragments))
                                    for f in faces]))
    return maps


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
    return value, _interpolation_rounding(fragments, largest) + \
        shift * (np.linalg.norm(dx, axis=1) + np.linalg.norm(dy, axis=1))


FLUSHABLE_COLOUR = TINY * 2.0**14   # a difference over 2¹³ pixels (8192²) below 2⁻¹²⁶, twice


def _interpolation_rounding(fragments: Fragments, largest: np.ndarray) -> np.ndarray:
    """The rounding of the GPU's interpolation at each pixel, for vertex values of at most
    `largest` ((n,) or (n, channels)): more where the barycentrics change fast, and more
    where the planes' terms are large at the framebuffer's origin, from which llvmpipe
    evaluates them (error.py)."""
    slopes = np.abs(fragments.bary_dx).sum(axis=1) + np.abs(fragments.bary_dy).sum(axis=1)
    relative = INTERPOLATE * (1.0 + slopes) + ORIGIN_INTERPOLATE * fragments.origin_lever
    return largest * relative.reshape((-1,) + (1,) * (largest.ndim - 1))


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


def _phong_geometry(features, meshes, fragments, shift) -> tuple:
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


def _phong(scene, features, meshes, fragments, shift, maps, interpolated):
    P, P_radius, N, N_radius, ambiguous = interpolated   # _phong_geometry's
    points = Points(P, P_radius, N, N_radius,
                    **_materials(scene, fragments.object[fragments.covered]))
    evaluation = _evaluate(scene, features, points, maps)
    return evaluation, lambda values: values, evaluation.lo, evaluation.hi, ambiguous


def _gouraud_geometry(features, meshes, fragments, shift) -> tuple:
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


def _gouraud(scene, features, meshes, fragments, shift, maps, interpolation):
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
    spread = _interpolation_rounding(fragments, largest) + moved + 16 * TINY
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


def _flat(scene, features, meshes, fragments, shift, maps=None):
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
