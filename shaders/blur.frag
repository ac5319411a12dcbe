// Cross-bilateral blur of occlusion along one axis (passes blur_h and blur_v), after the HBAO
// blur of nvpro-samples/gl_ssao (hbao_blur.frag.glsl): tap weights exp2(-r²/(2σ²) - x²) with
// σ = BLUR_RADIUS / 2 and x = sharpness (d_tap - d) / d on linear depth (relative, see
// effects/blur.py).
// Inputs: u_ao (occlusion A), u_depth (linear depth, 0 = background), u_axis ((1, 0) or
//   (0, 1)), u_sharpness.
// Output: the weighted mean of A over the taps on the same surface; 0 on the background.
// Defines: BLUR_RADIUS (taps on each side).
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;
uniform sampler2D u_depth;
uniform ivec2 u_axis;
uniform float u_sharpness;

out float out_ao;

const float SIGMA = float(BLUR_RADIUS) * 0.5;
const float FALLOFF = 1.0 / (2.0 * SIGMA * SIGMA);

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d = texelFetch(u_depth, px, 0).DEPTH_CHANNEL;
    if (d <= 0.0) {
        out_ao = 0.0;
        return;
    }
    ivec2 size = ivec2(u_viewport.xy);
    float k = u_sharpness / d;
    float sum = texelFetch(u_ao, px, 0).r;
    float weight = 1.0;
    for (int r = 1; r <= BLUR_RADIUS; ++r) {
        for (int side = -1; side <= 1; side += 2) {
            ivec2 q = px + u_axis * (side * r);
            if (any(lessThan(q, ivec2(0))) || any(greaterThanEqual(q, size))) {
                continue;
            }
            float dq = texelFetch(u_depth, q, 0).DEPTH_CHANNEL;
            float x = (dq - d) * k;
            // Background taps (dq = 0) take no part.
            float w = dq > 0.0 ? exp2(-float(r * r) * FALLOFF - x * x) : 0.0;
            sum += w * texelFetch(u_ao, q, 0).r;
            weight += w;
        }
    }
    out_ao = sum / weight;
}
