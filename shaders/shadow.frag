// Depth only: the rasteriser writes gl_FragCoord.z (plus the slope-scaled polygon offset).
void main() {}
