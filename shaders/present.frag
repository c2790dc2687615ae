// Copy the composited image into the render target, with the nearest surface's depth.
uniform sampler2D u_image;
uniform sampler2D u_behind;
layout(location = 0) out vec4 f_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    f_color = texelFetch(u_image, p, 0);
    gl_FragDepth = texelFetch(u_behind, p, 0).r;
}
