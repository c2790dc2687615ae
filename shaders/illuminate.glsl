// The lecture's sum over the lights, shared by the flat, Gouraud and Phong programs:
//   I = k_a I_a + Σ_l f_radatten f_angatten [k_d I_l (N·L) + k_s I_l S_l]
// The stage switches (STAGE_*, SPECULAR_BLINN, VIEWER_INFINITE) and the light counts are
// constants in a variant, so the compiler drops what is off and unrolls the loops; only the
// benchmark's uber-shader makes them uniforms (Features.uber), to measure what that saves.
#include "lighting.glsl"
#include "illumination_pars.glsl"

// One light's bracket, scaled by its attenuation: f [k_d I_l (N·L) + k_s I_l S_l]
vec3 light_term(vec3 L, float f, vec3 Il, vec3 N, vec3 V) {
    float NoL = dot(N, L);
    vec3 I = vec3(0.0);
    if (STAGE_DIFFUSE != 0) {
        I += diffuse(u_kd, Il, NoL);
    }
    if (STAGE_SPECULAR != 0 && SPECULAR_BLINN != 0) {
        I += specular_blinn(u_ks, Il, NoL, dot(N, halfway_H(L, V)), u_ns);
    } else if (STAGE_SPECULAR != 0) {
        I += specular_phong(u_ks, Il, NoL, dot(V, reflection_R(N, L)), u_ns);
    }
    return f * I;
}

// f_radatten of a light at `position`, and L, the unit vector from P toward it
float toward(vec3 position, vec3 attenuation, vec3 P, out vec3 L) {
    vec3 to_light = position - P;
    float d = length(to_light);
    // guard: a light at the surface point has no direction: L = 0 (it lights nothing there)
    L = d > 1e-15 ? to_light / d : vec3(0.0);
    return STAGE_RADIAL != 0 ? f_radatten(d, attenuation) : 1.0;
}

// V, the unit vector from eye-space point P toward the viewer
vec3 viewer(vec3 P) {
    // the lecture's fixed viewer, or the local one: toward the eye at the origin
    return VIEWER_INFINITE != 0 ? vec3(0.0, 0.0, 1.0) : normalize(-P);
}

// Each kind of light's share of the sum, light i of its array
#if MAX_POINT_LIGHTS > 0
vec3 point_light(int i, vec3 P, vec3 N, vec3 V) {
    vec3 L;
    float f = toward(u_point_position[i], u_point_attenuation[i], P, L);
    return light_term(L, f, u_point_intensity[i], N, V);
}
#endif
#if MAX_DIRECTIONAL_LIGHTS > 0
vec3 directional_light(int i, vec3 N, vec3 V) {
    vec3 L = -u_directional_direction[i];   // infinitely distant: f_radatten = 1
    return light_term(L, 1.0, u_directional_intensity[i], N, V);
}
#endif
#if MAX_SPOT_LIGHTS > 0
vec3 spot_light(int i, vec3 P, vec3 N, vec3 V) {
    vec3 L;
    float f = toward(u_spot_position[i], u_spot_attenuation[i], P, L);
    // V_obj = −L runs from the light to the surface point
    f *= f_angatten(dot(-L, u_spot_direction[i]), u_spot_cos_cutoff[i], u_spot_exponent[i]);
    return light_term(L, f, u_spot_intensity[i], N, V);
}
#endif

// The intensity at eye-space point P with unit normal N.
vec3 illuminate(vec3 P, vec3 N) {
    vec3 I = vec3(0.0);
    if (STAGE_AMBIENT != 0) {
        I += ambient(u_ka, u_Ia);
    }
    vec3 V = viewer(P);
    // Σ over the lights, a loop per kind (in a variant, whose counts are constants, the
    // program builder splits each loop into runs that the compiler unrolls:
    // gl/programs.py, split_light_loops)
#if MAX_POINT_LIGHTS > 0
    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) I += point_light(i, P, N, V);
#endif
#if MAX_DIRECTIONAL_LIGHTS > 0
    for (int i = 0; i < NUM_DIRECTIONAL_LIGHTS; ++i) I += directional_light(i, N, V);
#endif
#if MAX_SPOT_LIGHTS > 0
    for (int i = 0; i < NUM_SPOT_LIGHTS; ++i) I += spot_light(i, P, N, V);
#endif
    return I;
}

#if STAGE_REFRACTION
#if ENVIRONMENT_SCENE
uniform samplerCube u_environment_map;   // the opaque scene around this object (nearest texel)
vec3 environment(vec3 d) {
    return texture(u_environment_map, d).rgb;
}
#else
#include "environment.glsl"
#endif
// The front-most transparent surface: I = (1 − k_t) I_refl + k_t I_trans, where I_trans is
// the procedural environment along the bent ray T (one interface, no path shift: the
// lecture's own simplification). η_i = 1 outside, η_r = the material's eta.
vec3 refracted(vec3 P, vec3 N, vec3 I_refl) {
    vec3 T = refraction_T(N, viewer(P), 1.0, u_eta);
    return transmit(u_kt, I_refl, environment(u_eye_to_world * T));
}
#endif

// What a surface shows at P with the unit normal N (its own lit colour, or, refracting, the
// blend with the environment)
vec3 shade(vec3 P, vec3 N) {
#if STAGE_REFRACTION
    return refracted(P, N, illuminate(P, N));
#else
    return illuminate(P, N);
#endif
}
