// Phong shading: light every fragment with the interpolated, renormalised normal.
#include "illuminate.glsl"
#include "peel.glsl"

in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 f_color;

void main() {
    // the triangle's own normal (its winding's, as flat shading uses), for where the
    // interpolated normal vanishes; derivatives are taken outside any branch. They grow
    // with |P|: divided by it, their cross product stays far above the guard's 10⁻³⁰ in a
    // scene of any size (10⁻⁹ across, it fell below, and the normal was not a unit vector)
    float per_length = inversesqrt(dot(v_position, v_position));
    vec3 across = cross(dFdx(v_position) * per_length, dFdy(v_position) * per_length);
    vec3 geometric = across * inversesqrt(max(dot(across, across), 1e-30)) * (gl_FrontFacing ? 1.0 : -1.0);
    vec3 N = shading_normal(v_normal, geometric);
#if STAGE_TRANSPARENCY
    if (!gl_FrontFacing) N = -N;   // a transparent back face is lit from the viewer's side
#endif
#if STAGE_TRANSPARENCY && !STAGE_REFRACTION
#if !LAYERS_BY_FACING   // else the depth test did it: a discard would make it a late one
    if (already_peeled()) discard;
    write_layer();
#endif
#endif
    f_color = vec4(layer_colour(shade(v_position, N)), 1.0);
}
