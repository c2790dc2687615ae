// The live window's light markers: lines in world space, drawn with the scene's camera.
#include "transform_pars.glsl"

void main() {
    gl_Position = u_projection * (u_modelview * vec4(in_position, 1.0));
}
