// Declarations for illuminate(): the material, the ambient light and the lights of this
// variant, all in eye space (the camera at the origin, looking down −z). Array sizes are the
// exact light counts the scene calls for (MAX_*_LIGHTS = NUM_*_LIGHTS), never a maximum;
// only the benchmark's uber-shader sizes them for the most it takes.

uniform vec3 u_Ia;          // I_a
uniform vec3 u_ka;          // k_a
uniform vec3 u_kd;          // k_d
uniform vec3 u_ks;          // k_s
uniform float u_ns;         // n_s

#if MAX_POINT_LIGHTS > 0
uniform vec3 u_point_position[MAX_POINT_LIGHTS];
uniform vec3 u_point_intensity[MAX_POINT_LIGHTS];
uniform vec3 u_point_attenuation[MAX_POINT_LIGHTS];     // a0, a1, a2
#endif
#if MAX_DIRECTIONAL_LIGHTS > 0
uniform vec3 u_directional_direction[MAX_DIRECTIONAL_LIGHTS];  // unit; the way light travels
uniform vec3 u_directional_intensity[MAX_DIRECTIONAL_LIGHTS];
#endif
#if MAX_SPOT_LIGHTS > 0
uniform vec3 u_spot_position[MAX_SPOT_LIGHTS];
uniform vec3 u_spot_direction[MAX_SPOT_LIGHTS];        // V_light, unit cone axis
uniform vec3 u_spot_intensity[MAX_SPOT_LIGHTS];
uniform vec3 u_spot_attenuation[MAX_SPOT_LIGHTS];
uniform float u_spot_cos_cutoff[MAX_SPOT_LIGHTS];      // cos θ_l
uniform float u_spot_exponent[MAX_SPOT_LIGHTS];        // a_l
#endif

#if STAGE_TRANSPARENCY
#include "transparency_pars.glsl"
#endif
