"""How far the GPU's float32 evaluation may lie from the exact value: the derivation.

The oracle evaluates every term exactly (float64, far below float32's rounding) and, beside
it, an interval [lo, hi] that must contain what any conforming float32 GPU computes. The
interval is built by propagating error radii through the lecture's formulas:

* Rounding. GLSL's float32 rules (u = 2⁻²⁴, one ulp at most 2u, a / b 2.5 ulp, pow from
  exp2(y·log2 x), …) are lighting_demo/float32.py's, where the formula bounds of each GLSL
  function read them too. From them: a 3-component dot product of unit vectors is
  within 3u (three products and two sums, Higham's γ₃), normalize(v) = v·inversesqrt(v·v)
  within 8u per component (3u for v·v halved by the square root, 4u for inversesqrt, u for
  the product), length within 8u relative.
* Inputs. Uniforms (positions, directions, coefficients) are float32-rounded: u relative.
  A vertex transformed by the float32 model-view matrix is within 6u·(‖M₃‖‖p‖ + ‖t‖)
  (matrix rounding plus three products and three sums).
* Interpolation. The rasteriser's plane-equation setup and evaluation and the perspective
  division take about 16 float32 operations, each ≤ 1 ulp, on attribute values no larger than
  the largest vertex value: 32u·max|a_i|. The plane's slopes are rounded too, and applied
  away from where the plane is anchored, which a sliver seen edge-on (its barycentrics change
  by more than 1 from one pixel to the next) magnifies: 32u·max|a_i|·(1 + Σ_k |∂b_k/∂x| +
  |∂b_k/∂y|) in all (llvmpipe's error on the bundled cylinder's slivers at 320² needs about
  a third of the added term). llvmpipe evaluates each plane a·q (q = 1/w) from the
  framebuffer's origin, not from the triangle; each of the two planes, a·q and q, is set up
  there with 3 roundings and evaluated at the pixel with 4 more on the scale of its terms
  there, and the division adds them: 16u times that scale. The scale: llvmpipe
  (lp_state_setup.c) sets a plane up through a vertex v0 with its own rounded slopes,
  a0 = a_v0 − ((∂/∂x)·x0 + (∂/∂y)·y0), so what the origin adds is the rounding of terms the
  size of the slopes' values, |∂(a q)/∂x| x + |∂(a q)/∂y| y (x, y the pixel's distance from
  the origin), with |∂(a q)| ≤ q (|∂a| + |a| |∂q|/q); and an error of a slope cancels at v0,
  growing only with the distance from it, at most X and Y from the pixel to the triangle's
  farthest vertex. A slope is the vertex values a_k q_k, rounded, over the triangle's area,
  so it errs by a few u of Σ_k |a_k| q_k |∂λ_k/∂x| ≤ |a| q (|∂q/∂x|/q + Σ_k |∂b_k/∂x|) (λ_k
  the window's barycentrics, b_k = λ_k q_k / q). In all, 16u·(max|a_i| ((|∂q/∂x|/q) x +
  (|∂q/∂y|/q) y + (|∂q/∂x|/q + Σ_k |∂b_k/∂x|) X + (the same in y) Y) + |∂a/∂x| x +
  |∂a/∂y| y), for the attribute's own slopes ∂a: for a smooth mesh's normal, whose vertex
  values differ little, on triangles far smaller than the image, far less than for any
  vertex values, 16u·max|a_i|·((|∂q/∂x|/q + Σ_k |∂b_k/∂x|) x + (the same in y)) (a constant
  colour on a sliver 13 and 277 from the eye, 26 rows from its farthest vertex, uses 0.61 of
  the first form: tests/fuzzed/a_anchor.toml). A triangle that reaches outside the view volume
  keeps the second, and adds the slopes' term with X and Y measured to the corners of the
  triangle clipped at the near and far planes: the GPU clips it there (and a GL without a
  guard band at the sides too, within those corners) into pieces whose own vertex values
  the oracle does not follow, and whose slopes it takes as the triangle's (a steep triangle
  clipped at the near plane needed 13.5u of the lever from the origin; a floor through the
  eye's plane, whose clipped corners lie 2760 pixels away, 2.16 times it without the slopes'
  term: tests/fuzzed/c_clipped.toml). It also samples up to one sub-pixel unit
  δ = 2^-GL_SUBPIXEL_BITS away from the exact centre (vertices are snapped to that grid), which
  moves an interpolated attribute by δ·(|∂a/∂x| + |∂a/∂y|). (llvmpipe sets its planes up from
  the vertices' float positions, not the snapped ones, so away from edges it samples the
  exact centre; the allowance is for a GL whose barycentrics come from the snapped vertices.)
* Underflow. GLSL lets an implementation flush denormals (below 2⁻¹²⁶) to zero, so every
  operation may also be off by that much in absolute terms.
* Vectors carry one radius, a bound on the Euclidean norm of their error; every scalar term
  carries its own. Radii add to first order (the products of radii are below u²). A unit
  vector v/‖v‖ of a v known within e lies within 2e/(‖v‖ + ‖v'‖) ≤ e/(‖v‖ − e/2) of the
  exact one (the Dunkl–Williams inequality of inner-product spaces), plus normalize()'s own
  rounding.
* Cosines of unit vectors. A dot a·b = x of unit vectors is flat where a and b are parallel:
  for unit a' = a + α, b' = b + β, b·β = −‖β‖²/2, so a·β = x (b·β) + a⊥·β with ‖a⊥‖ =
  √(1 − x²), and |a'·b' − x| ≤ √(1 − x²)(r_a + r_b) + (r_a + r_b)²/2 (unit_dot_radius).
  Phong's V·R = 2(N·L)(N·V) − L·V is flat in N where R = V (mirror_cosine_radius). So the
  error of a cosine near 1, which (x ± e)^n_s magnifies by n_s, shrinks with the angle. The
  GPU's unit vectors are unit only to UNIT_LENGTH, whose stretch adds its own small term.
* Non-negative terms (f_radatten, f_angatten, diffuse, specular and their products) are
  carried as intervals: every one of them is monotone in its arguments (f_radatten falls
  with d; a gated power x^n with the gate x > 0 rises with x, for n ≥ 0 including n = 0;
  Lambert's max(N·L, 0) rises with N·L), so evaluating the formula at the ends of the
  arguments' intervals bounds it exactly, including the thresholds N·L = 0, V·R = 0, the cone
  edge, where a gate's decision may go either way: there the interval spans both outcomes.
  Each interval is then widened by the rounding of the operation that formed it.

For (V·R)^n_s the interval is n_s-sensitive twice: the argument's radius e gives
(x ± e)^n_s ≈ x^n_s (1 ± n_s e / x), and pow's own error near x = 1, 2^(n_s·2⁻²¹) − 1, grows
with n_s (0.33 % of the peak at n_s = 10⁴, 39 % at 10⁶; float32.pow_relative_error).
"""
from __future__ import annotations

import numpy as np

from ..float32 import TINY, U

DOT = 3 * U           # a dot product of unit vectors, absolute
NORMALIZE = 8 * U     # normalize(): per component of the unit result, absolute
LENGTH = 8 * U        # length(): relative
TRANSFORM = 6 * U     # M·p in float32 with a float32-rounded M: relative to ‖M₃‖‖p‖ + ‖t‖
INTERPOLATE = 32 * U  # the rasteriser's interpolation: relative to the largest vertex value,
                      # times 1 + the barycentrics' slopes (see above)
ORIGIN_INTERPOLATE = 16 * U  # and times the planes' lever at the framebuffer's origin (above)
# The depth buffer holds 24 bits; float32 readback and the float32 depth computation add a
# few ulp: two window depths closer than this may be ordered either way by the GPU.
DEPTH_PRECISION = 2.0**-22


# How far from 1 the length of a unit vector the GPU makes may lie: normalize() and
# s·inversesqrt(s·s) 7.5u (3u of the dot halved, 4u of inversesqrt, u of the product; the
# per-component rounding of the product moves the direction, not the length, and is in their
# radius), to_light / length(to_light) 13u (length 8u, the division 5u), a unit uniform u.
UNIT_LENGTH = 13 * U


def unit_radius(vector_radius, length):
    """The radius of v/‖v‖ given the radius e of v: e/(‖v‖ − e/2) by Dunkl–Williams (above),
    plus normalize()'s rounding, and never above 2."""
    known = vector_radius < 2.0 * length   # else v may be 0: its direction is anything
    direction = vector_radius / np.where(known, length - vector_radius / 2, 1.0)
    return np.where(known, np.minimum(direction + NORMALIZE, 2.0), 2.0)


def _direction_radius(radius):
    """How far the direction a'/‖a'‖ of the GPU's unit vector a' lies from the exact unit a,
    given ‖a' − a‖ ≤ radius: 2 r/(1 + ‖a'‖) ≤ r/(1 − r/2) (Dunkl–Williams), at most 2."""
    return np.where(radius < 1.0, radius / (1.0 - np.minimum(radius, 1.0) / 2), 2.0)


_STRETCH = (1 + UNIT_LENGTH)**2 - 1   # a' · b' = (1 + ε_a)(1 + ε_b) â'·b̂': a dot's stretch


def unit_dot_radius(x, *radii):
    """How far the GPU's a'·b' (b' may be exact: radius 0) may lie from x = a·b of unit
    vectors a, b, the GPU's within `radii` of them, of length within UNIT_LENGTH of 1, and
    rounded as a dot product (DOT): with r the sum of the directions' radii,
    (1 + stretch)(√(1 − x²) r + r²/2) + stretch |x| + DOT (the module's note)."""
    r = sum(_direction_radius(radius) for radius in radii)
    sine = np.sqrt(np.maximum(1.0 - np.square(x), 0.0))
    return (1 + _STRETCH) * (sine * r + r * r / 2) + _STRETCH * np.abs(x) + DOT * (1 + _STRETCH)


# R' = 2(N'·L')N' − L' and then V'·R' in float32: the doubled dot 6u, its product with N' 2u,
# the subtraction 3u (|2(N'·L')N'| + |L'| ≤ 3), then the dot with V' (|R'| ≤ 3) 9u: 20u,
# with room for the lengths' stretch
MIRROR_ROUNDING = 24 * U


def mirror_cosine_radius(N, L, V, x, N_radius, L_radius, V_radius):
    """How far the GPU's V'·R', R' = 2(N'·L')N' − L', may lie from x = V·R of unit N, L, V.

    Moving one vector at a time from the exact to the GPU's unit direction (Dunkl–Williams
    radii r_N, r_L, r_V): x = 2(N·L)(N·V) − L·V moves, with N, by 2δ·g + 2(δ·L)(δ·V) for
    g = (N·V)L + (N·L)V, and δ·N = −‖δ‖²/2: at most 2‖g⊥‖ r_N + 4 r_N² (g⊥ the part of g
    across N, 0 where R = V); with L, by λ·(2(N'·V)N' − V), a unit vector within 4 r_N of
    the reflection of V, whose dot with L is x: at most √(1 − x²) r_L + r_L²/2 + 4 r_N r_L;
    with V, by ν·R', R' within 4 r_N + 3 r_L of R: √(1 − x²) r_V + r_V²/2 + r_V (4 r_N +
    3 r_L). All the second-order terms are within 4(r_N + r_L + r_V)². The lengths' stretch:
    x' = 2(1 + ε_N)²(1 + ε_L)(1 + ε_V) p q − (1 + ε_L)(1 + ε_V) t, within 2((1 + ℓ)⁴ − 1)
    + ((1 + ℓ)² − 1) of the unit vectors' (ℓ = UNIT_LENGTH); and the rounding."""
    rN, rL, rV = (_direction_radius(r) for r in (N_radius, L_radius, V_radius))
    p, q = _row_dot(N, L), _row_dot(N, V)
    g = q[:, None] * L + p[:, None] * V
    across = np.linalg.norm(g - _row_dot(g, N)[:, None] * N, axis=1)
    sine = np.sqrt(np.maximum(1.0 - np.square(x), 0.0))
    stretch = 2 * ((1 + UNIT_LENGTH)**4 - 1) + _STRETCH
    return (2 * across * rN + sine * (rL + rV) + 4 * (rN + rL + rV)**2 + stretch
            + MIRROR_ROUNDING)


def _row_dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def product(a, b):
    """a · b of two factors' bounds, where a zero gives 0 even if the other bound is inf.
    Assumed, as in grow: the GPU's pow of a cosine ≤ 1 is finite (llvmpipe's is at most 1),
    however loosely GLSL's error bound, which past float32's range allows inf, bounds it."""
    if np.isfinite(a).all() and np.isfinite(b).all():   # no 0 · inf: a fifth of the time
        return a * b
    with np.errstate(invalid="ignore"):
        return np.where((a == 0) | (b == 0), 0.0, a * b)


def grow(value, relative):
    """value · (1 + relative), where a zero stays zero even for an infinite relative error (a
    zero channel of k_s is 0 times a finite pow, whatever pow's error)."""
    with np.errstate(invalid="ignore"):
        return np.where(value == 0, 0.0, value * (1 + relative))


def widen(lo, hi, relative):
    """[lo, hi] widened by a relative rounding error of each end, of either sign (a bound
    below a black channel may be negative), and by a flushed denormal."""
    return lo - np.abs(lo) * relative - TINY, hi + np.abs(hi) * relative + TINY
