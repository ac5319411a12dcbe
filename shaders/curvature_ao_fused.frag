// Curvature AO in one pass: the curvature pass and the occlusion pass fused, so the curvatures
// never leave registers (no RG32F target written and read back). Same estimator and model as
// curvature.frag + curvature_ao.frag (lib/curvature.glsl, lib/quadric_ao.glsl), same result.
// Inputs: u_depth, u_normal (G-buffer), u_radius_scale = radius x curvature_scale.
// Output: R16F occlusion A in [0, 1], 0 = open.
#include "lib/frame_uniforms.glsl"
#include "lib/curvature.glsl"
#include "lib/quadric_ao.glsl"

uniform float u_radius_scale;

out float out_ao;

void main() {
    vec2 k = principal_curvatures(gl_FragCoord.xy * u_viewport.zw);
    out_ao = quadric_occlusion(k * u_radius_scale);
}
