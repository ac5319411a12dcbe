// G-buffer vertex stage. Inputs: world-space position, normal, uv, linear RGBA colour (the scene
// is pre-transformed to world space, so there is no model matrix); with NORMAL_MAP also the
// world-space tangent (xyz, bitangent sign in w) and the normal map's uv. With INSTANCED the
// position, normal and tangent are in the mesh's own space and each instance brings its world
// matrix and normal matrix (the cofactors of its linear part, engine/render/gpu_scene.py
// instance_rows). Outputs: view-space position and normal (and tangent) for gbuffer.frag.
#include "lib/frame_uniforms.glsl"

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_color;

out vec3 v_view_position;
out vec3 v_view_normal;
out vec2 v_uv;
out vec4 v_color;
#ifdef INSTANCED
in mat4 in_model;
in mat3 in_normal_matrix;
#endif
#ifdef NORMAL_MAP
in vec4 in_tangent;
in vec2 in_uv1;
out vec4 v_view_tangent;
out vec2 v_uv1;
#endif

void main() {
#ifdef INSTANCED
    vec4 p = u_view * (in_model * vec4(in_position, 1.0));
    v_view_position = p.xyz;
    v_view_normal = mat3(u_view) * normalize(in_normal_matrix * in_normal);
#else
    vec4 p = u_view * vec4(in_position, 1.0);
    v_view_position = p.xyz;
    v_view_normal = mat3(u_view) * in_normal;  // the view matrix is a rigid motion
#endif
    v_uv = in_uv;
    v_color = in_color;
#ifdef NORMAL_MAP
#ifdef INSTANCED
    v_view_tangent = vec4(mat3(u_view) * normalize(mat3(in_model) * in_tangent.xyz),
                          in_tangent.w);
#else
    v_view_tangent = vec4(mat3(u_view) * in_tangent.xyz, in_tangent.w);
#endif
    v_uv1 = in_uv1;
#endif
    gl_Position = u_proj * p;
}
