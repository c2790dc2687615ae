// The lecture's formulas, one pure function each (no uniforms: the harness calls them alone).
// The NumPy oracle has a function of the same name with the same arguments in the same order.
// Vectors are unit vectors; intensities and coefficients are RGB.
// Each guard against a hard case (docs/numerics.md) is marked "guard:" and mirrored in the oracle.

// x^n for a cosine x in [0, 1] and n ≥ 0, with x^0 = 1 for every x (the limit n → 0). GLSL
// leaves pow(0, 0) undefined (llvmpipe gives 0, NumPy 1); taken literally, exp2(0·log2 0) is
// exp2(NaN). A cosine rounded past 1 is taken as 1: (1 + 10⁻⁷)^(10¹⁰) would overflow to inf,
// and a zero channel of k_s times inf is NaN. (With x ≤ 1 the exact value is at most 1; GLSL
// still lets pow(1, n) reach 2^(n·2⁻²¹), which passes float32's range beyond n ≈ 2.7·10⁸.)
float power(float x, float n) {
    return n == 0.0 ? 1.0 : pow(min(x, 1.0), n);   // guard: 0^0 is 1, and x is at most 1
}

// Ambient: I = k_a I_a
vec3 ambient(vec3 ka, vec3 Ia) {
    return ka * Ia;
}

// Radial attenuation: f_radatten(d) = 1 / (a0 + a1 d + a2 d²), a = (a0, a1, a2)
float f_radatten(float d, vec3 a) {
    // guard: with a0 = 0 the denominator vanishes at d = 0; at most 10⁶, never inf
    return 1.0 / max(a.x + a.y * d + a.z * d * d, 1e-6);
}

// Angular attenuation: f_angatten = (V_obj·V_light)^a_l inside the cone V_obj·V_light ≥ cos θ_l, else 0
float f_angatten(float VobjoVlight, float cos_cutoff, float a_l) {
    return VobjoVlight >= cos_cutoff ? power(VobjoVlight, a_l) : 0.0;
}

// Lambert diffuse: I = k_d I_l (N·L) if N·L > 0, else 0
vec3 diffuse(vec3 kd, vec3 Il, float NoL) {
    return NoL > 0.0 ? kd * Il * NoL : vec3(0.0);
}

// Phong's reflection vector: R = (2 N·L) N − L
vec3 reflection_R(vec3 N, vec3 L) {
    return 2.0 * dot(N, L) * N - L;
}

// Phong specular: I = k_s I_l (V·R)^n_s if V·R > 0 and N·L > 0, else 0
vec3 specular_phong(vec3 ks, vec3 Il, float NoL, float VoR, float ns) {
    return NoL > 0.0 && VoR > 0.0 ? ks * Il * power(VoR, ns) : vec3(0.0);
}

// Blinn's halfway vector: H = (L + V) / ‖L + V‖
vec3 halfway_H(vec3 L, vec3 V) {
    vec3 s = L + V;
    float s2 = dot(s, s);
    // guard: L = −V leaves H undefined (0/0); H = 0 makes N·H = 0: no specular
    return s2 > 1e-12 ? s * inversesqrt(s2) : vec3(0.0);
}

// Blinn specular: I = k_s I_l (N·H)^n_s if N·H > 0 and N·L > 0, else 0
vec3 specular_blinn(vec3 ks, vec3 Il, float NoL, float NoH, float ns) {
    return NoL > 0.0 && NoH > 0.0 ? ks * Il * power(NoH, ns) : vec3(0.0);
}

// The basic transparency model: I = (1 − k_t) I_refl + k_t I_trans
vec3 transmit(vec3 kt, vec3 I_refl, vec3 I_trans) {
    return (1.0 - kt) * I_refl + kt * I_trans;
}

// Snell's law for the direction: T = ((η_i/η_r) cos θ_i − cos θ_r) N − (η_i/η_r) V, with
// cos θ_i = N·V and cos θ_r = sqrt(1 − (η_i/η_r)² (1 − cos² θ_i)) (sin θ_r = (η_i/η_r) sin θ_i).
// V is the unit vector toward the viewer (the slide's L), N the unit normal on its side.
vec3 refraction_T(vec3 N, vec3 V, float eta_i, float eta_r) {
    float ratio = eta_i / eta_r;
    float cos_i = dot(N, V);
    float cos2_r = 1.0 - ratio * ratio * (1.0 - cos_i * cos_i);
    // guard: past the critical angle (sin θ_r > 1) there is no refracted ray: total internal
    // reflection, the reflected ray 2(N·V)N − V, never sqrt of a negative
    return cos2_r >= 0.0 ? (ratio * cos_i - sqrt(cos2_r)) * N - ratio * V : 2.0 * cos_i * N - V;
}

// Not a lecture formula: a vertex normal turned into eye space, made a unit vector again. The
// lecture's vertex normals are unit vectors; a non-uniform scale changes the turned ones'
// lengths, which Phong's interpolation would otherwise weigh.
vec3 unit_normal(vec3 n) {
    float n2 = dot(n, n);
    // guard: a zero normal (one the mesh loader could not repair) has no direction: it stays
    // 0, never normalize(0) = NaN
    return n2 > 0.0 ? n * inversesqrt(n2) : vec3(0.0);
}

// Not a lecture formula: the unit normal to light with, from an interpolated normal n and
// the triangle's own unit normal.
vec3 shading_normal(vec3 n, vec3 geometric) {
    float n2 = dot(n, n);
    // guard: opposite vertex normals cancel (n → 0) and a zero normal has no direction: use
    // the triangle's normal where |n| < 10⁻³, never normalize(0) = NaN
    return n2 >= 1e-6 ? n * inversesqrt(n2) : geometric;
}
