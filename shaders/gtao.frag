// GTAO: J. Jimenez, X.-C. Wu, A. Pesce, A. Jarabo, "Practical Realtime Strategies for Accurate
// Indirect Occlusion" (2016), Algorithm 1, as Intel's XeGTAO (XeGTAO_MainPass) implements it;
// MODE 1: the visibility bitmask of O. Therrien, Y. Levesque, G. Gilet, "Screen Space Indirect
// Lighting with Visibility Bitmask" (2023), with sectors of equal cosine weight.
//
// Angles in a slice are measured from the view vector v, positive towards the slice tangent s
// (the +dir side on the screen). With the normal projected into the slice at angle n and of
// length |n_p|, the cosine-weighted visibility of the arc [h0, h1] (h0 <= 0 <= h1) is
//   |n_p| (a(h0) + a(h1)),  a(h) = (cos n + 2 h sin n - cos(2h - n)) / 4,
// since d/dh (2h sin n - cos(2h - n)) / 4 = sin h cos(h - n): the cosine to the normal times the
// |sin h| of the slice's measure. The open hemisphere [n - π/2, n + π/2] gives |n_p| T,
// T = cos n + n sin n; the mean of |n_p| T over all slice angles is 1.
//
// Inputs: u_depth (linear depth, 0 = background), u_normal (view-space unit normal; not read
//   with NORMALS == 1),
//   u_noise (64x64 Hilbert tile: .x slice jitter, .y step jitter, .z sector-grid shift),
//   u_reach (radius x multiplier, world units), u_inv_falloff (1 / falloff length),
//   u_slab_radius (the bitmask's hard radius), u_depth_stretch (1 + thin occluder
//   compensation), u_thickness (world units: thickness x radius), u_power (final value power).
// Outputs: 0 = occlusion A = 1 - max(visibility^power, 0.03); with WRITE_EDGES 1 = the
//   denoiser's edge weights (left, right, top = +y, bottom); 0 on the background (depth-tested
//   away).
// Defines: MODE (0 horizon, 1 bitmask), NORMALS (0 G-buffer, 1 from depth), SLICES, STEPS
//   (samples per side), WRITE_EDGES (1 when the denoiser runs).
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2D u_noise;
uniform vec3 u_noise_offset;  // XeGTAO's frame-indexed noise: the tile + this, modulo 1
uniform float u_reach;
uniform float u_inv_falloff;
uniform float u_slab_radius;
uniform float u_depth_stretch;
uniform float u_thickness;
uniform float u_power;
#include "lib/ao_estimator.glsl"
#include "lib/horizon_march.glsl"

layout(location = 0) out float out_ao;
#if WRITE_EDGES == 1
layout(location = 1) out vec4 out_edges;
#endif

const float PI = 3.14159265359;
const float HALF_PI = 1.57079632679;
const int NOISE_TILE = 64;
const float MIN_OFFSET_PX = 1.3;  // XeGTAO's pixelTooCloseThreshold: no sample in the centre pixel
const float GOLDEN = 0.6180339887498949;  // the R1 sequence's step, for the per-step jitter
const float SECTORS = 32.0;
const float MAX_OCCLUSION = 0.97;  // XeGTAO keeps the visibility at 0.03 or more

// XeGTAO_CalculateEdges: per side 1 for the same surface, 0 across a depth edge. A neighbour's
// depth difference, or that difference less the opposite side's slope (so planes of any slope
// pass), against 1.1 % of the depth.
vec4 depth_edges(float d, vec4 lrtb) {
    vec4 e = lrtb - d;
    float slope_lr = (e.y - e.x) * 0.5;
    float slope_tb = (e.w - e.z) * 0.5;
    vec4 adjusted = e + vec4(slope_lr, -slope_lr, slope_tb, -slope_tb);
    e = min(abs(e), abs(adjusted));
    return clamp(1.25 - e / (d * 0.011), 0.0, 1.0);
}

uint popcount(uint x) {  // GLSL 3.30 has no bitCount
    x = x - ((x >> 1) & 0x55555555u);
    x = (x & 0x33333333u) + ((x >> 2) & 0x33333333u);
    x = (x + (x >> 4)) & 0x0F0F0F0Fu;
    return (x * 0x01010101u) >> 24;
}

// The sectors of a slice that the interval [lo, hi] of its weight fractions covers: those whose
// centres, shifted by `shift` in [-0.5, 0.5) sectors, lie in it. Over the shift, the expected
// count is exactly 32 (hi - lo): the paper floors the start and rounds the width up, marking
// every sector touched, which overcounts by up to a sector per sample.
uint sector_bits(float lo, float hi, float shift) {
    uint start = uint(clamp(floor(lo * SECTORS + 0.5 + shift), 0.0, SECTORS));
    uint count = uint(clamp(floor(hi * SECTORS + 0.5 + shift), 0.0, SECTORS)) - start;
    if (count == 0u) {
        return 0u;
    }
    return (count >= 32u ? 0xFFFFFFFFu : ((1u << count) - 1u)) << start;
}

vec3 g_p;  // the shaded point (view space), pulled towards the eye by 1e-5 of its depth
vec3 g_n;  // its unit normal
vec3 g_v;  // its view vector
// The slice: its normal angle n, cos n, sin n and 1 / |n_p|.
float g_slice_n;
float g_cos_n;
float g_sin_n;
float g_inv_n_proj;

// The elevation e of the offset u above the point's tangent plane, as (cos e, sin e) up to a
// common positive factor, on the side whose tangent direction is `tangent`. In the slice,
// sin e = n_p.u / |n_p| = n.u / |n_p| and cos e = tangent.u; XeGTAO measures cos h = v.u / |u|
// instead, which is the same for offsets in the slice. A sample on a texel centre lies off the
// slice by up to half a texel, and n.u stays exactly 0 for every point of the tangent plane
// while v.u does not: planes stay open (XeGTAO's snapped samples darken slopes).
vec2 elevation(vec3 u, vec3 tangent) {
    return vec2(dot(u, tangent), dot(u, g_n) * g_inv_n_proj);
}

// Whether the elevation `e` puts the sample on its own side of v in the slice (side sin h >= 0,
// sin h = (side cos n cos e + sin n sin e)): always so for a sample in the slice, since it is
// seen from the eye. A sample off the slice, where the slice runs nearly in the tangent plane
// (|n_p| small, at silhouettes), can land beyond v: it says nothing about this side's horizon.
bool on_its_side(vec2 e, float side) {
    return g_cos_n * e.x + side * g_sin_n * e.y >= 0.0;
}

#if MODE == 0
// XeGTAO's horizon update on one side (`side` +1 or -1): the sample's horizon cosine
// cos h = cos(n + side (π/2 - e)), blended towards the tangent plane's `low` by the falloff
// weight, raises the horizon `hc`.
void update_horizon(vec2 pos, float side, vec3 tangent, float low, inout float hc) {
    vec3 q;
    if (!scene_point(pos, q)) {  // the centre of the texel pos falls in, as XeGTAO samples it
        return;
    }
    vec3 delta = q - g_p;
    vec2 e = elevation(delta, tangent);
    if (!on_its_side(e, side)) {
        return;
    }
    float shc = (g_cos_n * e.y - side * g_sin_n * e.x) * inversesqrt(max(dot(e, e), 1e-30));
    // XeGTAO's thin occluder compensation stretches the depth (z) part of the falloff distance
    float reach = length(vec3(delta.xy, delta.z * u_depth_stretch));
    float weight = clamp((u_reach - reach) * u_inv_falloff, 0.0, 1.0);
    hc = max(hc, mix(low, shc, weight));
}
#else
float g_base;       // the weight a(n - π/2) of [n - π/2, 0]
float g_inv_total;  // 1 / T

// The slice's cumulative cosine weight, as a fraction of the open hemisphere's, at the slice
// angle h = n + side (π/2 - e) of the offset u: 0 at n - π/2, 1 at n + π/2, and
// (a(n - π/2) + sign(h) a(h)) / T between, a(h) being the weight between 0 and h on either side.
// cos(2h - n) = -(cos n cos 2e + side sin n sin 2e) needs no cosine; e is clamped to [0, π] (a
// point below the tangent plane is at its edge). False where u is not on its side.
bool weight_fraction(vec3 u, float side, vec3 tangent, out float fraction) {
    vec2 e = elevation(u, tangent);
    if (!on_its_side(e, side)) {
        return false;
    }
    e = e.y > 0.0 ? e * inversesqrt(max(dot(e, e), 1e-30)) : vec2(1.0, 0.0);
    float h = g_slice_n + side * (HALF_PI - atan(e.y, e.x));
    float cos_2h_n = -(g_cos_n * (e.x * e.x - e.y * e.y) + side * g_sin_n * 2.0 * e.x * e.y);
    float a = (g_cos_n + 2.0 * h * g_sin_n - cos_2h_n) * 0.25;
    fraction = (g_base + sign(h) * a) * g_inv_total;
    return true;
}

// The sectors covered by the slab of depth u_thickness behind the sample at `pos` (along its view
// ray, away from the eye), clipped to the ball of radius u_slab_radius around the point; the
// sector grid shifted by `shift` in [-0.5, 0.5) sectors.
uint slab_sectors(vec2 pos, float side, vec3 tangent, float shift) {
    vec3 q;
    if (!scene_point(pos, q)) {
        return 0u;
    }
    vec3 ray = normalize(q);
    vec3 f = q - g_p;
    // the slab's points f + t ray, t in [0, thickness], within the ball: |f + t ray|² <= R²
    float b = dot(f, ray);
    float disc = b * b - dot(f, f) + u_slab_radius * u_slab_radius;
    if (disc <= 0.0) {
        return 0u;
    }
    float root = sqrt(disc);
    float t0 = max(-b - root, 0.0);
    float t1 = min(-b + root, u_thickness);
    if (t0 >= t1) {
        return 0u;
    }
    float w0, w1;
    if (!weight_fraction(f + t0 * ray, side, tangent, w0)
            || !weight_fraction(f + t1 * ray, side, tangent, w1)) {
        return 0u;
    }
    return sector_bits(min(w0, w1), max(w0, w1), shift);
}
#endif

#if NORMALS == 1
vec3 safe_normalize(vec3 x) {
    return x * inversesqrt(max(dot(x, x), 1e-30));
}

// XeGTAO_CalculateNormal: the normal from the depths of the four neighbours, the mean of the
// four cross products of neighbouring directions, each weighted by how much both its sides are
// on the pixel's surface (the edge weights, + 0.01), turned towards the eye.
vec3 depth_normal(vec2 frag, float d, vec4 lrtb, vec4 edges) {
    vec3 c = view_position(frag * u_viewport.zw, d);
    vec3 l = safe_normalize(view_position((frag - vec2(1.0, 0.0)) * u_viewport.zw, lrtb.x) - c);
    vec3 r = safe_normalize(view_position((frag + vec2(1.0, 0.0)) * u_viewport.zw, lrtb.y) - c);
    vec3 t = safe_normalize(view_position((frag + vec2(0.0, 1.0)) * u_viewport.zw, lrtb.z) - c);
    vec3 b = safe_normalize(view_position((frag - vec2(0.0, 1.0)) * u_viewport.zw, lrtb.w) - c);
    vec4 accept = clamp(edges.xzyw * edges.zywx + 0.01, 0.0, 1.0);  // LT, TR, RB, BL
    vec3 n = accept.x * cross(t, l) + accept.y * cross(r, t) + accept.z * cross(b, r)
        + accept.w * cross(l, b);
    n = safe_normalize(n);
    return dot(n, c) > 0.0 ? -n : n;
}
#endif

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d;
    if (!ao_depth(d)) {
        out_ao = 0.0;
#if WRITE_EDGES == 1
        out_edges = vec4(0.0);
#endif
        return;
    }
#if WRITE_EDGES == 1 || NORMALS == 1
    ivec2 last = ivec2(u_viewport.xy) - 1;
    vec4 lrtb = vec4(texelFetch(u_depth, ivec2(max(px.x - 1, 0), px.y), 0).DEPTH_CHANNEL,
                     texelFetch(u_depth, ivec2(min(px.x + 1, last.x), px.y), 0).DEPTH_CHANNEL,
                     texelFetch(u_depth, ivec2(px.x, min(px.y + 1, last.y)), 0).DEPTH_CHANNEL,
                     texelFetch(u_depth, ivec2(px.x, max(px.y - 1, 0)), 0).DEPTH_CHANNEL);
    vec4 edges = depth_edges(d, lrtb);
#endif
#if WRITE_EDGES == 1
    out_edges = edges;
#endif

    // XeGTAO moves the centre towards the eye by 1e-5 of its depth (fp32 depths) against
    // rounding: samples on the point's own plane then lie just below its tangent plane.
    g_p = view_position(gl_FragCoord.xy * u_viewport.zw, d * 0.99999);
#if NORMALS == 1
    g_n = depth_normal(gl_FragCoord.xy, d, lrtb, edges);
#else
    g_n = normalize(texelFetch(u_normal, px, 0).xyz);
#endif
    MarchFrame frame = march_frame(g_p, d, u_reach);
    g_v = frame.v;

    vec3 noise = fract(texelFetch(u_noise, px % NOISE_TILE, 0).xyz + u_noise_offset);

    float visibility = 0.0;
    float open = 0.0;
    for (int slice = 0; slice < SLICES; ++slice) {
        float phi = PI * (float(slice) + noise.x) / float(SLICES);
        vec2 dir = vec2(cos(phi), sin(phi));
        // The slice (lib/horizon_march.glsl): s its unit vector perpendicular to v on the +dir
        // side, axis its normal.
        vec3 s = slice_tangent(frame, dir);
        vec3 axis = cross(s, g_v);
        vec3 n_proj = g_n - axis * dot(g_n, axis);
        float n_proj_len = length(n_proj);
        g_inv_n_proj = 1.0 / max(n_proj_len, 1e-4);
        g_cos_n = clamp(dot(n_proj, g_v) * g_inv_n_proj, 0.0, 1.0);
        g_slice_n = (dot(s, n_proj) < 0.0 ? -1.0 : 1.0) * acos(g_cos_n);
        g_sin_n = sin(g_slice_n);
        vec3 tangent = g_cos_n * s - g_sin_n * g_v;  // at angle n + π/2 (+dir side)
        float total = g_cos_n + g_slice_n * g_sin_n;  // T

        // Each side marches to where the ball leaves the slice on the screen, in pixels along
        // +dir and -dir.
        float march_pos = clamp(march_length(frame, s, dir), MIN_OFFSET_PX, frame.max_march);
        float march_neg = clamp(march_length(frame, -s, -dir), MIN_OFFSET_PX, frame.max_march);
        float min_pos = MIN_OFFSET_PX / march_pos;
        float min_neg = MIN_OFFSET_PX / march_neg;

#if MODE == 0
        float low_pos = -g_sin_n;  // cos(n + π/2): the tangent plane on the +dir side
        float low_neg = g_sin_n;   // cos(n - π/2)
        float hc_pos = low_pos;
        float hc_neg = low_neg;
#else
        g_base = ((g_slice_n - HALF_PI) * g_sin_n + g_cos_n) * 0.5;
        g_inv_total = 1.0 / max(total, 1e-6);
        float shift = fract(noise.z + float(slice) * GOLDEN) - 0.5;
        uint bits = 0u;
#endif
        for (int step = 0; step < STEPS; ++step) {
            // XeGTAO: the step's jitter along the R1 sequence, spacing s² (its sample
            // distribution power 2); here mapped into [min offset, 1] of the march.
            float jitter = fract(noise.y + float(slice + step * STEPS) * GOLDEN);
            float t = (float(step) + jitter) / float(STEPS);
            t *= t;
            vec2 pos = gl_FragCoord.xy + dir * ((min_pos + (1.0 - min_pos) * t) * march_pos);
            vec2 neg = gl_FragCoord.xy - dir * ((min_neg + (1.0 - min_neg) * t) * march_neg);
#if MODE == 0
            update_horizon(pos, 1.0, tangent, low_pos, hc_pos);
            update_horizon(neg, -1.0, -tangent, low_neg, hc_neg);
#else
            bits |= slab_sectors(pos, 1.0, tangent, shift);
            bits |= slab_sectors(neg, -1.0, -tangent, shift);
#endif
        }
#if MODE == 0
        float h0 = -acos(clamp(hc_neg, -1.0, 1.0));
        float h1 = acos(clamp(hc_pos, -1.0, 1.0));
        float arc0 = g_cos_n + 2.0 * h0 * g_sin_n - cos(2.0 * h0 - g_slice_n);
        float arc1 = g_cos_n + 2.0 * h1 * g_sin_n - cos(2.0 * h1 - g_slice_n);
        visibility += n_proj_len * (arc0 + arc1) * 0.25;
#else
        visibility += n_proj_len * total * (1.0 - float(popcount(bits)) / SECTORS);
#endif
        open += n_proj_len * total;
    }
    // Normalised by the open hemisphere of the same slices: exactly 1 on planes at any slice
    // count (XeGTAO divides by the slice count; its per-slice terms integrate to 1 only over
    // many slices, and a few slices leave slopes up to 2 % dark at 70 degrees).
    visibility /= max(open, 1e-6);
    // XeGTAO's fade for balls under 10 px on the screen
    float screen_radius = u_reach * pixels_per_unit(d);
    visibility += clamp((10.0 - screen_radius) / 100.0, 0.0, 1.0) * 0.5 / float(SLICES);
    out_ao = min(ao_with_power(clamp(visibility, 0.0, 1.0), u_power), MAX_OCCLUSION);
}
