// Declarations for the transparent objects' passes (STAGE_TRANSPARENCY).
uniform vec3 u_kt;             // k_t
uniform float u_eta;           // the material's index of refraction, η_r (η_i = 1 outside)
uniform mat3 u_eye_to_world;   // turns an eye-space direction into the world's
