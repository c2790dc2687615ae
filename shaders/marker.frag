uniform vec3 u_colour;
layout(location = 0) out vec4 f_color;

void main() {
    f_color = vec4(u_colour, 1.0);
}
