// What the screen-space estimators that read the G-buffer's depth and normal share (SSAO, HBAO,
// GTAO): the pixel they shade, and the contrast of their result, ao_with_power(V, u_power)
// (lib/ao_power.glsl). Needs lib/frame_uniforms.glsl, the samplers u_depth (linear depth d,
// 0 = background) and u_normal (view-space normal; ao_pixel reads it) and the define
// DEPTH_CHANNEL (the channel of u_depth that holds the depth).
#include "lib/ao_power.glsl"

// This fragment's linear depth d (world units): false on the background (where A = 0).
bool ao_depth(out float d) {
    d = texelFetch(u_depth, ivec2(gl_FragCoord.xy), 0).DEPTH_CHANNEL;
    return d > 0.0;
}

// The shaded point of this fragment: false on the background; else its linear depth d, view
// position p and unit view-space normal n (the G-buffer's, which may face away from the eye at
// silhouettes). GTAO takes only ao_depth: it moves p towards the eye and may rebuild n from
// the depths.
bool ao_pixel(out float d, out vec3 p, out vec3 n) {
    if (!ao_depth(d)) {
        return false;
    }
    p = view_position(gl_FragCoord.xy * u_viewport.zw, d);
    n = normalize(texelFetch(u_normal, ivec2(gl_FragCoord.xy), 0).xyz);
    return true;
}
