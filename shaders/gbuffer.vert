// G-buffer vertex stage. Inputs: world-space position, normal, uv, linear RGBA colour (the scene
// is pre-transformed to world space, so there is no model matrix); with NORMAL_MAP also the
// world-space tangent (xyz, bitangent sign in w) and the normal map's uv.
// Outputs: the view-space normal and the linear depth always; the others only for the variants
// that read them (each output is interpolated per fragment and set up per triangle: on a CPU
// rasteriser 12 floats instead of 4 cost a tenth of the G-buffer pass on a 100k-triangle model):
// the uv for a texture (BASE_TEXTURE, NORMAL_MAP, WRITE_SURFACE), the colour for a batch whose
// vertex colours differ (VERTEX_COLOR; otherwise gbuffer.frag takes it as a uniform), the view
// position for the G-buffer curvature (WRITE_CURVATURE). ALL_OUTPUTS: every one (the
// transparent pass). With INSTANCED the position, normal and tangent are in the mesh's own space
// and each instance brings its world matrix and normal matrix (the cofactors of its linear part,
// engine/render/gpu_scene.py instance_rows). WRITE_MOTION: also the previous frame's position
// (in_prev_position, in the same space as in_position: instanced meshes are static, so their
// instance matrix serves both frames) and from it the clip position of the point in the
// previous frame (u_prev_view_proj).
#include "lib/frame_uniforms.glsl"

#if defined(BASE_TEXTURE) || defined(NORMAL_MAP) || defined(WRITE_SURFACE) || defined(ALL_OUTPUTS)
#define OUT_UV
#endif
#if defined(VERTEX_COLOR) || defined(ALL_OUTPUTS)
#define OUT_COLOR
#endif
#if defined(WRITE_CURVATURE) || defined(ALL_OUTPUTS)
#define OUT_POSITION
#endif

in vec3 in_position;
in vec3 in_normal;
in vec2 in_uv;
in vec4 in_color;

out vec3 v_view_normal;
out float v_depth;
#ifdef OUT_POSITION
out vec3 v_view_position;
#endif
#ifdef OUT_UV
out vec2 v_uv;
#endif
#ifdef OUT_COLOR
out vec4 v_color;
#endif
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
#ifdef WRITE_MOTION
in vec3 in_prev_position;
out vec4 v_prev_clip;
#endif

void main() {
#ifdef INSTANCED
    vec4 p = u_view * (in_model * vec4(in_position, 1.0));
    v_view_normal = mat3(u_view) * normalize(in_normal_matrix * in_normal);
#else
    vec4 p = u_view * vec4(in_position, 1.0);
    v_view_normal = mat3(u_view) * in_normal;  // the view matrix is a rigid motion
#endif
    v_depth = -p.z;
#ifdef OUT_POSITION
    v_view_position = p.xyz;
#endif
#ifdef OUT_UV
    v_uv = in_uv;
#endif
#ifdef OUT_COLOR
    v_color = in_color;
#endif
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
#ifdef WRITE_MOTION
    // Clip coordinates interpolate linearly with perspective correction, so the fragment's
    // v_prev_clip is the previous clip position of the very surface point it shows.
#ifdef INSTANCED
    v_prev_clip = u_prev_view_proj * (in_model * vec4(in_prev_position, 1.0));
#else
    v_prev_clip = u_prev_view_proj * vec4(in_prev_position, 1.0);
#endif
#endif
}
