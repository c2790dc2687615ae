"""A whole render in float64: the surfaces each pixel shows, composited into the image.

The front-most surface; with the transparency stage the transparent layers in front of the
opaque surface, each blended over what lies behind it, back to front; with refraction the
front-most layer alone, in place of what lies behind it, its bent ray seeing the environment
(for environment = "scene", cube maps of the opaque objects, rendered here from each
transparent object's centre). Each surface is shaded by its method in shading.py (flat,
Gouraud or Phong); the image keeps every term and the float32 interval [lo, hi] of every
pixel.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from typing import Callable

import numpy as np

from ..errors import UserError
from ..features import Features
from ..float32 import U
from ..models import object_mesh
from ..scene import ENVIRONMENT_MAP_SIZE, Scene
from . import shading
from .environment import FACE_COORDINATES, CubeMap
from .error import DEPTH_PRECISION
from .raster import Fragments, Hits, View, cast, edges, eye_meshes, fragments, object_matrix
from .shade import Evaluation, transmit_interval
from .shading import Geometry
from .terms import transmit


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


MAX_PIXELS = 2048 * 2048   # the memory: a check of the default scene at 2048² takes 7.3 GB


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
            return Surface(these, *shading.flat(scene, with_features, meshes, these, shift, maps))
        methods = {"phong": (shading.phong_geometry, shading.phong),
                   "gouraud": (shading.gouraud_geometry, shading.gouraud)}
        interpolate, light = methods[features.shading]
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
