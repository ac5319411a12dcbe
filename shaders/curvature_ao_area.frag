// Curvature AO's area estimator, the main pass (lib/area_horizon.glsl; docs/curvature-ao.md,
// "The area estimator"). Inputs: u_normal (G-buffer), u_level1.. (the nearest-surface pyramid).
// Output, by TILE: 1, R16F occlusion A; 2, RG16F (A, 1) for the tent resolve (the background,
// cleared to 0, then takes no part in a linear fetch); 4, RG32F (A, linear depth) for the
// separable resolve.
#include "lib/frame_uniforms.glsl"
#include "lib/area_horizon.glsl"

#if TILE > 1
out vec2 out_ao;
#else
out float out_ao;
#endif

void main() {
    vec2 uv = gl_FragCoord.xy * u_viewport.zw;
#if TILE == 4
    out_ao = vec2(area_occlusion(uv), texture(u_normal, uv).w);
#elif TILE == 2
    out_ao = vec2(area_occlusion(uv), 1.0);
#else
    out_ao = area_occlusion(uv);
#endif
}
