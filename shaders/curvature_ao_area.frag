// Curvature AO's area estimator, the main pass (lib/area_horizon.glsl; docs/curvature-ao.md,
// "The area estimator"). Inputs: u_normal (G-buffer), u_level1.. (the nearest-surface pyramid).
// Output: RG32F (occlusion A, linear depth) for the resolve pass (INTERLEAVE = 1), or R16F A.
#include "lib/frame.glsl"
#include "lib/area_horizon.glsl"

#if INTERLEAVE
out vec2 out_ao;
#else
out float out_ao;
#endif

void main() {
    vec2 uv = gl_FragCoord.xy * u_viewport.zw;
#if INTERLEAVE
    out_ao = vec2(area_occlusion(uv), texture(u_normal, uv).w);
#else
    out_ao = area_occlusion(uv);
#endif
}
