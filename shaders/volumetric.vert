// Bounding volume of one spotlight (engine.gl.geometry.cone_volume: unit cone around +z,
// apex at the origin) scaled to (R tan(outer), R tan(outer), R) and placed at the
// light, or, with u_fullscreen, one triangle over the whole screen (camera inside or
// right next to the volume, where the near plane could clip the back faces).
#include "common/cone.glsl"

in vec3 in_position;
uniform mat4 u_view_proj;
uniform vec3 u_light_pos;     // world
uniform vec3 u_light_axis;    // world, unit
uniform vec3 u_volume_scale;
uniform int u_fullscreen;

void main() {
    if (u_fullscreen != 0) {
        gl_Position = vec4(in_position.xy, 0.0, 1.0);
        return;
    }
    // local = B (x - p) with B orthonormal, so x = p + B^T local.
    mat3 B = cone_basis(u_light_axis);
    vec3 world = u_light_pos + transpose(B) * (in_position * u_volume_scale);
    gl_Position = u_view_proj * vec4(world, 1.0);
}
