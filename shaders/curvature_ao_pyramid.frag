// One level of curvature AO's nearest-surface pyramid (curvature_ao with scale = area;
// docs/curvature-ao.md, "The area estimator"). Texel (i, j) of level L covers the full-resolution
// pixels [2^L i, 2^L (i + 1)) x [2^L j, 2^L (j + 1)) and holds the view position of the visible
// surface point nearest to the camera among them (the smallest linear depth), with w = 1, or 0
// everywhere when all of them are background. It is a point of the surface, not an average, so
// that a plane stays a plane and a sphere a sphere at every level; a linear fetch between texels
// mixes such points premultiplied by w (xyz / w is the mean of the valid ones, w their share).
// Input: u_source, the G-buffer's normal target (linear depth in w, 0 = background; FROM_GBUFFER
// = 1) or the level below (FROM_GBUFFER = 0). Output: RGBA32F (x, y, z, 1) or 0.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_source;

out vec4 out_point;

vec4 source_point(ivec2 q, ivec2 last) {
    q = min(q, last);  // odd sizes: the last row or column repeats
    vec4 t = texelFetch(u_source, q, 0);
#if FROM_GBUFFER
    if (!(t.w > 0.0)) return vec4(0.0);
    vec2 uv = (vec2(q) + 0.5) * u_viewport.zw;  // the full-resolution texel's centre
    return vec4(view_position(uv, t.w), 1.0);
#else
    return t;
#endif
}

void main() {
    ivec2 q = 2 * ivec2(gl_FragCoord.xy);
    ivec2 last = textureSize(u_source, 0) - 1;
    vec4 best = vec4(0.0);
    for (int k = 0; k < 4; ++k) {
        vec4 c = source_point(q + ivec2(k & 1, k >> 1), last);
        // nearest = the largest view z (z = -d); background (w = 0) never wins
        if (c.w > 0.0 && (best.w == 0.0 || c.z > best.z)) best = c;
    }
    out_point = best;
}
