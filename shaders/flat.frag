// Flat shading: the triangle's one colour.
#include "peel.glsl"

flat in vec3 g_color;
layout(location = 0) out vec4 f_color;

void main() {
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
    if (already_peeled()) discard;
    write_layer();
#endif
    f_color = vec4(g_color, 1.0);
}
