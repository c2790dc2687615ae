// Flat shading: the triangle's one colour.
flat in vec3 g_color;
out vec4 f_color;

void main() {
    f_color = vec4(g_color, 1.0);
}
