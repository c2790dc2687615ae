"""Tier 2 (docs/checking.md): each GLSL function of lighting.glsl against its NumPy twin.

Every formula runs on ≥ 10,000 inputs (random with a fixed seed, a grid, and values at and
next to each threshold) in the fragment and the vertex stage, on both backends, within the
bound formula_bounds.bound() derives from GLSL float32 precision. A broken copy of
lighting.glsl must fail, naming its function, and so must a copy with a guard
(docs/numerics.md) removed.

The guards' hard cases are all tested: power(0, 0) = 1 (f_angatten on the cone edge at
V_obj·V_light = cos θ_l = 0 with a_l = 0, n_s = 0), f_radatten with a0 = 0 at d = 0 (10⁶),
L = −V exactly (H = 0), zero and cancelled normals (the triangle's normal), k_t = 0 and 1
(transmit exactly I_refl resp. I_trans), refraction at normal incidence, at the critical
angle and beyond it (total internal reflection: the mirror ray, never sqrt of a negative).
Near a guard's threshold (|L + V|² = 1e-12, |n|² = 1e-6, denominator 1e-6, cos2_r = 0)
either branch is allowed within the computed value's rounding, and no further.
refraction_T is also checked against GLSL's own refract() on the same inputs, and against
closed forms (Snell's law over 20 angles, T = −V at normal incidence and for η_r = η_i),
in NumPy and on the GPU.

Inputs still left out on purpose, because GLSL does not define their result: denormal
inputs (GLSL may flush them to 0, so "one ulp below 0" is −2^-126, the smallest normal);
pow(x, y) with x < 0, or x = 0 and y < 0 (power(x, n) with n ≠ 0; no lecture formula calls
it there, since V·R, N·H > 0 and cos θ_l ≥ 0); f_radatten whose denominator or d² exceeds
2^126 (float32 overflow, outside division's 2.5-ulp rule). compare_with_twin() refuses
them, see the last tests.
"""
from __future__ import annotations

import inspect

import numpy as np
import pytest

from lighting_demo import formula_bounds
from lighting_demo.formula_bounds import HarnessMismatch, bound, compare_with_twin, refraction_parts
from lighting_demo.formula_inputs import (AXES, ETA_R, F32, at_angle, grid_of, inputs_for,
                                          rng_for, ulps_around, unit_vectors, vec)
from lighting_demo.gl.harness import with_functions
from lighting_demo.gl.programs import ShaderError, chunk
from lighting_demo.gl.prototypes import signature
from lighting_demo.oracle import terms
from lighting_demo.oracle.terms import FORMULAS

# -- every formula, both stages, both backends ---------------------------------------------

@pytest.mark.parametrize("stage", ["fragment", "vertex"])
@pytest.mark.parametrize("name", sorted(FORMULAS))
def test_each_glsl_formula_matches_its_numpy_twin(harness, name, stage):
    inputs = inputs_for(name)
    assert len(inputs[0]) >= 10_000
    worst = harness.check(name, inputs, FORMULAS[name], stage)
    assert 0.0 <= worst <= 1.0


def test_the_glsl_and_numpy_twins_take_the_same_arguments():
    for name, twin in FORMULAS.items():
        assert [p for _, p in signature(name).params] == list(inspect.signature(twin).parameters)


def test_the_bounds_know_the_guards_thresholds():
    # formula_bounds.bound() reasons about lighting.glsl's literals and terms.py's float64
    # constants
    source = chunk("lighting.glsl")
    for guard, literal, constant in (("max(a.x + a.y * d + a.z * d * d, 1e-6)", 1e-6, "RADATTEN_FLOOR"),
                                     ("s2 > 1e-12 ?", 1e-12, "HALFWAY_FLOOR"),
                                     ("n2 >= 1e-6 ?", 1e-6, "NORMAL_FLOOR")):
        assert source.count(guard) == 1, f"lighting.glsl no longer holds the guard {guard!r}, " \
            "whose threshold formula_bounds.bound() reasons about"
        assert getattr(formula_bounds, constant) == getattr(terms, constant) == literal
    # refraction_T's guard compares with 0.0, exact in float32: no literal error
    assert source.count("cos2_r >= 0.0 ?") == 1, "lighting.glsl no longer holds refraction_T's " \
        "guard 'cos2_r >= 0.0 ?', whose branches formula_bounds.bound() reasons about"


# -- the harness can fail ------------------------------------------------------------------

MUTATIONS = [   # a deliberately wrong copy of lighting.glsl: (function, text, replaced by)
    ("reflection_R", "2.0 * dot(N, L) * N - L", "dot(N, L) * N - L"),
    ("specular_phong", "power(VoR, ns)", "power(VoR, ns + 1.0)"),
    ("f_radatten", " + a.z * d * d", ""),
    ("transmit", "(1.0 - kt) * I_refl + kt * I_trans", "kt * I_refl + (1.0 - kt) * I_trans"),
    ("refraction_T", "- ratio * V", "- V"),
]
# the guards removed; each must be caught on its own hard case: (function, text, replaced by,
# the hard case's rows, GPU vs NumPy there). Observed on llvmpipe (docs/design.md): pow(0, 0)
# is 0, normalize(vec3(0)) NaN, 1/0 inf.
GUARDS = [
    ("power", "n == 0.0 ? 1.0 : pow(min(x, 1.0), n)", "pow(min(x, 1.0), n)",
     lambda x, n: (x == 0) & (n == 0), "GPU 0 vs NumPy 1"),
    ("power", "pow(min(x, 1.0), n)", "pow(x, n)",
     lambda x, n: (x > 1) & (n >= 1e9), "GPU inf vs NumPy 1"),
    ("halfway_H", "s2 > 1e-12 ? s * inversesqrt(s2) : vec3(0.0)", "normalize(s)",
     lambda L, V: (L == -V).all(axis=-1), "GPU (nan, nan, nan) vs NumPy (0, 0, 0)"),
    ("unit_normal", "n2 > 0.0 ? n * inversesqrt(n2) : vec3(0.0)", "normalize(n)",
     lambda n: (n == 0).all(axis=-1), "GPU (nan, nan, nan) vs NumPy (0, 0, 0)"),
    ("shading_normal", "n2 >= 1e-6 ? n * inversesqrt(n2) : geometric", "normalize(n)",
     lambda n, geometric: (n == 0).all(axis=-1), "GPU (nan, nan, nan) vs NumPy ("),
    ("f_radatten", "max(a.x + a.y * d + a.z * d * d, 1e-6)", "(a.x + a.y * d + a.z * d * d)",
     lambda d, a: a[:, 0] + a[:, 1] * d + a[:, 2] * d * d == 0, "GPU inf vs NumPy 1000000"),
    # total internal reflection, out of the rounding band: sqrt of a negative cos2_r is NaN
    ("refraction_T", "cos2_r >= 0.0 ? (ratio * cos_i - sqrt(cos2_r)) * N - ratio * V : 2.0 * cos_i * N - V",
     "(ratio * cos_i - sqrt(cos2_r)) * N - ratio * V",
     lambda *x: _refraction_branch(*x) == "reflected", "GPU (nan, nan, nan) vs NumPy ("),
]


def _refraction_branch(N, V, eta_i, eta_r):
    """Per row, the branch of refraction_T both sides must take ("refracted", "reflected"),
    or "either" inside cos2_r's rounding band."""
    p = refraction_parts(*[np.asarray(x, F32).astype(np.float64) for x in (N, V, eta_i, eta_r)])
    return np.where(p["cos2_r"] > p["margin"], "refracted",
                    np.where(-p["cos2_r"] > p["margin"], "reflected", "either"))


def _mutated(old, new):
    source = chunk("lighting.glsl")
    assert source.count(old) == 1, (
        f"this test breaks lighting.glsl on purpose, replacing {old!r}, which is no longer "
        "there once: the file was changed (whether it is right, the test of that function says)")
    return source.replace(old, new)


# one id per guard: power has two (0⁰, and a cosine past 1)
GUARD_IDS = ["power-0^0", "power-past-1", "halfway_H", "unit_normal", "shading_normal",
             "f_radatten-floor", "refraction_T-TIR"]
assert len(GUARD_IDS) == len(GUARDS) and all(i.startswith(g[0]) for i, g in zip(GUARD_IDS, GUARDS))


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
@pytest.mark.parametrize("name, old, new", MUTATIONS + [g[:3] for g in GUARDS],
                         ids=[m[0] for m in MUTATIONS] + [f"{i}-guard" for i in GUARD_IDS])
def test_a_wrong_formula_fails_and_names_its_function(harness, name, old, new, stage):
    with pytest.raises(HarnessMismatch, match=rf"^{name} \({stage} stage\): .* worst at input"):
        harness.check(name, inputs_for(name), FORMULAS[name], stage, source=_mutated(old, new))


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
@pytest.mark.parametrize("name, old, new, hard_case, shown", GUARDS, ids=GUARD_IDS)
def test_removing_a_guard_fails_on_every_input_of_its_hard_case(harness, name, old, new,
                                                                hard_case, shown, stage):
    inputs = inputs_for(name)
    rows = hard_case(*inputs)
    assert rows.sum() >= 5
    inputs = [x[rows] for x in inputs]
    k = signature(name).components
    assert harness.check(name, inputs, FORMULAS[name], stage) <= 1.0   # with the guard
    with pytest.raises(HarnessMismatch) as failure:
        harness.check(name, inputs, FORMULAS[name], stage, source=_mutated(old, new))
    message = str(failure.value)
    assert message.startswith(f"{name} ({stage} stage): {rows.sum() * k} of {rows.sum() * k} outputs")
    assert shown in message


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
@pytest.mark.parametrize("new", ["return ka * * Ia;", "return ka * Ib;"])
def test_a_broken_copy_that_does_not_compile_names_lighting_glsl_and_its_line(harness, new,
                                                                              stage):
    """A syntax error and an undeclared name (one Mesa gives source number 0 whatever the
    #line said): each names the copy's own line, as a render's program does."""
    source = chunk("lighting.glsl")
    line = source[:source.index("return ka * Ia;")].count("\n") + 1
    with pytest.raises(ShaderError, match=rf"ambient \({stage} stage\)[\s\S]*\nlighting\.glsl:{line}\("):
        harness.run("ambient", [np.zeros((1, 3)), np.zeros((1, 3))], stage,
                    source=source.replace("return ka * Ia;", new))


@pytest.mark.parametrize("stage, line", [("fragment", 6), ("vertex", 5)])
def test_an_error_in_the_wrapper_names_the_harness_not_lighting_glsl(harness, stage, line):
    """A copy whose macro breaks the wrapper's call: an error inside an expression, which
    Mesa gives source number 0 whatever the #line said; the line alone names the wrapper."""
    source = chunk("lighting.glsl") + "\n#define ambient(ka, Ia) ka.x\n"
    with pytest.raises(ShaderError) as failure:
        harness.run("ambient", [np.zeros((1, 3)), np.zeros((1, 3))], stage, source=source)
    assert f"\nharness:{line}(" in str(failure.value) and "lighting.glsl:" not in str(failure.value)


def test_points_land_one_per_pixel_across_rows(harness):
    # N not a multiple of the width: the last row is partly empty; alpha checks every pixel
    n = 3 * harness.width + 7
    d = np.arange(n, dtype=F32)
    a = np.broadcast_to(F32([0.25, 0.5, 1.0]), (n, 3))
    # a probe of the layout's own, not a formula: a wrong formula fails its own test, not this
    probe = "vec3 layout_probe(float i, vec3 a) { return vec3(i) + a; }"
    out = harness.run("layout_probe", [d, a], source=with_functions(probe))
    assert np.array_equal(out, d[:, None] + a)   # exact in float32: integers below 2²⁴ plus quarters


def test_compare_reports_the_worst_input_gpu_numpy_and_bound():
    with pytest.raises(HarnessMismatch) as failure:
        compare_with_twin("diffuse", [np.ones((2, 3)), np.ones((2, 3)), np.full(2, 0.5)],
                          np.full((2, 3), 0.5001), np.full((2, 3), 0.5))
    message = str(failure.value)
    assert message.startswith("diffuse: 6 of 6 outputs outside the float32 bound")
    assert "NoL=0.5" in message and "GPU (0.5001" in message and "NumPy (0.5, 0.5, 0.5)" in message
    assert "> bound 5.96e-08" in message   # 2 roundings of 0.5: 2 · 2^-24 · 0.5
    # either side may be the wrong one: the student is told where each lives
    assert "shaders/lighting.glsl's diffuse or its twin in lighting_demo/oracle/terms.py" in message


def test_compare_refuses_inputs_whose_glsl_result_is_undefined():
    with pytest.raises(ValueError, match="pow"):   # inside a cone wider than 90°, a_l ≠ 0
        compare_with_twin("f_angatten", [F32([-0.5]), F32([-1.0]), F32([2.0])], F32([0.25]), [0.0])
    with pytest.raises(ValueError, match="pow"):
        compare_with_twin("power", [np.zeros(1), F32([-1.0])], F32([np.inf]), [np.inf])
    with pytest.raises(ValueError, match="2\\^126"):
        compare_with_twin("f_radatten", [F32([1e20]), F32([[1.0, 0.0, 1.0]])], np.zeros(1), [1e-40])
    with pytest.raises(ValueError, match="eta_r outside"):   # 1 / 0: no 2.5-ulp rule
        compare_with_twin("refraction_T",
                          [F32([[0, 0, 1]]), F32([[0, 0, 1]]), F32([1.0]), F32([0.0])],
                          np.zeros((1, 3)), np.zeros((1, 3)))
    with pytest.raises(ValueError, match="denormal"):
        compare_with_twin("diffuse", [np.ones((1, 3)), np.ones((1, 3)), np.array([1e-40], F32)],
                          np.zeros((1, 3)), np.full((1, 3), 1e-40))


def test_the_guards_hard_cases_are_compared_not_refused():
    # defined since the guards: 0^0 = 1 (also for the cone edge at 90° with a_l = 0), x^0 = 1
    # for x < 0 (pow is not called), 1 / max(0, 1e-6) = 10⁶, L = −V → 0, n = 0 → geometric
    assert compare_with_twin("power", [F32([0.0, -0.0, -1.0]), np.zeros(3)], np.ones(3),
                             np.ones(3)) == 0
    assert compare_with_twin("f_angatten", [np.zeros(1), np.zeros(1), np.zeros(1)], F32([1]),
                             [1.0]) == 0
    assert compare_with_twin("f_radatten", [np.zeros(1), np.zeros((1, 3))], F32([1e6]), [1e6]) == 0
    L = F32([[0.6, 0.8, 0.0]])
    assert compare_with_twin("halfway_H", [L, -L], np.zeros((1, 3)), np.zeros((1, 3))) == 0
    g = F32([[0.0, 0.0, 1.0]])
    assert compare_with_twin("shading_normal", [np.zeros((1, 3)), g], g, g) == 0
    # the bound is exactly 0 where the guard's value is exact
    assert bound("power", [0.0, 0.0], 1.0) == 0 and bound("power", [0.5, 0.0], 1.0) == 0
    assert bound("halfway_H", [L, -L], np.zeros((1, 3))).max() == 0


def _accepts(name, inputs, gpu) -> bool:
    inputs = [np.asarray(x, F32) for x in inputs]
    expected = FORMULAS[name](*[x.astype(np.float64) for x in inputs])
    try:
        compare_with_twin(name, inputs, np.asarray(gpu, F32), expected)
    except HarnessMismatch:
        return False
    return True


def test_near_a_guard_either_branch_is_allowed_only_within_rounding():
    # shading_normal at |n| = F32(10⁻³) ± k ulps along x: |n|² = t² is 1e-6 (1 + 9.5e-8) at
    # k = 0, and moves by 2.3e-7 per ulp; dot's rounding (γ(3) ≈ 1.8e-7) decides the band
    t = ulps_around(1e-3, 3)
    geometric, unit = [[0.0, 1.0, 0.0]], [[1.0, 0.0, 0.0]]
    accepts = {(k, branch): _accepts("shading_normal", [[[t[k + 3], 0, 0]], geometric], gpu)
               for k in range(-3, 4) for branch, gpu in (("unit", unit), ("geometric", geometric))}
    assert [k for k in range(-3, 4) if accepts[k, "unit"] and accepts[k, "geometric"]] == [-1, 0]
    assert all(accepts[k, "unit"] and not accepts[k, "geometric"] for k in (1, 2, 3))
    assert all(accepts[k, "geometric"] and not accepts[k, "unit"] for k in (-3, -2))
    # halfway_H with L + V = (0, s, 0): |L + V|² = 1e-12 (1 − 5e-9) at s = F32(10⁻⁶), in the band
    # (γ(7) ≈ 4.2e-7); at s (1 ± 10⁻⁵) the branch is determined
    for s, allowed in ((1e-6, {"H", "0"}), (1e-6 * (1 + 1e-5), {"H"}), (1e-6 * (1 - 1e-5), {"0"})):
        L, V = [[1.0, F32(s), 0.0]], [[-1.0, 0.0, 0.0]]
        got = {branch for branch, gpu in (("H", [[0, 1, 0]]), ("0", [[0, 0, 0]]))
               if _accepts("halfway_H", [L, V], gpu)}
        assert got == allowed, s
    # f_radatten: a0 within ulps of the floor at d = 0 both give 10⁶ up to rounding; 1/a0 from
    # a0 = 2e-6 on must not be confused with 10⁶
    assert _accepts("f_radatten", [[0.0], [[F32(1e-6), 0, 0]]], [1e6])
    assert not _accepts("f_radatten", [[0.0], [[2e-6, 0, 0]]], [1e6])


def test_the_pow_bound_grows_with_the_exponent():
    # GLSL's pow is exp2(y · log2 x): log2's 2^-21 absolute error is multiplied by y (a_l, n_s)
    def relative(y):
        exact = 0.9999 ** y   # ≈ 0.37 at y = 10^4
        return bound("f_angatten", [0.9999, 0.0, y], exact) / exact
    assert relative(1.0) < 1e-5 and relative(1e4) > 1e-3


# -- transparency and refraction -----------------------------------------------------------

@pytest.mark.parametrize("stage", ["fragment", "vertex"])
def test_transmit_is_exact_at_kt_0_and_1(harness, stage):
    # k_t = 0: the surface is opaque, I = I_refl; k_t = 1: fully transparent, I = I_trans; no
    # rounding at all (1 − k_t is 1 or 0, and 1·x, 0·x, x + 0 are exact), channel by channel
    kt, I_refl, I_trans = inputs_for("transmit")
    out = harness.run("transmit", [kt, I_refl, I_trans], stage)
    opaque, clear = kt == 0, kt == 1
    assert opaque.sum() >= 1000 and clear.sum() >= 1000
    assert (opaque.any(axis=-1) & ~opaque.all(axis=-1)).sum() >= 500   # mixed channels
    assert np.array_equal(out[opaque], I_refl[opaque])
    assert np.array_equal(out[clear], I_trans[clear])
    assert bound("transmit", [kt, I_refl, I_trans], out)[opaque | clear].max() == 0


GLSL_REFRACT = """vec3 glsl_refract(vec3 N, vec3 V, float eta_i, float eta_r) {
    return refract(-V, N, eta_i / eta_r);   // the built-in takes the incident ray I = -V
}
"""


def _within(a, b, tolerance):
    return (np.abs(np.asarray(a, np.float64) - b) <= tolerance).all(axis=-1)


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
def test_refraction_T_is_tested_against_glsl_refract(harness, stage):
    # GLSL's refract(I, N, η) is defined as k = 1 − η²(1 − (N·I)²); k < 0 ? 0 :
    # η I − (η N·I + √k) N: with I = −V the same operations as refraction_T (N·I = −cos_i
    # exactly, k = cos2_r), so refraction_parts' bounds hold for it too
    inputs = inputs_for("refraction_T")
    ours = harness.run("refraction_T", inputs, stage)
    theirs = harness.run("glsl_refract", inputs, stage, source=with_functions(GLSL_REFRACT))
    p = refraction_parts(*[x.astype(np.float64) for x in inputs])
    branch = _refraction_branch(*inputs)
    tir = (theirs == 0).all(axis=-1)
    assert (branch == "reflected").sum() >= 1000 and (branch == "refracted").sum() >= 10_000
    # refract returns vec3(0) exactly where the light is totally reflected (out of the band)
    decided = branch != "either"
    assert np.array_equal(tir[decided], branch[decided] == "reflected")
    # where it refracts, refract's ray is NumPy's refracted ray within the bound, and so is ours:
    # the two lie within twice the bound of each other
    assert _within(theirs[~tir], p["refracted"][~tir], p["refracted_bound"][~tir]).all()
    ours_refracts = _within(ours, p["refracted"], p["refracted_bound"])
    ours_reflects = _within(ours, p["reflected"], p["reflected_bound"])
    same = _within(ours, theirs, 2 * p["refracted_bound"])
    assert (same | (branch == "either") & ours_reflects)[~tir].all()
    # where refract gives 0, refraction_T gives the reflected ray 2 (N·V) N − V instead
    assert (ours_reflects | (branch == "either") & ours_refracts)[tir].all()
    assert np.isfinite(ours).all()


def test_refraction_T_closed_forms_in_numpy():
    # float64, exactly unit inputs: each result meets ≤ 20 roundings of 2^-53, amplified by
    # ρ² ≤ 4 and through the sqrt by 1/(2 cos θ_r) ≤ 3 (cos θ_r ≥ 1/6 on these angles)
    tolerance = 20 * 4 * 3 * 2.0**-53
    rng = rng_for("refraction_T closed forms")
    N = unit_vectors(rng, 400)
    for eta_r in ETA_R:
        # normal incidence bends nothing, for any η; nor does η_r = η_i, at any angle (up to
        # cos θ_r = cos θ_i = 1/6 here; the GPU test goes to 89.9°)
        assert np.abs(terms.refraction_T(N, N, 1.0, eta_r) + N).max() <= tolerance
        V = at_angle(rng, N, rng.uniform(0, np.arccos(1 / 6), len(N)))
        assert np.abs(terms.refraction_T(N, V, eta_r, eta_r) + V).max() <= tolerance
    # Snell's law over 20 angles below the critical one, for each η: sin θ_r = (η_i/η_r) sin θ_i,
    # θ_r the angle between T and −N; T unit, coplanar with N and V, into the surface
    critical = np.arcsin(np.minimum(ETA_R, 1.0))
    e, j = grid_of(np.arange(len(ETA_R)), np.arange(20))
    e = e.astype(int)
    theta_i = np.minimum(np.radians(80), 0.98 * critical[e]) * j / 19
    N, rho = unit_vectors(rng, len(e)), 1 / ETA_R[e]
    V = at_angle(rng, N, theta_i)
    T = terms.refraction_T(N, V, 1.0, ETA_R[e])
    theta_r = np.arctan2(np.linalg.norm(np.cross(N, T), axis=-1), -np.sum(N * T, axis=-1))
    assert np.cos(theta_r).min() >= 1 / 6
    assert np.abs(np.sin(theta_r) - rho * np.sin(theta_i)).max() <= tolerance
    assert np.abs(np.linalg.norm(T, axis=-1) - 1).max() <= tolerance
    assert np.abs(np.sum(T * np.cross(N, V), axis=-1)).max() <= tolerance
    # beyond the critical angle (η_r < η_i): the mirror direction, N·T = N·V, finite
    inside = ETA_R < 1
    e, j = grid_of(np.flatnonzero(inside), np.arange(20))
    e = e.astype(int)
    theta_i = critical[e] * 1.02 + (np.radians(89) - critical[e] * 1.02) * j / 19
    N = unit_vectors(rng, len(e))
    V = at_angle(rng, N, theta_i)
    T = terms.refraction_T(N, V, 1.0, ETA_R[e])
    cos_i = np.sum(N * V, axis=-1)
    assert np.isfinite(T).all()
    assert np.abs(T - (2 * cos_i[:, None] * N - V)).max() <= tolerance
    assert np.abs(np.sum(N * T, axis=-1) - cos_i).max() <= tolerance
    # at the critical angle itself: finite, the grazing refracted ray (⊥ N) or the mirror one
    V = at_angle(rng, N[:4], critical[inside])
    T = terms.refraction_T(N[:4], V, 1.0, ETA_R[inside])
    cos_i = np.sum(N[:4] * V, axis=-1)
    grazing = np.abs(np.sum(N[:4] * T, axis=-1)) <= 1e-7   # √(float64 rounding of cos2_r)
    mirror = np.abs(T - (2 * cos_i[:, None] * N[:4] - V)).max(axis=-1) <= tolerance
    assert np.isfinite(T).all() and (grazing | mirror).all()


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
def test_refraction_T_closed_forms_on_the_gpu(harness, stage):
    rng = rng_for("refraction_T closed forms on the GPU")
    run = lambda *x: harness.run("refraction_T", list(x), stage).astype(np.float64)
    # normal incidence on exactly unit N = V = ±axis: T = −V exactly, for every η (eta_i 1, 1.5)
    a, e, i = (g.astype(int) for g in grid_of(np.arange(6), np.arange(len(ETA_R)), np.arange(2)))
    N, eta_i, eta_r = AXES[a], F32([1.0, 1.5])[i], ETA_R[e].astype(F32)
    assert compare_with_twin("refraction_T", [N, N, eta_i, eta_r], run(N, N, eta_i, eta_r), -N) <= 1
    # η_r = η_i bends nothing: (ĉ − √(ĉ²)) N − V = −V for any N·V ≥ 0, unit or not
    N = unit_vectors(rng, 500).astype(F32)
    V = at_angle(rng, N.astype(np.float64), rng.uniform(0, np.radians(89.9), 500)).astype(F32)
    eta = F32(rng.choice([0.5, 1.0, 1.33, 1.5, 2.5], 500))
    assert (np.sum(N.astype(np.float64) * V, axis=-1) > 0).all()
    assert compare_with_twin("refraction_T", [N, V, eta, eta], run(N, V, eta, eta),
                             -V.astype(np.float64)) <= 1
    # Snell's law over 20 angles below the critical one, for each η, N = ±axis (|N| = 1
    # exactly). For the exact T of the float32 inputs, N × T = −ρ N × V (exactly: T = kN − ρV)
    # and |T|² = 1 + ρ²(|V|² − 1); the GPU's T̂ is within b (bound, per component) of it, so
    # |N × T̂| and |T̂| are within β = ‖b‖ of ρ |N × V| and |T|, and T̂·(N × V) within Σ b |N × V|
    critical = np.arcsin(np.minimum(ETA_R, 1.0))
    e, j, a = (g.astype(int) for g in grid_of(np.arange(len(ETA_R)), np.arange(20), np.arange(6)))
    theta_i = np.minimum(np.radians(89), 0.98 * critical[e]) * j / 19
    N = AXES[a].astype(F32)
    V = at_angle(rng, N.astype(np.float64), theta_i).astype(F32)
    eta_r = ETA_R[e].astype(F32)
    x = [N.astype(np.float64), V.astype(np.float64), np.ones(len(e)), eta_r.astype(np.float64)]
    T = run(N, V, np.ones(len(e), F32), eta_r)
    assert (_refraction_branch(N, V, np.ones(len(e)), eta_r) == "refracted").all()
    b = bound("refraction_T", x, T)
    beta, slack = np.linalg.norm(b, axis=-1), 1e-14   # slack: this check's own float64 rounding
    rho = 1 / x[3]
    NxV = np.cross(x[0], x[1])
    length_V = np.linalg.norm(x[1], axis=-1)
    A0, B0 = rho * np.linalg.norm(NxV, axis=-1), np.sqrt(1 + rho**2 * (length_V**2 - 1))
    sin_r, length_T = np.linalg.norm(np.cross(x[0], T), axis=-1), np.linalg.norm(T, axis=-1)
    assert (np.abs(np.sum(T * NxV, axis=-1)) <= np.sum(b * np.abs(NxV), axis=-1) + slack).all()
    assert (np.sum(x[0] * T, axis=-1) < 0).all()                       # into the surface
    assert (np.abs(length_T - B0) <= beta + slack).all() and np.abs(B0 - 1).max() < 1e-6
    assert (np.abs(sin_r - A0) <= beta + slack).all()
    # sin θ_r = |N × T̂| / |T̂| against (η_i/η_r) sin θ_i = ρ |N × V| / |V|
    target = A0 / length_V
    tolerance = np.maximum(np.abs((A0 + beta) / (B0 - beta) - target),
                           np.abs((A0 - beta) / (B0 + beta) - target)) + slack
    assert (np.abs(sin_r / length_T - target) <= tolerance).all()
    assert tolerance.max() < 1e-4   # not vacuous: largest at 0.98 θ_c (cos θ_r ≈ 0.2, ρ = 2)
    # beyond the critical angle: the mirror direction 2 (N·V) N − V, finite
    inside = np.flatnonzero(ETA_R < 1)
    e, j = (g.astype(int) for g in grid_of(inside, np.arange(20)))
    theta_i = critical[e] * 1.02 + (np.radians(89) - critical[e] * 1.02) * j / 19
    N = unit_vectors(rng, len(e)).astype(F32)
    V = at_angle(rng, N.astype(np.float64), theta_i).astype(F32)
    eta_r = ETA_R[e].astype(F32)
    assert (_refraction_branch(N, V, np.ones(len(e)), eta_r) == "reflected").all()
    T = run(N, V, np.ones(len(e), F32), eta_r)
    n64, v64 = N.astype(np.float64), V.astype(np.float64)
    mirror = 2 * np.sum(n64 * v64, axis=-1)[:, None] * n64 - v64
    assert np.isfinite(T).all()
    assert compare_with_twin("refraction_T", [N, V, np.ones(len(e)), eta_r], T, mirror) <= 1
    # at, and ±1 ulp around, the critical angle (inputs_for's last rows): finite, no NaN
    assert np.isfinite(run(*inputs_for("refraction_T"))).all()


def test_at_the_critical_angle_either_branch_is_allowed_only_within_rounding():
    # N = z, η_r = 1/2 (ρ = 2, θ_c = 30°), cos_i = F32(cos 30°) + k ulps: cos2_r moves by
    # 2ρ² cos_i · ulp ≈ 4.1e-7 per ulp, against a rounding band (margin) of 2.9e-6
    cos_i = ulps_around(np.sqrt(0.75), 12).astype(np.float64)
    V = vec(np.sqrt(1 - cos_i**2), 0.0, cos_i).astype(F32)
    N, eta_i, eta_r = np.broadcast_to(F32([0, 0, 1]), V.shape), np.ones(len(V)), np.full(len(V), 0.5)
    p = refraction_parts(N.astype(np.float64), V.astype(np.float64), eta_i, eta_r)
    allowed = {k: {branch for branch in ("refracted", "reflected")
                   if _accepts("refraction_T", [N[k + 12:k + 13], V[k + 12:k + 13], [1.0], [0.5]],
                               p[branch][k + 12:k + 13])}
               for k in range(-12, 13)}
    # F32(cos 30°) is 0.26 ulp below cos 30° (cos2_r = −1.1e-7 there): the band is off-centre
    assert [k for k in allowed if allowed[k] == {"refracted", "reflected"}] == list(range(-6, 8))
    assert all(allowed[k] == {"reflected"} for k in range(-12, -6))
    assert all(allowed[k] == {"refracted"} for k in range(8, 13))
    # just outside the band the refracted ray's bound is √-limited, not infinite: cos θ_r ≈
    # √(8 · 4.1e-7) ≈ 1.8e-3 there, and its error ≤ √margin ≈ 1.7e-3 (plus the rest)
    assert p["refracted_bound"][12 + 8].max() < 5e-3 and np.isfinite(p["refracted_bound"]).all()
