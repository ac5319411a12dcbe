// Curvature AO's area estimator (curvature_ao with scale = area; docs/curvature-ao.md, "The area
// estimator"; tests/test_area_horizon.py checks it against closed forms and the ray tracer).
// Inputs: u_normal (G-buffer: view-space unit normal, linear depth d in w, 0 = background; read
// through a NEAREST, clamp-to-border-0 sampler), u_level1 .. u_level4 (the nearest-surface
// pyramid of shaders/curvature_ao_pyramid.frag: view position of the nearest visible point of
// each 2^L block, w = 1, or 0 for background; LINEAR, clamped). Needs lib/frame_uniforms.glsl.
// Defines: AREA_AZIMUTHS (per pixel, over a half turn, each sampled on both sides), DISTANCES
// (samples per side), LEVELS (pyramid levels read, 0 to 4; 0, the default, reads G-buffer
// texels only), TILE (1: the same azimuths at every pixel; 2 or 4: turned per pixel by a
// TILE x TILE ordered-dither pattern, which the resolve pass averages out), CIRCLE (0: the
// circle model from every sample of a side, 1: from its farthest only), DIRECT (1: also the
// samples' own elevations, for separate parts), OCCLUDER (with DIRECT, what a sample's elevation
// stands for: 0 fade, an occluder up to it; 1 column, the top of a column u_thickness r deep;
// 2 slice, the default, GTAO's view-space slice), CLAMP (0: each offset capped at u_max_px
// alone; 1: all shortened alike when the farthest passes it), THIN_TEST (with the slice, which
// samples the thin-occluder heuristic stretches: 0 every one, XeGTAO's; 1 linked, none of a side
// whose samples all rise above the tangent plane, a wall joined to P's surface), OFFSCREEN (what
// a side whose farthest sample leaves the screen does: 0 skip, it takes no part in A; 1 open, it
// counts, its samples off the screen reading background; 2 edge, it counts, its samples off the
// screen moved in along it to the last texel; 3 horizon, as edge, but a moved sample's circle
// fades out as it is moved in from its place to half its reach).
// Uniforms: u_radius (world units: where the samples go), u_radius_scale (radius x
// curvature_scale: the radius of the model), u_max_px (the longest screen offset, pixels),
// u_distances[DISTANCES] (sample distance / radius), u_area (pyramid block size / sample
// distance), u_circle_cut (squared distance / radius² where the circle's weight starts to fall,
// and where it is 0), u_direct_falloff (distance / radius where a sample's own elevation starts
// to fade, and where it is 0), u_azimuths[AREA_AZIMUTHS] ((cos, sin) of j pi / AREA_AZIMUTHS),
// u_stagger (TILE > 1: how far in, in sample spacings, the pattern moves the nearer samples and
// the farthest at most), u_thickness (column), u_thin (slice: the view-depth stretch of the
// falloff distance), u_link (THIN_TEST linked: the sine of elevation of a side's lowest
// sample from which the side counts as joined, and the share of the stretch it drops), u_gain
// (multiplies A, clamped to 1).
// Output of area_occlusion(): cosine-weighted occlusion A in [0, 1], 0 = open.
//
// Method. Per side of each azimuth, the samples Q at the pixel offsets s r f / d (s in
// u_distances, the radius's footprint at the pixel's depth d) are read from the pyramid level
// whose blocks are about u_area times that offset wide (level 0: the G-buffer texel), so that a
// thin part between two samples is still seen; a linear fetch mixes neighbouring blocks, so
// that a sample crossing a silhouette changes its point continuously. Each Q gives
//   * the circle tangent to the plane at P through Q (lib/radius_curvature.glsl's model): its
//     horizon at r, sin h = min(r (Q - P).n / |Q - P|², 1), exact inside a sphere, weighted by a
//     ramp in |Q - P|² that falls from 1 to 0 over u_circle_cut (no hard cut: a sample crossing
//     it changes the result continuously); the side's circle occlusion is the mean of sin² h
//     over its samples (CIRCLE_MEAN, as curvature_ao[multi] averages its two scales) or that of
//     its farthest sample (CIRCLE_FAR, the default: a near sample amplifies the normal's noise);
//   * with DIRECT, its own elevation sin e = (Q - P).n / |Q - P| (an occluder within r blocks
//     the rays below it), weighted by a ramp in |Q - P| over u_direct_falloff; the side's
//     direct occlusion is the largest sin² e.
// The side occludes max(circle, direct) (inside a sphere every sample's elevation is below the
// circle's horizon, so that stays exact), and A is the mean over the sides whose farthest sample
// lies on screen, as in lib/radius_curvature.glsl.

uniform sampler2D u_normal;
#if LEVELS >= 1
uniform sampler2D u_level1;
#endif
#if LEVELS >= 2
uniform sampler2D u_level2;
#endif
#if LEVELS >= 3
uniform sampler2D u_level3;
#endif
#if LEVELS >= 4
uniform sampler2D u_level4;
#endif
uniform float u_radius;
uniform float u_radius_scale;
uniform float u_max_px;
uniform float u_distances[DISTANCES];
uniform float u_area;
uniform vec2 u_circle_cut;
uniform vec2 u_direct_falloff;
uniform vec2 u_azimuths[AREA_AZIMUTHS];  // (cos, sin) of j pi / AREA_AZIMUTHS
uniform vec2 u_stagger;  // (nearer samples, farthest): how far in, in sample spacings, at most
uniform float u_thickness;  // OCCLUDER_COLUMN: a sample's column depth / radius
uniform float u_thin;       // OCCLUDER_SLICE: the thin-occluder heuristic's stretch
uniform vec2 u_link;  // THIN_TEST_LINKED: (lowest sine of elevation of a joined side, share of
                      // the stretch it drops)
uniform float u_gain;    // multiplies the sides' mean occlusion (clamped to 1)

#define CIRCLE_MEAN 0
#define CIRCLE_FAR 1
#define CLAMP_EACH 0
#define OCCLUDER_FADE 0
#define OCCLUDER_COLUMN 1
#define OCCLUDER_SLICE 2
#define CLAMP_TOGETHER 1
#define THIN_TEST_ALL 0
#define THIN_TEST_LINKED 1
#define OFFSCREEN_SKIP 0
#define OFFSCREEN_OPEN 1
#define OFFSCREEN_EDGE 2
#define OFFSCREEN_HORIZON 3
const float PI = 3.14159265358979;
// The 4x4 ordered-dither (Bayer) matrix (TILE = 4): neighbours get turns far apart, and every
// 4x4 block holds each of the 16 turns once.
const int BAYER[16] = int[16](0, 8, 2, 10, 12, 4, 14, 6, 3, 11, 1, 9, 15, 7, 13, 5);

// The point read at full-resolution pixel coordinates pix from pyramid level `level` (0: the
// G-buffer texel there): (view position premultiplied by its share w of surface, w).
vec4 surface_at(vec2 pix, int level) {
#if LEVELS >= 1
    if (level > 0) {
        float block = float(1 << level);
#if LEVELS >= 4
        if (level == 4) return textureLod(u_level4, pix / (block * vec2(textureSize(u_level4, 0))), 0.0);
#endif
#if LEVELS >= 3
        if (level == 3) return textureLod(u_level3, pix / (block * vec2(textureSize(u_level3, 0))), 0.0);
#endif
#if LEVELS >= 2
        if (level == 2) return textureLod(u_level2, pix / (block * vec2(textureSize(u_level2, 0))), 0.0);
#endif
        return textureLod(u_level1, pix / (block * vec2(textureSize(u_level1, 0))), 0.0);
    }
#endif
    vec2 uv = (floor(pix) + 0.5) * u_viewport.zw;
    float d = textureLod(u_normal, uv, 0.0).w;
    return d > 0.0 ? vec4(view_position(uv, d), 1.0) : vec4(0.0);
}

// OCCLUDER_SLICE: folds one sample into its side's horizon (the cosine from the view vector, the
// highest kept): the sample's cosine cos_h mixed towards the side's open edge lo (the tangent
// plane's cosine) by the falloff weight of its distance, read as sqrt(far2) (far2: |v|² with its
// view-depth part stretched by XeGTAO's thin-occluder heuristic, 1 + thin, squared); lo itself
// for an open sample.
void fold_horizon(inout vec2 horizon, int side, float lo, bool solid, float cos_h, float far2,
                  float direct_slope) {
    float wd = clamp((u_direct_falloff.y - sqrt(far2) / u_radius) * direct_slope, 0.0, 1.0);
    horizon[side] = max(horizon[side], solid ? mix(lo, cos_h, wd) : lo);
}

float area_occlusion(vec2 uv) {
    vec4 centre = texture(u_normal, uv);
    float depth = centre.w;
    vec3 n = centre.xyz;
    vec3 p = view_position(uv, depth);
    vec2 pix = uv * u_viewport.xy;
    float footprint = u_radius * u_clip.z / depth;  // pixels the radius covers at this depth
    float inv_r2 = 1.0 / (u_radius * u_radius);
    float circle_slope = 1.0 / (u_circle_cut.y - u_circle_cut.x);
    float direct_slope = 1.0 / (u_direct_falloff.y - u_direct_falloff.x);
#if TILE > 1
    // this pixel's turn of every azimuth: (its cell's rank + 1/2) / TILE² of their spacing
#if TILE == 4
    ivec2 cell = ivec2(pix) & 3;
    float rank = float(BAYER[cell.y * 4 + cell.x]);
#else
    ivec2 cell = ivec2(pix) & 1;
    float rank = float(2 * cell.x + 3 * cell.y - 4 * cell.x * cell.y);  // 0 2 / 3 1
#endif
    float turn = (rank + 0.5) / float(TILE * TILE) * PI / float(AREA_AZIMUTHS);
    vec2 rot = vec2(cos(turn), sin(turn));
    // and its stagger of the distances: another order of the same ranks (7 is prime to TILE²:
    // a permutation), so that within a block every turn meets a different distance; the
    // resolve's average then sees TILE² distances per sample instead of one.
    float stagger = (mod(rank * 7.0 + 5.0, float(TILE * TILE)) + 0.5) / float(TILE * TILE);
    float spacing = u_distances[0];  // the distances are i + 1 spacings (the first: one)
#endif
    float reach[DISTANCES];
#if LEVELS > 0
    int level[DISTANCES];
#endif
#if CLAMP == CLAMP_TOGETHER
    // the longest offset capped at u_max_px shortens every distance alike: the samples keep
    // their spacing (each capped alone, they would all meet at the cap)
    footprint = min(footprint, u_max_px / u_distances[DISTANCES - 1]);
#endif
    for (int i = 0; i < DISTANCES; ++i) {
        float s = u_distances[i];
#if TILE > 1
        s -= stagger * spacing * (i == DISTANCES - 1 ? u_stagger.y : u_stagger.x);
#endif
        reach[i] = clamp(s * footprint, 1.0, u_max_px);
#if LEVELS > 0
        level[i] = int(clamp(floor(log2(max(u_area * reach[i], 1.0))), 0.0, float(LEVELS)));
#endif
    }
    float sum = 0.0;   // of the sides' occlusion
    float seen = 0.0;  // sides whose farthest sample lies on screen
    for (int j = 0; j < AREA_AZIMUTHS; ++j) {
        vec2 dir = u_azimuths[j];
#if TILE > 1
        dir = vec2(dir.x * rot.x - dir.y * rot.y, dir.x * rot.y + dir.y * rot.x);
#endif
#if DIRECT && OCCLUDER == OCCLUDER_SLICE
        // GTAO's slice (Jimenez et al. 2016, as XeGTAO writes it): the plane through the view
        // vector and this screen direction, the normal projected into it at angle gamma from
        // the view vector; each side's horizon is the highest sample seen from the view
        // vector, everything behind the visible surface taken as solid.
        vec3 view = normalize(-p);
        // the screen direction in view space (a pixel's step at P's depth: the signs and
        // scales of view_position, whatever the projection's)
        vec3 step = view_position(uv + dir * u_viewport.zw, depth) - p;
        vec3 ortho = step - dot(step, view) * view;
        vec3 axis = normalize(cross(ortho, view));
        vec3 pn = n - axis * dot(n, axis);
        float pn_len = length(pn);
        float cos_g = clamp(dot(pn, view) / max(pn_len, 1e-30), 0.0, 1.0);
        float sign_g = dot(ortho, pn) < 0.0 ? -1.0 : 1.0;
        float gamma = sign_g * acos(cos_g);
        float sin_g = sign_g * sqrt(1.0 - cos_g * cos_g);  // sin(gamma), without a sine
        // cosine of the horizon per side: the open side's edge (the tangent plane) to start,
        // cos(gamma + pi/2) and cos(gamma - pi/2)
        vec2 low = vec2(-sin_g, sin_g);
        // the tangent line on the positive side (at gamma + pi/2 from the view vector)
        vec3 tangent = -sin_g * view + cos_g * normalize(ortho);
        vec2 horizon = low;
        float circles = 0.0;
        float on_sides = 0.0;
#endif
        for (int side = 0; side < 2; ++side) {
            vec2 sdir = side == 0 ? dir : -dir;
            float circle = 0.0;
            float direct = 0.0;
            vec2 pix_s = pix;
#if OFFSCREEN >= OFFSCREEN_EDGE
            // how far the side runs before it leaves the screen: to the last texel's centre
            vec2 room = mix(pix - 0.5, u_viewport.xy - 0.5 - pix,
                            greaterThanEqual(sdir, vec2(0.0))) / max(abs(sdir), 1e-6);
            float edge = min(room.x, room.y);
#endif
#if DIRECT && OCCLUDER == OCCLUDER_SLICE && THIN_TEST == THIN_TEST_LINKED
            // the side's samples, kept until the side is read as joined or not: the cosine of
            // each one's angle from the view vector (or -2: open), |v|² and v.z², and the sine
            // of the lowest one's elevation over the tangent plane
            float side_cos[DISTANCES];
            vec2 side_len[DISTANCES];
            float lowest = 1.0;
#endif
            for (int i = 0; i < DISTANCES; ++i) {
#if OFFSCREEN >= OFFSCREEN_EDGE
                pix_s = pix + min(reach[i], edge) * sdir;
#else
                pix_s = pix + reach[i] * sdir;
#endif
#if LEVELS > 0
                vec4 q = surface_at(pix_s, level[i]);
#else
                vec4 q = surface_at(pix_s, 0);
#endif
                vec3 v = q.xyz / max(q.w, 1e-30) - p;
                float h = dot(v, n);
                float vv = dot(v, v);
                // background (w = 0) and the side falling away (h <= 0) are open
                float share = q.w > 0.0 && h > 0.0 ? q.w : 0.0;
                float wc = clamp((u_circle_cut.y - vv * inv_r2) * circle_slope, 0.0, 1.0);
#if OFFSCREEN == OFFSCREEN_HORIZON
                // a sample moved in nearer than the nearer samples' place amplifies the normal's
                // noise and the facets by (r / |v|)² in the circle's curvature, which is why the
                // circle reads the farthest sample only (a dark band along the screen's edges on
                // Sponza with edge): its circle fades out as it is moved in to half its reach,
                // while its horizon in the slice still counts
                wc *= edge < reach[i] ? clamp(2.0 * edge / reach[i] - 1.0, 0.0, 1.0) : 1.0;
#endif
                float sh = min(u_radius_scale * h / max(vv, 1e-30), 1.0);  // sin h = r kappa / 2
#if CIRCLE == CIRCLE_FAR
                circle = i == DISTANCES - 1 ? share * wc * sh * sh * float(DISTANCES) : circle;
#else
                circle += share * wc * sh * sh;
#endif
#if DIRECT && OCCLUDER == OCCLUDER_COLUMN
                // Q as the top of a column u_thickness r deep along n, t from P across the
                // tangent plane: it blocks the elevations from the column's foot to its top,
                // as far as the rays stay within r (cos e <= t / r); their cosine-weighted share
                // of the side is sin² e_top - sin² e_foot (the slice integral of the elevation).
                float t2 = max(vv - h * h, 0.0);
                float top = min(h * h / max(vv, 1e-30), max(1.0 - t2 * inv_r2, 0.0));
                float foot_h = max(h - u_thickness * u_radius, 0.0);
                float foot = foot_h * foot_h / max(foot_h * foot_h + t2, 1e-30);
                direct = max(direct, share * max(top - foot, 0.0));
#elif DIRECT && OCCLUDER == OCCLUDER_SLICE
                // the sample's direction in the slice: its height over the tangent plane
                // h / pn_len (the slice's unit normal is pn / pn_len) and its run along the
                // side's tangent line (exact 0 height for a point of the plane, wherever its
                // texel's centre lies), and the cosine of its angle from the view vector (the
                // view vector is -sin(gamma) t + cos(gamma) pn / pn_len, t the positive side's
                // tangent line): past the normal when a part in front of P, nearer the camera,
                // closes the side and some of the other, everything behind it taken as solid;
                // the falloff weight mixes it towards the tangent line, as XeGTAO, with the
                // thin-occluder heuristic's view-depth stretch (a part far in front counts less)
                float rise = h / max(pn_len, 1e-30);
                float run = dot(v, tangent);
                float cos_h = (cos_g * rise - sin_g * run) * inversesqrt(max(rise * rise + run * run,
                                                                            1e-30));
#if THIN_TEST == THIN_TEST_LINKED
                side_cos[i] = share > 0.0 ? cos_h : -2.0;
                side_len[i] = vec2(vv, v.z * v.z);
                lowest = min(lowest, share > 0.0 ? h * inversesqrt(max(vv, 1e-30)) : 0.0);
#else
                fold_horizon(horizon, side, low[side], share > 0.0, cos_h,
                             vv + (u_thin * (u_thin + 2.0)) * v.z * v.z, direct_slope);
#endif
#elif DIRECT
                float len = sqrt(vv);
                float wd = clamp((u_direct_falloff.y - len / u_radius) * direct_slope, 0.0, 1.0);
                float se = share * wd * h / max(len, 1e-30);
                direct = max(direct, se * se);
#endif
            }
#if DIRECT && OCCLUDER == OCCLUDER_SLICE && THIN_TEST == THIN_TEST_LINKED
            // The heuristic is for a part in front that is not joined to P's surface (a rod
            // before a wall: the nearer sample lies on the wall, P's own plane, and only the
            // farther jumps forward). Where every sample of the side rises above the tangent
            // plane, the side reads as a wall joined to it (a fin beside a slot's floor), and
            // what lies behind its samples is solid: the stretch fades out as the lowest
            // sample's elevation rises to u_link.x (by the share u_link.y of it).
            float joined = clamp(lowest / u_link.x, 0.0, 1.0);
            float thin = u_thin * (1.0 - u_link.y * joined);
            for (int i = 0; i < DISTANCES; ++i)
                fold_horizon(horizon, side, low[side], side_cos[i] > -1.5, side_cos[i],
                             side_len[i].x + (thin * (thin + 2.0)) * side_len[i].y, direct_slope);
#endif
#if OFFSCREEN == OFFSCREEN_SKIP
            float on_screen = float(all(greaterThanEqual(pix_s, vec2(0.0)))
                                    && all(lessThan(pix_s, u_viewport.xy)));
#else
            // every side counts, whatever the screen's edges: a side dropped where it leaves the
            // screen gives the slices that stay on it more weight, so a round shadow round a
            // point near the edge takes the shape of the screen (the orb at 3x its radius)
            const float on_screen = 1.0;
#endif
#if DIRECT && OCCLUDER == OCCLUDER_SLICE
            circles += on_screen * circle / float(DISTANCES);
            on_sides += on_screen;
        }
        // the visible arc from h0 (the negative side) to h1, clamped to the hemisphere, and
        // its cosine-weighted integral (cos_g + 2 h sin gamma - cos(2 h - gamma)) / 4 per side;
        // the open hemisphere's is cos gamma + gamma sin gamma, the slice's weight in the
        // mean over slices (with the projected normal's length)
        float h0 = gamma + clamp(-acos(horizon.y) - gamma, -0.5 * PI, 0.5 * PI);
        float h1 = gamma + clamp(acos(horizon.x) - gamma, -0.5 * PI, 0.5 * PI);
        float arcs = 0.25 * (2.0 * cos_g + 2.0 * (h0 + h1) * sin_g - cos(2.0 * h0 - gamma)
                             - cos(2.0 * h1 - gamma));
        float open = cos_g + gamma * sin_g;
        float occluded = clamp(1.0 - arcs / max(open, 1e-30), 0.0, 1.0);
        float weight = pn_len * open * 0.5 * on_sides;
        sum += weight * max(circles / max(on_sides, 1.0), occluded);
        seen += weight;
#else
            sum += on_screen * max(circle / float(DISTANCES), direct);
            seen += on_screen;
        }
#endif
    }
    return min(u_gain * sum / max(seen, 1e-30), 1.0);
}
