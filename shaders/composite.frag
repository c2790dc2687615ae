// Lay one peeled transparent layer over what lies behind it, the lecture's basic model:
//   I = (1 − k_t) I_refl + k_t I_trans
// Layers come back to front, so I_trans is the image so far: the opaque scene and the
// layers behind this one.
#include "lighting.glsl"

uniform sampler2D u_image;          // I_trans so far
uniform sampler2D u_behind;         // the window depth of what u_image shows
uniform sampler2D u_layer_colour;   // this layer's I_refl; alpha 1 where it has a fragment
uniform sampler2D u_layer;          // this layer's (k_t, window depth)
layout(location = 0) out vec4 f_color;
layout(location = 1) out float f_behind;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    vec4 I_refl = texelFetch(u_layer_colour, p, 0);
    vec4 layer = texelFetch(u_layer, p, 0);
    vec3 I_trans = texelFetch(u_image, p, 0).rgb;
    bool here = I_refl.a > 0.0;
    f_color = vec4(here ? transmit(layer.rgb, I_refl.rgb, I_trans) : I_trans, 1.0);
    f_behind = here ? layer.a : texelFetch(u_behind, p, 0).r;
}
