// Gouraud shading: light each vertex with its own normal; the colour is interpolated
// (perspective-correctly, GLSL's default `smooth`).
#include "transform_pars.glsl"
#include "illuminate.glsl"

out vec3 v_color;
#if STAGE_TRANSPARENCY
out vec3 v_color_back;   // lit with the normal turned round, for a transparent back face
#endif

void main() {
    vec4 P = u_modelview * vec4(in_position, 1.0);
    // a vertex has no triangle: a zero normal (one the mesh loader could not repair) stays
    // zero and lights nothing but the ambient term
    vec3 N = unit_normal(u_normal_matrix * in_normal);
    v_color = shade(P.xyz, N);
#if STAGE_TRANSPARENCY
    v_color_back = shade(P.xyz, -N);
#endif
    gl_Position = u_projection * P;
}
