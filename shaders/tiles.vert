// Screen tiles as plain triangles: in_px is a tile corner in pixels (origin bottom left,
// as gl_FragCoord), u_size the target's size. The one-pass lighting draws each group of
// tiles that share a set of lights with its own program (engine/gl/light_batch.py).
in vec2 in_px;
uniform vec2 u_size;
void main() {
    gl_Position = vec4(in_px / u_size * 2.0 - 1.0, 0.0, 1.0);
}
