// Depth peeling from the back, for the transparency stage without refraction. Each pass
// keeps, per pixel, the farthest transparent fragment in front of u_behind: the opaque
// surface's depth in the first pass, then the layer the pass before kept. A composite pass
// then lays that layer over what lies behind it, I = (1 − k_t) I_refl + k_t I_trans.
// The layers by facing (LAYERS_BY_FACING: convex glass apart on the screen) are kept by the
// depth test instead, and laid over the image as they are drawn, by the blend.
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
#include "transparency_pars.glsl"
#if LAYERS_BY_FACING
#include "lighting.glsl"
// transmit() by the blend (ONE, SRC1_COLOR): the image behind, I_trans, times this weight,
// plus the fragment's colour
layout(location = 0, index = 1) out vec4 f_weight;

vec3 layer_colour(vec3 I_refl) {
    f_weight = vec4(transmit(u_kt, vec3(0.0), vec3(1.0)), 0.0);   // k_t; the alpha stays 1
    return transmit(u_kt, I_refl, vec3(0.0));                      // (1 − k_t) I_refl
}
#else
uniform sampler2D u_behind;             // window depth: nothing at or behind it is peeled again
layout(location = 1) out vec4 f_layer;  // this layer's (k_t, window depth)

// This fragment lies behind the opaque surface, or in a layer already peeled. (Two
// transparent surfaces at exactly the same depth: the depth test kept the one drawn first.)
bool already_peeled() {
    return gl_FragCoord.z >= texelFetch(u_behind, ivec2(gl_FragCoord.xy), 0).r;
}

void write_layer() {
    f_layer = vec4(u_kt, gl_FragCoord.z);
}
#endif
#endif

#if !(STAGE_TRANSPARENCY && !STAGE_REFRACTION && LAYERS_BY_FACING)
vec3 layer_colour(vec3 I) {   // what a pass writes: the colour itself, but by facing
    return I;
}
#endif
