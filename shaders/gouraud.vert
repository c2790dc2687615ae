// Gouraud shading: light each vertex with its own normal; the colour is interpolated
// (perspective-correctly, GLSL's default `smooth`).
#include "transform_pars.glsl"
#include "illuminate.glsl"

out vec3 v_color;

void main() {
    vec4 P = u_modelview * vec4(in_position, 1.0);
    // a vertex has no triangle: a zero normal (one the mesh loader could not repair) lights
    // nothing but the ambient term
    v_color = illuminate(P.xyz, shading_normal(u_normal_matrix * in_normal, vec3(0.0)));
    gl_Position = u_projection * P;
}
