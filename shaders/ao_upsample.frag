// Half-resolution AO's depth-aware upsample (effects/half_resolution.py): for full-size pixel p,
// the four half-size texels around it, at the full-size pixels (2i, 2j) they sampled, weighted
// bilinearly by those positions and by max(0, 1 - x²), x = (d_i - d_p) / (u_tolerance d_p):
// taps within the relative depth tolerance of p count, more the closer they are (no
// transcendental per tap: this pass runs at full size); the tap of the nearest depth where no
// tap is on p's surface. Background taps (d = 0) take no part.
// Inputs: u_ao (half-size occlusion A), u_half_depth (half-size linear depth, R32F), u_depth
// (full-size linear depth in DEPTH_CHANNEL).
// Output: occlusion A at full size. Drawn depth-tested: only pixels with geometry are shaded.
#extension GL_ARB_texture_gather : require
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;
uniform sampler2D u_half_depth;
uniform sampler2D u_depth;
uniform float u_tolerance;

out float out_ao;

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d = texelFetch(u_depth, px, 0).DEPTH_CHANNEL;
    // Half texel i sits at full pixel 2i: p lies between i0 = p / 2 and i0 + 1, at t = (p & 1) / 2.
    ivec2 i0 = px >> 1;
    vec2 t = vec2(px & 1) * 0.5;
    // textureGather at the corner shared by texels i0 and i0 + 1 returns them as
    // (x: (0, 1), y: (1, 1), z: (1, 0), w: (0, 0)) offsets from i0.
    vec2 corner = (vec2(i0) + 1.0) / vec2(textureSize(u_ao, 0));
    vec4 ao = textureGather(u_ao, corner);
    vec4 dq = textureGather(u_half_depth, corner);
    vec4 bilinear = vec4((1.0 - t.x) * t.y, t.x * t.y, t.x * (1.0 - t.y),
                         (1.0 - t.x) * (1.0 - t.y));
    vec4 x = (dq - d) * (1.0 / (u_tolerance * d));
    vec4 w = bilinear * max(1.0 - x * x, 0.0) * step(1e-30, dq);
    float sum = dot(w, vec4(1.0));
    if (sum > 1e-4) {
        out_ao = dot(w, ao) / sum;
        return;
    }
    // Nearest depth: no tap is on this pixel's surface (background taps never win).
    vec4 gap = mix(vec4(1e30), abs(dq - d), step(1e-30, dq));
    float best = min(min(gap.x, gap.y), min(gap.z, gap.w));
    out_ao = gap.x == best ? ao.x : gap.y == best ? ao.y : gap.z == best ? ao.z : ao.w;
}
