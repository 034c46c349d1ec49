// One triangle covering the screen; fragment shaders use gl_FragCoord / v_uv.
// FULLSCREEN_Z: its NDC depth (1: the far end, for draws depth-tested against a mask).
#ifndef FULLSCREEN_Z
#define FULLSCREEN_Z 0.0
#endif
in vec2 in_ndc;
out vec2 v_uv;
void main() {
    v_uv = in_ndc * 0.5 + 0.5;
    gl_Position = vec4(in_ndc, FULLSCREEN_Z, 1.0);
}
