// Curvature AO's resolve pass (scale = area with interleave on): one axis of the separable
// [1 2 2 2 1] / 8 filter, which averages each 4-pixel period of the per-pixel azimuth turns
// (lib/area_horizon.glsl's 4x4 pattern) to the same value wherever the occlusion is smooth, so
// that the result holds 16 turns' samples and no pattern. Taps that are not on the centre's
// tangent plane (within u_tolerance pixel footprints per pixel of offset) take no part.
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
#if FINAL
    out_ao = sum / weight;
#else
    out_ao = vec2(sum / weight, d);
#endif
}
