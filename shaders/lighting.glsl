// The lecture's formulas, one pure function each (no uniforms: the harness calls them alone).
// The NumPy oracle has a function of the same name with the same arguments in the same order.
// Vectors are unit vectors; intensities and coefficients are RGB.

// Ambient: I = k_a I_a
vec3 ambient(vec3 ka, vec3 Ia) {
    return ka * Ia;
}

// Radial attenuation: f_radatten(d) = 1 / (a0 + a1 d + a2 d²), a = (a0, a1, a2)
float f_radatten(float d, vec3 a) {
    return 1.0 / (a.x + a.y * d + a.z * d * d);
}

// Angular attenuation: f_angatten = (V_obj·V_light)^a_l inside the cone V_obj·V_light ≥ cos θ_l, else 0
float f_angatten(float VobjoVlight, float cos_cutoff, float a_l) {
    return VobjoVlight >= cos_cutoff ? pow(VobjoVlight, a_l) : 0.0;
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
    return NoL > 0.0 && VoR > 0.0 ? ks * Il * pow(VoR, ns) : vec3(0.0);
}

// Blinn's halfway vector: H = (L + V) / ‖L + V‖
vec3 halfway_H(vec3 L, vec3 V) {
    return normalize(L + V);
}

// Blinn specular: I = k_s I_l (N·H)^n_s if N·H > 0 and N·L > 0, else 0
vec3 specular_blinn(vec3 ks, vec3 Il, float NoL, float NoH, float ns) {
    return NoL > 0.0 && NoH > 0.0 ? ks * Il * pow(NoH, ns) : vec3(0.0);
}
