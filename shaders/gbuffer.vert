// G-buffer vertex stage. Inputs: world-space position, normal, uv, linear RGBA colour (the scene
// is pre-transformed to world space, so there is no model matrix); with NORMAL_MAP also the
// world-space tangent (xyz, bitangent sign in w) and the normal map's uv. Outputs: view-space
// position and normal (and tangent) for gbuffer.frag.
#include "lib/frame_uniforms.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_color;

out vec3 v_view_position;
out vec3 v_view_normal;
out vec2 v_uv;
out vec4 v_color;
#ifdef NORMAL_MAP
in vec4 in_tangent;
in vec2 in_uv1;
out vec4 v_view_tangent;
out vec2 v_uv1;
#endif

void main() {
    vec4 p = u_view * vec4(in_position, 1.0);
    v_view_position = p.xyz;
    v_view_normal = mat3(u_view) * in_normal;  // the view matrix is a rigid motion
    v_uv = in_uv;
    v_color = in_color;
#ifdef NORMAL_MAP
    v_view_tangent = vec4(mat3(u_view) * in_tangent.xyz, in_tangent.w);
    v_uv1 = in_uv1;
#endif
    gl_Position = u_proj * p;
}
