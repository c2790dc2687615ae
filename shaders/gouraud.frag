// Gouraud shading: the interpolated vertex colour.
#include "peel.glsl"

in vec3 v_color;
#if STAGE_TRANSPARENCY
in vec3 v_color_back;
#endif
layout(location = 0) out vec4 f_color;

void main() {
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
#if !LAYERS_BY_FACING   // else the depth test did it: a discard would make it a late one
    if (already_peeled()) discard;
    write_layer();
#endif
#endif
#if STAGE_TRANSPARENCY
    f_color = vec4(layer_colour(gl_FrontFacing ? v_color : v_color_back), 1.0);
#else
    f_color = vec4(v_color, 1.0);
#endif
}
