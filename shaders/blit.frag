// Copies a texture onto the bound framebuffer, scaled to its viewport (window output).
uniform sampler2D u_src;
in vec2 v_uv;
out vec4 f_color;
void main() {
    f_color = texture(u_src, v_uv);
}
