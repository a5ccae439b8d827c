// mesh.frag: flat / Gouraud / Phong, texture, tangent-space normal map, specular map,
// shadow maps and the lights of docs/contract.md §8 (twin: cpu_raster.fragment.fragment).
// The SHADING_*, LIGHT_TYPE_* and SPECULAR_* values are #defines from rasterlab.enums
// (gpu_ref.shaders.assemble); SHADING, LIGHT_COUNT and SHADOW_COUNT pick the variant (see
// mesh.vert). Sampling (nearest or bilinear, repeat or clamp) is sampler
// state set by gpu_ref; the CPU twins are cpu_raster.shading.sample_nearest / _bilinear.

uniform int u_light_type[MAX_LIGHTS];
uniform vec3 u_light_direction[MAX_LIGHTS];
uniform vec3 u_light_position[MAX_LIGHTS];
uniform vec3 u_light_radiance[MAX_LIGHTS];
uniform vec3 u_light_attenuation[MAX_LIGHTS];
uniform int u_light_shadow[MAX_LIGHTS];      // its shadow map, -1: none
uniform int u_shadow_light[MAX_SHADOWS];     // the light of each map
uniform mat4 u_shadow_matrix[MAX_SHADOWS];   // world -> the light's clip space
uniform float u_shadow_size;                 // texels per side of a map
uniform float u_texel_depth;                 // rasterlab.shadow.texel_depth
uniform sampler2D u_shadow_maps;             // float32 depths, map j in rows j S .. j S + S - 1
uniform vec3 u_eye;
uniform int u_specular_model;
uniform vec3 u_ambient;         // the object's Ka times the scene's ambient
uniform vec3 u_color;
uniform vec3 u_ks;
uniform float u_ns;
uniform bool u_highlights;      // ks > 0
uniform bool u_has_texture;
uniform bool u_has_normal_map;
uniform bool u_has_specular_map;
uniform sampler2D u_texture;
uniform sampler2D u_normal_map;
uniform sampler2D u_specular_map;

#if MAPS
uniform int u_object;           // the object's index in the scene (Frame.object_id)
#endif

INTERP in vec2 v_uv;
INTERP in vec3 v_world;
flat in vec3 v_face_normal;
#if SHADING == SHADING_PHONG
INTERP in vec3 v_normal;
INTERP in vec4 v_tangent;
#elif SHADING == SHADING_FLAT
flat in vec3 v_face_center;
#else
INTERP in float v_diffuse[LIGHT_COUNT];
INTERP in vec3 v_specular;
#if SHADOW_COUNT > 0
INTERP in float v_shadow_specular[SHADOW_COUNT];
#endif
#if MAPS
INTERP in vec3 v_normal;        // Gouraud: only for the normal map of the Frame
#endif
#endif

layout(location = 0) out vec4 f_color;
#if MAPS
// the maps beside the color (docs/contract.md §11; twin: cpu_raster.maps.maps_part)
layout(location = 1) out int f_object;
layout(location = 2) out vec4 f_normal;  // the unit world-space shading normal, w = 1
#endif

// Shadow map j's factor at world point p: 1.0 lit (also outside the map), 0.0 in shadow.
// Twin: cpu_raster.shading.shadow_factor
float shadow_factor(int j, vec3 p, float bias) {
    vec3 c = shadow_coords(u_shadow_matrix[j], p, u_shadow_size);
    if (c.x >= 0.0 && c.y >= 0.0 && c.x < u_shadow_size && c.y < u_shadow_size) {
        int row = int(c.y) + j * int(u_shadow_size);
        return shadow_visible(c.z, bias, texelFetch(u_shadow_maps, ivec2(int(c.x), row), 0).r);
    }
    return 1.0;
}

// The sums over the lights of s_k L_k max(0, -n.l_k) (into diffuse) and s_k L_k spec_k
// (into specular) at p with normal n, s_k = vis[k] the shadow factors; unit: n is unit,
// else only its direction counts. Twin: cpu_raster.lights.light_sum
void light_sum(vec3 n, bool unit, vec3 p, float vis[LIGHT_COUNT], out vec3 diffuse,
               out vec3 specular) {
    diffuse = vec3(0.0);
    specular = vec3(0.0);
    vec3 nn = n;
    vec3 e = vec3(0.0);
    if (u_highlights) {
        if (!unit) {
            nn = normalize(n);
        }
        e = normalize(u_eye - p);
    }
    for (int k = 0; k < LIGHT_COUNT; ++k) {
        vec3 l = light_direction(u_light_type[k], u_light_direction[k], u_light_position[k], p);
        float a = u_light_type[k] == LIGHT_TYPE_POINT
            ? attenuation(u_light_attenuation[k],
                          light_distance(u_light_type[k], u_light_position[k], p))
            : 1.0;
        float i = clamp(unit ? lambert(n, l) : lambert_normalized(n, l), 0.0, 1.0) * a * vis[k];
        diffuse += u_light_radiance[k] * i;
        if (u_highlights) {
            specular += u_light_radiance[k]
                * (specular_term(u_specular_model, nn, l, e, u_ns) * a * vis[k]);
        }
    }
}

void main() {
    vec3 base = u_color;
    if (u_has_texture) {
        base = base * texture(u_texture, v_uv).rgb;
    }
    vec3 ks = u_ks;
    if (u_has_specular_map) {
        ks = ks * texture(u_specular_map, v_uv).rgb;
    }
    // the shadow maps at the pixel's world position, biased by its face's slope
    float vis[LIGHT_COUNT];
    for (int k = 0; k < LIGHT_COUNT; ++k) {
        vis[k] = 1.0;
    }
#if SHADOW_COUNT > 0
    for (int j = 0; j < SHADOW_COUNT; ++j) {
        int k = u_shadow_light[j];
        vis[k] = shadow_factor(j, v_world,
                               shadow_bias(v_face_normal, u_light_direction[k], u_texel_depth));
    }
#endif
    vec3 diffuse;
    vec3 specular;
    vec3 lit_normal;  // the normal the pixel is lit with (the Frame's normal)
#if SHADING == SHADING_FLAT
    lit_normal = v_face_normal;
    light_sum(v_face_normal, true, v_face_center, vis, diffuse, specular);
#elif SHADING == SHADING_GOURAUD
#if MAPS
    lit_normal = normalize(v_normal);
#endif
    diffuse = vec3(0.0);
    for (int k = 0; k < LIGHT_COUNT; ++k) {
        diffuse += u_light_radiance[k] * (clamp(v_diffuse[k], 0.0, 1.0) * vis[k]);
    }
    specular = v_specular;
#if SHADOW_COUNT > 0
    if (u_highlights) {
        for (int j = 0; j < SHADOW_COUNT; ++j) {
            int k = u_shadow_light[j];
            specular += u_light_radiance[k] * (v_shadow_specular[j] * vis[k]);
        }
    }
#endif
#else
    if (u_has_normal_map) {
        vec3 m = decode_normal(texture(u_normal_map, v_uv).rgb);
        vec3 n = perturb_normal(v_normal, v_tangent.xyz, v_tangent.w < 0.0 ? -1.0 : 1.0, m);
        lit_normal = n;
        light_sum(n, true, v_world, vis, diffuse, specular);
    } else {
#if MAPS
        lit_normal = normalize(v_normal);
#endif
        light_sum(v_normal, false, v_world, vis, diffuse, specular);
    }
#endif
    // alpha 1 marks coverage (the framebuffer is cleared with alpha 0)
    f_color = vec4(shade_lit(base, diffuse, ks * specular, u_ambient), 1.0);
#if MAPS
    f_object = u_object;
    f_normal = vec4(lit_normal, 1.0);
#endif
}
