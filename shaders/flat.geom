// Flat shading: one evaluation per triangle, at its centroid P, with its face normal
// N = (P1 − P0) × (P2 − P0) / ‖…‖ (counter-clockwise winding faces outward).
#include "illuminate.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_position[];
flat out vec3 g_color;

void main() {
    vec3 P = (v_position[0] + v_position[1] + v_position[2]) / 3.0;
    vec3 across = cross(v_position[1] - v_position[0], v_position[2] - v_position[0]);
    if (dot(across, across) < 1e-30) return;   // guard: a zero-area triangle covers no pixel; no NaN normal
    vec3 N = across * inversesqrt(dot(across, across));
#if STAGE_TRANSPARENCY
    if (dot(N, P) > 0.0) N = -N;   // a transparent back face is lit from the viewer's side
#endif
    vec3 color = shade(P, N);
    for (int i = 0; i < 3; ++i) {
        g_color = color;
        gl_Position = gl_in[i].gl_Position;
        EmitVertex();
    }
    EndPrimitive();
}
