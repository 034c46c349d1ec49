// A spotlight's bounding cone (unit cone around +z scaled to range R and radius
// R tan(outer)) placed at the light; drawn back faces only, see spotlights.py.
in vec3 in_position;
uniform mat4 u_model_view_proj;
void main() {
    gl_Position = u_model_view_proj * vec4(in_position, 1.0);
}
