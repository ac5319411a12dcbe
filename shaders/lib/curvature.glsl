// Screen-space principal curvatures from the G-buffer (shared by curvature.frag and
// curvature_ao_fused.frag; docs/curvature-ao.md, "The screen-space estimator").
// Input: u_normal, the G-buffer's (view-space unit normal, linear depth d) with d = 0 on the
// background (one fetch gives both), read through a NEAREST, clamp-to-border-0 sampler (effects/curvature.py binds it), so texels
// outside the frame read as background; u_depth_threshold in pixel footprints (d / focal px).
// Needs lib/frame_uniforms.glsl and the define NO_CURVATURE.
// Output of principal_curvatures(): (k_max, k_min) in 1/world units, positive = concave (the
// surface bends towards its normal), k_max >= k_min; (0, 0) on the background; NO_CURVATURE in
// both channels where some screen axis has no neighbour on the pixel's surface.
//
// Method. Per axis, the differences of view position and of normal across the pixel: central
// where both neighbours lie on its surface, one-sided where only one does (gl_ssao's
// min-difference idea). A neighbour q of p lies on p's surface when |(n_p + n_q).(q - p)|, the
// sum of their distances from each other's tangent planes, is within 2 x threshold footprints:
// blind to slope (a tilted plane gives 0), small across creases (the two distances have opposite
// signs there), large across steps and silhouettes. The differences then go through
// lib/shape_operator.glsl (the eigenvalues of the symmetrised 2x2 shape operator).
// 5 fetches, no matrix product, one division, one square root.
#include "lib/shape_operator.glsl"

uniform sampler2D u_normal;
uniform float u_depth_threshold;

// One axis: position and normal differences across the pixel (uv, view position p, normal n)
// along the texel offset uv_step, whose view ray (at depth 1) differs from the pixel's by
// ray_step. False when neither neighbour lies on the pixel's surface.
bool axis_difference(vec2 uv, vec2 uv_step, vec2 ray, vec2 ray_step, vec3 p, vec3 n,
                     float limit, out vec3 dp, out vec3 dn) {
    vec4 plus = texture(u_normal, uv + uv_step);    // (normal, linear depth)
    vec4 minus = texture(u_normal, uv - uv_step);
    float d_plus = plus.w;
    float d_minus = minus.w;
    vec3 n_plus = plus.xyz;
    vec3 n_minus = minus.xyz;
    vec3 to_plus = vec3((ray + ray_step) * d_plus, -d_plus) - p;
    vec3 from_minus = p - vec3((ray - ray_step) * d_minus, -d_minus);
    float w_plus = float(d_plus > 0.0 && abs(dot(n + n_plus, to_plus)) <= limit);
    float w_minus = float(d_minus > 0.0 && abs(dot(n + n_minus, from_minus)) <= limit);
    // Half each when both sides are valid (central difference), else the valid side alone.
    float both = 0.5 * w_plus * w_minus;
    float a_plus = w_plus - both;
    float a_minus = w_minus - both;
    dp = a_plus * to_plus + a_minus * from_minus;
    dn = a_plus * n_plus - a_minus * n_minus + (a_minus - a_plus) * n;
    return w_plus + w_minus > 0.0;
}

// At the pixel whose centre is uv.
vec2 principal_curvatures(vec2 uv) {
    vec4 centre = texture(u_normal, uv);
    float d = centre.w;
    vec3 n = centre.xyz;
    vec2 ray = uv * u_proj_info.xy + u_proj_info.zw;      // view position at depth 1
    vec2 ray_step = u_proj_info.xy * u_viewport.zw;       // its change per pixel
    vec3 p = vec3(ray * d, -d);
    float limit = 2.0 * u_depth_threshold * d / u_clip.z;
    vec3 dp_u, dp_v, dn_u, dn_v;
    bool ok = axis_difference(uv, vec2(u_viewport.z, 0.0), ray, vec2(ray_step.x, 0.0), p, n,
                              limit, dp_u, dn_u);
    ok = axis_difference(uv, vec2(0.0, u_viewport.w), ray, vec2(0.0, ray_step.y), p, n,
                         limit, dp_v, dn_v) && ok;
    // A pixel with no neighbour on its surface along some axis has no estimate.
    vec2 k = ok ? shape_operator_curvatures(n, dp_u, dp_v, dn_u, dn_v) : vec2(NO_CURVATURE);
    return d > 0.0 ? k : vec2(0.0);
}
