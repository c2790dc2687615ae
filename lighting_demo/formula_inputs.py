"""The inputs each function of shaders/lighting.glsl is checked on against its NumPy twin.

At least 10,000 rows per function: random with a fixed seed, a grid, and values at and next
to each threshold (each side of N·L = 0, V·R = 0, N·H = 0, the cone's edge, a guard's
threshold, the critical angle of total internal reflection). tests/test_harness.py runs
every function on them, and `lighting-demo lab grade` a student's. Inputs whose GLSL result
is undefined (denormals, pow(x < 0, y), overflow) are left out: formula_bounds refuses them.
"""
from __future__ import annotations

import zlib
from functools import lru_cache

import numpy as np

SEED = 20240613
RANDOM = 10_000                       # random rows per formula; grid and thresholds come on top
TINY = np.float32(2.0**-126)          # the smallest normal float32
F32 = np.float32

def rng_for(name: str) -> np.random.Generator:
    return np.random.default_rng([SEED, zlib.crc32(name.encode())])


def unit_vectors(rng, n):
    v = rng.normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _around(values):
    """Each value and its float32 neighbours; ±2^-126 stand in for the denormals around 0."""
    out = []
    for v in np.asarray(values, F32):
        below, above = np.nextafter(v, F32(-np.inf)), np.nextafter(v, F32(np.inf))
        out += [v, below if v != 0 else -TINY, above if v != 0 else TINY]
    return np.array(out, F32)


def ulps_around(value, k):
    """float32(value) and its k float32 neighbours on either side, in order."""
    v = F32(value)
    below, above = [v], [v]
    for _ in range(k):
        below.append(np.nextafter(below[-1], F32(-np.inf)))
        above.append(np.nextafter(above[-1], F32(np.inf)))
    return np.array(below[::-1] + above[1:], F32)


# scalar dot products at and next to 0, the threshold of every `> 0.0` test
NEAR_ZERO = np.array([0.0, -0.0, TINY, -TINY, 1e-30, -1e-30, 1e-7, -1e-7], F32)


def _rows(*pieces):
    """Concatenate pieces (tuples of per-argument arrays) into one float32 array per argument."""
    return [np.concatenate([np.asarray(p[i], F32) for p in pieces]) for i in range(len(pieces[0]))]


def grid_of(*axes):
    """Every combination of the axes' values, one flat array per axis."""
    return [a.ravel() for a in np.meshgrid(*axes, indexing="ij")]


def vec(*components):
    return np.stack(np.broadcast_arrays(*components), axis=-1)


def _specular_inputs(rng):
    n = RANDOM
    ks, Il = rng.random((n, 3)), rng.random((n, 3))
    NoL = rng.uniform(-1, 1, n)
    cosine = rng.uniform(-1, 1, n)
    cosine[: n // 4] = 1 - 10 ** rng.uniform(-7, -1, n // 4)   # near the peak: large n_s stays > 0
    ns = rng.uniform(0, 200, n)
    ns[::10] = 10 ** rng.uniform(np.log10(200), 4, len(ns[::10]))  # some up to 10^4
    cos_g, ns_g, nol_g = grid_of(np.linspace(-1, 1, 81), np.array([0, 0.5, 1, 2, 10, 50, 200, 1e3, 1e4]),
                               np.array([-0.5, 0.0, 0.5]))
    grid = (np.full((len(cos_g), 3), 0.8), np.full((len(cos_g), 3), 0.9), nol_g, cos_g, ns_g)
    # N·L and V·R (N·H) at and beside 0, the peak 1 and one ulp below, n_s from 0 to 10^4
    cosines = np.concatenate([NEAR_ZERO, _around([1.0])])
    cos_t, nol_t, ns_t = grid_of(cosines, np.concatenate([NEAR_ZERO, [0.5, 1.0]]),
                               np.array([0, 1, 7.5, 200, 1e4]))
    m = len(cos_t)
    thresholds = (rng.random((m, 3)), rng.random((m, 3)), nol_t, cos_t, ns_t)
    return _rows((ks, Il, NoL, cosine, ns), grid, thresholds)


@lru_cache(maxsize=None)
def inputs_for(name: str) -> tuple[np.ndarray, ...]:
    rng, n = rng_for(name), RANDOM
    if name == "power":
        x = rng.random(n)
        x[::97] = 0.0
        ns = rng.uniform(0, 200, n)
        ns[::10] = 10 ** rng.uniform(np.log10(200), 4, len(ns[::10]))   # some up to 10^4
        ns[::7] = 0.0
        # x: 0 (and −0), the smallest normal and its neighbour above (below it: denormals),
        # 1 and one ulp either side; n: 0 (x^0 = 1 for every x, 0^0 included), small, 1 … 10^4
        xs = np.concatenate([[0.0, -0.0, TINY, np.nextafter(TINY, F32(1))],
                             _around([1e-30, 1e-7, 0.5, 1.0]), np.linspace(0, 1, 41)])
        gx, gn = grid_of(xs, np.array([0.0, -0.0, TINY, 1e-30, 1e-7, 1e-3, 0.5, 1.0, 7.5, 200, 1e4]))
        # a cosine rounded up to 1 + k ulp, to n = 10⁹: (1 + 2^-23)^(10⁹) overflows float32 where
        # pow is not given min(x, 1), beyond the bound (2^(10⁹·2^-21) ≈ 10¹⁴³ in float64)
        near_one = np.array([1.0 + k * 2.0**-23 for k in range(-1, 6)], F32)
        # n = 0 with x < 0: the guard gives 1 without calling pow (pow(x < 0, y) is undefined)
        negative = F32([-TINY, -1e-7, -0.5, -1.0, -2.0])
        return tuple(_rows((x, ns), (gx, gn), (negative, np.zeros(5)), (negative, np.full(5, -0.0)),
                           (near_one, np.full(len(near_one), 1e9))))
    if name == "ambient":
        g = np.linspace(0, 1, 17)
        a, b = grid_of(g, g)
        return tuple(_rows((rng.random((n, 3)), rng.random((n, 3))),
                           (vec(a, b, 0.5), vec(b, a, 1.0)),
                           (vec(*grid_of([0, 1], [0, 1], [0, 1])), np.ones((8, 3)))))
    if name == "f_radatten":
        d = 10 ** rng.uniform(-4, 6, n)   # a wide range of distances
        d[::50] = 0.0
        a = vec(10 ** rng.uniform(-3, 0.3, n), rng.random(n), rng.random(n))  # a0 > 0
        a[::5, 1] = 0.0
        a[::7, 2] = 0.0
        gd, a0, a1, a2 = grid_of(np.r_[0.0, np.geomspace(1e-3, 1e4, 36)], np.array([1e-3, 0.5, 1.0]),
                               np.array([0.0, 0.1, 1.0]), np.array([0.0, 0.01, 1.0]))
        # the guard: a0 = 0 at d = 0 (also a = 0, which a scene may not have) and at small d,
        # the denominator below the floor 1e-6 (f = 10⁶ on both sides) and across it; and a0,
        # a1 d or a2 d² within float32 ulps of the floor, where either branch may be taken
        zd, z1, z2 = grid_of(np.r_[0.0, np.geomspace(1e-12, 1e-2, 41)], np.array([0.0, 0.5, 1.0, 3.0]),
                           np.array([0.0, 1.0, 100.0]))
        floor = ulps_around(1e-6, 8)
        root = ulps_around(1e-3, 8)
        return tuple(_rows((d, a), (gd, vec(a0, a1, a2)), (zd, vec(0.0, z1, z2)),
                           (np.zeros(len(floor)), vec(floor, 0.0, 0.0)),
                           (floor, vec(0.0 * floor, 1.0, 0.0)), (root, vec(0.0 * root, 0.0, 1.0))))
    if name == "f_angatten":
        cos_cutoff = rng.random(n)
        x = rng.uniform(-1, 1, n)
        x[::2] = rng.uniform(cos_cutoff[::2], 1)   # half of them inside the cone
        a_l = rng.uniform(0, 64, n)
        gx, gc, ga = grid_of(np.linspace(-1, 1, 41), np.linspace(0, 1, 11),
                           np.array([0, 0.5, 1, 2, 8, 64]))
        # the cone edge: V_obj·V_light == cos θ_l exactly and one float32 ulp either side,
        # for random cutoffs and for θ_l = 90°, tiny θ_l (cos = 1) and 1°; a_l = 0 in a
        # quarter of them, 0^0 = 1 at θ_l = 90° included
        edges = np.concatenate([F32(rng.random(300)), F32([0.0, 1.0, np.cos(np.radians(1.0))])])
        ex = np.concatenate([_around([c]) for c in edges])
        ec = np.repeat(edges, 3)
        ea = rng.uniform(0, 64, len(ex))
        ea[::4] = 0.0
        # 0^0 with every sign of zero (expected 1), and a_l = 0 inside a cone wider than 90°
        zx, zc, za = grid_of([0.0, -0.0], [0.0, -0.0], [0.0, -0.0])
        wide = (F32([-0.5, -1.0, 0.0]), F32([-1.0, -1.0, -1.0]), np.zeros(3))
        return tuple(_rows((x, cos_cutoff, a_l), (gx, gc, ga), (ex, ec, ea), (zx, zc, za), wide))
    if name == "diffuse":
        g = np.linspace(-1, 1, 201)
        colours = np.array([[1.0, 0.5, 0.25], [0.2, 0.4, 0.6], [1.0, 1.0, 1.0]])
        gi, gk = grid_of(np.arange(3), g)
        near = np.tile(np.concatenate([NEAR_ZERO, _around([1.0])]), 25)
        m = len(near)
        return tuple(_rows((rng.random((n, 3)), rng.random((n, 3)), rng.uniform(-1, 1, n)),
                           (colours[gi], colours[::-1][gi], gk),
                           (rng.random((m, 3)), rng.random((m, 3)), near)))
    if name in ("reflection_R", "halfway_H"):
        theta, phi = grid_of(np.linspace(0, np.pi, 33), np.linspace(0, 2 * np.pi, 33))
        sphere = vec(np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta))
        z = np.broadcast_to([0.0, 0.0, 1.0], sphere.shape)   # the grid's θ = π: L ≈ −V
        if name == "halfway_H":
            L = unit_vectors(rng, 300)
            # L = V, L ⟂ V, and L nearly −V (L + V cancels to 1e-1 … 1e-5 of its length)
            perpendicular = np.cross(L, unit_vectors(rng, 300))
            opposite = [-L + eps * unit_vectors(rng, 300) for eps in (1e-1, 1e-3, 1e-5)]
            special = (np.concatenate([L, L] + [L] * 3),
                       np.concatenate([L, perpendicular / np.linalg.norm(perpendicular, axis=-1,
                                                                         keepdims=True)] + opposite))
            return tuple(_rows((unit_vectors(rng, n), unit_vectors(rng, n)), (z, sphere), (sphere, z), special,
                               *_halfway_guard_inputs(rng)))
        # N·L = 0 exactly and ±tiny (N = z, L in the xy-plane), L = ±N, and N·L ≈ 0 from
        # L ⟂ N for random N (float32 rounding leaves |N·L| ~ 1e-8)
        phi_t = rng.uniform(0, 2 * np.pi, 40)
        tilts = np.concatenate([NEAR_ZERO, [1.0, -1.0]])
        p, t = grid_of(phi_t, tilts)
        L = vec(np.cos(p) * np.sqrt(1 - t * t), np.sin(p) * np.sqrt(1 - t * t), t)
        N = unit_vectors(rng, 300)
        side = np.cross(N, unit_vectors(rng, 300))
        special = (np.concatenate([np.broadcast_to([0.0, 0.0, 1.0], L.shape), N]),
                   np.concatenate([L, side / np.linalg.norm(side, axis=-1, keepdims=True)]))
        return tuple(_rows((unit_vectors(rng, n), unit_vectors(rng, n)), (z, sphere), (sphere, z), special))
    if name in ("specular_phong", "specular_blinn"):
        return tuple(_specular_inputs(rng))
    if name == "shading_normal":
        return tuple(_shading_normal_inputs(rng))
    if name == "unit_normal":
        return tuple(_unit_normal_inputs(rng))
    if name == "transmit":
        return tuple(_transmit_inputs(rng))
    if name == "refraction_T":
        return tuple(_refraction_inputs(rng))
    raise KeyError(name)


def _transmit_inputs(rng):
    """transmit: k_t in [0, 1] per channel, exactly 0 and 1 in some channels of many rows (the
    result is then I_refl resp. I_trans exactly), intensities in [0, 4] and up to 10³."""
    n = RANDOM
    kt = rng.random((n, 3))
    kt[::7] = 0.0
    kt[::11] = 1.0
    kt[::13, 1], kt[::13, 2] = 0.0, 1.0                    # mixed channels
    I_refl, I_trans = rng.uniform(0, 4, (n, 3)), rng.uniform(0, 4, (n, 3))
    I_refl[::17] *= 250.0                                  # up to 10³ (many lights summed)
    I_trans[::19] = 0.0
    # k_t at 0, 1, 1/2 and their float32 neighbours inside [0, 1], a grid, against intensities
    # from 0 to 10³ (the I_refl and I_trans of a row differ)
    kts = np.concatenate([[0.0, TINY, 1e-7, np.nextafter(F32(1), F32(0)), 1.0],
                          _around([0.5]), np.linspace(0, 1, 21)])
    levels = F32([0.0, 0.25, 1.0, 1.5, 3.0, 1e3])
    k, a, b = grid_of(kts, levels, levels)
    grid = (vec(k, k, k), vec(a, b, a), vec(b, a, 1.0))
    return _rows((kt, I_refl, I_trans), grid)


ETA_R = np.array([0.5, 2 / 3, 0.75, 1 / 1.33, 1.0, 1.33, 1.5, 2.0, 2.5])   # eta_i = 1


def _tangent(rng, N):
    """A random unit vector perpendicular to each row of N (float64)."""
    t = np.cross(N, unit_vectors(rng, len(N)))
    return t / np.linalg.norm(t, axis=-1, keepdims=True)


def at_angle(rng, N, theta):
    """Unit V at the angle theta from the unit N, in a random azimuth (float64)."""
    theta = np.asarray(theta, np.float64)[:, None]
    return np.cos(theta) * N + np.sin(theta) * _tangent(rng, N)


def _critical_inputs(rng):
    """Around the critical angle asin(eta_r / eta_i) (eta_r < eta_i = 1, ρ = 1/eta_r > 1).
    N = ±axis, where cos_i = N·V is V's component exactly: cos_i = F32(cos θ_c) and 8 float32
    ulps either side (cos2_r crosses 0 there; the rounding band is ~2 ulps wide); and θ =
    F32(θ_c), ±1 float32 ulp, with V = (cos θ) N + (sin θ) t rounded, for axis and random N.
    The band where either branch may be taken is ±7 ulps of cos_i wide at ρ = 2 (the bound
    cannot see that a dot product with an axis is exact), so cos_i also steps out to ±64."""
    eta_r = np.concatenate([ETA_R[ETA_R < 1], rng.uniform(0.5, 1.0, 60)]).astype(F32)
    cos_c = np.sqrt(1.0 - eta_r.astype(np.float64) ** 2)
    steps = np.r_[-64, -32, -16, -12, np.arange(-8, 9), 12, 16, 32, 64]
    ei, ci = grid_of(np.arange(len(eta_r)), steps + 64)
    ei, ci = ei.astype(int), ci.astype(int)
    cos_i = np.stack([ulps_around(c, 64) for c in cos_c])[ei, ci].astype(np.float64)
    axis = AXES[rng.integers(0, 6, len(ei))]
    sin_i = np.sqrt(1 - cos_i**2)[:, None]
    V = (cos_i[:, None] * axis + sin_i * _tangent(rng, axis)).astype(F32)
    V[np.arange(len(V)), np.argmax(np.abs(axis), axis=-1)] = (cos_i * axis.sum(-1)).astype(F32)
    by_cos = (axis, V, np.ones(len(V)), eta_r[ei])
    theta = np.stack([ulps_around(np.arcsin(e), 1) for e in eta_r.astype(np.float64)])
    m = theta.size
    N = np.concatenate([AXES[rng.integers(0, 6, m)], unit_vectors(rng, m)])
    by_angle = (N, at_angle(rng, N, np.tile(theta.ravel(), 2)), np.ones(2 * m),
                np.tile(np.repeat(eta_r, 3), 2))
    return by_cos, by_angle


def _refraction_inputs(rng):
    """refraction_T: random unit N and V with N·V > 0 (the normal on the viewer's side, as
    the renderer passes it) and some N·V < 0, eta_i = 1, eta_r in [0.5, 2.5] (< 1 an air
    bubble, with total internal reflection; 1 and 1.5 exactly); a grid over the incidence
    angle 0…90° for the lecture's η; normal incidence V = N; the critical angle."""
    n = RANDOM
    N, V = unit_vectors(rng, n), unit_vectors(rng, n)
    NoV = np.sum(N * V, axis=-1)
    V[(NoV < 0) & (rng.random(n) < 0.9)] *= -1            # ~5% stay on the far side
    eta_r = rng.uniform(0.5, 2.5, n)
    eta_r[::10] = rng.choice(ETA_R, len(eta_r[::10]))
    random = (N, V, np.ones(n), eta_r)
    theta, er = grid_of(np.radians(np.linspace(0, 90, 91)), ETA_R)
    Ng = unit_vectors(rng, len(theta))
    grid = (Ng, at_angle(rng, Ng, theta), np.ones(len(theta)), er)
    Na = AXES[rng.integers(0, 6, len(theta))]
    grid_axes = (Na, at_angle(rng, Na, theta), np.ones(len(theta)), er)
    # normal incidence V = N exactly, random N and the axes, every η (eta_i ≠ 1 too)
    Nn = np.concatenate([unit_vectors(rng, 200), AXES]).astype(F32)
    ni, ne = grid_of(np.arange(len(Nn)), np.arange(len(ETA_R)))
    ni, ne = ni.astype(int), ne.astype(int)
    normal = (Nn[ni], Nn[ni], np.where(ni % 2, 1.0, 1.5), ETA_R[ne])
    return _rows(random, grid, grid_axes, normal, *_critical_inputs(rng))


AXES = np.concatenate([np.eye(3), -np.eye(3)])   # ±x, ±y, ±z


def _halfway_guard_inputs(rng):
    """halfway_H's guard |L + V|² > 1e-12: L = −V exactly, |L + V| from 1e-8 to 1e-4, and
    |L + V| within float32 rounding of 1e-6, where either branch (H or 0) may be taken."""
    L = unit_vectors(rng, 300).astype(F32)
    exact = (L, -L)                                    # L + V = 0 exactly: H = 0
    axes = (AXES, -AXES)
    # V = −L + a small random vector, rounded to float32: |L + V| across the threshold
    small = np.repeat(np.geomspace(1e-8, 1e-4, 25), 40)
    Ls = unit_vectors(rng, len(small)).astype(F32)
    across = (Ls, (-Ls + small[:, None] * unit_vectors(rng, len(small))).astype(F32))
    # L = σ e_k + t, V = −σ e_k with t ⟂ e_k of length 10^-6 (1 + 10^-7 j): L + V = t exactly
    # and |t|² = 1e-12 (1 + 2·10^-7 j), j = −40 … 40; dot's rounding band (γ(7) ≈ 4.2e-7, so
    # j ≈ −2 … 2, blurred by t's own float32 rounding) allows either branch, the rest not
    k, j, phi = grid_of(np.arange(6), np.arange(-40, 41), rng.uniform(0, 2 * np.pi, 8))
    k = k.astype(int)
    axis = AXES[k]
    e_a, e_b = np.roll(np.abs(axis), 1, axis=-1), np.roll(np.abs(axis), 2, axis=-1)
    r = (1e-6 * (1 + 1e-7 * j))[:, None]
    t = (r * (np.cos(phi)[:, None] * e_a + np.sin(phi)[:, None] * e_b)).astype(F32)
    band = (axis + t, -axis)
    return exact, axes, across, band


def _shading_normal_inputs(rng):
    """shading_normal: |n| from 1e-6 to 2, at and around the guard's |n| = 10⁻³ (|n|² = 1e-6),
    zero and cancelled normals; `geometric` a random unit vector."""
    n = RANDOM
    length = 10 ** rng.uniform(-6, np.log10(2), n)
    random = (unit_vectors(rng, n) * length[:, None], unit_vectors(rng, n))
    theta, phi = grid_of(np.linspace(0, np.pi, 9), np.linspace(0, 2 * np.pi, 9))
    directions = vec(np.sin(theta) * np.cos(phi), np.sin(theta) * np.sin(phi), np.cos(theta))
    directions[np.abs(directions) < 1e-12] = 0.0   # sin π ≈ 1e-16 would scale to a denormal
    di, gl = grid_of(np.arange(len(directions)), np.geomspace(1e-6, 2, 40))
    grid = (directions[di.astype(int)] * gl[:, None], unit_vectors(rng, len(gl)))
    # along an axis: F32(10⁻³) and 12 float32 ulps either side. |n|² = t² is within dot's
    # rounding of 1e-6 only at F32(10⁻³) and one ulp below (either branch allowed there);
    # from 2 ulps away on, the branch is determined and both sides must take it
    t = ulps_around(1e-3, 12)
    ai, ti = grid_of(np.arange(6), np.arange(len(t)))
    axis = (AXES[ai.astype(int)] * t[ti.astype(int)][:, None], unit_vectors(rng, len(ai)))
    # random directions, lengths 10⁻³ (1 + 10⁻⁷ j): |n|² from 1e-6 (1 − 2e-6) to (1 + 2e-6)
    j = np.repeat(np.arange(-10, 11), 100)
    near = (unit_vectors(rng, len(j)) * (1e-3 * (1 + 1e-7 * j))[:, None], unit_vectors(rng, len(j)))
    # zero normals (±0), components whose squares flush to 0 (normalize would give inf), and
    # opposite unit vertex normals a, −a interpolated at w ≈ 1/2 in float32: (1 − w) a − w a
    zero = (F32([[0, 0, 0], [-0.0, 0, 0], [1e-20, 1e-20, 1e-20], [TINY, 0, 0], [0, TINY, -TINY]]),
            unit_vectors(rng, 5))
    a = unit_vectors(rng, 400).astype(F32)
    w = F32(0.5 + rng.choice([0.0, 1e-8, 1e-6, 1e-4, 1e-3, 3e-3], 400) * rng.choice([-1, 1], 400))
    cancelled = (F32(1 - w)[:, None] * a + w[:, None] * -a, unit_vectors(rng, 400))
    return _rows(random, grid, axis, near, zero, cancelled)


def _unit_normal_inputs(rng):
    """unit_normal: vertex normals turned by a normal matrix of norm 1, so |n| ≤ 1 down to the
    squashed axis of a strong non-uniform scale (10⁻¹⁸), along axes and random directions;
    zero normals (±0) and components whose squares flush to 0."""
    n = RANDOM
    random = (unit_vectors(rng, n) * (10 ** rng.uniform(-18, 0, n))[:, None],)
    di, gl = grid_of(np.arange(6), np.geomspace(1e-18, 1, 40))
    axis = (AXES[di.astype(int)] * gl[:, None],)
    zero = (F32([[0, 0, 0], [-0.0, 0, 0], [0, -0.0, 0], [0, 0, -0.0], [-0.0, -0.0, -0.0],
                 [0, 0, 0], [1e-20, 1e-20, 1e-20], [TINY, 0, 0], [0, TINY, -TINY]]),)
    return _rows(random, axis, zero)
