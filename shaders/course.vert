// course.vert: camera-space corners in (the labs' v' = R v + t, made in numpy), clip space
// out through u_proj, the labs' u = fx x/z + cx, v = fy y/z + cy shifted by half a pixel
// (GL samples pixel centers, the labs integer pixels; made in numpy, GLSL only multiplies).
// Every attribute is noperspective: the labs interpolate in screen space.

uniform mat4 u_proj;
uniform vec3 u_light;

in vec3 a_pos;
in vec3 a_normal;
in vec2 a_uv;
in vec3 a_face_normal;

noperspective out float v_z;
noperspective out vec3 v_normal;
noperspective out vec2 v_uv;
noperspective out float v_cos;
flat out vec3 v_face_normal;

void main() {
    gl_Position = u_proj * vec4(a_pos, 1.0);
    v_z = a_pos.z;
    v_normal = a_normal;
    v_uv = a_uv;
    v_cos = course_cos(a_normal, u_light, true);  // Gouraud: I_i = cos(n_i, l)
    v_face_normal = a_face_normal;
}
