// shadow.frag: stores the window depth of the nearest caster (the depth test keeps it) in a
// float32 color texture that mesh.frag reads with texelFetch.
out vec4 f_depth;

void main() {
    f_depth = vec4(gl_FragCoord.z, 0.0, 0.0, 1.0);
}
