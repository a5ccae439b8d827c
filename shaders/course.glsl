// course.glsl: the functions of the course mode (docs/contract.md section 7). Each has a
// numba twin of the same name in cpu_raster/course.py (tests/gpu/test_course_twins.py).

// cos(n, l) = (n . l) / (|n| |l|), the lecture's l.n / (||l|| ||n||); without normalized
// just n . l
float course_cos(vec3 n, vec3 l, bool normalized) {
    float d = n.x * l.x + n.y * l.y + n.z * l.z;
    if (!normalized) {
        return d;
    }
    float s = sqrt(n.x * n.x + n.y * n.y + n.z * n.z) * sqrt(l.x * l.x + l.y * l.y + l.z * l.z);
    return s > 0.0 ? d / s : 0.0;  // a zero normal (degenerate triangle): unlit
}

// the texel index of s along an axis of n texels: int() truncates toward 0, then clamped
int course_texel(float s, int n) {
    if (isnan(s)) {
        return 0;
    }
    s = clamp(s, -1.0, float(n));
    return clamp(int(s), 0, n - 1);
}

// a color channel value to 8 bits: np.clip(value, 0, 255).astype(np.uint8), as a float
// 0..255 (truncation); without clamp_it the uint8 wrap-around int(value) mod 256
vec3 course_quantize(vec3 value, bool clamp_it) {
    vec3 r;
    for (int k = 0; k < 3; ++k) {
        float v = value[k];
        if (isnan(v)) {
            r[k] = 0.0;
        } else if (clamp_it) {
            r[k] = float(int(clamp(v, 0.0, 255.0)));
        } else {
            r[k] = float(int(clamp(v, -2.0e9, 2.0e9)) & 255);
        }
    }
    return r;
}
