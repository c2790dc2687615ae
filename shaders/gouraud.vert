// Gouraud shading: light each vertex with its own normal; the colour is interpolated
// (perspective-correctly, GLSL's default `smooth`).
#include "transform_pars.glsl"
#include "illuminate.glsl"

out vec3 v_color;

void main() {
    vec4 P = u_modelview * vec4(in_position, 1.0);
    v_color = illuminate(P.xyz, normalize(u_normal_matrix * in_normal));
    gl_Position = u_projection * P;
}
