// One HUD tile (TILE x TILE window pixels, injected) per instance: a quad from
// gl_VertexID (triangle strip of 4), placed at its tile of the window, top row first.
in ivec2 in_tile;
uniform ivec2 u_window;
void main() {
    ivec2 corner = ivec2(gl_VertexID & 1, (gl_VertexID >> 1) & 1);
    vec2 px = min(vec2((in_tile + corner) * TILE), vec2(u_window));   // from the top left
    gl_Position = vec4(2.0 * px.x / float(u_window.x) - 1.0, 1.0 - 2.0 * px.y / float(u_window.y), 0.0, 1.0);
}
