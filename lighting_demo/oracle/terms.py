"""The lecture's formulas in NumPy, float64: the twins of shaders/lighting.glsl.

Each function has the GLSL function's name and arguments in the same order, and broadcasts
over leading axes: a vector is an array whose last axis has length 3, a scalar an array of
any shape (or a number). Nothing here is shared with the GPU path. The guards against the
hard cases (docs/numerics.md) are the GLSL's, marked "guard:" in both.
"""
from __future__ import annotations

import numpy as np


def _dot(a, b):
    return np.einsum("...j,...j->...", a, b)


RADATTEN_FLOOR = 1e-6     # the smallest denominator of f_radatten: f ≤ 10⁶
NORMAL_FLOOR = 1e-6       # |n|² below this: the interpolated normal has no direction
HALFWAY_FLOOR = 1e-12     # |L + V|² below this: L = −V, H is undefined


def power(x, n):
    """x^n for a cosine x in [0, 1], n ≥ 0, with x^0 = 1 for every x (guard: 0^0 is 1, as the
    limit n → 0; guard: x past 1 is 1, so that a huge n never overflows to inf)."""
    x, n = np.broadcast_arrays(np.asarray(x, dtype=np.float64), np.asarray(n, dtype=np.float64))
    with np.errstate(divide="ignore"):
        return np.where(n == 0.0, 1.0, np.power(np.clip(x, 0.0, 1.0), n))


def ambient(ka, Ia):
    """Ambient: I = k_a I_a."""
    return np.asarray(ka, dtype=np.float64) * Ia


def f_radatten(d, a):
    """Radial attenuation: f_radatten(d) = 1 / (a0 + a1 d + a2 d²), a = (a0, a1, a2)."""
    a = np.asarray(a, dtype=np.float64)
    # guard: with a0 = 0 the denominator vanishes at d = 0; at most 10⁶, never inf
    return 1.0 / np.maximum(a[..., 0] + a[..., 1] * d + a[..., 2] * d * d, RADATTEN_FLOOR)


def f_angatten(VobjoVlight, cos_cutoff, a_l):
    """Angular attenuation: (V_obj·V_light)^a_l inside the cone V_obj·V_light ≥ cos θ_l, else 0."""
    x = np.asarray(VobjoVlight, dtype=np.float64)
    inside = x >= cos_cutoff
    return np.where(inside, power(np.where(inside, x, 1.0), a_l), 0.0)


def diffuse(kd, Il, NoL):
    """Lambert diffuse: I = k_d I_l (N·L) if N·L > 0, else 0."""
    NoL = np.asarray(NoL, dtype=np.float64)[..., None]
    return np.where(NoL > 0.0, np.asarray(kd) * Il * NoL, 0.0)


def reflection_R(N, L):
    """Phong's reflection vector: R = (2 N·L) N − L."""
    return 2.0 * _dot(N, L)[..., None] * N - L


def specular_phong(ks, Il, NoL, VoR, ns):
    """Phong specular: I = k_s I_l (V·R)^n_s if V·R > 0 and N·L > 0, else 0."""
    return _specular(ks, Il, NoL, VoR, ns)


def halfway_H(L, V):
    """Blinn's halfway vector: H = (L + V) / ‖L + V‖."""
    s = np.asarray(L, dtype=np.float64) + V
    s2 = _dot(s, s)[..., None]
    # guard: L = −V leaves H undefined (0/0); H = 0 makes N·H = 0: no specular
    return np.where(s2 > HALFWAY_FLOOR, s / np.sqrt(np.maximum(s2, HALFWAY_FLOOR)), 0.0)


def specular_blinn(ks, Il, NoL, NoH, ns):
    """Blinn specular: I = k_s I_l (N·H)^n_s if N·H > 0 and N·L > 0, else 0."""
    return _specular(ks, Il, NoL, NoH, ns)


def _specular(ks, Il, NoL, cosine, ns):
    """k_s I_l cosine^n_s where N·L > 0 and cosine > 0: Phong's and Blinn's common shape."""
    cosine = np.asarray(cosine, dtype=np.float64)
    lit = (np.asarray(NoL) > 0.0) & (cosine > 0.0)
    raised = power(np.where(lit, cosine, 1.0), ns)
    return np.where(lit[..., None], np.asarray(ks) * Il * np.where(lit, raised, 0.0)[..., None], 0.0)


def transmit(kt, I_refl, I_trans):
    """The basic transparency model: I = (1 − k_t) I_refl + k_t I_trans."""
    kt = np.asarray(kt, dtype=np.float64)
    return (1.0 - kt) * I_refl + kt * I_trans


def refraction_T(N, V, eta_i, eta_r):
    """Snell's law for the direction: T = ((η_i/η_r) cos θ_i − cos θ_r) N − (η_i/η_r) V, with
    cos θ_i = N·V and cos θ_r = sqrt(1 − (η_i/η_r)² (1 − cos² θ_i)). Past the critical angle
    (guard: no sqrt of a negative) total internal reflection: the reflected ray 2(N·V)N − V."""
    N, V = np.asarray(N, dtype=np.float64), np.asarray(V, dtype=np.float64)
    ratio = np.asarray(eta_i, dtype=np.float64) / eta_r
    cos_i = _dot(N, V)
    cos2_r = 1.0 - ratio * ratio * (1.0 - cos_i * cos_i)
    refracted = ((ratio * cos_i - np.sqrt(np.maximum(cos2_r, 0.0)))[..., None] * N
                 - np.asarray(ratio)[..., None] * V)
    return np.where((cos2_r >= 0.0)[..., None], refracted, 2.0 * cos_i[..., None] * N - V)


def unit_normal(n):
    """Not a lecture formula: a vertex normal turned into eye space, made a unit vector again
    (the lecture's vertex normals are unit vectors; a non-uniform scale changes the turned
    ones' lengths). guard: a zero normal has no direction: it stays 0."""
    n = np.asarray(n, dtype=np.float64)
    n2 = _dot(n, n)[..., None]
    return np.where(n2 > 0.0, n / np.sqrt(np.where(n2 > 0.0, n2, 1.0)), 0.0)


def shading_normal(n, geometric):
    """Not a lecture formula: the unit normal to light with, from an interpolated normal n
    (guard: where |n| < 10⁻³, opposite vertex normals or a zero normal, the triangle's own
    unit normal `geometric`)."""
    n = np.asarray(n, dtype=np.float64)
    n2 = _dot(n, n)[..., None]
    return np.where(n2 >= NORMAL_FLOOR, n / np.sqrt(np.maximum(n2, NORMAL_FLOOR)), geometric)


FORMULAS = {f.__name__: f for f in (power, ambient, f_radatten, f_angatten, diffuse,
                                      reflection_R, specular_phong, halfway_H, specular_blinn,
                                      transmit, refraction_T, unit_normal, shading_normal)}
