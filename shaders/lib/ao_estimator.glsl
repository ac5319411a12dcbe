// What the screen-space estimators that read the G-buffer's depth and normal share (SSAO, HBAO):
// the pixel they shade and the contrast of their result.
// Needs lib/frame_uniforms.glsl, the samplers u_depth (linear depth d, 0 = background) and
// u_normal (view-space normal), the uniform u_power and the define DEPTH_CHANNEL (the channel
// of u_depth that holds the depth).

// The shaded point of this fragment: false on the background (where A = 0); else its linear
// depth d (world units), view position p and unit view-space normal n (the G-buffer's, which
// may face away from the eye at silhouettes).
bool ao_pixel(out float d, out vec3 p, out vec3 n) {
    ivec2 px = ivec2(gl_FragCoord.xy);
    d = texelFetch(u_depth, px, 0).DEPTH_CHANNEL;
    if (d <= 0.0) {
        return false;
    }
    p = view_position(gl_FragCoord.xy * u_viewport.zw, d);
    n = normalize(texelFetch(u_normal, px, 0).xyz);
    return true;
}

// The occlusion A = 1 - V^power of a visibility V in [0, 1] (gl_ssao's intensity: power 1
// keeps the estimator, more darkens).
float ao_with_power(float visibility) {
    return 1.0 - pow(visibility, u_power);
}
