"""Each GLSL function of shaders/lighting.glsl against its float64 NumPy twin: the bound.

`bound(name, inputs, expected)` is the largest |GPU − NumPy| that GLSL 4.60 §4.7.1 float32
precision allows each output of `name` (the rules: lighting_demo/float32.py), derived per
function below; nothing is tuned. `compare_with_twin()` checks a GPU's results against the
twin's within it, and raises HarnessMismatch naming the worst input where they part. The results
may come from the harness (gl/harness.py, whose `Harness.check()` runs a function and
compares it) or from anywhere else that ran the same function on the same float32 inputs.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .float32 import BIG, DIVIDE, INVERSESQRT, TINY, U as U32, pow_relative_error
from .gl.prototypes import signature


class HarnessMismatch(AssertionError):
    """GPU results outside the float32 bound; the message names the function and worst input."""


# -- each function's bound -----------------------------------------------------------------
#
# Conversions used throughout: k roundings of relative error ≤ u each, in any order, give
# relative error ≤ γ(k) = k u / (1 − k u) (Higham); an ulp of a normal float32 r is at most
# 2^-23 |r| = 2u |r|, so "k ulp" is relative error k · 2u. The float64 reference errs too, by
# the same count of roundings at 2^-53 each: folded into γ by using u = 2^-24 + 2^-53.
# A comparison of inputs (N·L > 0, x ≥ cos θ_l, n_s == 0) is exact on both sides: the GPU and
# NumPy compare the same float32 values, so both take the same branch and a 0 branch has
# bound 0. A guard that compares a *computed* value with a threshold (|L + V|² > 1e-12,
# |n|² ≥ 1e-6, max(D, 1e-6)) is not: the GPU's value errs, and its literal is the float32
# nearest the oracle's float64 constant. Within that error of the threshold either side may
# take either branch, and the bound there covers the gap between the two branches' results.

U64 = 2.0**-53
U = U32 + U64           # the unit roundoff of one float32 operation plus its float64 twin

# The guards' thresholds: lighting.glsl's literals (float32 there) and terms.py's float64
# constants of the same names and values (a test checks that the three agree).
RADATTEN_FLOOR = 1e-6     # f_radatten: 1 / max(D, 1e-6)
NORMAL_FLOOR = 1e-6       # shading_normal: |n|² ≥ 1e-6
HALFWAY_FLOOR = 1e-12     # halfway_H: |L + V|² > 1e-12


def _literal(value: float) -> tuple[float, float]:
    """A GLSL float literal's float32 value, and its distance from the float64 `value`."""
    f32 = float(np.float32(value))
    return f32, abs(f32 - value)


def _gamma(k: float) -> float:
    return k * U / (1.0 - k * U)


def _abs(v):
    return np.abs(np.asarray(v, np.float64))


def _power_relative(x, n):
    """Relative error of power(x, n) = n == 0.0 ? 1.0 : pow(min(x, 1.0), n) (lighting.glsl's
    guards).

    n == 0 compares an input, so both sides take the same branch: exactly 1 there (relative
    error 0, also at x = 0 and for x < 0, where pow is never called), else pow's error at
    min(x, 1), which is exact in float32.
    """
    # (past float32's range the finite float64 bound, which a pow given x > 1 exceeds with inf)
    relative = pow_relative_error(np.minimum(x, 1.0), n, reference=U64, unbounded_past_range=False)
    return np.where(np.asarray(n) == 0, 0.0, relative)


def _power(out, x, n):
    # exactly 1 where n = 0 (bound 0); elsewhere pow(x, n) (see _power_relative), and an
    # underflowed result loses < TINY
    return np.where(np.asarray(n) == 0, 0.0, _power_relative(x, n) * _abs(out) + TINY)


def _ambient(out, ka, Ia):
    # ka · Ia: one product per channel; a flushed product loses < TINY
    return _gamma(1) * _abs(out) + TINY


def _f_radatten(out, d, a):
    # D = a0 + a1 d + a2 d d: the a2 d² term meets 4 roundings (2 products, 2 sums) in any
    # order, so |D̂ − D| ≤ dD = γ(4)(|a0| + |a1 d| + |a2 d²|) + 4 TINY (flushes).
    # guard: the GPU divides by m̂ = max(D̂, F̂), F̂ the float32 literal 1e-6, NumPy by
    # m = max(D, F), F = 1e-6. max is exact, so whichever branch each side takes (near D = F
    # they may differ) m̂ ∈ [lo, hi] = [max(D − dD, F̂), max(D + dD, F̂)], with lo ≥ F̂ > 0:
    # |1/m̂ − 1/m| / (1/m) ≤ max(m/lo − 1, 1 − m/hi); then the 2.5-ulp division (m̂ ≤ 2^126:
    # _undefined refuses larger) and NumPy's own rounding. Where D + dD < F̂ (a0 = 0 at d = 0)
    # both sides give 10⁶ up to F̂/F − 1 (2.5e-9) and the division: never inf.
    d, a = np.asarray(d, np.float64), np.asarray(a, np.float64)
    terms = _abs(a[..., 0]) + _abs(a[..., 1] * d) + _abs(a[..., 2] * d * d)
    D = a[..., 0] + a[..., 1] * d + a[..., 2] * d * d
    dD = _gamma(4) * terms + 4 * TINY
    floor = _literal(RADATTEN_FLOOR)[0]
    m = np.maximum(D, RADATTEN_FLOOR)
    lo, hi = np.maximum(D - dD, floor), np.maximum(D + dD, floor)
    spread = np.maximum(m / lo - 1, 1 - m / hi)
    relative = (1 + spread) * (1 + DIVIDE) * (1 + U64) - 1
    return relative * _abs(out) + TINY


def _f_angatten(out, x, cos_cutoff, a_l):
    # inside the cone power(x, a_l) (see _power: exactly 1 where a_l = 0, 0^0 included);
    # outside exactly 0 on both sides
    inside = np.asarray(x) >= cos_cutoff
    return np.where(inside, _power(out, x, a_l), 0.0)


def _diffuse(out, kd, Il, NoL):
    # kd · Il · NoL: 2 products in any order; each flush < TINY, the first one then scaled
    # by the remaining factor (at most the largest of the three)
    NoL = np.asarray(NoL, np.float64)[..., None]
    largest = np.maximum(np.maximum(_abs(kd), _abs(Il)), np.abs(NoL))
    return np.where(NoL > 0, _gamma(2) * _abs(out) + TINY * (1 + largest), 0.0)


def _reflection_R(out, N, L):
    # R_j = Σ_i 2 N_i L_i N_j − L_j: each product term meets 5 roundings (N_i L_i, 2 sums in
    # dot, × N_j, − L_j; × 2 is exact), so |R̂_j − R_j| ≤ γ(5)(2 Σ|N_i L_i| |N_j| + |L_j|).
    # This is an absolute bound: R_j may cancel to 0. Flushes: 5 in dot (scaled by 2|N_j|),
    # then the product and the difference.
    N, L = np.asarray(N, np.float64), np.asarray(L, np.float64)
    dot_terms = np.sum(np.abs(N * L), axis=-1, keepdims=True)
    return _gamma(5) * (2 * dot_terms * np.abs(N) + np.abs(L)) + TINY * (2 + 10 * np.abs(N))


def _guarded_unit(v, v2, dv2, relative, flush, floor, fallback):
    """Bound per component of `dot(v, v) > floor ? v * inversesqrt(dot(v, v)) : fallback`
    (or ≥: the same bound), against NumPy's float64 twin of it.

    v is the exact vector (float64, from the float32 inputs) and v2 = |v|²; the GPU's dot errs
    by at most dv2, so it lies on the side of the float32 literal F̂ that v2 lies of NumPy's F,
    unless |v2 − F| ≤ dv2 + |F̂ − F| (NumPy's own rounding is inside dv2: u holds 2^-53).
    Above that band both normalise: `relative` · |v_j|/|v| + `flush`. Below it both return
    `fallback` exactly (an input, or 0): bound 0. Inside it either side may return either,
    so the bound is the gap between the two, |v_j/|v| − fallback_j|, plus normalising's.
    """
    literal_error = _literal(floor)[1]
    margin = dv2 + literal_error
    unit = v / np.sqrt(v2)
    normalised = relative * np.abs(unit) + flush
    either = np.abs(unit - fallback) + normalised
    return np.where(v2 - floor > margin, normalised, np.where(floor - v2 > margin, 0.0, either))


def _halfway_H(out, L, V):
    # H = s * inversesqrt(dot(s, s)), s = L + V: ŝ_j = s_j (1 ± u); dot(ŝ, ŝ) = |s|² (1 ± γ(7))
    # (2 from ŝ², 5 in dot), plus 5 TINY of flushes; 1/sqrt of that is off by
    # (1 − rel)^(-1/2); inversesqrt 2 ulp, and 2.5 ulp twice for the product (s / length(s),
    # with sqrt's 1/x and a division, is inside the same bound). Per component, relative to
    # |H_j|, plus a flushed s_j (< TINY) scaled by 1/|s|.
    # guard: dot(ŝ, ŝ) > 1e-12, else 0 (see _guarded_unit). L = −V exactly gives ŝ = 0 on
    # both sides: exactly 0, bound 0.
    s = np.asarray(L, np.float64) + V
    s2 = np.sum(s**2, axis=-1, keepdims=True)
    dv2 = _gamma(7) * s2 + 5 * TINY
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = ((1 + U) * (1 - dv2 / s2) ** -0.5 * (1 + INVERSESQRT)
                    * (1 + DIVIDE) ** 2 - 1)
        return _guarded_unit(s, s2, dv2, relative, TINY * (1 + 1 / np.sqrt(s2)),
                             HALFWAY_FLOOR, 0.0)


def _specular(out, ks, Il, NoL, cosine, ns):
    # ks · Il · power(cosine, ns) where N·L > 0 and cosine > 0: power's relative error (which
    # grows with n_s; 0 at n_s = 0), then 2 products; flushes: power's result (< TINY, scaled
    # by |ks Il|) and each product (< TINY, the first scaled by the largest remaining factor)
    cosine = np.asarray(cosine, np.float64)
    lit = ((np.asarray(NoL) > 0) & (cosine > 0))[..., None]
    relative = (1 + _gamma(2)) * (1 + _power_relative(np.where(lit[..., 0], cosine, 1.0), ns)) - 1
    power = np.abs(np.minimum(np.where(lit[..., 0], cosine, 1.0), 1.0)
                   ** np.asarray(ns, np.float64))[..., None]
    largest = np.maximum(np.maximum(_abs(ks), _abs(Il)), power)
    flushes = TINY * (1 + largest + _abs(ks) * _abs(Il))
    return np.where(lit, relative[..., None] * _abs(out) + flushes, 0.0)


def _shading_normal(out, n, geometric):
    # n * inversesqrt(dot(n, n)): dot(n, n) sums 3 non-negative squares, each meeting 3
    # roundings in any order, so it is |n|² (1 ± γ(3)), plus 5 TINY of flushes (3 squares,
    # 2 sums); then as in _halfway_H, less ŝ's rounding (n is an input, exact), plus a
    # flushed result (< TINY).
    # guard: dot(n, n) ≥ 1e-6, else `geometric`, passed through exactly (see _guarded_unit).
    n = np.asarray(n, np.float64)
    n2 = np.sum(n**2, axis=-1, keepdims=True)
    dv2 = _gamma(3) * n2 + 5 * TINY
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = (1 - dv2 / n2) ** -0.5 * (1 + INVERSESQRT) * (1 + DIVIDE) ** 2 - 1
        return _guarded_unit(n, n2, dv2, relative, TINY, NORMAL_FLOOR,
                             np.asarray(geometric, np.float64))


def _unit_normal(out, n):
    # as _shading_normal, with the guard at 0: dot(n, n) > 0.0, else 0. Where |n|² is within
    # dot's error of 0 (its squares may flush to 0) either side may return either branch
    # (_guarded_unit), and the normalised one may point anywhere: a unit vector or 0, each
    # component within 2 of NumPy's
    n = np.asarray(n, np.float64)
    n2 = np.sum(n**2, axis=-1, keepdims=True)
    dv2 = _gamma(3) * n2 + 5 * TINY
    with np.errstate(divide="ignore", invalid="ignore"):
        relative = np.where(dv2 < n2, (1 - dv2 / n2) ** -0.5 * (1 + INVERSESQRT) * (1 + DIVIDE) ** 2
                            - 1, np.inf)
        return np.minimum(_guarded_unit(n, n2, dv2, relative, TINY, 0.0, np.zeros(3)), 2.0)


def _transmit(out, kt, I_refl, I_trans):
    # (1 − kt) I_refl + kt I_trans per channel: the I_refl term meets 3 roundings (1 − kt,
    # the product, the sum), the I_trans term 2 (the product, the sum), in any order (an
    # fma has fewer), so |err| ≤ γ(3) (|(1 − kt) I_refl| + |kt I_trans|); flushes: 1 − kt is
    # never a denormal for kt in [0, 1], the two products and the sum each lose < TINY.
    # kt = 0 or 1 exactly (±0 included): 1 − kt is 1 or 0 exactly, and so are 1·x = x,
    # 0·x = ±0 and x ± 0 = x: I_refl resp. I_trans exactly, bound 0.
    kt = np.asarray(kt, np.float64)
    terms = np.abs((1 - kt) * I_refl) + np.abs(kt * I_trans)
    return np.where((kt == 0) | (kt == 1), 0.0, _gamma(3) * terms + 3 * TINY)


def refraction_parts(N, V, eta_i, eta_r) -> dict[str, np.ndarray]:
    """refraction_T's two branches and their bounds, for bound() and the tests.

    The float64 values (from the float32 inputs) of cos2_r, of the refracted ray
    (ρ cos_i − sqrt(max(cos2_r, 0))) N − ρ V and the reflected ray 2 cos_i N − V, with ρ =
    eta_i / eta_r; `margin`, the most the GPU's cos2_r can differ from NumPy's (so the GPU's
    branch `cos2_r >= 0.0` is NumPy's wherever |cos2_r| > margin, and either elsewhere); and
    per component the bounds `refracted_bound`, `reflected_bound` of |GPU − NumPy| when both
    take that branch. GLSL's own refract(−V, N, ρ) computes the same quantities (dot(N, −V)
    is −cos_i exactly; k is cos2_r), so the same bounds hold for it.

    The derivation, with ĉ etc. the GPU's values (u = U: each rounding of float32 plus the
    float64 twin's own, see above):
      ρ̂ = ρ (1 + e0), e0 the division's 2.5 ulp (and NumPy's rounding).
      ĉ = dot(N, V): |ĉ − c| ≤ dc = γ(3) Σ|N_i V_i| + 5 TINY (3 products, 2 sums, flushes).
      ŝ = 1 − ĉ ĉ: the 1 meets 1 rounding, ĉ² 2, so |ŝ − s| ≤ ds = γ(2) (1 + ĉ²) + |ĉ² − c²|,
        |ĉ² − c²| ≤ (2|c| + dc) dc, plus 2 TINY (a flushed c²).
      cos2_r = 1 − ρ̂ ρ̂ ŝ: ρ̂² ŝ meets 3 roundings, the 1 one: γ(3) (1 + ρ̂² |ŝ|); and the
        inputs' errors |ρ̂² ŝ − ρ² s| ≤ ρ² ((1 + e0)² − 1) |ŝ| + ρ² ds: the sum is `margin`
        (+ 3 TINY of flushes, so a denormal cos2_r flushed to 0 is inside it too).
      sqrt(cos2_r): where both are ≥ 0, |√â − √a| ≤ min(|â − a| / √a, √|â − a|): the first
        is the derivative's bound, which blows up as cos θ_r = √a → 0 near the critical
        angle; the second is the worst case of any change of size |â − a| (√ is
        subadditive), so the error of cos θ_r there is √margin, ~10⁻³, not ∞. Then GLSL's
        sqrt, inherited from 1 / inversesqrt: relative (1 + 2.5 ulp) / (1 − 2 ulp) − 1.
      k = ρ̂ ĉ − sqrt(cos2_r): ρ̂ĉ errs by ρ e0 |ĉ| + ρ dc + u |ρ̂ ĉ|, the difference by u |k̂|.
      T_j = k̂ N_j − ρ̂ V_j: |k̂ − k| |N_j| and ρ e0 |V_j|, then 2 products and a difference,
        each with relative error u on its magnitude; flushes 3 TINY.
      The reflected ray 2 ĉ N − V: reflection_R's bound (same operations, L = V).
    """
    N, V = np.asarray(N, np.float64), np.asarray(V, np.float64)
    rho = np.asarray(eta_i, np.float64) / np.asarray(eta_r, np.float64)
    e0 = (1 + DIVIDE) * (1 + U64) - 1
    rho_hi = rho * (1 + e0)
    c = np.sum(N * V, axis=-1)
    dc = _gamma(3) * np.sum(np.abs(N * V), axis=-1) + 5 * TINY
    c_hi = np.abs(c) + dc
    s = 1 - c * c
    ds = _gamma(2) * (1 + c_hi**2) + (2 * np.abs(c) + dc) * dc + 2 * TINY
    s_hi = np.abs(s) + ds
    cos2_r = 1 - rho * rho * s
    margin = (_gamma(3) * (1 + rho_hi**2 * s_hi) + rho**2 * ((1 + e0) ** 2 - 1) * s_hi
              + rho**2 * ds + 3 * TINY)
    r = np.sqrt(np.maximum(cos2_r, 0.0))
    with np.errstate(divide="ignore"):
        dr_in = np.minimum(np.where(r > 0, margin / r, np.inf), np.sqrt(margin))
    e_sqrt = (1 + DIVIDE) / (1 - INVERSESQRT) * (1 + U64) - 1
    dr = dr_in + e_sqrt * (r + dr_in)
    a_hi = rho_hi * c_hi
    da = rho * e0 * c_hi + rho * dc + U * a_hi
    k = rho * c - r
    dk = da + dr + U * (a_hi + da + r + dr)
    k_hi = (np.abs(k) + dk)[..., None]
    dk, rho, e0, rho_hi = dk[..., None], rho[..., None], e0, rho_hi[..., None]
    products = k_hi * np.abs(N) + rho_hi * np.abs(V)
    refracted_bound = (dk * np.abs(N) + rho * e0 * np.abs(V) + U * products
                       + U * (1 + U) * products + 3 * TINY)
    return {"cos2_r": cos2_r, "margin": margin,
            "refracted": k[..., None] * N - rho * V,
            "reflected": 2 * c[..., None] * N - V,
            "refracted_bound": refracted_bound,
            "reflected_bound": _reflection_R(None, N, V)}


def _refraction_T(out, N, V, eta_i, eta_r):
    # cos2_r >= 0.0 ? refracted : reflected (see refraction_parts): where |cos2_r| > margin
    # both sides take the same branch and its bound applies; inside the band either side may
    # take either (refraction or total internal reflection), so the bound there is the gap
    # between the two rays plus both branches' bounds.
    p = refraction_parts(N, V, eta_i, eta_r)
    cos2_r, margin = p["cos2_r"][..., None], p["margin"][..., None]
    either = np.abs(p["refracted"] - p["reflected"]) + p["refracted_bound"] + p["reflected_bound"]
    return np.where(cos2_r > margin, p["refracted_bound"],
                    np.where(-cos2_r > margin, p["reflected_bound"], either))


_BOUNDS = {"power": _power, "ambient": _ambient, "f_radatten": _f_radatten,
           "f_angatten": _f_angatten, "diffuse": _diffuse, "reflection_R": _reflection_R,
           "halfway_H": _halfway_H, "specular_phong": _specular, "specular_blinn": _specular,
           "transmit": _transmit, "refraction_T": _refraction_T,
           "unit_normal": _unit_normal, "shading_normal": _shading_normal}


def _undefined(name: str, x: list[np.ndarray], rows: tuple[int, ...]) -> tuple[np.ndarray, str]:
    """Rows whose GLSL result the precision rules do not pin down, and why.

    Not among them since the guards: pow(0, 0) (power's n == 0 branch gives 1 without
    calling pow), a denominator of f_radatten below 2^-126 (the floor 1e-6 replaces it),
    L = −V and |n| → 0 (halfway_H and shading_normal never normalise a vector that short),
    total internal reflection (refraction_T never takes sqrt of cos2_r < 0).
    """
    denormal = np.zeros(rows, bool)
    for a in x:
        flushable = (np.abs(a) < TINY) & (a != 0)
        denormal |= flushable.any(axis=-1) if a.ndim > len(rows) else flushable
    if denormal.any():
        return denormal, "has a denormal input, which GLSL may flush to 0 (§4.7.1)"
    if name in ("power", "f_angatten"):
        value, *_, n = x
        called = value >= x[1] if name == "f_angatten" else np.ones(rows, bool)
        pow_undefined = called & (n != 0) & ((value < 0) | ((value == 0) & (n < 0)))
        return pow_undefined, ("calls pow(x, y) with x < 0 or x = 0, y < 0 (y = 0 never calls "
                               "pow: the guard gives 1): undefined in GLSL")
    if name == "f_radatten":
        d, a = x
        terms = np.abs(a[..., 0]) + np.abs(a[..., 1] * d) + np.abs(a[..., 2] * d * d)
        large = np.maximum(np.maximum(terms, d * d), np.abs(a[..., 2] * d)) > BIG
        return large, ("has a denominator or a product above 2^126 (float32 overflow, or "
                       "a divisor outside the 2.5-ulp rule)")
    if name == "refraction_T":
        eta_i, eta_r = np.abs(x[2]), np.abs(x[3])
        with np.errstate(divide="ignore", invalid="ignore"):
            rho = eta_i / eta_r
        large = (eta_r < TINY) | (eta_r > BIG) | ~(rho * rho <= BIG)
        return large, ("has eta_r outside [2^-126, 2^126] (a divisor outside the 2.5-ulp "
                       "rule) or (eta_i / eta_r)² above 2^126 (float32 overflow)")
    return denormal, ""


def bound(name: str, inputs, expected) -> np.ndarray:
    """The largest |GPU − NumPy| allowed per output element (see the derivations above)."""
    x = [np.asarray(a, np.float64) for a in inputs]
    expected = np.asarray(expected, np.float64)
    with np.errstate(all="ignore"):  # inf/NaN bounds only where both sides are NaN
        return np.broadcast_to(_BOUNDS[name](expected, *x), expected.shape)


@dataclass(frozen=True)
class TwinComparison:
    """A function's results beside its twin's, per output element: `ok` where they agree
    within the bound, `same` where they are equal (NaN and NaN too). `x` holds the float32 inputs (as float64) broadcast to the rows."""
    name: str
    params: list[str]
    x: list[np.ndarray]
    gpu: np.ndarray
    expected: np.ndarray
    difference: np.ndarray
    tolerance: np.ndarray
    same: np.ndarray
    ok: np.ndarray

    @property
    def failing_rows(self) -> np.ndarray:
        """Per input row, whether an output of it is outside the bound."""
        vector = signature(self.name).components > 1
        return ~self.ok.all(axis=-1) if vector else ~self.ok

    def inputs_at(self, row) -> str:
        return _inputs(self.params, self.x, row)


def twin_comparison(name: str, inputs, gpu, expected) -> TwinComparison:
    """`gpu` beside `expected` (the twin's float64 results on the float32 `inputs`) within
    bound(). NaN matches NaN; equal infinities match. Inputs whose GLSL result is undefined
    (pow(x < 0, y), denormals…) are refused (ValueError)."""
    sig = signature(name)
    names = [pname for _, pname in sig.params]
    vectors = [type_ != "float" for type_, _ in sig.params]
    x = [np.asarray(a, np.float32).astype(np.float64) for a in inputs]
    rows = np.broadcast_shapes(*[a.shape[:-1] if v else a.shape for a, v in zip(x, vectors)])
    x = [np.broadcast_to(a, rows + a.shape[-1:] if v else rows) for a, v in zip(x, vectors)]
    gpu = np.asarray(gpu, np.float64)
    expected = np.asarray(expected, np.float64)
    undefined, why = _undefined(name, x, rows)
    if undefined.any():
        row = np.unravel_index(int(np.argmax(undefined.ravel())), rows)
        raise ValueError(f"{name}: input #{_row(row)} ({_inputs(names, x, row)}) {why}; "
                         f"leave such inputs out ({int(undefined.sum())} of them)")
    tolerance = bound(name, x, expected)
    with np.errstate(invalid="ignore", divide="ignore"):
        difference = np.abs(gpu - expected)
        same = (gpu == expected) | (np.isnan(gpu) & np.isnan(expected))
        ok = same | (difference <= tolerance)
    return TwinComparison(name, names, x, gpu, expected, difference, tolerance, same, ok)


def compare_with_twin(name: str, inputs, gpu, expected, *, stage: str | None = None) -> float:
    """Raise HarnessMismatch unless every |gpu − expected| ≤ bound, naming the output that
    exceeds its bound the most; else return the largest |gpu − expected| / bound (≤ 1).
    `inputs` are the float32 inputs the GPU saw, `expected` the twin's float64 results on
    them (see twin_comparison)."""
    c = twin_comparison(name, inputs, gpu, expected)
    gpu, expected, difference, tolerance, ok = (c.gpu, c.expected, c.difference, c.tolerance,
                                                c.ok)
    with np.errstate(invalid="ignore", divide="ignore"):
        ratio = np.where(c.same, 0.0, difference / tolerance)  # NaN where a value is NaN
    if ok.all():
        return float(np.where(ok, ratio, 0.0).max(initial=0.0))
    # the worst output: the largest excess over its bound (a NaN exceeds every bound)
    excess = np.where(ok, -np.inf, np.nan_to_num(difference - tolerance, nan=np.inf))
    worst = np.unravel_index(int(np.argmax(excess)), excess.shape)
    vector = signature(name).components > 1
    row = worst[:-1] if vector else worst
    where = f" (component {worst[-1]})" if vector else ""
    raise HarnessMismatch(
        f"{name}{f' ({stage} stage)' if stage else ''}: {int((~ok).sum())} of {ok.size} outputs "
        f"outside the float32 bound; worst at input #{_row(row)}: {c.inputs_at(row)}; "
        f"GPU {_value(gpu[row])} vs NumPy {_value(expected[row])}{where}: "
        f"|GPU − NumPy| = {difference[worst]:.3g} > bound {tolerance[worst]:.3g} (one of the "
        f"two is wrong: shaders/lighting.glsl's {name} or its twin in lighting_demo/oracle/"
        "terms.py, which tests/test_oracle.py checks against closed forms)")


def _row(row) -> str:
    return ",".join(str(int(i)) for i in row) if len(row) else "0"


def _inputs(names, x, row) -> str:
    return ", ".join(f"{n}={_value(a[row], f32=True)}" for n, a in zip(names, x))


def _value(v, f32: bool = False) -> str:
    v = np.asarray(v)
    text = [str(np.float32(e)) if f32 else f"{float(e):.9g}" for e in v.ravel()]
    return text[0] if v.ndim == 0 else "(" + ", ".join(text) + ")"
