// Temporal accumulation of occlusion (effects/temporal.py): the current frame's A blended into
// the history reprojected by the motion vectors, with the history rejected where the surface
// was not visible in the previous frame and clamped to the current neighbourhood.
//
// Reprojection: the point this pixel shows was at p' = gl_FragCoord.xy - motion.xy (pixels) in
// the previous frame, at linear depth motion.z. With MOTION_FROM_DEPTH (a static scene: only
// the camera moves) the motion is not read from the G-buffer but computed here from the depth
// and the previous view-projection, as engines do for static geometry; otherwise u_motion holds
// it (camera and skinned or morphed surfaces). The history is read at p' with the texture
// unit's bilinear filter (one fetch: A, frames and the depth they were made at, each filtered)
// and kept only if it shows the same surface: the filtered previous depth within
// u_depth_tolerance x the expected depth plus 1.5 x the depth change of one pixel's step here
// (the larger screen derivative of the depth, capped at a slope of MAX_SLOPE). Next to a depth
// step the filter mixes the two surfaces' depths, so the history is rejected there too; a
// disocclusion, or a point that was off the screen, has none.
//
// Blend: out = mix(history, A, alpha) with alpha = max(1 / frames, u_blend): the mean of the
// frames so far until 1 / frames reaches the declared blend factor, then an exponential moving
// average (the current frame's weight u_blend). frames (1 .. 255) is kept in the history's y.
// Without a valid history alpha = 1: the output is the current A, bit for bit.
// Clamping (CLAMP 1): the history is first clamped to [min, max] of the current A over the
// 3x3 pixels around this one (the background's 0 included), which bounds ghosting where the AO
// changed.
//
// Inputs: u_ao (current A), u_depth (linear depth in its DEPTH_CHANNEL), u_motion (unless
//   MOTION_FROM_DEPTH), u_history (previous (A, frames, linear depth)), u_history_valid (0: no
//   previous frame), u_blend, u_depth_tolerance.
// Output: (A, frames, linear depth, 0): the new history and, in x, this frame's AO.
//   Depth-tested: the background keeps 0.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;
uniform sampler2D u_depth;
#if MOTION_FROM_DEPTH == 0
uniform sampler2D u_motion;
#endif
uniform sampler2D u_history;
uniform float u_history_valid;
uniform float u_blend;
uniform float u_depth_tolerance;

out vec4 out_history;

const float MAX_FRAMES = 255.0;
const float MAX_SLOPE = 8.0;  // tan of the steepest slope whose depth change a tap may have

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d = texelFetch(u_depth, px, 0).DEPTH_CHANNEL;
    float a = texelFetch(u_ao, px, 0).r;
    // The depth change of one pixel's step on this surface (a 2x2 quad's derivative: on a
    // silhouette it is that of the depth step, hence the cap).
    float step_d = min(max(abs(dFdx(d)), abs(dFdy(d))), MAX_SLOPE * d / u_clip.z);

    vec2 history = vec2(0.0);
    bool kept = false;
    if (u_history_valid > 0.5) {
        vec3 p = view_position(gl_FragCoord.xy * u_viewport.zw, d);
#if MOTION_FROM_DEPTH == 1
        vec4 prev_clip = u_prev_view_proj * (u_inv_view * vec4(p, 1.0));
        vec2 prev_px = (prev_clip.xy / prev_clip.w * 0.5 + 0.5) * u_viewport.xy;
        float prev_d = prev_clip.w;
#else
        vec4 motion = texelFetch(u_motion, px, 0);
        vec2 prev_px = gl_FragCoord.xy - motion.xy;
        float prev_d = motion.z;
#endif
        float tolerance = prev_d * u_depth_tolerance + 1.5 * step_d * prev_d / d;
        // on the screen: the centres of the border texels (the filter would clamp beyond)
        if (all(greaterThanEqual(prev_px, vec2(0.5)))
                && all(lessThanEqual(prev_px, u_viewport.xy - 0.5))) {
            vec3 h = texture(u_history, prev_px * u_viewport.zw).xyz;
            kept = abs(h.z - prev_d) <= tolerance;
            history = h.xy;
        }
    }
    if (!kept) {
        out_history = vec4(a, 1.0, d, 0.0);  // no history: this frame alone
        return;
    }
    float h = history.x;
#if CLAMP == 1
    ivec2 last = ivec2(u_viewport.xy) - 1;
    float lo = a, hi = a;
    for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
            float aq = texelFetch(u_ao, clamp(px + ivec2(i, j), ivec2(0), last), 0).r;
            lo = min(lo, aq);
            hi = max(hi, aq);
        }
    }
    h = clamp(h, lo, hi);
#endif
    float frames = min(floor(history.y + 0.5) + 1.0, MAX_FRAMES);
    float alpha = max(1.0 / frames, u_blend);
    out_history = vec4(mix(h, a, alpha), frames, d, 0.0);
}
