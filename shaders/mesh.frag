// mesh.frag: flat / Gouraud / Phong, texture and tangent-space normal map (docs/contract.md §4).
// The SHADING_* values are #defines from rasterlab.enums (gpu_ref.shaders.assemble).
// Sampling (nearest or bilinear, repeat or clamp) is sampler state set by gpu_ref; the
// CPU twins are cpu_raster.shading.sample_nearest / sample_bilinear.

uniform vec3 u_light;
uniform float u_ambient;
uniform vec3 u_color;
uniform int u_shading;          // SHADING_FLAT, SHADING_GOURAUD or SHADING_PHONG
uniform bool u_has_texture;
uniform bool u_has_normal_map;
uniform sampler2D u_texture;
uniform sampler2D u_normal_map;

INTERP in vec3 v_normal;
INTERP in vec2 v_uv;
INTERP in vec4 v_tangent;
INTERP in float v_intensity;
flat in vec3 v_face_normal;

out vec4 f_color;

void main() {
    vec3 base = u_color;
    if (u_has_texture) {
        base = base * texture(u_texture, v_uv).rgb;
    }
    float intensity;
    if (u_shading == SHADING_FLAT) {
        intensity = lambert(v_face_normal, u_light);
    } else if (u_shading == SHADING_GOURAUD) {
        intensity = v_intensity;
    } else if (u_has_normal_map) {
        vec3 m = decode_normal(texture(u_normal_map, v_uv).rgb);
        vec3 n = perturb_normal(v_normal, v_tangent.xyz, v_tangent.w < 0.0 ? -1.0 : 1.0, m);
        intensity = lambert(n, u_light);
    } else {
        intensity = lambert_normalized(v_normal, u_light);
    }
    // alpha 1 marks coverage (the framebuffer is cleared with alpha 0)
    f_color = vec4(shade(base, intensity, u_ambient), 1.0);
}
