// G-buffer fragment stage. It writes only the targets the frame asks for (effects/gbuffer.py),
// each at the output location the pass gives it:
//   WRITE_DEPTH (DEPTH_LOCATION): linear depth, R32F, world units;
//   WRITE_NORMAL (NORMAL_LOCATION): view-space normal in xyz, linear depth in w (RGBA32F when
//     the curvature estimators read it, RGBA16F otherwise);
//   WRITE_ALBEDO (ALBEDO_LOCATION): base colour in rgb, (1 + max(0, n.l)) / 2 in a for the key
//     light u_light_dir (0 is the cleared background);
//   WRITE_CURVATURE (CURVATURE_LOCATION): principal curvatures (RG32F k_max, k_min, 1/world
//     units, positive = concave) from the screen-space derivatives of this fragment's own view
//     position and normal (lib/shape_operator.glsl; docs/curvature-ao.md, "The G-buffer
//     pipeline"). A 2x2 quad's derivatives come from one primitive, so they never cross a
//     silhouette; within a triangle they see its plane and its interpolated vertex normals;
//   WRITE_SURFACE (SURFACE_LOCATION): the glTF material's emissive colour (linear RGB: factor x
//     sRGB-decoded texture) and, in alpha, its baked occlusion 1 + strength *
//     (occlusionTexture.r - 1) (1 = open), RGBA16F;
//   WRITE_MOTION (MOTION_LOCATION): the motion vector (effects/gbuffer.py): xy = this pixel's
//     centre minus the point's previous position, pixels; z = its previous linear depth (the
//     previous clip w, = -z of the previous view for a perspective projection), RGBA32F.
// Surfaces are two-sided: a back face gets the flipped normal, as glTF's doubleSided does.
// Two normals: the geometric one (the interpolated vertex normal), which the normal target and
// the curvature hold for the AO effects, and the shading one, which lights the surface: with
// NORMAL_MAP the glTF normal texture's tangent-space normal n_t = (2 t - 1) * (scale, scale, 1)
// turned into view space by the frame (T, B, N), with T the vertex tangent made orthogonal to N
// and B = cross(N, T) * (bitangent sign). AO_NORMAL_MAP gives the AO the shading normal too.
// BASE_TEXTURE: the batch has a base-colour texture (without, the colour is the vertex colour).
// VERTEX_COLOR: the batch's vertex colours differ (without, u_color holds its one colour).
#include "lib/frame_uniforms.glsl"
#include "lib/geometric_normal.glsl"
#ifdef WRITE_CURVATURE
#include "lib/shape_operator.glsl"
#endif

in vec3 v_view_normal;
in float v_depth;  // linear depth, world units
#ifdef WRITE_CURVATURE
in vec3 v_view_position;
#endif
#if defined(BASE_TEXTURE) || defined(NORMAL_MAP) || defined(WRITE_SURFACE)
in vec2 v_uv;
#endif
#ifdef VERTEX_COLOR
in vec4 v_color;
#else
uniform vec4 u_color;  // the batch's one vertex colour (engine/scene/model.py)
#define v_color u_color
#endif
#ifdef NORMAL_MAP
in vec4 v_view_tangent;
in vec2 v_uv1;
uniform sampler2D u_normal_map;  // linear RGB, not sRGB
uniform float u_normal_scale;
#endif

uniform sampler2D u_base_color;
#ifdef ALPHA_MASK
// glTF alpha MASK: a fragment whose base-colour alpha is below the cutoff is discarded, so every
// AO effect sees the cut-out.
uniform float u_alpha_cutoff;
#endif
#ifdef MIRRORED_REPEAT
// Mirrored repeat per axis (moderngl sets only REPEAT or CLAMP_TO_EDGE): a mirrored axis's
// texture holds the image and its mirror side by side and repeats (engine/render/gpu_scene.py
// mirror_tile), so its uv is halved here: no fold, so the implicit derivatives pick the mip level.
uniform vec2 u_mirror_scale;  // 0.5 on a mirrored axis, else 1
#endif

#ifdef WRITE_DEPTH
layout(location = DEPTH_LOCATION) out float out_depth;
#endif
#ifdef WRITE_NORMAL
layout(location = NORMAL_LOCATION) out vec4 out_normal;
#endif
#ifdef WRITE_ALBEDO
layout(location = ALBEDO_LOCATION) out vec4 out_albedo;
uniform vec3 u_light_dir;  // the composite's key light, view space, unit
#endif
#ifdef WRITE_CURVATURE
layout(location = CURVATURE_LOCATION) out vec2 out_curvature;
#endif
#ifdef WRITE_SURFACE
layout(location = SURFACE_LOCATION) out vec4 out_surface;
uniform vec3 u_emissive;             // emissiveFactor (times KHR_materials_emissive_strength)
uniform sampler2D u_emissive_map;    // sRGB: sampling linearises; white without one
uniform sampler2D u_occlusion_map;   // linear, R channel; white without one
uniform float u_occlusion_strength;  // 0 without an occlusion texture
#ifdef NORMAL_MAP
uniform ivec2 u_surface_uv;          // which uv column each map reads: 0 in_uv, 1 in_uv1
#endif
#endif
#ifdef WRITE_MOTION
in vec4 v_prev_clip;
layout(location = MOTION_LOCATION) out vec4 out_motion;
#endif

void main() {
    // The facet normal's position is rebuilt from the pixel and its depth: v_view_position
    // is interpolated only for WRITE_CURVATURE.
    vec3 n = geometric_normal(v_view_normal,
                              view_position(gl_FragCoord.xy * u_viewport.zw, v_depth));
    vec3 shading = n;
#ifdef NORMAL_MAP
    vec3 t = v_view_tangent.xyz - n * dot(n, v_view_tangent.xyz);
    if (dot(t, t) > 1e-12) {
        t = normalize(t);
        vec3 b = cross(n, t) * (v_view_tangent.w < 0.0 ? -1.0 : 1.0);
        vec3 tn = texture(u_normal_map, v_uv1).xyz * 2.0 - 1.0;
        tn.xy *= u_normal_scale;
        vec3 mapped = t * tn.x + b * tn.y + n * tn.z;
        if (dot(mapped, mapped) > 1e-12) {
            shading = normalize(mapped);
        }
    }
#endif
    if (!gl_FrontFacing) {
        n = -n;
        shading = -shading;
    }
#ifdef AO_NORMAL_MAP
    n = shading;
#endif
#ifdef WRITE_DEPTH
    out_depth = v_depth;
#endif
#ifdef WRITE_NORMAL
    out_normal = vec4(n, v_depth);  // w: the linear depth (one fetch for both)
#endif
#ifndef BASE_TEXTURE
    vec4 albedo = v_color;  // an untextured batch samples nothing (the texture would be white)
#else
#ifdef MIRRORED_REPEAT
    vec4 texel = texture(u_base_color, v_uv * u_mirror_scale);
#else
    vec4 texel = texture(u_base_color, v_uv);
#endif
    vec4 albedo = v_color * texel;
#endif
#ifdef ALPHA_MASK
    // A discard turns off the early depth test for the whole draw: only alpha-MASK materials
    // get this variant (engine/scene/model.py, MaterialVariant).
    if (albedo.a < u_alpha_cutoff) {
        discard;
    }
#endif
#ifdef WRITE_ALBEDO
    out_albedo = vec4(albedo.rgb, 0.5 + 0.5 * max(dot(shading, u_light_dir), 0.0));
#endif
#ifdef WRITE_SURFACE
    vec2 uv_emissive = v_uv, uv_occlusion = v_uv;
#ifdef NORMAL_MAP
    if (u_surface_uv.x == 1) uv_emissive = v_uv1;
    if (u_surface_uv.y == 1) uv_occlusion = v_uv1;
#endif
    float occlusion = 1.0 + u_occlusion_strength * (texture(u_occlusion_map, uv_occlusion).r - 1.0);
    out_surface = vec4(u_emissive * texture(u_emissive_map, uv_emissive).rgb, occlusion);
#endif
#ifdef WRITE_MOTION
    vec2 prev_px = (v_prev_clip.xy / v_prev_clip.w * 0.5 + 0.5) * u_viewport.xy;
    out_motion = vec4(gl_FragCoord.xy - prev_px, v_prev_clip.w, 0.0);
#endif
#ifdef WRITE_CURVATURE
    out_curvature = shape_operator_curvatures(n, dFdx(v_view_position), dFdy(v_view_position),
                                              dFdx(n), dFdy(n));
#endif
}
