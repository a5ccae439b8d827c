// mesh.vert: world-space corners in, clip space out. The matrix is made in numpy
// (rasterlab.prepare: view_proj = proj @ view); GLSL only multiplies.
// gpu_ref compiles one program per variant (gpu_ref.shaders.variant_defines):
//   INTERP        `smooth` (perspective-correct) or `noperspective` (affine)
//   SHADING       SHADING_FLAT, SHADING_GOURAUD or SHADING_PHONG: the objects it draws
//   LIGHT_COUNT   1..MAX_LIGHTS, the scene's lights
//   SHADOW_COUNT  0..MAX_SHADOWS, its shadow maps
//   MAPS          1: also write the object id and the shading normal (mesh.frag), 0: not
// so that each program carries only its mode's varyings and loops of constant length.
// MAX_LIGHTS, LIGHT_TYPE_* and SPECULAR_* come from rasterlab (gpu_ref.shaders.assemble).

uniform mat4 u_view_proj;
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

INTERP out vec2 v_uv;
INTERP out vec3 v_world;
flat out vec3 v_face_normal;
#if SHADING == SHADING_PHONG
INTERP out vec3 v_normal;
INTERP out vec4 v_tangent;
#elif SHADING == SHADING_FLAT
flat out vec3 v_face_center;
#else
INTERP out float v_diffuse[LIGHT_COUNT];
INTERP out vec3 v_specular;
#if SHADOW_COUNT > 0
INTERP out float v_shadow_specular[SHADOW_COUNT];
#endif
#if MAPS
INTERP out vec3 v_normal;
#endif
#endif

void main() {
    gl_Position = u_view_proj * vec4(a_world, 1.0);
    v_uv = a_uv;
    v_world = a_world;
    v_face_normal = a_face_normal;
#if SHADING == SHADING_PHONG
    v_normal = a_normal;
    v_tangent = a_tangent;
#elif SHADING == SHADING_FLAT
    v_face_center = a_face_center;
#else
#if MAPS
    v_normal = a_normal;
#endif
    // Gouraud: per light the signed attenuated diffuse term at the corner (interpolated,
    // clamped in the fragment shader), the sum of the highlights of the lights without a
    // shadow map, and each shadowing light's a spec (shadowed per pixel)
    v_specular = vec3(0.0);
#if SHADOW_COUNT > 0
    for (int j = 0; j < SHADOW_COUNT; ++j) {
        v_shadow_specular[j] = 0.0;
    }
#endif
    vec3 n = normalize(a_normal);
    vec3 e = normalize(u_eye - a_world);
    for (int k = 0; k < LIGHT_COUNT; ++k) {
        vec3 l = light_direction(u_light_type[k], u_light_direction[k], u_light_position[k],
                                 a_world);
        float a = u_light_type[k] == LIGHT_TYPE_POINT
            ? attenuation(u_light_attenuation[k],
                          light_distance(u_light_type[k], u_light_position[k], a_world))
            : 1.0;
        v_diffuse[k] = lambert(n, l) * a;
        if (u_highlights) {
            float h = specular_term(u_specular_model, n, l, e, u_ns) * a;
#if SHADOW_COUNT > 0
            if (u_light_shadow[k] >= 0) {
                for (int j = 0; j < SHADOW_COUNT; ++j) {
                    if (j == u_light_shadow[k]) {
                        v_shadow_specular[j] = h;
                    }
                }
            } else {
                v_specular += u_light_radiance[k] * h;
            }
#else
            v_specular += u_light_radiance[k] * h;
#endif
        }
    }
#endif
}
