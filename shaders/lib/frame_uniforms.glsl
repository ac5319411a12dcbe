// The per-frame uniform block (written by RenderContext.set_frame_uniforms, engine/render/
// context.py) and the helpers every pass uses to go between pixels, uv and view space.
// View space: camera at the origin looking down -z, y up, world units.
// Linear depth d = -z_view > 0 (0 marks "no geometry" in the depth texture).
layout(std140) uniform Frame {
    mat4 u_proj;          // view -> clip
    mat4 u_inv_proj;      // clip -> view
    mat4 u_view;          // world -> view
    mat4 u_inv_view;      // view -> world
    vec4 u_proj_info;     // view position = ((uv * xy + zw) * d, -d)
    vec4 u_viewport;      // (width, height, 1/width, 1/height) in pixels
    vec4 u_clip;          // (near, far, focal length in pixels, scene radius in world units)
    vec4 u_depth_range;   // (nearest, farthest) linear depth of the scene's bounding sphere
    mat4 u_prev_view_proj;  // world -> clip of the previous frame (this frame's after a reset)
    vec4 u_frame;         // (frame index since the history began, 0, 0, 0)
};

// The channel of a pass's u_depth that holds the linear depth: r of the G-buffer's R32F depth,
// or w when the depth lives in its RGBA32F normal target (effects/gbuffer.py depth_channel).
#ifndef DEPTH_CHANNEL
#define DEPTH_CHANNEL r
#endif

vec3 view_position(vec2 uv, float d) {
    return vec3((uv * u_proj_info.xy + u_proj_info.zw) * d, -d);
}

// uv of a view-space point (perspective divide included).
vec2 project_to_uv(vec3 p) {
    vec4 c = u_proj * vec4(p, 1.0);
    return c.xy / c.w * 0.5 + 0.5;
}

// project_to_uv for a perspective projection in two multiply-adds and one division: the
// inverse of view_position, without the mat4 product (per-sample maths in the AO passes).
vec2 project_to_uv_fast(vec3 p) {
    return (p.xy / -p.z - u_proj_info.zw) / u_proj_info.xy;
}

// Pixels covered by a world-space length at linear depth d.
float pixels_per_unit(float d) {
    return u_clip.z / d;
}
