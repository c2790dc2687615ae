// Phong shading: light every fragment with the interpolated, renormalised normal.
#include "illuminate.glsl"

in vec3 v_position;
in vec3 v_normal;
out vec4 f_color;

void main() {
    f_color = vec4(illuminate(v_position, normalize(v_normal)), 1.0);
}
