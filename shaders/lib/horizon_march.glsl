// The screen-space march of the horizon estimators (hbao.frag, gtao.frag). A slice is the plane
// through the eye and the shaded point p that projects onto the screen line through the pixel
// along a unit screen direction dir; each estimator marches along dir (and GTAO along -dir too)
// out to where the ball of radius R around p leaves the slice on the screen, reading the depth
// buffer's point at each sample. What they do with a sample (HBAO's tangent-relative elevation
// sums, GTAO's horizon angles or sector bits) and how they space the samples stays theirs.
// Needs lib/frame_uniforms.glsl and the sampler u_depth (linear depth in its DEPTH_CHANNEL,
// 0 = background).

const float MAX_BALL_SIN = 0.95;  // the eye inside (or nearly) the ball: march a finite length

// What every slice of one pixel shares.
struct MarchFrame {
    vec3 v;            // the unit view vector -p / |p|: in every slice
    float sin_ball;    // sin, cos of the half-angle asin(R / |p|) the ball subtends from the eye
    float cos_ball;
    vec2 view_per_px;  // view-space xy per pixel at the pixel's linear depth
    float max_march;   // the screen's diagonal, pixels: the march when the rim is not in front
};

// The frame of the point p (view space) at linear depth d for a ball of radius `radius`.
MarchFrame march_frame(vec3 p, float d, float radius) {
    MarchFrame f;
    float inv_len_p = inversesqrt(dot(p, p));
    f.v = -p * inv_len_p;
    f.sin_ball = min(radius * inv_len_p, MAX_BALL_SIN);
    f.cos_ball = sqrt(1.0 - f.sin_ball * f.sin_ball);
    f.view_per_px = u_proj_info.xy * u_viewport.zw * d;
    f.max_march = length(u_viewport.xy);
    return f;
}

// The slice's unit vector perpendicular to v on the +dir side: the view-space step of one pixel
// along dir, less its part along v.
vec3 slice_tangent(MarchFrame f, vec2 dir) {
    vec3 e = vec3(dir * f.view_per_px, 0.0);
    return normalize(e - dot(e, f.v) * f.v);
}

// How far (pixels along dir, from this fragment) the ball reaches in the slice on the side of
// its unit vector s: to the screen point of the ray from the eye that grazes the ball in the
// slice, at the ball's half-angle from the ray to p; max_march where that ray does not point
// in front of the eye. For GTAO's other side: march_length(f, -s, -dir).
float march_length(MarchFrame f, vec3 s, vec2 dir) {
    vec3 rim = f.cos_ball * -f.v + f.sin_ball * s;
    return rim.z < -1e-6
        ? dot(project_to_uv_fast(rim) * u_viewport.xy - gl_FragCoord.xy, dir) : f.max_march;
}

// Whether the screen position `pos` (pixels) lies on the screen.
bool on_screen(vec2 pos) {
    return !(any(lessThan(pos, vec2(0.0))) || any(greaterThanEqual(pos, u_viewport.xy)));
}

// The point the depth buffer holds at the on-screen position `pos` (pixels): the view position
// of the centre of the texel it falls in, at that texel's depth, in xyz; the depth in w (0 on
// the background, where xyz is the eye).
vec4 depth_point(vec2 pos) {
    ivec2 texel = ivec2(pos);
    float dq = texelFetch(u_depth, texel, 0).DEPTH_CHANNEL;
    return vec4(view_position((vec2(texel) + 0.5) * u_viewport.zw, dq), dq);
}

// The scene point q at the screen position `pos` (pixels), as depth_point; false off the screen
// or on the background.
bool scene_point(vec2 pos, out vec3 q) {
    if (!on_screen(pos)) {
        return false;
    }
    vec4 point = depth_point(pos);
    q = point.xyz;
    return point.w > 0.0;
}
