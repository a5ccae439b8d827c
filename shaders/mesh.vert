// mesh.vert: world-space corners in, clip space out. The matrix is made in numpy
// (rasterlab.prepare: view_proj = proj @ view); GLSL only multiplies.
// INTERP is defined by gpu_ref as `smooth` (perspective-correct) or `noperspective` (affine).

uniform mat4 u_view_proj;
uniform vec3 u_light;

in vec3 a_world;
in vec3 a_normal;
in vec2 a_uv;
in vec4 a_tangent;
in vec3 a_face_normal;

INTERP out vec3 v_normal;
INTERP out vec2 v_uv;
INTERP out vec4 v_tangent;
INTERP out float v_intensity;
flat out vec3 v_face_normal;

void main() {
    gl_Position = u_view_proj * vec4(a_world, 1.0);
    v_normal = a_normal;
    v_uv = a_uv;
    v_tangent = a_tangent;
    // Gouraud: the signed intensity at the corner, interpolated, clamped in shade()
    v_intensity = lambert(normalize(a_normal), u_light);
    v_face_normal = a_face_normal;
}
