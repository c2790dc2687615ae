"""The oracle's own camera and rasteriser, in float64, vectorised over (triangle, pixel) pairs.

Every pixel centre (docs/design.md) casts a ray from the eye. Its perspective-correct
barycentrics in a triangle are exactly the barycentrics of the ray's hit point, the signed
volumes b_i ∝ r·(P_j × P_k) of the eye-space vertices, so no projection is needed for the
shading itself. Clipping against the near and far planes becomes a test on the hit distance.
The nearest hit wins (the depth test). Nothing here is shared with the GPU path.
"""
from __future__ import annotations

from dataclasses import dataclass, replace
from functools import lru_cache

import numpy as np

from ..models import file_stamp, load_mesh, object_mesh
from ..float32 import TINY
from .error import DEPTH_PRECISION, TRANSFORM, unit_radius
from .terms import unit_normal
from ..scene import Camera, Scene

_CHUNK = 1 << 20   # (triangle, pixel) candidates per batch: bounds the memory in use


# -- camera ---------------------------------------------------------------------------------

def view_matrix(camera: Camera) -> np.ndarray:
    """gluLookAt(eye, target, up): world → eye, the eye at the origin looking down −z."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    f = np.asarray(camera.target, dtype=np.float64) - eye
    f /= np.linalg.norm(f)
    s = np.cross(f, camera.up)
    s /= np.linalg.norm(s)
    u = np.cross(s, f)
    rotation = np.stack([s, u, -f])
    view = np.identity(4)
    view[:3, :3] = rotation
    view[:3, 3] = -rotation @ eye
    return view


def object_matrix(translate, rotate_degrees, scale) -> np.ndarray:
    """M = T · Rz · Ry · Rx · S (rotations in degrees about x, then y, then z)."""
    def rotation(axis: int, degrees: float) -> np.ndarray:
        c, s = np.cos(np.radians(degrees)), np.sin(np.radians(degrees))
        i, j = [k for k in range(3) if k != axis]
        r = np.identity(3)
        r[i, i], r[i, j], r[j, i], r[j, j] = c, -s, s, c
        return r if axis != 1 else r.T   # about y the sine's sign is the other way round

    m = np.identity(4)
    m[:3, :3] = (rotation(2, rotate_degrees[2]) @ rotation(1, rotate_degrees[1])
                 @ rotation(0, rotate_degrees[0]) @ np.diag(np.asarray(scale, dtype=np.float64)))
    m[:3, 3] = translate
    return m


@dataclass(frozen=True)
class View:
    """The pixel grid as rays in eye space: pixel (i, j) looks along (x[i], y[j], −1). The
    grid may be a window of the image: its first pixel is (column0, row0) of the image's."""
    width: int
    height: int
    near: float
    far: float
    x: np.ndarray         # (W,) eye-space x of each column's ray at z = −1
    y: np.ndarray         # (H,) eye-space y of each row's ray at z = −1 (row 0 at the top)
    dx: float             # change of x per pixel to the right
    dy: float             # change of y per pixel downwards (negative)
    tan_x: float          # tan of half the field of view across and up, the whole image's
    tan_y: float
    image_height: int     # the whole image's: where the framebuffer's origin lies
    column0: int = 0      # the window's place in the image
    row0: int = 0

    @classmethod
    def of(cls, camera: Camera, width: int, height: int) -> "View":
        tan_y = np.tan(np.radians(camera.fov_y) / 2.0)
        tan_x = tan_y * width / height
        ndc_x = 2.0 * (np.arange(width) + 0.5) / width - 1.0
        ndc_y = 1.0 - 2.0 * (np.arange(height) + 0.5) / height
        return cls(width, height, camera.near, camera.far, ndc_x * tan_x, ndc_y * tan_y,
                   2.0 * tan_x / width, -2.0 * tan_y / height, tan_x, tan_y, height)

    def window(self, column0: int, row0: int, width: int, height: int) -> "View":
        """The pixels [column0, column0 + width) × [row0, row0 + height) of this image."""
        if not (0 <= column0 and column0 + width <= len(self.x) and 0 <= row0
                and row0 + height <= len(self.y) and width > 0 and height > 0):
            raise ValueError(f"window {width}x{height} at ({column0}, {row0}) is not inside "
                             f"the {len(self.x)}x{len(self.y)} view")
        return replace(self, width=width, height=height, x=self.x[column0:column0 + width],
                       y=self.y[row0:row0 + height], column0=column0, row0=row0)

    def window_depth(self, t: np.ndarray) -> np.ndarray:
        """The depth buffer's value [0, 1] at eye-space distance t = −z along the axis."""
        n, f = self.near, self.far
        return 0.5 * ((f + n) / (f - n) - 2.0 * f * n / ((f - n) * t)) + 0.5

    def depth_per_t(self, t: np.ndarray) -> np.ndarray:
        """d(window depth)/dt."""
        n, f = self.near, self.far
        return f * n / ((f - n) * t * t)


# -- geometry in eye space ------------------------------------------------------------------

@dataclass(frozen=True)
class EyeMesh:
    """One object in eye space, with what the float32 error bounds need about its transform."""
    positions: np.ndarray      # (V, 3) float64 eye-space positions of the float32 mesh vertices
    normals: np.ndarray        # (V, 3) float64 unit normals: the normal matrix, then unit_normal
    faces: np.ndarray          # (F, 3) vertex indices
    position_scale: np.ndarray  # (V,) ‖M₃‖·‖p‖ + ‖t‖: the magnitudes summed in M·p
    normal_radius: np.ndarray  # (V,) how far the GPU's unit vertex normal may lie from it
    neighbour: np.ndarray      # (F, 3) the face across edge k (opposite vertex k), −1: a border
    seam: np.ndarray           # (F, 3) bool: attributes may jump across edge k (split vertices)
    beyond_near: bool = False  # closed, its bounding box wholly beyond the near plane: the
                               # renderer culls its back faces when it draws it opaque


def eye_meshes(scene: Scene) -> list[EyeMesh]:
    view = view_matrix(scene.camera)
    meshes = []
    for obj in scene.objects:
        mesh = object_mesh(obj)
        modelview = view @ object_matrix(obj.translate, obj.rotate, obj.scale)
        linear, translation = modelview[:3, :3], modelview[:3, 3]
        normal_matrix = _normal_matrix(linear)
        p = mesh.positions.astype(np.float64)
        n = mesh.normals.astype(np.float64)
        faces = mesh.faces.astype(np.int64)
        turned = n @ normal_matrix.T
        # the float32 product errs per component by TRANSFORM · (|N_m| |n|)_i (a sum of three
        # products of rounded factors), which normalising divides by |N_m n|
        length = np.linalg.norm(turned, axis=1)
        radius = unit_radius(TRANSFORM * np.linalg.norm(np.abs(n) @ np.abs(normal_matrix).T, axis=1),
                             length)
        # |n|² below float32's smallest normal may be flushed to 0 (llvmpipe does): the GPU's
        # unit normal is then 0, or anything; twice the threshold leaves room for rounding
        radius[length < 2.0 * np.sqrt(TINY)] = 2.0
        box = mesh.box_corners @ linear.T + translation
        # a margin over the near plane: where this holds, the renderer's own test holds too
        beyond = mesh.closed and bool((-box[:, 2]).min() >= scene.camera.near * (1 + 1e-6))
        meshes.append(EyeMesh(
            p @ linear.T + translation, unit_normal(turned), faces,
            np.linalg.norm(linear) * np.linalg.norm(p, axis=1) + np.linalg.norm(translation),
            radius,
            *_topology(obj.mesh_path, file_stamp(obj.mesh_path), obj.smooth, obj.fit),
            beyond_near=beyond))
    return meshes


def _normal_matrix(linear: np.ndarray) -> np.ndarray:
    """M⁻ᵀ up to a positive factor: the cofactor matrix (det · M⁻ᵀ, cross products of the
    rows, no division) of M over its largest element, signed by det, over its largest
    singular value. A unit normal stays unit under a uniform scale of any size, none grows
    longer, and nothing overflows at any scale."""
    m = linear / np.abs(linear).max()
    cofactor = np.array([np.cross(m[1], m[2]), np.cross(m[2], m[0]), np.cross(m[0], m[1])])
    sign = 1.0 if m[0] @ cofactor[0] >= 0 else -1.0   # det, by Laplace along the first row
    return sign * cofactor / np.linalg.svd(cofactor, compute_uv=False)[0]


@lru_cache(maxsize=32)
def _topology(path, stamp, smooth, fit):
    mesh = load_mesh(path, smooth=smooth, fit=fit)
    return _neighbours(mesh.positions, mesh.faces.astype(np.int64))


def _neighbours(positions: np.ndarray, faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The face across each edge (vertices welded by position; −1 at a border), and whether
    the attributes may jump there: the two faces do not share both vertices (split normals).
    Where more than two faces meet at an edge, one of them is taken and the edge is a seam."""
    _, welded = np.unique(positions, axis=0, return_inverse=True)
    welded = welded.reshape(-1)
    # edge k of a face joins vertices k+1 and k+2 (it lies opposite vertex k)
    a, b = faces[:, [1, 2, 0]].reshape(-1), faces[:, [2, 0, 1]].reshape(-1)
    key = np.sort(np.stack([welded[a], welded[b]], axis=1), axis=1)
    original = np.sort(np.stack([a, b], axis=1), axis=1)
    order = np.lexsort((key[:, 1], key[:, 0]))
    pair = np.all(key[order][1:] == key[order][:-1], axis=1)
    first, second = order[:-1][pair], order[1:][pair]
    neighbour = np.full(len(key), -1)
    neighbour[first], neighbour[second] = second // 3, first // 3
    seam = np.ones(len(key), dtype=bool)
    split = np.any(original[first] != original[second], axis=1)
    seam[first], seam[second] = split, split
    return neighbour.reshape(-1, 3), seam.reshape(-1, 3)


# -- rasterisation --------------------------------------------------------------------------

@dataclass(frozen=True)
class Fragments:
    """The front-most surface under each pixel centre. Per-pixel arrays are (H, W); the rest
    are over the covered pixels in row-major order (`np.flatnonzero(covered)`)."""
    view: View
    covered: np.ndarray        # (H, W) bool
    object: np.ndarray         # (H, W) int, −1 where nothing is hit
    depth: np.ndarray          # (H, W) window depth, 1.0 where nothing is hit (the cleared value)
    depth_slope_x: np.ndarray  # (H, W) |∂depth/∂x| per pixel, from the front triangle's plane
    depth_slope_y: np.ndarray
    rival_depth: np.ndarray    # (H, W) the nearest hit of any other object, or of a face of
                               # the same one facing the other way (1.0 if none)
    triangle: np.ndarray       # (n,) face index within its object
    bary: np.ndarray           # (n, 3) perspective-correct barycentrics
    bary_dx: np.ndarray        # (n, 3) their change per pixel to the right
    bary_dy: np.ndarray        # (n, 3) and per pixel downwards
    edge_distance: np.ndarray  # (n, 3) distance in pixels to edge k (opposite vertex k)
    origin_lever: np.ndarray   # (n,) how far the planes a·q (q = 1/w) reach, relative to
                               # a·q here, at the framebuffer's origin, for any vertex
                               # values of at most |a| (_origin_lever)
    q_lever: np.ndarray        # (n,) the same of the plane q alone (_origin_lever)
    anchor_lever: np.ndarray   # (n,) how far the planes' slopes reach from a vertex of the
                               # triangle to the pixel, relative to a·q here (_origin_lever)
    clippable: np.ndarray      # (n,) bool: the triangle reaches outside the view volume,
                               # where the GPU may clip it (clippable)


@dataclass(frozen=True)
class Hits:
    """Every (pixel, triangle) pair whose triangle covers the pixel centre between the near
    and far planes: the layers behind each pixel, in no order."""
    view: View
    corners: np.ndarray   # (T, 3, 3) eye-space vertices of every triangle of every object
    c: np.ndarray         # (T, 3, 3) P_j × P_k: the ray's barycentrics are r·c_k / r·Σc
    owner: np.ndarray     # (T,) the object of each triangle
    first: np.ndarray     # (O + 1,) each object's first triangle (global numbering)
    pixel: np.ndarray     # (h,) row-major pixel index
    triangle: np.ndarray  # (h,) global triangle index
    t: np.ndarray         # (h,) distance along the eye-space ray (x, y, −1): −z of the hit
    facing: np.ndarray    # (T,) the sign of det(P0, P1, P2): toward the eye or away from it
    culled: np.ndarray    # (h,) bool: on a back face the GPU culls, so never drawn

    def nearest(self, among: np.ndarray | None = None) -> np.ndarray:
        """The index of the nearest hit per pixel (−1: none), among the hits where `among`."""
        H, W = self.view.height, self.view.width
        drawn = ~self.culled if among is None else among & ~self.culled
        chosen = np.flatnonzero(drawn)
        best = np.full(H * W, np.inf)
        np.minimum.at(best, self.pixel[chosen], self.t[chosen])
        winners = chosen[self.t[chosen] == best[self.pixel[chosen]]]
        nearest = np.full(H * W, len(self.t))
        np.minimum.at(nearest, self.pixel[winners], winners)   # a tie: the first listed
        return np.where(nearest < len(self.t), nearest, -1)


def cast(meshes: list[EyeMesh], view: View, culled: np.ndarray | None = None) -> Hits:
    """Every hit of a pixel centre's ray. `culled` (O,) bool: the objects drawn with their
    back faces culled, whose back faces then cannot be hit (det(P0, P1, P2) > 0: the face
    looks away from the eye)."""
    vertices = [m.positions[m.faces] for m in meshes]                  # (F, 3, 3) each
    corners = np.concatenate(vertices) if vertices else np.zeros((0, 3, 3))
    owner = np.concatenate([np.full(len(v), k) for k, v in enumerate(vertices)] or [[]]).astype(int)
    P0, P1, P2 = corners[:, 0], corners[:, 1], corners[:, 2]
    c = edge_planes(corners)
    volume = np.einsum("ij,ij->i", P0, c[:, 0])                         # det(P0, P1, P2)
    lo, hi = _pixel_boxes(corners, view)
    # a zero-area triangle covers no pixel centre (its plane through the eye is undefined)
    e1, e2 = P1 - P0, P2 - P0
    area = np.linalg.norm(np.cross(e1, e2), axis=1)
    hi[area <= 1e-12 * np.linalg.norm(e1, axis=1) * np.linalg.norm(e2, axis=1)] = -1
    found = [_hits(c, volume, lo, hi, first, last, view) for first, last in _batches(lo, hi)]
    pixel, tri, t = (np.concatenate(x) for x in zip(*found)) if found else (np.zeros(0, int),) * 3
    first = np.concatenate([[0], np.cumsum([len(v) for v in vertices])]).astype(int)
    back = np.zeros(len(tri), dtype=bool) if culled is None else \
        culled[owner[tri]] & (volume[tri] > 0)
    return Hits(view, corners, c, owner, first, pixel, tri, t, np.sign(volume), back)


def rasterise(meshes: list[EyeMesh], view: View) -> Fragments:
    """The front-most surface under each pixel centre (the depth test)."""
    hits = cast(meshes, view)
    return fragments(hits, hits.nearest())


def fragments(hits: Hits, chosen: np.ndarray) -> Fragments:
    """Fragments from one chosen hit per pixel (`chosen`: (H·W,) hit index or −1). The rival
    depth is the nearest hit not culled of another object than the chosen one's, or of a face
    of the same object that faces the other way (a card's two coincident sides, or the two
    halves of a sphere squashed flat drawn whole, which the depth test orders by rounding)."""
    view = hits.view
    H, W = view.height, view.width
    covered = chosen >= 0
    front, obj = np.full(H * W, -1), np.full(H * W, -1)
    front[covered] = hits.triangle[chosen[covered]]
    obj[covered] = hits.owner[front[covered]]
    rival = np.full(H * W, np.inf)
    chosen_facing = np.zeros(H * W)
    chosen_facing[covered] = hits.facing[hits.triangle[chosen[covered]]]
    other = (obj[hits.pixel] != hits.owner[hits.triangle]) | \
        (hits.facing[hits.triangle] * chosen_facing[hits.pixel] < 0)
    other &= ~hits.culled
    np.minimum.at(rival, hits.pixel[other], hits.t[other])

    index = np.flatnonzero(covered)
    T = front[index]
    s, total, bary, ds_x, ds_y, bary_dx, bary_dy = ray_weights(view, index, hits.c[T])
    t_front = hits.t[chosen[index]]
    slope = view.depth_per_t(t_front) * t_front / total[:, 0]
    depth = np.ones(H * W)
    depth[index] = view.window_depth(t_front)
    slope_x, slope_y = np.zeros(H * W), np.zeros(H * W)
    slope_x[index] = np.abs(slope * ds_x.sum(axis=1))   # t = volume/(r·S): dt = −t d(r·S)/(r·S)
    slope_y[index] = np.abs(slope * ds_y.sum(axis=1))

    local = T - hits.first[obj[index]]
    shape = (H, W)
    return Fragments(view, covered.reshape(shape), obj.reshape(shape), depth.reshape(shape),
                     slope_x.reshape(shape), slope_y.reshape(shape),
                     np.where(np.isinf(rival), 1.0, view.window_depth(rival)).reshape(shape),
                     local, bary, bary_dx, bary_dy,
                     _edge_distances(s, ds_x, ds_y),
                     *_origin_lever(index, view, total, ds_x, ds_y, bary_dx, bary_dy,
                                    _window_extent(hits.corners, view)[T]),
                     clippable(hits.corners, view)[T])


def edge_planes(corners: np.ndarray) -> np.ndarray:
    """(T, 3, 3) c_k = P_j × P_k of each eye-space triangle (T, 3, 3): the normal of the plane
    through the eye and edge k, the one opposite vertex k."""
    P0, P1, P2 = corners[:, 0], corners[:, 1], corners[:, 2]
    return np.stack([np.cross(P1, P2), np.cross(P2, P0), np.cross(P0, P1)], axis=1)


def ray_weights(view: View, pixel: np.ndarray, c: np.ndarray):
    """For the rays r through the pixel centres `pixel` (row-major) and triangles of edge
    planes `c` (n, 3, 3): s_k = r·c_k, their sum, the perspective-correct barycentrics
    s_k / Σs (outside the triangle too: a negative weight), the change of s per pixel in x
    and in y (r changes only in that coordinate), and the barycentrics' change."""
    r = np.stack([view.x[pixel % view.width], view.y[pixel // view.width],
                  -np.ones(len(pixel))], axis=1)
    s = np.einsum("nj,nkj->nk", r, c)
    total = s.sum(axis=1, keepdims=True)
    bary = s / total
    ds_x, ds_y = view.dx * c[:, :, 0], view.dy * c[:, :, 1]
    bary_dx, bary_dy = ((ds - bary * ds.sum(axis=1, keepdims=True)) / total
                        for ds in (ds_x, ds_y))
    return s, total, bary, ds_x, ds_y, bary_dx, bary_dy


def _pixel_boxes(corners: np.ndarray, view: View) -> tuple[np.ndarray, np.ndarray]:
    """Each triangle's range of pixel columns and rows ([lo, hi], inclusive) that may be hit.

    A triangle entirely nearer than `near` or farther than `far` is empty (hi < lo); one with a
    vertex at or behind the eye's plane cannot be projected, so it gets the whole screen."""
    W, H = view.width, view.height
    w = -corners[..., 2]                                   # clip w = −z_eye
    behind = (w <= 0).any(axis=1)
    safe = np.where(w > 0, w, 1.0)
    column = (corners[..., 0] / safe - view.x[0]) / view.dx     # pixel-centre units: 0 at col 0
    row = (corners[..., 1] / safe - view.y[0]) / view.dy
    lo = np.stack([np.ceil(column.min(1)), np.ceil(row.min(1))], axis=1)
    hi = np.stack([np.floor(column.max(1)), np.floor(row.max(1))], axis=1)
    # clipped to the screen (one past it where empty) before the cast: a far-off triangle's
    # pixel coordinates may exceed int64
    lo = np.where(behind[:, None], 0, np.clip(lo, 0, [W, H])).astype(np.int64)
    hi = np.where(behind[:, None], [W - 1, H - 1], np.clip(hi, -1, [W - 1, H - 1])).astype(np.int64)
    clipped = (w < view.near).all(axis=1) | (w > view.far).all(axis=1)
    hi[clipped] = -1
    return lo, hi


def _batches(lo, hi):
    """Runs of triangles whose candidate pixels together stay near _CHUNK."""
    count = np.prod(np.maximum(hi - lo + 1, 0), axis=1)
    ends = np.cumsum(count)
    first = 0
    while first < len(count):
        last = max(int(np.searchsorted(ends, ends[first] - count[first] + _CHUNK, "right")),
                   first + 1)
        yield first, last
        first = last


def _hits(c, volume, lo, hi, first, last, view: View):
    """(pixel, triangle, t) for every pixel centre inside triangles [first, last)."""
    size = np.maximum(hi[first:last] - lo[first:last] + 1, 0)
    count = size[:, 0] * size[:, 1]
    tri = np.repeat(np.arange(first, last), count)
    k = np.arange(len(tri)) - np.repeat(np.cumsum(count) - count, count)
    col = lo[tri, 0] + k % size[tri - first, 0]
    row = lo[tri, 1] + k // size[tri - first, 0]
    rx, ry = view.x[col], view.y[row]
    s = [rx * c[tri, i, 0] + ry * c[tri, i, 1] - c[tri, i, 2] for i in range(3)]
    total = s[0] + s[1] + s[2]
    sign = np.sign(total)
    inside = (sign != 0) & (s[0] * sign >= 0) & (s[1] * sign >= 0) & (s[2] * sign >= 0)
    t = np.divide(volume[tri], total, out=np.zeros_like(total), where=inside)
    inside &= (t >= view.near) & (t <= view.far)
    return (row * view.width + col)[inside], tri[inside], t[inside]


def _edge_distances(s: np.ndarray, ds_x: np.ndarray, ds_y: np.ndarray) -> np.ndarray:
    """Distance in pixels from each pixel centre to the three edges of its triangle: edge k
    (opposite vertex k) lies in the plane through the eye with normal c_k, which the image
    plane cuts in the line r·c_k = 0, and r·c_k changes by (ds_x, ds_y) a pixel. Any
    triangle, also one through the eye's plane. (Screen-space barycentrics were once taken
    as the perspective-correct ones divided by w, where λ_k ∝ b_k w_k: up to 5 times off.)"""
    slope = np.hypot(ds_x, ds_y)
    with np.errstate(divide="ignore", invalid="ignore"):   # an edge seen end on: a point
        return np.where(slope > 0, np.abs(s) / slope, np.inf)


def _origin_lever(index, view: View, total, ds_x, ds_y, bary_dx, bary_dy, extent):
    """llvmpipe evaluates each attribute's plane a·q (q = 1/w, affine in the window) from the
    framebuffer's origin, not from the triangle (Mesa's lp_state_setup.c: "interpolation is
    always done wrt fb origin (0/0)"), so its terms there, and their rounding, reach
    |a| q (|∂q/∂x|/q + Σ|∂b_k/∂x|) x + (the same in y) for vertex values |a_k| ≤ |a|: q
    changes by Σ ds over the triangle's volume a pixel (q = r·Σc_k / volume), and a by at
    most |a| Σ|∂b_k|. x and y are the pixel's distances from the origin (origin_distances).
    Returned with the lever of q alone, (|∂q/∂x|/q) x + (|∂q/∂y|/q) y, to which an
    attribute's own slopes add theirs, and the lever of the slopes' rounding from the
    farthest vertex of the triangle as the GPU clips it at the near and far planes, the same
    with x and y its distances from the pixel (`extent`: _window_extent's of the pixels'
    triangles) (oracle/error.py)."""
    x, y = origin_distances(index, view)
    q_x = np.abs(ds_x.sum(axis=1) / total[:, 0])
    q_y = np.abs(ds_y.sum(axis=1) / total[:, 0])
    b_x, b_y = np.abs(bary_dx).sum(axis=1), np.abs(bary_dy).sum(axis=1)
    column = view.column0 + index % view.width
    row = view.row0 + index // view.width
    far_x = np.maximum(extent[:, 1] - column, column - extent[:, 0])
    far_y = np.maximum(extent[:, 3] - row, row - extent[:, 2])
    q_lever = q_x * x + q_y * y
    return (q_lever + b_x * x + b_y * y, q_lever,
            (q_x + b_x) * far_x + (q_y + b_y) * far_y)


def _window_extent(corners: np.ndarray, view: View) -> np.ndarray:
    """(T, 4) the least and the largest column, then row, of the image (0 at the first one's
    centre, the same in any window) that the corners of each eye-space triangle (T, 3, 3),
    clipped at the near and far planes, project to; 0 for a triangle wholly outside them."""
    points, kept = _clipped_corners(corners, view.near, view.far)
    w = np.where(kept, -points[..., 2], 1.0)
    column = (points[..., 0] / w + view.tan_x) / view.dx - 0.5
    row = (points[..., 1] / w - view.tan_y) / view.dy - 0.5
    extent = np.stack([np.where(kept, column, np.inf).min(axis=1),
                       np.where(kept, column, -np.inf).max(axis=1),
                       np.where(kept, row, np.inf).min(axis=1),
                       np.where(kept, row, -np.inf).max(axis=1)], axis=1)
    return np.where(kept.any(axis=1)[:, None], extent, 0.0)


def _clipped_corners(corners: np.ndarray, near: float, far: float):
    """(n, 9, 3) the corners of eye-space triangles (n, 3, 3) and where their edges cross the
    near and far planes, and (n, 9) which of them are the corners of the triangle clipped to
    near ≤ w ≤ far (w = −z): those of its corners between the planes, and the crossings."""
    w = -corners[..., 2]
    points, kept = [corners], [(w >= near) & (w <= far)]
    for plane in (near, far):
        for i, j in ((0, 1), (1, 2), (2, 0)):
            wi, wj = w[:, i], w[:, j]
            crosses = (wi - plane) * (wj - plane) < 0
            t = np.where(crosses, (wi - plane) / np.where(crosses, wi - wj, 1.0), 0.0)
            point = corners[:, i] + t[:, None] * (corners[:, j] - corners[:, i])
            inside = (-point[:, 2] >= near * (1 - 1e-9)) & (-point[:, 2] <= far * (1 + 1e-9))
            points.append(point[:, None])
            kept.append((crosses & inside)[:, None])
    return np.concatenate(points, axis=1), np.concatenate(kept, axis=1)


# How far inside the view volume a vertex must lie, relative to w, to be sure the GPU's
# float32 clip test (on coordinates within a few ulp of the oracle's) keeps it
_INSIDE = 1e-5


def clippable(corners: np.ndarray, view: View) -> np.ndarray:
    """(n,) whether each eye-space triangle (n, 3, 3) reaches outside the view volume, or so
    near its boundary that the GPU's float32 test may find it outside: the GPU clips it at
    the near and far planes (and, without a guard band, at the sides; GL allows either) into
    pieces whose vertices the oracle does not follow."""
    w = -corners[..., 2]
    tan_x, tan_y = view.tan_x, view.tan_y
    inside = (w >= view.near * (1 + _INSIDE)) & (w <= view.far * (1 - _INSIDE))
    inside &= np.abs(corners[..., 0]) <= w * tan_x * (1 - _INSIDE)
    inside &= np.abs(corners[..., 1]) <= w * tan_y * (1 - _INSIDE)
    return ~inside.all(axis=1)


def origin_distances(index: np.ndarray, view: View) -> tuple[np.ndarray, np.ndarray]:
    """x, y in pixels of the pixels `index` (row-major) from the framebuffer's origin, which
    llvmpipe's planes start from: GL's bottom left, or the top left, whichever is farther."""
    row = view.row0 + index // view.width + 0.5
    return view.column0 + index % view.width + 0.5, np.maximum(row, view.image_height - row)


# (row, column) steps to the neighbours whose boundary with a pixel is within one pixel
_NEIGHBOURS = ((0, 1), (1, 0), (1, 1), (1, -1))


def edges(fragments: Fragments, covered=None, depth=None) -> np.ndarray:
    """(H, W) pixels within one pixel of a silhouette or a depth discontinuity of this
    surface: a neighbour differs in coverage or object, or its depth differs by more than the
    two pixels' slopes allow a continuous surface. `covered` and `depth` are another image's
    (the GPU's), tested the same way with the oracle's slopes. Objects tying in depth within
    the depth buffer's precision are marked too: the depth test may keep either."""
    marked = depth_ties(fragments)
    for dr, dc in _NEIGHBOURS:
        p, q = _pairs(marked.shape, dr, dc)
        slope = (fragments.depth_slope_x if dc else 0) + (fragments.depth_slope_y if dr else 0)
        allowed = slope[p] + slope[q] + DEPTH_PRECISION    # a continuous surface moves this much
        edge = fragments.covered[p] != fragments.covered[q]
        edge |= fragments.object[p] != fragments.object[q]
        edge |= np.abs(fragments.depth[p] - fragments.depth[q]) > allowed
        if covered is not None:
            edge |= covered[p] != covered[q]
            edge |= np.abs(depth[p] - depth[q]) > allowed
        marked[p] |= edge
        marked[q] |= edge
    return marked


def depth_ties(fragments: Fragments) -> np.ndarray:
    """(H, W) covered pixels where another object's depth (or that of a face of the same one
    facing the other way) is within the depth buffer's precision of the front-most one's:
    the GPU's depth test may keep either."""
    return fragments.covered & (np.abs(fragments.rival_depth - fragments.depth) <= DEPTH_PRECISION)


def _pairs(shape, dr: int, dc: int):
    """Slices (p, q) over all pixels p and their neighbours q = p + (dr, dc) in the image."""
    H, W = shape
    p_cols = slice(max(0, -dc), W - max(0, dc))
    q_cols = slice(max(0, dc), W - max(0, -dc))
    return (slice(0, H - dr), p_cols), (slice(dr, H), q_cols)
