// Camera helpers shared by every screen-space pass.
// The G-buffer stores *linear* view depth d > 0 (metres), so a view-space position is
// rebuilt from the pixel's view ray scaled to z_view = -d. Going through the inverse
// projection keeps this right for any perspective (also off-centre) projection.

// View-space direction through NDC (x, y), scaled so that its z is -1.
vec3 camera_view_ray(vec2 ndc, mat4 inv_proj) {
    vec4 p = inv_proj * vec4(ndc, 1.0, 1.0);
    vec3 r = p.xyz / p.w;
    return r / -r.z;
}

// NDC of the centre of integer pixel px in a framebuffer of the given size.
vec2 camera_pixel_ndc(ivec2 px, vec2 size) {
    return (vec2(px) + 0.5) / size * 2.0 - 1.0;
}

// View-space position of pixel px whose linear depth is d.
vec3 camera_view_position(ivec2 px, float d, vec2 size, mat4 inv_proj) {
    return camera_view_ray(camera_pixel_ndc(px, size), inv_proj) * d;
}
