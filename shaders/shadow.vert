// shadow.vert: a shadow map's pass (docs/contract.md section 8): world corners into the
// light's orthographic clip space; the matrix is made in numpy (rasterlab.shadow).
uniform mat4 u_light_view_proj;

in vec3 a_world;

void main() {
    gl_Position = u_light_view_proj * vec4(a_world, 1.0);
}
