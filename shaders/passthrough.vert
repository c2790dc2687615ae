// The benchmark's baseline: transform only, no lighting.
#include "transform_pars.glsl"

void main() {
    gl_Position = u_projection * (u_modelview * vec4(in_position, 1.0));
}
