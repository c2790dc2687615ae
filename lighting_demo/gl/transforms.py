"""The GPU path's matrices, formed in float64 on the CPU and sent as float32.

gluLookAt, gluPerspective and the scene's M = T · Rz · Ry · Rx · S. Everything the shaders
see is in eye space, so large world coordinates cancel here, in float64, not on the GPU.
"""
from __future__ import annotations

import numpy as np


def look_at(eye, target, up) -> np.ndarray:
    """gluLookAt: world → eye, the camera at the origin looking down −z, y up."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    forward = target - eye
    forward /= np.linalg.norm(forward)
    side = _cross(forward, up)
    side /= np.linalg.norm(side)
    true_up = _cross(side, forward)
    view = np.identity(4)
    view[0, :3], view[1, :3], view[2, :3] = side, true_up, -forward
    view[:3, 3] = -view[:3, :3] @ eye
    return view


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b of two 3-vectors (np.cross costs a tenth of a millisecond on every frame)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2],
                     a[0] * b[1] - a[1] * b[0]])


def perspective(fov_y_degrees: float, aspect: float, near: float, far: float) -> np.ndarray:
    """gluPerspective: eye → clip."""
    f = 1.0 / np.tan(np.radians(fov_y_degrees) / 2.0)
    return np.array([
        [f / aspect, 0.0, 0.0, 0.0],
        [0.0, f, 0.0, 0.0],
        [0.0, 0.0, (far + near) / (near - far), 2.0 * far * near / (near - far)],
        [0.0, 0.0, -1.0, 0.0],
    ])


def model_matrix(translate, rotate_degrees, scale) -> np.ndarray:
    """M = T · Rz · Ry · Rx · S, the rotations in degrees about x, then y, then z."""
    ax, ay, az = np.radians(rotate_degrees)
    cx, sx, cy, sy, cz, sz = np.cos(ax), np.sin(ax), np.cos(ay), np.sin(ay), np.cos(az), np.sin(az)
    rx = np.array([[1, 0, 0], [0, cx, -sx], [0, sx, cx]])
    ry = np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    rz = np.array([[cz, -sz, 0], [sz, cz, 0], [0, 0, 1]])
    m = np.identity(4)
    m[:3, :3] = rz @ ry @ rx @ np.diag(np.asarray(scale, dtype=np.float64))
    m[:3, 3] = translate
    return m


def normal_matrix(modelview: np.ndarray) -> np.ndarray:
    """The inverse-transpose of the upper 3×3 (normals stay perpendicular under scaling), up
    to a positive factor, which is all a normal's direction needs: the cofactor matrix (det
    times the inverse-transpose, from cross products: no division, so no overflow at any
    scale) of the 3×3 scaled to a largest element of 1, over its largest singular value. So a
    unit normal stays unit under a uniform scale of any size (the degenerate-normal guard's
    |n| < 10⁻³ means the same at scale 1000), and none grows longer."""
    r0, r1, r2 = modelview[:3, :3] / np.abs(modelview[:3, :3]).max()
    cofactor = np.array([_cross(r1, r2), _cross(r2, r0), _cross(r0, r1)])
    if r0 @ cofactor[0] < 0:   # det < 0, a mirroring transform: det · M⁻ᵀ points the other way
        cofactor = -cofactor
    return cofactor / np.linalg.norm(cofactor, 2)


def gl_matrix(m: np.ndarray) -> bytes:
    """Column-major float32 bytes, as GLSL's matN uniforms expect."""
    return np.ascontiguousarray(m.T, dtype=np.float32).tobytes()
