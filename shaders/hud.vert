// HUD overlay: a textured quad covering the viewport, drawn from gl_VertexID alone
// (triangle strip of 4 vertices, no vertex buffer). v_uv has its origin bottom-left,
// matching a pygame Surface uploaded bottom row first.
out vec2 v_uv;
void main() {
    vec2 corner = vec2(float(gl_VertexID & 1), float((gl_VertexID >> 1) & 1));
    v_uv = corner;
    gl_Position = vec4(corner * 2.0 - 1.0, 0.0, 1.0);
}
