"""Tier 2 (DESIGN.md §3): each GLSL function of lighting.glsl against its NumPy twin.

Every formula runs on ≥ 10,000 inputs (random with a fixed seed, a grid, and values at and
next to each threshold) in the fragment and the vertex stage, on both backends, within the
bound harness.bound() derives from GLSL float32 precision. A broken copy of lighting.glsl
must fail, naming its function.

Inputs left out on purpose: pow(0, 0) (f_angatten with V_obj·V_light = cos θ_l = 0 and
a_l = 0; GLSL leaves it undefined, llvmpipe gives 0 and NumPy 1: DESIGN.md §4) and denormal
inputs (GLSL may flush them to 0, so "one ulp below 0" is −2^-126, the smallest normal).
compare() refuses both, see the last tests.
"""
from __future__ import annotations

import inspect
import zlib
from functools import lru_cache

import numpy as np
import pytest

from lighting_demo.gl.harness import Harness, HarnessMismatch, bound, compare, signature
from lighting_demo.gl.programs import ShaderError, chunk
from lighting_demo.oracle.terms import FORMULAS

SEED = 20240613
RANDOM = 10_000                       # random rows per formula; grid and thresholds come on top
TINY = np.float32(2.0**-126)          # the smallest normal float32
F32 = np.float32

_harnesses: dict[str, Harness] = {}


@pytest.fixture
def harness(renderer_of, backend) -> Harness:
    """One Harness per backend on the shared 32×32 renderer's context, kept for the module."""
    ctx = renderer_of(32, 32).ctx
    if backend not in _harnesses or _harnesses[backend].ctx is not ctx:
        _harnesses[backend] = Harness(ctx)
    return _harnesses[backend]


@pytest.fixture(scope="module", autouse=True)
def _release_harnesses():
    yield
    for harness in _harnesses.values():
        harness.release()
    _harnesses.clear()


# -- inputs --------------------------------------------------------------------------------

def _rng(name: str) -> np.random.Generator:
    return np.random.default_rng([SEED, zlib.crc32(name.encode())])


def _unit(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _around(values):
    """Each value and its float32 neighbours; ±2^-126 stand in for the denormals around 0."""
    out = []
    for v in np.asarray(values, F32):
        below, above = np.nextafter(v, F32(-np.inf)), np.nextafter(v, F32(np.inf))
        out += [v, below if v != 0 else -TINY, above if v != 0 else TINY]
    return np.array(out, F32)


# scalar dot products at and next to 0, the threshold of every `> 0.0` test
NEAR_ZERO = np.array([0.0, -0.0, TINY, -TINY, 1e-30, -1e-30, 1e-7, -1e-7], F32)


def _rows(*pieces):
    """Concatenate pieces (tuples of per-argument arrays) into one float32 array per argument."""
    return [np.concatenate([np.asarray(p[i], F32) for p in pieces]) for i in range(len(pieces[0]))]


def _grid(*axes):
    """Every combination of the axes' values, one flat array per axis."""
    return [a.ravel() for a in np.meshgrid(*axes, indexing="ij")]


def _vec(*components):
    return np.stack(np.broadcast_arrays(*components), axis=-1)


def _specular_inputs(rng):
    n = RANDOM
    ks, Il = rng.random((n, 3)), rng.random((n, 3))
    NoL = rng.uniform(-1, 1, n)
    cosine = rng.uniform(-1, 1, n)
    cosine[: n // 4] = 1 - 10 ** rng.uniform(-7, -1, n // 4)   # near the peak: large n_s stays > 0
    ns = rng.uniform(0, 200, n)
    ns[::10] = 10 ** rng.uniform(np.log10(200), 4, len(ns[::10]))  # some up to 10^4
    cos_g, ns_g, nol_g = _grid(np.linspace(-1, 1, 81), np.array([0, 0.5, 1, 2, 10, 50, 200, 1e3, 1e4]),
                               np.array([-0.5, 0.0, 0.5]))
    grid = (np.full((len(cos_g), 3), 0.8), np.full((len(cos_g), 3), 0.9), nol_g, cos_g, ns_g)
    # N·L and V·R (N·H) at and beside 0, the peak 1 and one ulp below, n_s from 0 to 10^4
    cosines = np.concatenate([NEAR_ZERO, _around([1.0])])
    cos_t, nol_t, ns_t = _grid(cosines, np.concatenate([NEAR_ZERO, [0.5, 1.0]]),
                               np.array([0, 1, 7.5, 200, 1e4]))
    m = len(cos_t)
    thresholds = (rng.random((m, 3)), rng.random((m, 3)), nol_t, cos_t, ns_t)
    return _rows((ks, Il, NoL, cosine, ns), grid, thresholds)


@lru_cache(maxsize=None)
def inputs_for(name: str) -> tuple[np.ndarray, ...]:
    rng, n = _rng(name), RANDOM
    if name == "ambient":
        g = np.linspace(0, 1, 17)
        a, b = _grid(g, g)
        return tuple(_rows((rng.random((n, 3)), rng.random((n, 3))),
                           (_vec(a, b, 0.5), _vec(b, a, 1.0)),
                           (_vec(*_grid([0, 1], [0, 1], [0, 1])), np.ones((8, 3)))))
    if name == "f_radatten":
        d = 10 ** rng.uniform(-4, 6, n)   # a wide range of distances
        d[::50] = 0.0
        a = _vec(10 ** rng.uniform(-3, 0.3, n), rng.random(n), rng.random(n))  # a0 > 0
        a[::5, 1] = 0.0
        a[::7, 2] = 0.0
        gd, a0, a1, a2 = _grid(np.r_[0.0, np.geomspace(1e-3, 1e4, 36)], np.array([1e-3, 0.5, 1.0]),
                               np.array([0.0, 0.1, 1.0]), np.array([0.0, 0.01, 1.0]))
        return tuple(_rows((d, a), (gd, _vec(a0, a1, a2))))
    if name == "f_angatten":
        cos_cutoff = rng.random(n)
        x = rng.uniform(-1, 1, n)
        x[::2] = rng.uniform(cos_cutoff[::2], 1)   # half of them inside the cone
        a_l = rng.uniform(0, 64, n)
        gx, gc, ga = _grid(np.linspace(-1, 1, 41), np.linspace(0, 1, 11),
                           np.array([0, 0.5, 1, 2, 8, 64]))
        keep = ~((gx == 0) & (gc == 0) & (ga == 0))   # pow(0, 0): see the module docstring
        # the cone edge: V_obj·V_light == cos θ_l exactly and one float32 ulp either side,
        # for random cutoffs and for θ_l = 90°, tiny θ_l (cos = 1) and 1°
        edges = np.concatenate([F32(rng.random(300)), F32([0.0, 1.0, np.cos(np.radians(1.0))])])
        ex = np.concatenate([_around([c]) for c in edges])
        ec = np.repeat(edges, 3)
        ea = rng.uniform(0, 64, len(ex))
        ea[::4] = 0.0
        ea[(ex == 0) & (ea == 0)] = 1.0   # no pow(0, 0)
        return tuple(_rows((x, cos_cutoff, a_l), (gx[keep], gc[keep], ga[keep]), (ex, ec, ea)))
    if name == "diffuse":
        g = np.linspace(-1, 1, 201)
        colours = np.array([[1.0, 0.5, 0.25], [0.2, 0.4, 0.6], [1.0, 1.0, 1.0]])
        gi, gk = _grid(np.arange(3), g)
        near = np.tile(np.concatenate([NEAR_ZERO, _around([1.0])]), 25)
        m = len(near)
        return tuple(_rows((rng.random((n, 3)), rng.random((n, 3)), rng.uniform(-1, 1, n)),
                           (colours[gi], colours[::-1][gi], gk),
                           (rng.random((m, 3)), rng.random((m, 3)), near)))
    if name in ("reflection_R", "halfway_H"):
        theta, phi = _grid(np.linspace(0, np.pi, 33), np.linspace(0, 2 * np.pi, 33))
        sphere = _vec(np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta))
        z = np.broadcast_to([0.0, 0.0, 1.0], sphere.shape)
        if name == "halfway_H":
            sphere = sphere[sphere[:, 2] > -0.999]   # L = −V has no H (DESIGN.md §5.4)
            z = z[: len(sphere)]
            L = _unit(rng, 300)
            # L = V, L ⟂ V, and L nearly −V (L + V cancels to 1e-1 … 1e-5 of its length)
            perpendicular = np.cross(L, _unit(rng, 300))
            opposite = [-L + eps * _unit(rng, 300) for eps in (1e-1, 1e-3, 1e-5)]
            special = (np.concatenate([L, L] + [L] * 3),
                       np.concatenate([L, perpendicular / np.linalg.norm(perpendicular, axis=-1,
                                                                         keepdims=True)] + opposite))
        else:
            # N·L = 0 exactly and ±tiny (N = z, L in the xy-plane), L = ±N, and N·L ≈ 0 from
            # L ⟂ N for random N (float32 rounding leaves |N·L| ~ 1e-8)
            phi_t = rng.uniform(0, 2 * np.pi, 40)
            tilts = np.concatenate([NEAR_ZERO, [1.0, -1.0]])
            p, t = _grid(phi_t, tilts)
            L = _vec(np.cos(p) * np.sqrt(1 - t * t), np.sin(p) * np.sqrt(1 - t * t), t)
            N = _unit(rng, 300)
            side = np.cross(N, _unit(rng, 300))
            special = (np.concatenate([np.broadcast_to([0.0, 0.0, 1.0], L.shape), N]),
                       np.concatenate([L, side / np.linalg.norm(side, axis=-1, keepdims=True)]))
        return tuple(_rows((_unit(rng, n), _unit(rng, n)), (z, sphere), (sphere, z), special))
    if name in ("specular_phong", "specular_blinn"):
        return tuple(_specular_inputs(rng))
    raise KeyError(name)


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


# -- the harness can fail ------------------------------------------------------------------

MUTATIONS = {   # a deliberately wrong copy of lighting.glsl: (text, replaced by)
    "reflection_R": ("2.0 * dot(N, L) * N - L", "dot(N, L) * N - L"),
    "specular_phong": ("pow(VoR, ns)", "pow(VoR, ns + 1.0)"),
    "f_radatten": (" + a.z * d * d", ""),
}


@pytest.mark.parametrize("stage", ["fragment", "vertex"])
@pytest.mark.parametrize("name", sorted(MUTATIONS))
def test_a_wrong_formula_fails_and_names_its_function(harness, name, stage):
    old, new = MUTATIONS[name]
    source = chunk("lighting.glsl")
    assert source.count(old) == 1
    with pytest.raises(HarnessMismatch, match=rf"^{name} \({stage} stage\): .* worst at input"):
        harness.check(name, inputs_for(name), FORMULAS[name], stage, source=source.replace(old, new))


def test_a_broken_copy_that_does_not_compile_names_lighting_glsl(harness):
    source = chunk("lighting.glsl").replace("return ka * Ia;", "return ka * Ia")
    with pytest.raises(ShaderError, match=r"ambient \(fragment stage\)[\s\S]*lighting\.glsl:\d+"):
        harness.run("ambient", [np.zeros((1, 3)), np.zeros((1, 3))], source=source)


def test_points_land_one_per_pixel_across_rows(harness):
    # N not a multiple of the width: the last row is partly empty; alpha checks every pixel
    n = 3 * harness.width + 7
    d = np.arange(n, dtype=F32)
    a = np.broadcast_to(F32([1.0, 1.0, 0.0]), (n, 3))
    out = harness.run("f_radatten", [d, a])
    assert np.array_equal(out, (1.0 / (1.0 + d)).astype(F32))


def test_compare_reports_the_worst_input_gpu_numpy_and_bound():
    with pytest.raises(HarnessMismatch) as failure:
        compare("diffuse", [np.ones((2, 3)), np.ones((2, 3)), np.full(2, 0.5)],
                np.full((2, 3), 0.5001), np.full((2, 3), 0.5))
    message = str(failure.value)
    assert message.startswith("diffuse: 6 of 6 outputs outside the float32 bound")
    assert "NoL=0.5" in message and "GPU (0.5001" in message and "NumPy (0.5, 0.5, 0.5)" in message
    assert "> bound 5.96e-08" in message   # 2 roundings of 0.5: 2 · 2^-24 · 0.5


def test_compare_refuses_inputs_whose_glsl_result_is_undefined():
    with pytest.raises(ValueError, match="pow"):
        compare("f_angatten", [np.zeros(1), np.zeros(1), np.zeros(1)], np.zeros(1), np.ones(1))
    with pytest.raises(ValueError, match="denormal"):
        compare("diffuse", [np.ones((1, 3)), np.ones((1, 3)), np.array([1e-40], F32)],
                np.zeros((1, 3)), np.full((1, 3), 1e-40))


def test_the_pow_bound_grows_with_the_exponent():
    # GLSL's pow is exp2(y · log2 x): log2's 2^-21 absolute error is multiplied by y (a_l, n_s)
    def relative(y):
        exact = 0.9999 ** y   # ≈ 0.37 at y = 10^4
        return bound("f_angatten", [0.9999, 0.0, y], exact) / exact
    assert relative(1.0) < 1e-5 and relative(1e4) > 1e-3
