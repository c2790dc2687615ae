// Declarations for illuminate(): the material, the ambient light and the lights of this
// variant, all in eye space (the camera at the origin, looking down −z). Array sizes are the
// exact light counts the scene calls for (NUM_*_LIGHTS), never a maximum.

uniform vec3 u_Ia;          // I_a
uniform vec3 u_ka;          // k_a
uniform vec3 u_kd;          // k_d
uniform vec3 u_ks;          // k_s
uniform float u_ns;         // n_s

#if NUM_POINT_LIGHTS > 0
uniform vec3 u_point_position[NUM_POINT_LIGHTS];
uniform vec3 u_point_intensity[NUM_POINT_LIGHTS];
uniform vec3 u_point_attenuation[NUM_POINT_LIGHTS];     // a0, a1, a2
#endif
#if NUM_DIRECTIONAL_LIGHTS > 0
uniform vec3 u_directional_direction[NUM_DIRECTIONAL_LIGHTS];  // unit; the way light travels
uniform vec3 u_directional_intensity[NUM_DIRECTIONAL_LIGHTS];
#endif
#if NUM_SPOT_LIGHTS > 0
uniform vec3 u_spot_position[NUM_SPOT_LIGHTS];
uniform vec3 u_spot_direction[NUM_SPOT_LIGHTS];        // V_light, unit cone axis
uniform vec3 u_spot_intensity[NUM_SPOT_LIGHTS];
uniform vec3 u_spot_attenuation[NUM_SPOT_LIGHTS];
uniform float u_spot_cos_cutoff[NUM_SPOT_LIGHTS];      // cos θ_l
uniform float u_spot_exponent[NUM_SPOT_LIGHTS];        // a_l
#endif

#if STAGE_TRANSPARENCY
#include "transparency_pars.glsl"
#endif
