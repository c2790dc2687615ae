// Copy the composited image into the render target, with the nearest surface's depth.
// Outside the rectangle of the peel and composite passes the opaque pass's image is the
// whole picture (the composite passes leave the rest of their textures unwritten).
uniform sampler2D u_image;
uniform sampler2D u_behind;
uniform sampler2D u_opaque_image;
uniform sampler2D u_opaque_depth;
uniform ivec4 u_rectangle;          // (x₀, y₀, x₁, y₁): x₀ ≤ x < x₁, y₀ ≤ y < y₁
layout(location = 0) out vec4 f_color;

void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    bool peeled = all(greaterThanEqual(p, u_rectangle.xy)) && all(lessThan(p, u_rectangle.zw));
    f_color = peeled ? texelFetch(u_image, p, 0) : texelFetch(u_opaque_image, p, 0);
    gl_FragDepth = peeled ? texelFetch(u_behind, p, 0).r : texelFetch(u_opaque_depth, p, 0).r;
}
