// The display transform (lighting_demo/display.py is its twin on the CPU): the linear image
// times 2^exposure, clamped to [0, 1], then shown as it is or sRGB-encoded.
uniform sampler2D u_image;          // the render's linear intensities
uniform float u_exposure_scale;     // 2^exposure
uniform bool u_srgb;
layout(location = 0) out vec4 f_color;

// IEC 61966-2-1: 12.92 x up to 0.0031308, 1.055 x^(1/2.4) − 0.055 above (pow(0, y > 0) = 0
// is defined, and the bvec mix selects, so the unused side never reaches the result)
vec3 srgb_encode(vec3 x) {
    return mix(12.92 * x, 1.055 * pow(x, vec3(1.0 / 2.4)) - 0.055,
               greaterThan(x, vec3(0.0031308)));
}

void main() {
    vec3 shown = clamp(texelFetch(u_image, ivec2(gl_FragCoord.xy), 0).rgb * u_exposure_scale,
                       0.0, 1.0);
    f_color = vec4(u_srgb ? srgb_encode(shown) : shown, 1.0);
}
