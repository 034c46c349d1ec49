// HUD overlay and debug-view display, one program.
// u_mode 0: straight (non-premultiplied) RGBA of the HUD Surface, drawn with blend
//           SRC_ALPHA, ONE_MINUS_SRC_ALPHA over the final image;
//        1: a single-channel buffer (AO, linear depth) as grey, times u_scale;
//        2: a signed vector buffer (normals) mapped 0.5 + 0.5 * v;
//        3: an HDR light buffer (direct, volumetric) times u_scale, Reinhard-mapped;
//        4: a packed albedo (RenderSettings.albedo_in_depth: an RG32F texel,
//           common/albedo_depth.glsl), its colour. The texture is sampled nearest, so
//           the packed bits arrive as stored.
// u_shift 1: the light is in .gba (the reduced pipeline's effects values: AO, light rgb).
#include "common/albedo_depth.glsl"
uniform sampler2D u_hud;
uniform int u_shift;
uniform int u_mode;
uniform float u_scale;
in vec2 v_uv;
out vec4 f_color;
void main() {
    vec4 c = texture(u_hud, v_uv);
    if (u_shift != 0) c = vec4(c.gba, 1.0);
    if (u_mode == 1) {
        f_color = vec4(vec3(clamp(c.r * u_scale, 0.0, 1.0)), 1.0);
    } else if (u_mode == 2) {
        f_color = vec4(0.5 + 0.5 * c.rgb, 1.0);
    } else if (u_mode == 3) {
        vec3 x = max(c.rgb * u_scale, vec3(0.0));
        f_color = vec4(pow(x / (1.0 + x), vec3(1.0 / 2.2)), 1.0);
    } else if (u_mode == 4) {
        f_color = vec4(unpack_albedo(c.rg).rgb, 1.0);
    } else {
        f_color = c;
    }
}
