"""The lecture's formulas in NumPy, float64: the twins of shaders/lighting.glsl.

Each function has the GLSL function's name and arguments in the same order, and broadcasts
over leading axes: a vector is an array whose last axis has length 3, a scalar an array of
any shape (or a number). Nothing here is shared with the GPU path.
"""
from __future__ import annotations

import numpy as np


def _dot(a, b):
    return np.einsum("...j,...j->...", a, b)


def _unit(v):
    v = np.asarray(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def ambient(ka, Ia):
    """Ambient: I = k_a I_a."""
    return np.asarray(ka, dtype=np.float64) * Ia


def f_radatten(d, a):
    """Radial attenuation: f_radatten(d) = 1 / (a0 + a1 d + a2 d²), a = (a0, a1, a2)."""
    a = np.asarray(a, dtype=np.float64)
    return 1.0 / (a[..., 0] + a[..., 1] * d + a[..., 2] * d * d)


def f_angatten(VobjoVlight, cos_cutoff, a_l):
    """Angular attenuation: (V_obj·V_light)^a_l inside the cone V_obj·V_light ≥ cos θ_l, else 0."""
    x = np.asarray(VobjoVlight, dtype=np.float64)
    inside = x >= cos_cutoff
    return np.where(inside, np.power(np.where(inside, x, 1.0), a_l), 0.0)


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
    return _unit(np.asarray(L) + V)


def specular_blinn(ks, Il, NoL, NoH, ns):
    """Blinn specular: I = k_s I_l (N·H)^n_s if N·H > 0 and N·L > 0, else 0."""
    return _specular(ks, Il, NoL, NoH, ns)


def _specular(ks, Il, NoL, cosine, ns):
    """k_s I_l cosine^n_s where N·L > 0 and cosine > 0: Phong's and Blinn's common shape."""
    cosine = np.asarray(cosine, dtype=np.float64)
    lit = (np.asarray(NoL) > 0.0) & (cosine > 0.0)
    power = np.power(np.where(lit, cosine, 1.0), ns)
    return np.where(lit[..., None], np.asarray(ks) * Il * np.where(lit, power, 0.0)[..., None], 0.0)


FORMULAS = {f.__name__: f for f in (ambient, f_radatten, f_angatten, diffuse, reflection_R,
                                      specular_phong, halfway_H, specular_blinn)}
