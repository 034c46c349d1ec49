// A HUD pixel 1:1 from the tile texture, whose rows are the Surface's, top row first
// (the texture swizzle maps the Surface's byte order to RGBA). Straight alpha.
uniform sampler2D u_hud;
uniform ivec2 u_window;
out vec4 f_color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    f_color = texelFetch(u_hud, ivec2(p.x, u_window.y - 1 - p.y), 0);
}
