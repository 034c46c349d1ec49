// Scene geometry from a spotlight's apex (depth only).
in vec3 in_position;
in vec3 i_min;
in vec3 i_max;
uniform mat4 u_light_view_proj;
void main() {
    vec3 world = i_min + (in_position + 0.5) * (i_max - i_min);
    gl_Position = u_light_view_proj * vec4(world, 1.0);
}
