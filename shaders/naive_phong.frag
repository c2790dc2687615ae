// The benchmark's second baseline: the lecture's sum for point lights written as one plain
// loop, I = k_a I_a + Σ_l I_l / (a0 + a1 d + a2 d²) [k_d (N·L) + k_s (V·R)^n_s], with no stage
// switches and no guards. Its time is what the lighting itself costs on this GPU; the real
// Phong variant is measured against it. Not the lecture's contract at the hard cases (0^0,
// d = 0, a degenerate normal), so it is never checked against the oracle.
in vec3 v_position;
in vec3 v_normal;
layout(location = 0) out vec4 f_color;

uniform vec3 u_Ia;
uniform vec3 u_ka;
uniform vec3 u_kd;
uniform vec3 u_ks;
uniform float u_ns;
uniform vec3 u_point_position[NUM_POINT_LIGHTS];
uniform vec3 u_point_intensity[NUM_POINT_LIGHTS];
uniform vec3 u_point_attenuation[NUM_POINT_LIGHTS];

void main() {
    vec3 N = normalize(v_normal);
    vec3 V = normalize(-v_position);
    vec3 I = u_ka * u_Ia;
    for (int i = 0; i < NUM_POINT_LIGHTS; ++i) {
        vec3 to_light = u_point_position[i] - v_position;
        float d = length(to_light);
        vec3 L = to_light / d;
        vec3 a = u_point_attenuation[i];
        float NoL = dot(N, L);
        float VoR = dot(V, 2.0 * NoL * N - L);
        vec3 bracket = u_kd * max(NoL, 0.0) + u_ks * pow(max(VoR, 0.0), u_ns) * step(0.0, NoL);
        I += u_point_intensity[i] / (a.x + a.y * d + a.z * d * d) * bracket;
    }
    f_color = vec4(I, 1.0);
}
