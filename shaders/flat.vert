// Flat shading: only positions here; the geometry stage lights each triangle once.
#include "transform_pars.glsl"

out vec3 v_position;

void main() {
    vec4 P = u_modelview * vec4(in_position, 1.0);
    v_position = P.xyz;
    gl_Position = u_projection * P;
}
