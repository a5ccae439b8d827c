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

// color = clamp(base * (clamp(I, 0, 1) + ambient), 0, 1). Twin: cpu_raster.shading.shade
vec3 shade(vec3 base, float intensity, float ambient) {
    float k = clamp(intensity, 0.0, 1.0) + ambient;
    return clamp(base * k, 0.0, 1.0);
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
