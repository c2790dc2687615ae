// Flat shading: the triangle's one colour.
#include "peel.glsl"

flat in vec3 g_color;
layout(location = 0) out vec4 f_color;

void main() {
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
#if !LAYERS_BY_FACING   // else the depth test did it: a discard would make it a late one
    if (already_peeled()) discard;
    write_layer();
#endif
#endif
    f_color = vec4(layer_colour(g_color), 1.0);
}
