// Curvature AO at the scale of the radius (curvature_ao with scale = radius or multi;
// docs/curvature-ao.md, "The radius-scale estimator"; tests/test_radius_curvature.py checks it
// against closed forms).
// Input: u_normal (view-space unit normal, linear depth d in w; d = 0 on the background), read
// through a NEAREST, clamp-to-border-0 sampler, so texels outside the frame read as background.
// Needs lib/frame_uniforms.glsl. Defines: SCALE_COUNT (1 or 2), AZIMUTHS (per side, per scale), SURFACE
// (0 parabola, 1 circle), MODE (0 exact, 1 paper), NORMAL (0 shading, 1 geometric), PLACEMENT
// (0 tangent, 1 screen).
// Uniforms: u_radius (world units: where the samples go), u_radius_scale (radius x
// curvature_scale: the radius of the model), u_scales[SCALE_COUNT] (sample distance / radius),
// u_azimuths[SCALE_COUNT * AZIMUTHS] (cos, sin of each azimuth: in the tangent frame, or on the
// screen),
// u_max_px (the longest screen offset of a sample, pixels), u_cutoff2 (the squared distance,
// world units², beyond which a sample does not count).
// Output of radius_occlusion(): cosine-weighted occlusion A in [0, 1], 0 = open.
//
// Method. For each scale s and azimuth φ, the visible surface points Q are read back at the
// screen positions of the tangent-plane points P ± s r t(φ) (placement tangent), or at the
// pixel offsets ± s r f / d along the screen direction φ (placement screen: the radius's
// footprint at the pixel's depth d, focal length f in pixels); either offset clamped to
// [1, u_max_px] pixels. Q − P gives the normal curvature of the cut through P and Q at the
// scale of the radius: the circle tangent to the plane at P through Q has κ = 2h / |Q − P|²
// (h = (Q − P)·n, its height over the tangent plane), the parabola κ = 2h / ρ² (ρ its distance
// in the plane). Only the occluding side counts: h < 0 gives κ = 0, so each side of each azimuth
// has its own horizon sin h(φ) = min(r κ / 2, 1) (circle; exact inside a sphere) or c*(r κ)
// (parabola), and A = mean over the 2 x AZIMUTHS x SCALE_COUNT sides of sin² h: the azimuth
// integral (1/2π) ∫ sin² h dφ of the exact mode, averaged over the scales. A side whose sample
// falls off screen is left out of the mean (the background on screen is open). Paper mode takes one
// horizon per scale from the mean of its sides' curvatures (isotropic, as the paper's Eq. 8).
// Per sample: one fetch and one division, and for placement tangent one projection (a division)
// and a length.

#ifndef MODE_EXACT
#define MODE_EXACT 0
#define MODE_PAPER 1
#endif
#define SURFACE_PARABOLA 0
#define SURFACE_CIRCLE 1
#define PLACEMENT_TANGENT 0
#define PLACEMENT_SCREEN 1
#define NORMAL_SHADING 0
#define NORMAL_GEOMETRIC 1

uniform sampler2D u_normal;
uniform float u_radius;
uniform float u_radius_scale;
uniform float u_scales[SCALE_COUNT];
uniform vec2 u_azimuths[SCALE_COUNT * AZIMUTHS];
uniform float u_max_px;
uniform float u_cutoff2;

// The view position of the texel that a NEAREST fetch at uv reads, and that texel's depth
// (0 = background or outside the frame).
vec3 texel_position(vec2 uv, out float d) {
    vec2 centre = (floor(uv * u_viewport.xy) + 0.5) * u_viewport.zw;
    d = texture(u_normal, centre).w;
    return vec3((centre * u_proj_info.xy + u_proj_info.zw) * d, -d);
}

#if NORMAL == NORMAL_GEOMETRIC
// The normal of the visible facet, from the four neighbours' positions: per axis the one-sided
// difference with the smaller depth change (gl_ssao's min-difference), turned to the side of
// the shading normal n. The reference AO is defined with this normal.
vec3 facet_normal(vec2 uv, vec3 p, vec3 n) {
    float d;
    vec3 right = texel_position(uv + vec2(u_viewport.z, 0.0), d) - p;
    right = d > 0.0 ? right : vec3(1e30);
    vec3 left = p - texel_position(uv - vec2(u_viewport.z, 0.0), d);
    left = d > 0.0 ? left : vec3(1e30);
    vec3 up = texel_position(uv + vec2(0.0, u_viewport.w), d) - p;
    up = d > 0.0 ? up : vec3(1e30);
    vec3 down = p - texel_position(uv - vec2(0.0, u_viewport.w), d);
    down = d > 0.0 ? down : vec3(1e30);
    vec3 du = abs(right.z) < abs(left.z) ? right : left;
    vec3 dv = abs(up.z) < abs(down.z) ? up : down;
    vec3 g = cross(du, dv);
    float len2 = dot(g, g);
    // Both sides missing on an axis (1e30 overflows): keep the shading normal.
    if (!(len2 > 0.0) || len2 > 1e30) return n;
    g /= sqrt(len2);
    return dot(g, n) < 0.0 ? -g : g;
}
#endif

float radius_occlusion(vec2 uv) {
    vec4 centre = texture(u_normal, uv);
    float depth = centre.w;
    vec3 n = centre.xyz;
    vec3 p = vec3((uv * u_proj_info.xy + u_proj_info.zw) * depth, -depth);
#if NORMAL == NORMAL_GEOMETRIC
    n = facet_normal(uv, p, n);
#endif
#if PLACEMENT == PLACEMENT_TANGENT
    // Tangent frame: the screen's x axis projected into the tangent plane (degenerate only
    // for a surface seen edge-on along x), and n x e1.
    vec3 e1 = vec3(1.0, 0.0, 0.0) - n.x * n;
    e1 *= 1.0 / sqrt(max(dot(e1, e1), 1e-12));
    vec3 e2 = cross(n, e1);
#else
    float footprint = u_radius * u_clip.z / depth;  // pixels the radius covers at this depth
#endif
    float sum = 0.0;    // of sin² h over the sides seen (exact), of the scales' A (paper)
    float seen = 0.0;   // sides whose sample lies on screen
    for (int s = 0; s < SCALE_COUNT; ++s) {
#if PLACEMENT == PLACEMENT_TANGENT
        float reach = u_scales[s] * u_radius;  // world units, in the tangent plane
#else
        // The scale's screen distance, clamped to [1, u_max_px] pixels.
        float reach = clamp(u_scales[s] * footprint, 1.0, u_max_px);
#endif
#if MODE == MODE_PAPER
        float kappa_sum = 0.0;
        float seen_here = 0.0;
#endif
        for (int j = 0; j < AZIMUTHS; ++j) {
            vec2 cs = u_azimuths[s * AZIMUTHS + j];
#if PLACEMENT == PLACEMENT_TANGENT
            vec3 t = reach * (cs.x * e1 + cs.y * e2);
#else
            vec2 step_uv = reach * cs * u_viewport.zw;
#endif
            for (int side = 0; side < 2; ++side) {
#if PLACEMENT == PLACEMENT_TANGENT
                // The tangent-plane point's pixel offset, clamped to [1, u_max_px] pixels.
                vec3 target = side == 0 ? p + t : p - t;
                vec2 uv_t = (target.xy / max(-target.z, 1e-6) - u_proj_info.zw) / u_proj_info.xy;
                vec2 offset = (uv_t - uv) * u_viewport.xy;
                float len = length(offset);
                offset *= clamp(len, 1.0, u_max_px) / max(len, 1e-6);
                vec2 uv_s = uv + offset * u_viewport.zw;
#else
                vec2 uv_s = side == 0 ? uv + step_uv : uv - step_uv;
#endif
                float d;
                vec3 v = texel_position(uv_s, d) - p;
                // Off screen the surface is unknown: the side does not count at all (the
                // background, d = 0 on screen, counts as open).
                float on_screen = float(all(greaterThanEqual(uv_s, vec2(0.0)))
                                        && all(lessThan(uv_s, vec2(1.0))));
                float h = dot(v, n);
                float vv = dot(v, v);
                // Occluding side only (h > 0, which also implies |v| > 0); background open; a
                // sample farther than the cut-off (2 radii: another part of the scene, in front
                // of a depth step) says nothing about the surface within the radius.
                bool occludes = d > 0.0 && h > 0.0 && vv <= u_cutoff2;
#if SURFACE == SURFACE_CIRCLE
                float kappa = occludes ? 2.0 * h / vv : 0.0;  // circle through P and Q
#else
                float kappa = occludes ? 2.0 * h / max(vv - h * h, 1e-30) : 0.0;  // parabola
#endif
#if MODE == MODE_PAPER
                kappa_sum += on_screen * kappa;
                seen_here += on_screen;
#else
                float x = u_radius_scale * kappa;
#if SURFACE == SURFACE_CIRCLE
                float sh = min(0.5 * x, 1.0);
#else
                float sh = x / (sqrt(1.0 + x * x) + 1.0);  // c*(x)
#endif
                sum += on_screen * sh * sh;
                seen += on_screen;
#endif
            }
        }
#if MODE == MODE_PAPER
        float x = u_radius_scale * kappa_sum / max(seen_here, 1.0);
#if SURFACE == SURFACE_CIRCLE
        float sh = min(0.5 * x, 1.0);
#else
        float sh = x / (sqrt(1.0 + x * x) + 1.0);
#endif
        sum += seen_here > 0.0 ? sh * sh : 0.0;
        seen += seen_here > 0.0 ? 1.0 : 0.0;
#endif
    }
    return sum / max(seen, 1.0);
}
