// lighting.glsl: the lectures' lighting, shared by mesh.vert and mesh.frag.
// Every function here has a numpy/numba twin of the same name in cpu_raster/shading.py,
// and tests/gpu/test_twins.py holds each pair to each other on a grid of inputs.

// The diffuse term I = -(n . l) for unit n and unit light direction l (signed, unclamped).
// Twin: cpu_raster.shading.lambert
float lambert(vec3 n, vec3 l) {
    return -(n.x * l.x + n.y * l.y + n.z * l.z);
}

// The diffuse term of the direction of n (n need not be unit): lambert(normalize(n), l)
// computed as -(n . l) / |n|; 0 where n = 0. Twin: cpu_raster.shading.lambert_normalized
float lambert_normalized(vec3 n, vec3 l) {
    float s = length(n);
    return s > 0.0 ? lambert(n, l) / s : 0.0;
}

// A normal-map texel (rgb in 0..1) to a tangent-space vector. Twin: shading.decode_normal
vec3 decode_normal(vec3 texel) {
    return texel * 2.0 - 1.0;
}

// Tangent-space normal m through the TBN basis of interpolated n and t (Gram-Schmidt),
// B = cross(N, T) * handedness. Twin: cpu_raster.shading.perturb_normal
vec3 perturb_normal(vec3 n, vec3 t, float handedness, vec3 m) {
    vec3 nn = normalize(n);
    vec3 tt = normalize(t - nn * dot(nn, t));
    vec3 b = cross(nn, tt) * handedness;
    return normalize(tt * m.x + b * m.y + nn * m.z);
}

// ---- lights and materials (docs/contract.md section 8) ----

// A point light's factor 1 / (c + l d + q d^2), att = (c, l, q). Twin: shading.attenuation
float attenuation(vec3 att, float d) {
    return 1.0 / (att.x + att.y * d + att.z * d * d);
}

// The unit direction light travels at p: direction (directional), normalize(p - position)
// (point). Twin: cpu_raster.shading.light_direction
vec3 light_direction(int kind, vec3 direction, vec3 position, vec3 p) {
    return kind == LIGHT_TYPE_POINT ? normalize(p - position) : direction;
}

// |p - position| for a point light, 0 for a directional one. Twin: shading.light_distance
float light_distance(int kind, vec3 position, vec3 p) {
    return kind == LIGHT_TYPE_POINT ? length(p - position) : 0.0;
}

// Blinn: max(0, n.h)^ns, h = normalize(e - l); 0 where -n.l <= 0. Twin: shading.blinn
float blinn(vec3 n, vec3 l, vec3 e, float ns) {
    if (lambert(n, l) <= 0.0) {
        return 0.0;
    }
    float c = dot(n, normalize(e - l));
    return c > 0.0 ? pow(c, ns) : 0.0;
}

// Phong: max(0, r.e)^ns, r = reflect(l, n); 0 where -n.l <= 0. Twin: shading.phong_specular
float phong_specular(vec3 n, vec3 l, vec3 e, float ns) {
    float nl = dot(n, l);
    if (-nl <= 0.0) {
        return 0.0;
    }
    float c = dot(l - 2.0 * nl * n, e);
    return c > 0.0 ? pow(c, ns) : 0.0;
}

// blinn or phong_specular, as the model says. Twin: cpu_raster.shading.specular_term
float specular_term(int model, vec3 n, vec3 l, vec3 e, float ns) {
    return model == SPECULAR_PHONG ? phong_specular(n, l, e, ns) : blinn(n, l, e, ns);
}

// clamp(base * (diffuse + ambient) + specular, 0, 1). Twin: cpu_raster.shading.shade_lit
vec3 shade_lit(vec3 base, vec3 diffuse, vec3 specular, vec3 ambient) {
    return clamp(base * (diffuse + ambient) + specular, 0.0, 1.0);
}

// ---- shadow maps (docs/contract.md section 8, rasterlab.shadow) ----

// World point p in a shadow map: (x, y, depth), x and y in texels from the map's
// bottom-left corner, depth the window depth. m: the light's clip matrix (orthographic).
// Twin: cpu_raster.shading.shadow_coords
vec3 shadow_coords(mat4 m, vec3 p, float size) {
    vec4 q = m * vec4(p, 1.0);
    return vec3((q.x * 0.5 + 0.5) * size, (q.y * 0.5 + 0.5) * size, q.z * 0.5 + 0.5);
}

// The slope-scaled depth bias of a receiver with unit face normal n under a light of unit
// direction l: texel_depth (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE min(tan, SHADOW_MAX_SLOPE)).
// Twin: cpu_raster.shading.shadow_bias
float shadow_bias(vec3 n, vec3 l, float texel_depth) {
    float c = abs(n.x * l.x + n.y * l.y + n.z * l.z);
    float t = SHADOW_MAX_SLOPE;
    if (c > 0.0) {
        t = min(sqrt(max(1.0 - c * c, 0.0)) / c, SHADOW_MAX_SLOPE);
    }
    return texel_depth * (SHADOW_BIAS_CONSTANT + SHADOW_BIAS_SLOPE * t);
}

// 1.0 where a receiver at window depth `depth` is lit, 0.0 in shadow (depth - bias > stored).
// Twin: cpu_raster.shading.shadow_visible
float shadow_visible(float depth, float bias, float stored) {
    return depth - bias > stored ? 0.0 : 1.0;
}
