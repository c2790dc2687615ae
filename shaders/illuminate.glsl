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

// I += Σ_i `share` (an expression of the light's index i) over `count` lights, in runs of 4
// lights, each run its own loop: Mesa's compiler unrolls a loop only while its trip count
// times its body stays small, and a loop it keeps makes every light cost about 1.7 times as
// much on llvmpipe (from 10 point lights or 8 spotlights in one loop). A run past `count` is
// cut by its `if`, a constant the front end folds: left to Mesa's loop passes as an empty
// loop, seven of them made the depth-peeling Phong variant take a minute to compile. Eight
// runs: the most lights of a kind a scene may have (scene.MAX_LIGHTS, 32).
// The uber-shader, whose counts are uniforms, unrolls nothing: one loop, as it would be
// written (eight loops with bounds known only at run time cost it four times as much).
#if UBER_SHADER
#define SUM_OVER_LIGHTS(count, share) for (int i = 0; i < count; ++i) { I += share; }
#else
#define LIGHT_RUN(first, count, share) \
    if (first < count) { for (int i = first; i < min(count, first + 4); ++i) { I += share; } }
#define SUM_OVER_LIGHTS(count, share) \
    LIGHT_RUN(0, count, share) LIGHT_RUN(4, count, share) LIGHT_RUN(8, count, share) \
    LIGHT_RUN(12, count, share) LIGHT_RUN(16, count, share) LIGHT_RUN(20, count, share) \
    LIGHT_RUN(24, count, share) LIGHT_RUN(28, count, share)
#endif

// The intensity at eye-space point P with unit normal N.
vec3 illuminate(vec3 P, vec3 N) {
    vec3 I = vec3(0.0);
    if (STAGE_AMBIENT != 0) {
        I += ambient(u_ka, u_Ia);
    }
    vec3 V = viewer(P);
#if MAX_POINT_LIGHTS > 0
    SUM_OVER_LIGHTS(NUM_POINT_LIGHTS, point_light(i, P, N, V))
#endif
#if MAX_DIRECTIONAL_LIGHTS > 0
    SUM_OVER_LIGHTS(NUM_DIRECTIONAL_LIGHTS, directional_light(i, N, V))
#endif
#if MAX_SPOT_LIGHTS > 0
    SUM_OVER_LIGHTS(NUM_SPOT_LIGHTS, spot_light(i, P, N, V))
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
