// course.frag: the labs' flat / Gouraud / Phong intensity, the texel
// tex[int(h v), int(w u)] of the flipped texture, np.clip(...).astype(np.uint8); the
// depth is the screen-space interpolated camera z, mapped linearly into [0, 1].

uniform vec3 u_light;
uniform int u_shading;       // SHADING_FLAT, SHADING_GOURAUD or SHADING_PHONG
uniform vec3 u_color;        // 0..255
uniform bool u_has_texture;
uniform sampler2D u_texture; // rows bottom-up: row 0 = v 0 (the labs' flipped texture)
uniform vec2 u_depth;        // depth = (z - u_depth.x) * u_depth.y

noperspective in float v_z;
noperspective in vec3 v_normal;
noperspective in vec2 v_uv;
noperspective in float v_cos;
flat in vec3 v_face_normal;

out vec4 f_color;

void main() {
    gl_FragDepth = (v_z - u_depth.x) * u_depth.y;
    float intensity;
    if (u_shading == SHADING_FLAT) {
        intensity = -course_cos(v_face_normal, u_light, true);
    } else if (u_shading == SHADING_GOURAUD) {
        intensity = -v_cos;
    } else {
        intensity = -course_cos(v_normal, u_light, true);
    }
    vec3 value;
    if (u_has_texture) {
        ivec2 size = textureSize(u_texture, 0);
        int row = course_texel(float(size.y) * v_uv.y, size.y);
        int col = course_texel(float(size.x) * v_uv.x, size.x);
        vec3 texel = floor(texelFetch(u_texture, ivec2(col, row), 0).rgb * 255.0 + 0.5);
        value = texel * intensity * (u_color / 255.0);
    } else {
        value = intensity * u_color;
    }
    f_color = vec4(course_quantize(value, true) / 255.0, 1.0);
}
