"""The oracle's lighting: the lecture's sum at evaluation points, term by term, with bounds.

    I = k_a I_a + Σ_l f_radatten f_angatten [k_d I_l (N·L) + k_s I_l S_l]

Evaluation points are pixels (Phong), vertices (Gouraud) or triangle centroids (flat), as
the GPU path defines them (docs/design.md). Each term is kept under its lecture name, per light,
and each point also gets the interval [lo, hi] a float32 GPU may produce (see error.py).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ..features import Features
from ..scene import Scene
from ..float32 import DIVIDE, TINY, U, pow_relative_error
from . import error
from .error import DOT, LENGTH
from .raster import view_matrix
from .environment import HIGHEST, LOWEST, environment, near_an_edge
from .terms import (HALFWAY_FLOOR, ambient, diffuse, f_angatten, f_radatten, halfway_H,
                    reflection_R, refraction_T, specular_blinn, specular_phong, transmit)


@dataclass(frozen=True)
class EyeLight:
    label: str                  # "light[0] (spot)": the scene's numbering
    kind: str                   # how it lights here: a spot with the angular stage off is "point"
    intensity: np.ndarray       # I_l
    position: np.ndarray | None
    direction: np.ndarray | None  # unit: the way light travels (directional), V_light (spot)
    attenuation: np.ndarray
    cos_cutoff: float
    exponent: float


def eye_lights(scene: Scene, features: Features) -> list[EyeLight]:
    """The scene's lights in eye space, as the stages of `features` make them light."""
    view = view_matrix(scene.camera)
    lights = []
    for i, light in enumerate(scene.lights):
        kind = "point" if light.type == "spot" and not features.angular else light.type
        position = None if light.position is None else view[:3, :3] @ light.position + view[:3, 3]
        direction = None
        if light.direction is not None:
            direction = view[:3, :3] @ light.direction
            direction /= np.linalg.norm(direction)
        lights.append(EyeLight(f"light[{i}] ({light.type})", kind, np.asarray(light.intensity),
                               position, direction, np.asarray(light.attenuation),
                               float(np.cos(np.radians(light.cutoff))), light.exponent))
    return lights


@dataclass
class Points:
    """Where the lecture's sum is evaluated, with the radii of the GPU's inputs there."""
    P: np.ndarray          # (n, 3) eye-space position
    P_radius: np.ndarray   # (n,)
    N: np.ndarray          # (n, 3) unit normal
    N_radius: np.ndarray   # (n,)
    ka: np.ndarray         # (n, 3) the material at each point
    kd: np.ndarray
    ks: np.ndarray
    ns: np.ndarray         # (n,)
    kt: np.ndarray | None = None    # (n, 3), for the transparency stage
    eta: np.ndarray | None = None   # (n,)
    owner: np.ndarray | None = None   # (n,) the object of each point


@dataclass
class Evaluation:
    """The intensity at each point, its float32 interval, and every term by name."""
    value: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    terms: dict[str, np.ndarray] = field(default_factory=dict)


def illuminate(points: Points, lights: list[EyeLight], Ia, features: Features) -> Evaluation:
    n = len(points.P)
    total = Evaluation(np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3)))
    terms = total.terms
    terms["P"], terms["N"] = points.P, points.N
    additions = 0
    if features.ambient:
        a = ambient(points.ka, np.asarray(Ia))
        terms["ambient"] = a
        _add(total, a, *error.widen(a, a, 3 * U))   # k_a and I_a rounded, one product
        additions += 1
    V, V_radius = _viewer(points, features)
    terms["V"] = V
    if features.diffuse or features.specular:
        for light in lights:
            _add(total, *_light(points, light, V, V_radius, features, terms))
            additions += 1
    # the float32 sum of the terms, then the store into the RGBA32F target
    total.lo, total.hi = error.widen(total.lo, total.hi, (additions + 1) * U)
    return total


def refracted(points: Points, lit: Evaluation, features: Features,
              eye_to_world: np.ndarray, maps=None) -> Evaluation:
    """The front-most transparent surface: I = (1 − k_t) I_refl + k_t I_trans, I_trans what
    the environment shows along T (η_i = 1 outside, η_r = the material's eta): the procedural
    one, or (`maps`) the point's object's cube map of the opaque scene."""
    N, N_radius = points.N, points.N_radius
    V, V_radius = _viewer(points, features)
    T = refraction_T(N, V, 1.0, points.eta)
    ratio = 1.0 / points.eta
    cos_i = _dot(N, V)
    cos_radius = N_radius + V_radius + DOT
    cos2_r = 1.0 - ratio**2 * (1.0 - cos_i**2)
    spread = 2 * ratio**2 * np.abs(cos_i) * cos_radius + 4 * U   # of cos² θ_r
    a = np.abs(ratio * cos_i - np.sqrt(np.maximum(cos2_r, 0.0)))
    # d cos θ_r = (η_i/η_r)² cos θ_i d cos θ_i / cos θ_r; near the critical angle the GPU may
    # take either branch, refraction or total internal reflection: then T is unknown (2)
    T_radius = np.where(cos2_r >= 0,
                        a * N_radius + ratio * (V_radius + cos_radius)
                        + ratio**2 * np.abs(cos_i) * cos_radius / np.sqrt(np.maximum(cos2_r, 1e-300)),
                        2 * cos_radius + 2 * N_radius + V_radius) + 8 * U
    T_radius = np.where(np.abs(cos2_r) <= spread, 2.0, np.minimum(T_radius, 2.0))
    world = T @ eye_to_world.T
    if maps:
        seen, seen_lo, seen_hi = np.zeros_like(T), np.zeros_like(T), np.zeros_like(T)
        for k, cube in maps.items():
            mine = points.owner == k
            seen[mine], seen_lo[mine], seen_hi[mine] = cube.lookup(world[mine], T_radius[mine])
    else:
        seen = environment(world)
        # an edge of a cell or an axis mark within reach: the GPU may see either side
        unsure = near_an_edge(world / np.linalg.norm(world, axis=1, keepdims=True), T_radius)
        seen_lo = np.where(unsure[:, None], LOWEST, seen)
        seen_hi = np.where(unsure[:, None], HIGHEST, seen)
    kt = points.kt
    out = Evaluation(transmit(kt, lit.value, seen),
                     *transmit_interval(kt, lit.lo, lit.hi, seen_lo, seen_hi), dict(lit.terms))
    out.terms.update({"I_refl": lit.value, "T": T, "I_trans": seen})
    return out


def transmit_interval(kt, refl_lo, refl_hi, trans_lo, trans_hi):
    """[lo, hi] of the GPU's (1 − k_t) I_refl + k_t I_trans for I_refl and I_trans in their
    intervals. k_t is a float32 uniform, rounded by up to u k_t, which the difference 1 − k_t
    turns into a relative error of u k_t / (1 − k_t) of I_refl's share (10⁵ u at k_t =
    0.99999). The formula rises with I_refl and I_trans and is linear in k_t: its extremes lie
    at the ends of k_t's rounding. Then its own roundings (four: 1 − k_t, two products, the
    sum; five allowed, as before)."""
    ends = [np.clip(kt * (1.0 + side * U), 0.0, 1.0) for side in (-1, 1)]

    def transmitted(k, refl, trans):   # transmit, where a share of 0 gives 0 even of an inf
        return transmit(k, np.where(k < 1.0, refl, 0.0), np.where(k > 0.0, trans, 0.0))
    lo = np.minimum(*(transmitted(k, refl_lo, trans_lo) for k in ends))
    hi = np.maximum(*(transmitted(k, refl_hi, trans_hi) for k in ends))
    return error.widen(lo, hi, 5 * U)


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _add(total: Evaluation, value, lo, hi) -> None:
    total.value += value
    total.lo += lo
    total.hi += hi


def _viewer(points: Points, features: Features):
    if features.viewer == "infinite":
        return np.broadcast_to([0.0, 0.0, 1.0], points.P.shape), np.zeros(len(points.P))
    distance = np.linalg.norm(points.P, axis=1)
    # a vertex at the eye (Gouraud lights every vertex) has no V, 0/0 (NaN on the GPU); every
    # triangle through the eye is seen edge-on and covers no pixel, so V = 0 there will do
    return -points.P / np.maximum(distance, 1e-300)[:, None], \
        error.unit_radius(points.P_radius, distance)


def _light(points: Points, light: EyeLight, V, V_radius, features: Features, terms):
    """One light's f_radatten f_angatten [diffuse + specular], its interval, and its terms."""
    name = light.label
    P, N = points.P, points.N
    Il = light.intensity
    n = len(P)
    f, f_lo, f_hi = np.ones(n), np.ones(n), np.ones(n)
    if light.kind == "directional":
        L = np.broadcast_to(-light.direction, P.shape)
        L_radius = np.full(n, 2 * U)
    else:
        to_light = light.position - P
        to_light_radius = 2 * U * np.linalg.norm(light.position) + points.P_radius + U * np.linalg.norm(to_light, axis=1)
        d = np.linalg.norm(to_light, axis=1)
        d_radius = to_light_radius + LENGTH * d
        # guard: a light at the surface point has no direction: L = 0 (it lights nothing there)
        L = np.where(d[:, None] > 1e-15, to_light / np.maximum(d, 1e-15)[:, None], 0.0)
        L_radius = error.unit_radius(to_light_radius, d)
        terms[f"{name}.d"] = d
        if features.radial:
            a = light.attenuation
            f = f_radatten(d, a)
            # f falls with d; a0 + a1 d + a2 d² takes four roundings, the quotient 2.5 ulp
            f_lo, f_hi = error.widen(f_radatten(d + d_radius, a),
                                     f_radatten(np.maximum(d - d_radius, 0.0), a),
                                     5 * U + DIVIDE)
            terms[f"{name}.f_radatten"] = f
        if light.kind == "spot":
            x = -(L @ light.direction)
            # V_light a unit uniform (2u off), cos θ_l rounded too
            x_radius = error.unit_dot_radius(x, L_radius, 2 * U) + U * abs(light.cos_cutoff)
            g = f_angatten(x, light.cos_cutoff, light.exponent)
            g_lo = f_angatten(x - x_radius, light.cos_cutoff, light.exponent)
            g_hi = f_angatten(np.minimum(x + x_radius, 1.0), light.cos_cutoff, light.exponent)
            # (a denormal power may be flushed to 0, before f_radatten multiplies it)
            g_lo, g_hi = (np.maximum(g_lo * np.maximum(1 - pow_relative_error(
                              x - x_radius, light.exponent), 0) - TINY, 0),
                          error.grow(g_hi, pow_relative_error(np.minimum(x + x_radius, 1.0),
                                                              light.exponent)))
            terms[f"{name}.VobjoVlight"] = x
            terms[f"{name}.f_angatten"] = g
            f, f_lo, f_hi = f * g, error.product(f_lo, g_lo), error.product(f_hi, g_hi)
    terms[f"{name}.L"] = L
    NoL = _dot(N, L)
    NoL_radius = error.unit_dot_radius(NoL, points.N_radius, L_radius)
    terms[f"{name}.NoL"] = NoL

    bracket = np.zeros((n, 3))
    b_lo, b_hi = np.zeros((n, 3)), np.zeros((n, 3))
    if features.diffuse:
        D = diffuse(points.kd, Il, NoL)
        # k_d and I_l rounded, two products
        D_lo, D_hi = error.widen(diffuse(points.kd, Il, NoL - NoL_radius),
                                 diffuse(points.kd, Il, NoL + NoL_radius), 4 * U)
        terms[f"{name}.diffuse"] = D
        bracket, b_lo, b_hi = bracket + D, b_lo + D_lo, b_hi + D_hi
    if features.specular:
        S, S_lo, S_hi = _specular(points, Il, N, L, L_radius, NoL, NoL_radius, V, V_radius,
                                  features.specular, name, terms)
        bracket, b_lo, b_hi = bracket + S, b_lo + S_lo, b_hi + S_hi
    value = f[:, None] * bracket
    terms[f"{name}.I"] = value   # this light's share of the sum: f_radatten f_angatten [...]
    # the sum in the bracket and the product with f: three roundings
    lo, hi = error.widen(error.product(f_lo[:, None], b_lo),
                         error.product(f_hi[:, None], b_hi), 3 * U)
    return value, lo, hi


def _specular(points, Il, N, L, L_radius, NoL, NoL_radius, V, V_radius, model, name, terms):
    """k_s I_l (V·R)^n_s (Phong) or k_s I_l (N·H)^n_s (Blinn), with its interval."""
    ks, ns = points.ks, points.ns
    if model == "phong":
        R = reflection_R(N, L)
        x = _dot(V, R)
        x_radius = error.mirror_cosine_radius(N, L, V, x, points.N_radius, L_radius, V_radius)
        either, upper = np.zeros(len(x), dtype=bool), x   # R has no guard
        terms[f"{name}.R"], terms[f"{name}.VoR"] = R, x
        formula = specular_phong
    else:
        H = halfway_H(L, V)
        length = np.linalg.norm(L + V, axis=1)
        s_radius = L_radius + V_radius + U * length   # of L + V
        H_radius = error.unit_radius(s_radius, length)
        x = _dot(N, H)
        x_radius = error.unit_dot_radius(x, points.N_radius, H_radius)
        # where |L + V|² is within its error of the guard's floor the GPU may take either
        # branch of halfway_H: H = 0 (N·H = 0, no specular) or the halfway vector, with N·H
        # within x_radius of N·(L + V)/|L + V| (the unguarded one: x is 0 under the floor)
        s2_radius = (2 * length + s_radius) * s_radius + DOT * (length + s_radius)**2 + \
            U * HALFWAY_FLOOR
        either = np.abs(length**2 - HALFWAY_FLOOR) <= s2_radius
        upper = np.where(either, _dot(N, L + V) / np.maximum(length, 1e-300), x)
        terms[f"{name}.H"], terms[f"{name}.NoH"] = H, x
        formula = specular_blinn
    S = formula(ks, Il, NoL, x, ns)
    top = np.minimum(upper + x_radius, 1.0)    # power() takes a cosine past 1 as 1
    S_lo = formula(ks, Il, NoL - NoL_radius, np.where(either, 0.0, x - x_radius), ns)
    S_hi = formula(ks, Il, NoL + NoL_radius, top, ns)
    # pow's own error, and k_s, I_l rounded with two products; a denormal power or product
    # may be flushed to 0, before f_radatten (up to 10⁶) multiplies it
    S_lo = np.maximum(S_lo * np.maximum(1 - pow_relative_error(x - x_radius, ns) - 4 * U,
                                        0)[:, None] - TINY, 0)
    S_hi = error.grow(S_hi, (pow_relative_error(top, ns) + 4 * U)[:, None])
    terms[f"{name}.specular"] = S
    return S, S_lo, S_hi
