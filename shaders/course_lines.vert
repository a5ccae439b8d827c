// course_lines.vert: lab 1's wireframe and points. a_pixel is the labs' integer pixel
// (int(u), int(v)) of an end point or vertex, made in numpy; u_pixel_to_ndc (numpy) puts
// it at the pixel's center.

uniform mat4 u_pixel_to_ndc;

in vec2 a_pixel;

void main() {
    gl_Position = u_pixel_to_ndc * vec4(a_pixel, 0.0, 1.0);
    gl_PointSize = 1.0;
}
