// Flat shading: one evaluation per triangle, at its centroid P, with its face normal
// N = (P1 − P0) × (P2 − P0) / ‖…‖ (counter-clockwise winding faces outward).
#include "illuminate.glsl"

layout(triangles) in;
layout(triangle_strip, max_vertices = 3) out;

in vec3 v_position[];
flat out vec3 g_color;

void main() {
    vec3 P = (v_position[0] + v_position[1] + v_position[2]) / 3.0;
    vec3 e1 = v_position[1] - v_position[0];
    vec3 e2 = v_position[2] - v_position[0];
    // each edge over its largest component, so that neither the cross product nor the squares
    // below underflow or overflow at any scale (a repeated vertex: no area, no normal)
    float s1 = max(max(abs(e1.x), abs(e1.y)), abs(e1.z));
    float s2 = max(max(abs(e2.x), abs(e2.y)), abs(e2.z));
    if (s1 == 0.0 || s2 == 0.0) return;
    e1 /= s1;
    e2 /= s2;
    vec3 across = cross(e1, e2);
    float a2 = dot(across, across);
    // guard: a zero-area triangle covers no pixel, and has no normal (never NaN); zero area as
    // the oracle tests it, relative to the edges (sin of the angle ≤ 10⁻¹²), so at any scale
    if (a2 <= 1e-24 * dot(e1, e1) * dot(e2, e2)) return;
    vec3 N = across * inversesqrt(a2);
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
