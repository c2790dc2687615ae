// The live window's overlay: its text image (row 0 at the bottom, as GL's), its corner at
// u_origin; the viewport is the image's rectangle, and blending lays it over the frame.
uniform sampler2D u_text;
uniform ivec2 u_origin;
layout(location = 0) out vec4 f_color;

void main() {
    f_color = texelFetch(u_text, ivec2(gl_FragCoord.xy) - u_origin, 0);
}
