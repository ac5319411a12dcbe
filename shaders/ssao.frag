// SSAO with a normal-oriented hemisphere kernel: J. Chapman, "SSAO Tutorial" (2013), and
// J. de Vries, LearnOpenGL "SSAO" (kernel, 4x4 rotation tile, bias, Chapman's range check).
// Inputs: u_depth (linear depth d, 0 = background), u_normal (view-space unit normal),
//   u_noise (4x4 rotation tile, REPEAT: .xy = cos, sin of the angle about the normal),
//   u_kernel[SAMPLES] (tangent-space points in the unit half-ball z >= 0, see effects/ssao.py),
//   u_radius and u_bias (world units), u_power.
// Output: occlusion A = the fraction of kernel points inside the depth-buffer solid (within the
//   range check), then A = 1 - (1 - A)^power; 0 on the background.
// Defines: SAMPLES.
#include "lib/frame_uniforms.glsl"

uniform sampler2D u_depth;
uniform sampler2D u_normal;
uniform sampler2D u_noise;
uniform vec2 u_frame_turn;  // (cos, sin) of the frame's turn of the tile (1, 0 on frame 0)
uniform vec3 u_kernel[SAMPLES];
uniform float u_radius;
uniform float u_bias;
uniform float u_power;
#include "lib/ao_estimator.glsl"

out float out_ao;

const float NOISE_TILE = 4.0;

// An orthonormal basis (t, b, n) around the unit vector n, without branches on its direction:
// T. Duff et al., "Building an Orthonormal Basis, Revisited", JCGT 6(1), 2017.
void orthonormal_basis(vec3 n, out vec3 t, out vec3 b) {
    float s = n.z >= 0.0 ? 1.0 : -1.0;
    float a = -1.0 / (s + n.z);
    float c = n.x * n.y * a;
    t = vec3(1.0 + s * n.x * n.x * a, s * c, -s * n.x);
    b = vec3(c, s + n.y * n.y * a, -n.y);
}

void main() {
    float d;
    vec3 p, n;
    if (!ao_pixel(d, p, n)) {
        out_ao = 0.0;
        return;
    }

    // The kernel's frame: the tangents turned about n by this pixel's tile angle, all scaled
    // by the radius, so a kernel point k lands at p + fx k.x + fy k.y + fz k.z.
    vec2 rot = texture(u_noise, gl_FragCoord.xy / NOISE_TILE).xy;
    // The frame's turn (temporal accumulation): exactly the tile's rotation for (1, 0).
    rot = vec2(rot.x * u_frame_turn.x - rot.y * u_frame_turn.y,
               rot.x * u_frame_turn.y + rot.y * u_frame_turn.x);
    vec3 t, b;
    orthonormal_basis(n, t, b);
    vec3 fx = (rot.x * t + rot.y * b) * u_radius;
    vec3 fy = (rot.x * b - rot.y * t) * u_radius;
    vec3 fz = n * u_radius;
    float n_dot_p = dot(n, p);

    float occlusion = 0.0;
    for (int i = 0; i < SAMPLES; ++i) {
        vec3 k = u_kernel[i];
        vec3 s = p + fx * k.x + fy * k.y + fz * k.z;
        vec2 texel = floor(project_to_uv_fast(s) * u_viewport.xy);
        if (s.z >= 0.0 || any(lessThan(texel, vec2(0.0)))
                || any(greaterThanEqual(texel, u_viewport.xy))) {
            continue;  // behind the eye or off the screen: nothing is known, the point is open
        }
        float scene_d = texelFetch(u_depth, ivec2(texel), 0).DEPTH_CHANNEL;
        // Test the point on the ray through the texel's centre, moved within its plane parallel
        // to the tangent plane: the plane {x : n.x = n.s}, with n.s = n.p + radius k.z, meets
        // the ray r (r.z = -1) at depth (n.s) / (n.r). Exact for planes; elsewhere a sub-texel
        // shift of the point.
        vec3 ray = view_position((texel + 0.5) * u_viewport.zw, 1.0);
        float n_dot_r = dot(n, ray);
        float sample_d = n_dot_r < -1e-4 ? (n_dot_p + u_radius * k.z) / n_dot_r : -s.z;
        // Chapman's range check: a surface more than the radius nearer in depth cannot lie
        // within the radius of p. (LearnOpenGL's smoothstep(0, 1, R / depth difference) still
        // gives weight 0.26 at 3R, which darkens the far side of every silhouette.)
        bool in_range = abs(d - scene_d) < u_radius;
        occlusion += (scene_d > 0.0 && in_range && scene_d <= sample_d - u_bias) ? 1.0 : 0.0;
    }
    float visibility = 1.0 - occlusion / float(SAMPLES);
    out_ao = ao_with_power(visibility, u_power);
}
