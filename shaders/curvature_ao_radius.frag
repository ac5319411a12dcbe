// Curvature AO at the scale of the radius, in one pass: the curvature of the visible surface
// measured between the pixel and points at the radius's footprint, and the occlusion of its
// horizons (lib/radius_curvature.glsl; docs/curvature-ao.md, "The radius-scale estimator").
// Inputs: u_normal (G-buffer: view-space normal, linear depth in w). Output: R16F occlusion A in
// [0, 1], 0 = open.
#include "lib/frame_uniforms.glsl"
#include "lib/radius_curvature.glsl"

out float out_ao;

void main() {
    out_ao = radius_occlusion(gl_FragCoord.xy * u_viewport.zw);
}
