// Phong shading: pass the eye-space position and normal on for per-fragment lighting.
#include "transform_pars.glsl"
#include "lighting.glsl"

out vec3 v_position;
out vec3 v_normal;

void main() {
    vec4 P = u_modelview * vec4(in_position, 1.0);
    v_position = P.xyz;
    v_normal = unit_normal(u_normal_matrix * in_normal);   // interpolated, then renormalised
    gl_Position = u_projection * P;
}
