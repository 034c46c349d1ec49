in vec3 v_pos_view;
in vec3 v_normal_view;
in vec3 v_color;

layout(location = 0) out vec4 f_albedo;
layout(location = 1) out vec4 f_normal;   // view-space unit normal, w = 1 on geometry
layout(location = 2) out float f_depth;   // linear view depth, metres (> 0)

void main() {
    vec3 n = normalize(v_normal_view);
    // Seen from behind (camera inside a box, open meshes): the visible side faces us.
    if (!gl_FrontFacing) n = -n;
    f_albedo = vec4(v_color, 1.0);
    f_normal = vec4(n, 1.0);
    f_depth = -v_pos_view.z;
}
