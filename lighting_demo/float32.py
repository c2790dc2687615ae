"""The float32 error model: what GLSL lets a GPU's float32 arithmetic get wrong, and by how much.

GLSL 4.60 §4.7.1, float32 ("highp"): + − × correctly rounded (≤ u relative each, u = 2⁻²⁴
float32's unit roundoff; one ulp is at most 2u relative); a / b 2.5 ulp (for |b| in
[2⁻¹²⁶, 2¹²⁶]); inversesqrt 2 ulp; sqrt inherited from 1 / inversesqrt; exp2(x) (3 + 2|x|)
ulp; log2(x) 3 ulp outside [0.5, 2] and absolute error < 2⁻²¹ inside; pow(x, y) inherited
from exp2(y·log2 x); length and normalize inherited from their definitions, sqrt(dot(x, x))
and x / length(x); max and comparisons exact. Denormals (below 2⁻¹²⁶), as inputs or
results, may be flushed to 0.

Two bounds are built on these rules: the oracle's interval around every pixel
(oracle/error.py) and each GLSL formula's bound against its NumPy twin (formula_bounds.py).
The rules are GLSL's, neither the oracle's nor the GPU path's, so they live here, in a module
that imports only NumPy: the oracle reads them without importing anything from
lighting_demo.gl, and the formula bounds, which need the GL side's prototypes, read the same
rules without reaching into the oracle's interval arithmetic.
"""
from __future__ import annotations

import numpy as np

U = 2.0**-24            # float32 unit roundoff
ULP = 2.0 * U           # one ulp, relative, at most
DIVIDE = 2.5 * ULP      # a / b: relative
INVERSESQRT = 2 * ULP   # inversesqrt(x): relative
LOG2_NEAR_1 = 2.0**-21  # log2(x) for x in [0.5, 2]: absolute
TINY = 2.0**-126        # the smallest normal float32: anything below may be flushed to zero
BIG = 2.0**126          # the largest divisor the 2.5-ulp rule for a / b covers


def pow_relative_error(x, y, reference: float = 0.0, unbounded_past_range: bool = True):
    """GLSL pow(x, y) = exp2(y·log2 x): its relative error at x > 0 (0 where x ≤ 0: pow → 0).

    log2's error e (2⁻²¹ absolute in [0.5, 2], else 3 ulp) moves the exponent z = y·log2 x
    by z_error = |y|·e·(1 + u) + u|z| (the product's rounding), which scales the result by
    up to 2^z_error, and exp2 adds (3 + 2(|z| + z_error)) ulp. Exact, not to first order
    (which falls short near x = 1 from y ≈ 2000 on). So the error grows with |y| (n_s, a_l):
    at x ≈ 1 and y = 10⁴ it is 2^(10⁴·2⁻²¹) − 1.

    `reference`: the unit roundoff of a float64 twin the GPU's result is compared with
    (2⁻⁵³), whose own rounding the bound then covers too (each operation's u becomes
    u + reference, and its pow adds 2 reference); 0 against an exact value.
    Where 2^z_error passes float32's range (z_error ≥ 128) the rules let pow give anything:
    inf there, unless `unbounded_past_range` is False, which keeps the formula's float64
    value (finite to z_error ≈ 1024): a bound that an inf still exceeds, as from a pow of a
    cosine rounded past 1 at y = 10⁹."""
    x, y = np.asarray(x, dtype=np.float64), np.asarray(y, dtype=np.float64)
    u = U + reference
    positive = x > 0
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        log2x = np.log2(np.where(positive, x, 1.0))
        log_error = np.where((x >= 0.5) & (x <= 2.0), LOG2_NEAR_1, 3 * ULP * np.abs(log2x))
        z = np.abs(y * log2x)
        z_error = np.abs(y) * log_error * (1 + u) + u * z
        relative = 2.0**z_error * (1 + (3 + 2 * (z + z_error)) * ULP) * (1 + 2 * reference) - 1
    if unbounded_past_range:
        relative = np.where(z_error < 128.0, relative, np.inf)
    return np.where(positive, relative, 0.0)
