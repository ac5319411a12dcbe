// GTAO's spatial denoiser, one pass: XeGTAO's edge-aware 3x3 filter with diagonals
// (XeGTAO_Denoise). The main pass's edge weights (left, right, top = +y, bottom; 1 = same
// surface) are made symmetric with the neighbours' weights back towards this pixel, raised a
// little where three or four edges close the pixel in (XeGTAO's leak: 0.5 (1.5 - Σ) / 1.5 when
// Σ < 1.5), and give the four side taps; a diagonal tap gets 0.425 times the two two-step paths
// to it. The centre weighs u_beta (β = 1.2 in the last pass, β / 5 before it).
// Inputs: u_ao (occlusion A), u_edges (RGBA8 edge weights), u_beta.
// Output: the weighted mean of A; 0 on the background (depth-tested away).
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_ao;
uniform sampler2D u_edges;
uniform float u_beta;

out float out_ao;

const float DIAGONAL = 0.85 * 0.5;
const float LEAK_THRESHOLD = 2.5;
const float LEAK_STRENGTH = 0.5;

float ao_at(ivec2 q) {
    return texelFetch(u_ao, q, 0).r;
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    ivec2 last = ivec2(u_viewport.xy) - 1;
    // Neighbours clamped to the screen: at a border the missing side is the pixel itself.
    int xl = max(px.x - 1, 0), xr = min(px.x + 1, last.x);
    int yt = min(px.y + 1, last.y), yb = max(px.y - 1, 0);

    vec4 edges = texelFetch(u_edges, px, 0);
    vec4 left = texelFetch(u_edges, ivec2(xl, px.y), 0);
    vec4 right = texelFetch(u_edges, ivec2(xr, px.y), 0);
    vec4 top = texelFetch(u_edges, ivec2(px.x, yt), 0);
    vec4 bottom = texelFetch(u_edges, ivec2(px.x, yb), 0);
    edges *= vec4(left.y, right.x, top.w, bottom.z);
    float edginess = clamp(4.0 - LEAK_THRESHOLD - dot(edges, vec4(1.0)), 0.0, 1.0)
        / (4.0 - LEAK_THRESHOLD) * LEAK_STRENGTH;
    edges = clamp(edges + edginess, 0.0, 1.0);

    float w_tl = DIAGONAL * (edges.x * left.z + edges.z * top.x);
    float w_tr = DIAGONAL * (edges.z * top.y + edges.y * right.z);
    float w_bl = DIAGONAL * (edges.w * bottom.x + edges.x * left.w);
    float w_br = DIAGONAL * (edges.y * right.w + edges.w * bottom.y);

    float sum = u_beta * ao_at(px)
        + edges.x * ao_at(ivec2(xl, px.y)) + edges.y * ao_at(ivec2(xr, px.y))
        + edges.z * ao_at(ivec2(px.x, yt)) + edges.w * ao_at(ivec2(px.x, yb))
        + w_tl * ao_at(ivec2(xl, yt)) + w_tr * ao_at(ivec2(xr, yt))
        + w_bl * ao_at(ivec2(xl, yb)) + w_br * ao_at(ivec2(xr, yb));
    float weight = u_beta + dot(edges, vec4(1.0)) + w_tl + w_tr + w_bl + w_br;
    out_ao = clamp(sum / weight, 0.0, 1.0);
}
