// course_lines.frag: the object's color (0..255), as it is.

uniform vec3 u_color;

out vec4 f_color;

void main() {
    f_color = vec4(u_color / 255.0, 1.0);
}
