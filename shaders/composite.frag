// Composite: the lit image or one debug view, sRGB-encoded, into the output target.
// Inputs: u_depth (linear depth, 0 = background) and, by view, u_albedo, u_normal, u_ao or
// u_ao_raw (occlusion A), u_curvature (k_max, k_min in 1/world units, positive = concave),
// u_surface (glTF emissive RGB, baked occlusion in alpha; with HAS_SURFACE in the lit view).
// Defines (from the view table, effects/composite.py VIEWS): VIEW_<NAME> for every view and
// VIEW, the one shown.
#include "lib/frame.glsl"

in vec2 v_uv;
out vec4 out_color;

uniform sampler2D u_depth;
uniform sampler2D u_albedo;
uniform sampler2D u_normal;
uniform sampler2D u_ao;
uniform sampler2D u_ao_raw;
uniform sampler2D u_curvature;
uniform sampler2D u_surface;  // glTF emissive RGB and baked occlusion (HAS_SURFACE, views)
uniform float u_baked_ao;
uniform sampler2D u_transparent;  // glTF BLEND surfaces: premultiplied RGB, coverage (HAS_TRANSPARENT)

uniform vec3 u_light_dir;
uniform float u_ambient;
uniform float u_key;
uniform float u_curvature_scale;

vec3 srgb_encode(vec3 c) {
    c = clamp(c, 0.0, 1.0);
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(0.0031308, c));
}

float occlusion(ivec2 px) {
#if VIEW == VIEW_AO_RAW
    return texelFetch(u_ao_raw, px, 0).r;
#else
    return texelFetch(u_ao, px, 0).r;
#endif
}

void main() {
    ivec2 px = ivec2(gl_FragCoord.xy);
    float d = texelFetch(u_depth, px, 0).r;
#ifdef HAS_TRANSPARENT
    vec4 over = texelFetch(u_transparent, px, 0);  // premultiplied "over" the opaque image
#endif
    if (d <= 0.0) {
        vec3 sky = mix(vec3(0.16, 0.17, 0.19), vec3(0.40, 0.42, 0.45), v_uv.y);
#ifdef HAS_TRANSPARENT
        sky = sky * (1.0 - over.a) + over.rgb;
#endif
        out_color = vec4(srgb_encode(sky), 1.0);
        return;
    }
    vec3 c;
#if VIEW == VIEW_COMPOSITE
    vec3 albedo = texelFetch(u_albedo, px, 0).rgb;
    vec3 n = texelFetch(u_normal, px, 0).xyz;
    float A = occlusion(px);
    float baked = 1.0;
    vec3 emitted = vec3(0.0);
#ifdef HAS_SURFACE
    vec4 surface = texelFetch(u_surface, px, 0);
    baked = mix(1.0, surface.a, u_baked_ao);
    emitted = surface.rgb;
#endif
    c = albedo * (u_ambient * (1.0 - A) * baked + u_key * max(dot(n, u_light_dir), 0.0))
        + emitted;
#ifdef HAS_TRANSPARENT
    c = c * (1.0 - over.a) + over.rgb;
#endif
#elif VIEW == VIEW_AO || VIEW == VIEW_AO_RAW
    out_color = vec4(vec3(1.0 - occlusion(px)), 1.0);  // debug views are display values
    return;
#elif VIEW == VIEW_CURVATURE
    vec2 k = texelFetch(u_curvature, px, 0).rg;
    float t = tanh(0.5 * (k.x + k.y) * u_curvature_scale * u_clip.w);
    c = t > 0.0 ? mix(vec3(0.92), vec3(0.85, 0.15, 0.1), t)
                : mix(vec3(0.92), vec3(0.1, 0.3, 0.85), -t);
    out_color = vec4(c, 1.0);
    return;
#elif VIEW == VIEW_NORMAL
    out_color = vec4(texelFetch(u_normal, px, 0).xyz * 0.5 + 0.5, 1.0);
    return;
#elif VIEW == VIEW_DEPTH
    float t = (d - u_depth_range.x) / max(u_depth_range.y - u_depth_range.x, 1e-9);
    out_color = vec4(vec3(1.0 - clamp(t, 0.0, 1.0)), 1.0);
    return;
#elif VIEW == VIEW_ALBEDO
    c = texelFetch(u_albedo, px, 0).rgb;
#elif VIEW == VIEW_BAKED
    out_color = vec4(vec3(texelFetch(u_surface, px, 0).a), 1.0);  // a display value, as ao
    return;
#elif VIEW == VIEW_EMISSIVE
    c = texelFetch(u_surface, px, 0).rgb;
#endif
    out_color = vec4(srgb_encode(c), 1.0);
}
