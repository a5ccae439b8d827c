// mesh.vert: world-space corners in, clip space out. The matrix is made in numpy
// (rasterlab.prepare: view_proj = proj @ view); GLSL only multiplies.
// INTERP is defined by gpu_ref as `smooth` (perspective-correct) or `noperspective` (affine);
// MAX_LIGHTS, LIGHT_TYPE_* and SPECULAR_* come from rasterlab (gpu_ref.shaders.assemble).

uniform mat4 u_view_proj;
uniform int u_shading;
uniform int u_light_count;
uniform int u_light_type[MAX_LIGHTS];
uniform vec3 u_light_direction[MAX_LIGHTS];
uniform vec3 u_light_position[MAX_LIGHTS];
uniform vec3 u_light_radiance[MAX_LIGHTS];
uniform vec3 u_light_attenuation[MAX_LIGHTS];
uniform int u_light_shadow[MAX_LIGHTS];      // its shadow map, -1: none
uniform vec3 u_eye;
uniform int u_specular_model;
uniform float u_ns;
uniform bool u_highlights;

in vec3 a_world;
in vec3 a_normal;
in vec2 a_uv;
in vec4 a_tangent;
in vec3 a_face_normal;
in vec3 a_face_center;

INTERP out vec3 v_normal;
INTERP out vec2 v_uv;
INTERP out vec4 v_tangent;
INTERP out vec3 v_world;
INTERP out float v_diffuse[MAX_LIGHTS];
INTERP out vec3 v_specular;
INTERP out float v_shadow_specular[MAX_SHADOWS];
flat out vec3 v_face_normal;
flat out vec3 v_face_center;

void main() {
    gl_Position = u_view_proj * vec4(a_world, 1.0);
    v_normal = a_normal;
    v_uv = a_uv;
    v_tangent = a_tangent;
    v_world = a_world;
    v_face_normal = a_face_normal;
    v_face_center = a_face_center;
    // Gouraud: per light the signed attenuated diffuse term at the corner (interpolated,
    // clamped in the fragment shader), the sum of the highlights of the lights without a
    // shadow map, and each shadowing light's a spec (shadowed per pixel)
    v_specular = vec3(0.0);
    for (int k = 0; k < MAX_LIGHTS; ++k) {
        v_diffuse[k] = 0.0;
    }
    for (int j = 0; j < MAX_SHADOWS; ++j) {
        v_shadow_specular[j] = 0.0;
    }
    if (u_shading == SHADING_GOURAUD) {
        vec3 n = normalize(a_normal);
        vec3 e = normalize(u_eye - a_world);
        for (int k = 0; k < u_light_count; ++k) {
            vec3 l = light_direction(u_light_type[k], u_light_direction[k], u_light_position[k],
                                     a_world);
            float a = u_light_type[k] == LIGHT_TYPE_POINT
                ? attenuation(u_light_attenuation[k],
                              light_distance(u_light_type[k], u_light_position[k], a_world))
                : 1.0;
            v_diffuse[k] = lambert(n, l) * a;
            if (u_highlights) {
                float h = specular_term(u_specular_model, n, l, e, u_ns) * a;
                if (u_light_shadow[k] >= 0) {
                    v_shadow_specular[u_light_shadow[k]] = h;
                } else {
                    v_specular += u_light_radiance[k] * h;
                }
            }
        }
    }
}
