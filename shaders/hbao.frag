// Horizon-based ambient occlusion: L. Bavoil, M. Sainz, R. Dimitrov, "Image-Space Horizon-Based
// Ambient Occlusion", SIGGRAPH 2008 talk (and Bavoil & Sainz, ShaderX7, 2009).
//   A = 1/(2π) ∫ (sin h(θ) - sin t(θ)) dθ, with per-sample attenuation W(r) = 1 - r²/R²,
// estimated with DIRECTIONS directions of STEPS samples each.
// Inputs: u_depth (linear depth, 0 = background), u_normal (view-space unit normal),
//   u_noise (4x4 tile: .z = rotation in [0, 1) of the first direction's step, .w = jitter),
//   u_radius (R, world units), u_bias (cos, sin of the tangent bias angle),
//   u_attenuation (1: W(r) = 1 - r²/R², 0: W = 1), u_power.
// Output: occlusion A (then A = 1 - (1 - A)^power); 0 on the background.
// Defines: DIRECTIONS, STEPS.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2D u_noise;
uniform vec2 u_noise_offset;  // the frame's offsets of rotation and jitter (0 on frame 0)
uniform float u_radius;
uniform vec2 u_bias;
uniform float u_attenuation;
uniform float u_power;
#include "lib/ao_estimator.glsl"
#include "lib/horizon_march.glsl"

out float out_ao;

const float NOISE_TILE = 4.0;
const float TWO_PI = 6.28318530718;
const float DIRECTION_ANGLE = TWO_PI / float(DIRECTIONS);

// sin(t + bias) for the elevation t given by (cos t, sin t), clamped at the zenith.
float biased_sin(float cos_t, float sin_t) {
    float c = cos_t * u_bias.x - sin_t * u_bias.y;
    return c < 0.0 ? 1.0 : sin_t * u_bias.x + cos_t * u_bias.y;
}

// sin(t + bias) for the tangent elevation t below the sample offset h: the tangent plane's point
// straight below p + h along v is h - (n.h / n.v) v, with h's horizontal part. Each sample takes
// its own tangent, as the 2008 sample's high-quality path does: snapping samples to texel
// centres moves them off the slice, and a slice-wide tangent would then self-occlude planes.
float tangent_sin(vec3 h, float h_dot_v, float h2, vec3 n, float inv_n_dot_v) {
    float across2 = max(h2 - h_dot_v * h_dot_v, 0.0);
    float up = h_dot_v - dot(n, h) * inv_n_dot_v;
    float inv = inversesqrt(max(up * up + across2, 1e-20));
    return biased_sin(sqrt(across2) * inv, up * inv);
}

void main() {
    float d;
    vec3 p, n;
    if (!ao_pixel(d, p, n)) {
        out_ao = 0.0;
        return;
    }
    MarchFrame frame = march_frame(p, d, u_radius);
    vec3 v = frame.v;  // the zenith of every elevation angle
    float inv_n_dot_v = 1.0 / max(dot(n, v), 1e-3);  // normals may face away at silhouettes

    vec4 noise = texture(u_noise, gl_FragCoord.xy / NOISE_TILE);
    float angle = fract(noise.z + u_noise_offset.x) * DIRECTION_ANGLE;
    vec2 dir = vec2(cos(angle), sin(angle));
    const vec2 turn = vec2(cos(DIRECTION_ANGLE), sin(DIRECTION_ANGLE));

    float r2 = u_radius * u_radius;
    float inv_r2 = 1.0 / r2;

    float occlusion = 0.0;
    for (int k = 0; k < DIRECTIONS; ++k) {
        // March along dir to where the ball leaves this direction's slice on the screen, in
        // STEPS + 1 equal steps (the first sample jittered within the first step, at least a
        // pixel away).
        vec3 s = slice_tangent(frame, dir);
        float march = march_length(frame, s, dir);
        float step_px = max(min(march, frame.max_march) / float(STEPS + 1), 1.0);
        float jitter = fract(fract(noise.w + float(k) / float(DIRECTIONS)) + u_noise_offset.y);

        float above = 0.0;  // the horizon so far, as sin h - sin t
        float rise_sum = 0.0;
        for (int j = 1; j <= STEPS; ++j) {
            vec2 pos = gl_FragCoord.xy + dir * (step_px * (float(j) + jitter));
            if (!on_screen(pos)) {
                break;  // and every later sample too
            }
            vec4 q = depth_point(pos);
            vec3 h = q.xyz - p;
            float h2 = dot(h, h);
            if (q.w > 0.0 && h2 < r2) {
                float h_dot_v = dot(h, v);
                float sin_s = h_dot_v * inversesqrt(h2);
                float lift = sin_s - tangent_sin(h, h_dot_v, h2, n, inv_n_dot_v);
                float rise = max(lift - above, 0.0);
                rise_sum += rise * (1.0 - u_attenuation * h2 * inv_r2);
                above += rise;
            }
        }
        occlusion += rise_sum;
        dir = vec2(dir.x * turn.x - dir.y * turn.y, dir.x * turn.y + dir.y * turn.x);
    }
    float visibility = clamp(1.0 - occlusion / float(DIRECTIONS), 0.0, 1.0);
    out_ao = ao_with_power(visibility, u_power);
}
