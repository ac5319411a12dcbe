// Curvature AO's resolve pass (scale = area with interleave on): one axis of the separable
// [1 2 2 2 1] / 8 filter, which averages each 4-pixel period of the per-pixel azimuth turns
// (lib/area_horizon.glsl's 4x4 pattern) to the same value wherever the occlusion is smooth, so
// that the result holds 16 turns' samples and no pattern. Taps that are not on the centre's
// tangent plane (within u_tolerance pixel footprints per pixel of offset) take no part.
// BALANCE = 1: the filter holds the pattern's 4 phases along the axis at equal weight even where
// taps are rejected (a crease, a silhouette, a thin strip): the phase of k = -2 and +2 moves the
// weight of a rejected one to the other, and the phases of k = -1 and +1 fall back on the taps
// 4 pixels on, k = +3 and -3, so that a side of the centre alone still holds all 4 phases (with
// BALANCE = 0, the plain weights: a rejected tap's phase is missing from the mean, and the
// pattern shows through in 4-pixel blocks and streaks).
// Inputs: u_ao (RG32F: occlusion A, linear depth), u_normal (G-buffer, for the centre's normal),
// u_axis (1, 0) or (0, 1). Output: RG32F (A, depth) (FINAL = 0) or R16F A (FINAL = 1).
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;
uniform sampler2D u_normal;
uniform ivec2 u_axis;
uniform float u_tolerance;

#if FINAL
out float out_ao;
#else
out vec2 out_ao;
#endif

const float WEIGHTS[5] = float[5](1.0, 2.0, 2.0, 2.0, 1.0);

// The plane test's weight of the tap k pixels along the axis (0 for the background); its A in a.
float accept(ivec2 px, int k, ivec2 last, vec3 p, vec3 n, float tol, out float a) {
    ivec2 q = clamp(px + k * u_axis, ivec2(0), last);
    vec2 t = texelFetch(u_ao, q, 0).xy;
    a = t.x;
    if (!(t.y > 0.0)) return 0.0;  // background
    vec3 pq = view_position((vec2(q) + 0.5) * u_viewport.zw, t.y);
    float off = abs(dot(pq - p, n));
    return clamp(1.0 - off / (tol * float(abs(k)) + 1e-30), 0.0, 1.0);
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 last = ivec2(u_viewport.xy) - 1;
    vec4 centre = texelFetch(u_normal, px, 0);
    float d = centre.w;
    vec2 uv = gl_FragCoord.xy * u_viewport.zw;
    vec3 p = view_position(uv, d);
    float tol = u_tolerance * d / u_clip.z;  // world units per pixel of offset
    float sum = 0.0;
    float weight = 0.0;
#if BALANCE
    float a[7];
    float w[7];
    for (int k = -3; k <= 3; ++k) w[k + 3] = k == 0 ? 1.0 : accept(px, k, last, p, centre.xyz,
                                                                   tol, a[k + 3]);
    a[3] = texelFetch(u_ao, px, 0).x;
    // each phase's weight 2 of 8, as the plain filter's when every tap counts
    float pair = w[1] + w[5];
    float share = 2.0 * max(w[1], w[5]) / max(pair, 1e-30);  // k = -2, +2
    float e[7] = float[7](2.0 * (1.0 - w[4]) * w[0], share * w[1], 2.0 * w[2], 2.0,
                          2.0 * w[4], share * w[5], 2.0 * (1.0 - w[2]) * w[6]);
    for (int i = 0; i < 7; ++i) {
        sum += e[i] * a[i];
        weight += e[i];
    }
#else
    for (int k = -2; k <= 2; ++k) {
        ivec2 q = clamp(px + k * u_axis, ivec2(0), last);
        vec2 t = texelFetch(u_ao, q, 0).xy;
        if (!(t.y > 0.0)) continue;  // background
        vec3 pq = view_position((vec2(q) + 0.5) * u_viewport.zw, t.y);
        float off = abs(dot(pq - p, centre.xyz));
        float w = WEIGHTS[k + 2] * clamp(1.0 - off / (tol * float(abs(k)) + 1e-30), 0.0, 1.0);
        w = k == 0 ? WEIGHTS[2] : w;
        sum += w * t.x;
        weight += w;
    }
#endif
#if FINAL
    out_ao = sum / weight;
#else
    out_ao = vec2(sum / weight, d);
#endif
}
