// Half-resolution AO's downsample (effects/half_resolution.py): per half-size pixel (i, j), the
// G-buffer of the full-size pixel (2i, 2j), a point sample (one real surface point and its own
// normal), and the half-size depth attachment the AO passes test against.
// Inputs: u_depth (full-size linear depth in DEPTH_CHANNEL, 0 = background), u_normal (with
// WRITE_NORMAL: the full-size normal target, copied as it is: RGBA32F with the depth in w, or
// RGBA16F). Outputs: WRITE_NORMAL at 0, the R32F linear depth at DEPTH_LOCATION; gl_FragDepth
// 0 on geometry, 1 on the background.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;

#ifndef DEPTH_LOCATION
#define DEPTH_LOCATION 0
#endif
#ifdef WRITE_NORMAL
layout(location = 0) out vec4 out_normal;
#endif
layout(location = DEPTH_LOCATION) out float out_depth;

void main() {
    ivec2 src = ivec2(gl_FragCoord.xy) * 2;
#ifdef DEPTH_IN_NORMAL  // the RGBA32F normal with the depth in w: one fetch for both
    vec4 normal = texelFetch(u_normal, src, 0);
    float d = normal.w;
#else
    float d = texelFetch(u_depth, src, 0).DEPTH_CHANNEL;
#ifdef WRITE_NORMAL
    vec4 normal = texelFetch(u_normal, src, 0);
#endif
#endif
#ifdef WRITE_NORMAL
    out_normal = normal;
#endif
    out_depth = d;
    gl_FragDepth = d > 0.0 ? 0.0 : 1.0;
}
