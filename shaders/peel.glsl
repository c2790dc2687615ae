// Depth peeling from the back, for the transparency stage without refraction. Each pass
// keeps, per pixel, the farthest transparent fragment in front of u_behind: the opaque
// surface's depth in the first pass, then the layer the pass before kept. A composite pass
// then lays that layer over what lies behind it, I = (1 − k_t) I_refl + k_t I_trans.
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
#include "transparency_pars.glsl"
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
