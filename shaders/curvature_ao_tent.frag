// Curvature AO's 2x2 resolve (scale = area, interleave 2x2): the 3x3 tent [1 2 1] x [1 2 1] / 16
// in four linear fetches, one at each corner of the pixel (each averages the 2x2 texels around
// it). It maps every 2x2 period of the per-pixel azimuth turns to the same value wherever the
// occlusion is smooth. The main pass wrote (A, 1) on geometry and the background is cleared to
// (0, 0), so the ratio of the two channels leaves the background out.
// Inputs: u_ao (RG16F (A, 1), LINEAR). Output: R16F occlusion A.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;

out float out_ao;

void main() {
    vec2 uv = gl_FragCoord.xy * u_viewport.zw;
    vec2 h = 0.5 * u_viewport.zw;
    vec2 t = texture(u_ao, uv + vec2(-h.x, -h.y)).xy + texture(u_ao, uv + vec2(h.x, -h.y)).xy
           + texture(u_ao, uv + vec2(-h.x, h.y)).xy + texture(u_ao, uv + vec2(h.x, h.y)).xy;
    out_ao = t.x / t.y;
}
