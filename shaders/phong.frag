// Phong shading: light every fragment with the interpolated, renormalised normal.
#include "illuminate.glsl"

in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;

void main() {
    // the triangle's own normal (its winding's, as flat shading uses), for where the
    // interpolated normal vanishes; derivatives are taken outside any branch
    vec3 across = cross(dFdx(v_position), dFdy(v_position));
    vec3 geometric = across * inversesqrt(max(dot(across, across), 1e-30)) * (gl_FrontFacing ? 1.0 : -1.0);
    f_color = vec4(illuminate(v_position, shading_normal(v_normal, geometric)), 1.0);
}
